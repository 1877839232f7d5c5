//! The whole detection pipeline — curvature, feature flags, surface types and refinement regions
//! — on trenches, in samples per second. Targets (docs/performance.md): a sparse level-set trench
//! of a few million surface points at ≥ 10⁷ points/s on 2 cores (20× ViennaLS's
//! `DetectFeatures`, 5.3·10⁵ points/s), and on a trench mesh and point cloud of about 10⁶
//! samples detection adding at most 20% to the curvature time.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use curvkit::convert::{ShapeGridParams, sparse_grid_from_shape};
use curvkit::curvature::{level_set, mesh, point_cloud};
use curvkit::detect::{DetectParams, detect};
use curvkit::shapes::FeatureShape;
use curvkit::surface::mesh::TriMesh;
use curvkit::surface::point_cloud::PointCloud;
use curvkit::{CurvatureField, NoProgress};

/// A trench 4 wide and 2 deep across a plane of half-extent `half_extent`, rotated by 30° about
/// z so that its edges are not grid-aligned.
fn trench(half_extent: f64) -> FeatureShape {
    FeatureShape::trench(4.0, 2.0, half_extent)
        .and_then(|t| t.rotated(curvkit::Vec3::z(), 30.0))
        .expect("valid trench")
}

/// Prints what the benchmark detects on `field`: samples, flagged fraction, regions and boxes.
fn describe(name: &str, field: &CurvatureField, params: &DetectParams) {
    let detection = detect(field, params).expect("detection");
    eprintln!(
        "{name}: {} samples, {:.2} % flagged, {} regions, {} boxes",
        field.len(),
        100.0 * detection.features.flagged as f64 / field.len() as f64,
        detection.regions.regions.len(),
        detection.regions.boxes.len()
    );
}

fn level_set_trench(c: &mut Criterion) {
    // ±50 at Δx = 0.05: about 4·10⁶ surface points
    let shape = trench(50.0);
    let grid =
        sparse_grid_from_shape(&shape, 0.05, &ShapeGridParams::default()).expect("trench band");
    let params = DetectParams::default();
    let mut field = CurvatureField::default();
    level_set::estimate_into(&grid, &Default::default(), &NoProgress, &mut field)
        .expect("curvature");
    describe("level-set trench", &field, &params);
    let mut group = c.benchmark_group("detect_level_set_trench_50_dx0.05");
    group.sample_size(10);
    group.throughput(Throughput::Elements(field.len() as u64));
    group.bench_function("curvature+detect", |b| {
        b.iter(|| {
            level_set::estimate_into(&grid, &Default::default(), &NoProgress, &mut field)
                .expect("curvature");
            detect(&field, &params).expect("detection")
        })
    });
    group.bench_function("curvature", |b| {
        b.iter(|| {
            level_set::estimate_into(&grid, &Default::default(), &NoProgress, &mut field)
                .expect("curvature")
        })
    });
    group.bench_function("detect", |b| {
        b.iter(|| detect(&field, &params).expect("detection"))
    });
    group.finish();
}

/// Times the curvature of `estimate` (connectivity and neighbour search included) and the
/// detection on its field separately, so that their ratio is the cost detection adds.
fn curvature_and_detection(c: &mut Criterion, name: &str, estimate: impl Fn() -> CurvatureField) {
    let field = estimate();
    let params = DetectParams::default();
    describe(name, &field, &params);
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    group.throughput(Throughput::Elements(field.len() as u64));
    group.bench_function("curvature", |b| b.iter(&estimate));
    group.bench_function("detect", |b| {
        b.iter(|| detect(&field, &params).expect("detection"))
    });
    group.finish();
}

fn mesh_and_points(c: &mut Criterion) {
    // half-extent 25 at spacing 0.05: about 10⁶ vertices
    let shape = trench(25.0);
    let (positions, triangles) = shape.mesh(0.05).expect("trench mesh").into_parts();
    curvature_and_detection(c, "detect_mesh_trench_25_h0.05", || {
        let mesh = TriMesh::new(positions.clone(), triangles.clone()).expect("mesh");
        mesh::estimate(&mesh, &Default::default(), &NoProgress).expect("curvature")
    });
    let points = shape.points(0.05).expect("trench points");
    curvature_and_detection(c, "detect_points_trench_25_h0.05", || {
        let cloud = PointCloud::from_points(&points).expect("cloud");
        point_cloud::estimate(&cloud, &Default::default(), &NoProgress).expect("curvature")
    });
}

criterion_group!(benches, level_set_trench, mesh_and_points);
criterion_main!(benches);
