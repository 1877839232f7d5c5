//! Times [`reinitialize`] on the implicit sphere |x|² − R² and writes the grids that
//! scripts/compare/reinit_skfmm.py compares with scikit-fmm: `input.npy` (φ on the whole box,
//! x slowest), `curvkit.npy` (the reinitialized band on the same box, NaN outside it) and
//! `exact.npy` (the exact signed distance).
//!
//! Run with `cargo run --release -p curvkit --example reinit_timing -- OUT_DIR [RADIUS SPACING]`
//! (defaults 25 and 0.25); it prints one JSON line with the timings.

use std::path::PathBuf;
use std::time::Instant;

use curvkit::convert::{
    ReinitParams, ShapeGridParams, ShapeValues, reinitialize, sparse_grid_from_shape,
};
use curvkit::io::npy::write_npy;
use curvkit::shapes::{Shape3, Sphere};
use curvkit::{Error, Vec3};

fn main() -> curvkit::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().ok_or_else(|| {
        Error::InvalidInput("usage: reinit_timing OUT_DIR [RADIUS SPACING]".into())
    })?);
    let number = |s: Option<String>, default: f64| {
        s.map_or(Ok(default), |s| {
            s.parse::<f64>()
                .map_err(|e| Error::InvalidInput(format!("{s}: {e}")))
        })
    };
    let radius = number(args.next(), 25.0)?;
    let h = number(args.next(), 0.25)?;
    let sphere = Sphere::new(Vec3::zeros(), radius)?;
    let implicit = ShapeGridParams {
        values: ShapeValues::Implicit,
        band_half_width: 4.0,
    };
    let grid = sparse_grid_from_shape(&sphere, h, &implicit)?;
    let params = ReinitParams::default();
    let mut times = Vec::new();
    let mut result = None;
    for _ in 0..5 {
        let start = Instant::now();
        result = Some(reinitialize(&grid, &params)?);
        times.push(start.elapsed().as_secs_f64());
    }
    let (out_grid, report) = result.ok_or_else(|| Error::Empty("no run".into()))?;
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    // the dense box: the band plus the old band's margin
    let n = ((radius / h) + 6.0).ceil() as i64;
    let side = (2 * n + 1) as usize;
    let mut input = Vec::with_capacity(side * side * side);
    let mut reinit = Vec::with_capacity(side * side * side);
    let mut exact = Vec::with_capacity(side * side * side);
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let p = Vec3::new(i as f64, j as f64, k as f64) * h;
                input.push(sphere.implicit(p));
                exact.push(sphere.signed_distance(p));
                reinit.push(out_grid.probe([i, j, k]).unwrap_or(f64::NAN));
            }
        }
    }
    let shape = [side, side, side];
    write_npy(&out.join("input.npy"), &shape, &input)?;
    write_npy(&out.join("curvkit.npy"), &shape, &reinit)?;
    write_npy(&out.join("exact.npy"), &shape, &exact)?;
    println!(
        "{{\"radius\": {radius}, \"spacing\": {h}, \"band_points\": {}, \"seconds\": {median}, \
         \"points_per_second\": {}, \"threads\": {}, \"eikonal_max_after\": {}}}",
        report.band_points_after,
        report.band_points_after as f64 / median,
        rayon::current_num_threads(),
        report.after.max
    );
    Ok(())
}
