//! Times reading `.vdb` level sets into curvkit's sparse grid, the curvkit side of
//! `scripts/compare/vdb_read_pyopenvdb.py` (pyopenvdb reading the same files).
//!
//! `cargo run --release -p curvkit --example vdb_read -- FILE.vdb...` prints one JSON line per
//! file: active voxels, leaves' worth of sparse tiles, and the best of 5 reads in seconds, with
//! the file read from the page cache and the parse (decompression and sparse-grid build) apart.

use std::time::Instant;

use curvkit::io::vdb::parse_vdb;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for path in std::env::args().skip(1) {
        let (mut read, mut parse) = (f64::INFINITY, f64::INFINITY);
        let mut summary = String::new();
        for _ in 0..5 {
            let start = Instant::now();
            let bytes = std::fs::read(&path)?;
            let loaded = start.elapsed().as_secs_f64();
            let level_set = parse_vdb(&bytes, None)?;
            let total = start.elapsed().as_secs_f64();
            read = read.min(total);
            parse = parse.min(total - loaded);
            summary = format!(
                "\"active_voxels\": {}, \"tiles\": {}, \"half_float\": {}, \"compression\": \"{:?}\"",
                level_set.active_voxels,
                level_set.grid.tile_count(),
                level_set.half_float,
                level_set.compression
            );
        }
        println!(
            "{{\"file\": \"{path}\", {summary}, \"seconds\": {read:.3}, \"parse_seconds\": {parse:.3}}}"
        );
    }
    Ok(())
}
