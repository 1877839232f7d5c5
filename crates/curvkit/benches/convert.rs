//! Conversion throughput on the sparse signed-distance sphere R = 50, Δx = 0.25 (band
//! half-width 3 voxels, as in benches/level_set.rs), in band (active) points per second:
//! marching cubes (the mesh connectivity build included) and level set → points.
//! Target: ≥ 2·10⁷ band points/s on 2 cores (docs/conversions.md).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use curvkit::Vec3;
use curvkit::convert::{ShapeGridParams, level_set_points, marching_cubes, sparse_grid_from_shape};
use curvkit::shapes::Sphere;

fn convert(c: &mut Criterion) {
    let sphere = Sphere::new(Vec3::zeros(), 50.0).expect("valid sphere");
    let grid =
        sparse_grid_from_shape(&sphere, 0.25, &ShapeGridParams::default()).expect("sphere band");
    let mut group = c.benchmark_group("convert_sphere_r50_dx0.25");
    group.sample_size(10);
    group.throughput(Throughput::Elements(grid.active_count() as u64));
    group.bench_function("marching_cubes", |b| {
        b.iter(|| marching_cubes(&grid).expect("mesh"))
    });
    group.bench_function("level_set_points", |b| {
        b.iter(|| level_set_points(&grid).expect("points"))
    });
    group.finish();
}

criterion_group!(benches, convert);
criterion_main!(benches);
