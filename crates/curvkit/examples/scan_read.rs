//! Times reading scan files (`.las`, `.laz`, `.e57`, `.pcd`) into a point cloud, nothing else,
//! for the reading-speed comparison with laspy/lazrs (`scripts/compare/laz_read.py` makes the
//! file and times laspy on it).
//!
//! Run with `cargo run --release -p curvkit --example scan_read -- FILE [REPEATS]` (default 3);
//! it prints one line per read: seconds, points, and millions of points a second.

use std::path::PathBuf;
use std::time::Instant;

use curvkit::io::point_formats::read_point_cloud;
use curvkit::{Error, Result};

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(
        args.next()
            .ok_or_else(|| Error::InvalidInput("usage: scan_read FILE [REPEATS]".into()))?,
    );
    let repeats: usize = match args.next() {
        Some(s) => s
            .parse()
            .map_err(|e| Error::InvalidInput(format!("{s}: {e}")))?,
        None => 3,
    };
    for _ in 0..repeats {
        let start = Instant::now();
        let cloud = read_point_cloud(&path)?;
        let seconds = start.elapsed().as_secs_f64();
        println!(
            "curvkit {} points in {seconds:.3} s ({:.2} M points/s)",
            cloud.len(),
            cloud.len() as f64 / seconds / 1e6
        );
    }
    Ok(())
}
