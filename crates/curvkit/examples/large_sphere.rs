//! A signed-distance sphere R = 200 at Δx = 0.25, built straight into a sparse narrow band and
//! run through the General Formula end to end — the memory check of the level-set grids.
//!
//! Run with `cargo run --release -p curvkit --example large_sphere` under `/usr/bin/time -v` to
//! see the peak resident memory.

use std::time::Instant;

use curvkit::convert::{ShapeGridParams, sparse_grid_from_shape};
use curvkit::curvature::level_set::{LevelSetParams, estimate};
use curvkit::shapes::Sphere;
use curvkit::{NoProgress, Vec3};

fn main() -> curvkit::Result<()> {
    let radius = 200.0;
    let spacing = 0.25;
    let start = Instant::now();
    let sphere = Sphere::new(Vec3::zeros(), radius)?;
    let grid = sparse_grid_from_shape(&sphere, spacing, &ShapeGridParams::default())?;
    let built = start.elapsed();
    println!(
        "sparse band: {} tiles, {} active points, {:.0} MiB, built in {:.2} s",
        grid.tile_count(),
        grid.active_count(),
        grid.memory_bytes() as f64 / (1 << 20) as f64,
        built.as_secs_f64()
    );
    let start = Instant::now();
    let field = estimate(&grid, &LevelSetParams::default(), &NoProgress)?;
    let elapsed = start.elapsed().as_secs_f64();
    let (mut max_err, mut sum_err) = (0.0f64, 0.0);
    for &h in &field.mean {
        let e = (h - 1.0 / radius).abs();
        max_err = max_err.max(e);
        sum_err += e;
    }
    println!(
        "general formula: {} surface points ({} valid) in {:.2} s = {:.3e} points/s",
        field.len(),
        field.valid_count(),
        elapsed,
        field.len() as f64 / elapsed
    );
    println!(
        "H = 1/R = {:.6}: mean |error| {:.3e}, max |error| {:.3e}",
        1.0 / radius,
        sum_err / field.len() as f64,
        max_err
    );
    Ok(())
}
