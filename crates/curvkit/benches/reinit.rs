//! Reinitialization throughput on the sparse sphere R = 50, Δx = 0.25 of benches/level_set.rs,
//! in output band points per second: the implicit function |x|² − R² (no distance) through
//! second- and first-order fast marching and the local redistancing (band half-width 3).
//! scripts/compare/reinit_skfmm.py compares with scikit-fmm.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use curvkit::Vec3;
use curvkit::convert::{
    ReinitMethod, ReinitOrder, ReinitParams, ShapeGridParams, ShapeValues, reinitialize,
    sparse_grid_from_shape,
};
use curvkit::shapes::Sphere;

fn reinit(c: &mut Criterion) {
    let sphere = Sphere::new(Vec3::zeros(), 50.0).expect("valid sphere");
    let implicit = ShapeGridParams {
        values: ShapeValues::Implicit,
        band_half_width: 4.0,
    };
    let grid = sparse_grid_from_shape(&sphere, 0.25, &implicit).expect("sphere band");
    let mut group = c.benchmark_group("reinit_sphere_r50_dx0.25");
    group.sample_size(10);
    for (name, method) in [
        (
            "fast-marching-2",
            ReinitMethod::FastMarching(ReinitOrder::Second),
        ),
        (
            "fast-marching-1",
            ReinitMethod::FastMarching(ReinitOrder::First),
        ),
        ("local", ReinitMethod::Local),
    ] {
        let params = ReinitParams {
            method,
            ..Default::default()
        };
        let (_, report) = reinitialize(&grid, &params).expect("reinitialize");
        group.throughput(Throughput::Elements(report.band_points_after as u64));
        group.bench_function(name, |b| {
            b.iter(|| reinitialize(&grid, &params).expect("reinitialize"))
        });
    }
    group.finish();
}

criterion_group!(benches, reinit);
criterion_main!(benches);
