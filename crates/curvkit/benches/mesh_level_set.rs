//! Mesh → narrow-band signed distance throughput, in band points per second: a unit icosphere
//! at a spacing that gives about 10⁶ band points (2·10⁵ triangles), or with
//! `CURVKIT_BENCH_FULL=1` about 10⁷ band points from 1.0·10⁶ triangles (frequency 224).
//! docs/mesh-to-level-set.md compares both with OpenVDB's `createLevelSetFromPolygons`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use curvkit::Vec3;
use curvkit::convert::{MeshLevelSetParams, mesh_to_level_set};
use curvkit::shapes::mesh::icosphere;

fn mesh_level_set(c: &mut Criterion) {
    let full = std::env::var_os("CURVKIT_BENCH_FULL").is_some();
    // band points ≈ 4π·2W/Δx² for the unit sphere with W = 3
    let (frequency, spacing) = if full { (224, 0.00275) } else { (100, 0.0087) };
    let mesh = icosphere(Vec3::zeros(), 1.0, frequency).expect("icosphere");
    let params = MeshLevelSetParams {
        spacing: Some(spacing),
        ..Default::default()
    };
    let points = mesh_to_level_set(&mesh, &params)
        .expect("level set")
        .report
        .band_points;
    let mut group = c.benchmark_group("mesh_level_set");
    group.sample_size(10);
    group.throughput(Throughput::Elements(points as u64));
    group.bench_function(
        format!("icosphere_{}_triangles_dx{spacing}", mesh.face_count()),
        |b| b.iter(|| mesh_to_level_set(&mesh, &params).expect("level set")),
    );
    group.finish();
}

criterion_group!(benches, mesh_level_set);
criterion_main!(benches);
