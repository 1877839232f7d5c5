//! Level-set curvature throughput: every method on a sparse signed-distance sphere R = 50,
//! Δx = 0.25 (band half-width 3 voxels), in surface points per second. The reference point is
//! OpenVDB's `CurvatureStencil` at 1.3·10⁷ surface voxels/s on 2 cores (docs/performance.md).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use curvkit::convert::{ShapeGridParams, sparse_grid_from_shape};
use curvkit::curvature::level_set::{LevelSetMethod, LevelSetParams, estimate, estimate_into};
use curvkit::shapes::Sphere;
use curvkit::surface::level_set::{DenseGrid3, SparseGrid3};
use curvkit::{CurvatureField, NoProgress, Vec3};

fn level_set(c: &mut Criterion) {
    let sphere = Sphere::new(Vec3::zeros(), 50.0).expect("valid sphere");
    let grid =
        sparse_grid_from_shape(&sphere, 0.25, &ShapeGridParams::default()).expect("sphere band");
    let mut group = c.benchmark_group("level_set_sphere_r50_dx0.25");
    for method in [
        LevelSetMethod::General,
        LevelSetMethod::ShapeOperator,
        LevelSetMethod::VariationOfNormal,
    ] {
        let params = LevelSetParams {
            method,
            ..Default::default()
        };
        let points = estimate(&grid, &params, &NoProgress)
            .expect("curvature")
            .len();
        group.throughput(Throughput::Elements(points as u64));
        group.bench_function(method.name(), |b| {
            b.iter(|| estimate(&grid, &params, &NoProgress).expect("curvature"))
        });
        // the same into a reused field: no allocation or first-touch page faults of the
        // 116 bytes of output per point, as in a simulation that re-evaluates every step
        let mut field = CurvatureField::default();
        group.bench_function(format!("{}/reused-output", method.name()), |b| {
            b.iter(|| estimate_into(&grid, &params, &NoProgress, &mut field).expect("curvature"))
        });
    }
    group.finish();
    let mut build = c.benchmark_group("level_set_build");
    build.sample_size(10);
    build.throughput(Throughput::Elements(grid.active_count() as u64));
    build.bench_function("sparse_sphere_r50_dx0.25", |b| {
        b.iter(|| sparse_grid_from_shape(&sphere, 0.25, &ShapeGridParams::default()))
    });
    // a dense volume's tiles near the surface, as `curvkit curvature` reads a .vti or .npy:
    // throughput in volume points (the 416³ volume `curvkit shape` writes for this sphere)
    let n = 416;
    let origin = Vec3::repeat(-0.5 * (n - 1) as f64 * 0.25);
    let mut dense = DenseGrid3::from_fn([n; 3], origin, 0.25, |p| p.norm() - 50.0).expect("dense");
    build.throughput(Throughput::Elements((n * n * n) as u64));
    build.bench_function("from_slabs_dense_416", |b| {
        b.iter(|| SparseGrid3::from_slabs(&mut dense, origin, 0.25).expect("tiles"))
    });
    build.finish();
}

criterion_group!(benches, level_set);
criterion_main!(benches);
