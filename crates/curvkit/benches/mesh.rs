//! Mesh curvature on a ~1M-vertex geodesic sphere (frequency 316: 998 562 vertices, 1 997 120
//! faces): connectivity build, the orientation repair on a consistent mesh, the discrete operators (H, K, κ1, κ2) with and without the
//! connectivity build, the default (auto: all well shaped here, so the operators plus the
//! shape test), the fit at every vertex, the curvature tensor, and reading the mesh back from a
//! binary PLY; then auto on a mesh where a third of the vertices take the fit.
//! Throughput is in vertices per second.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use curvkit::curvature::mesh::{MeshMethod, MeshParams, estimate};
use curvkit::io::ply::{PlyData, PlyFormat, read_ply, write_ply};
use curvkit::shapes::mesh::{icosphere, split_edges};
use curvkit::surface::mesh::TriMesh;
use curvkit::{NoProgress, Quality, Vec3};

fn mesh_benches(c: &mut Criterion) {
    let mesh = icosphere(Vec3::zeros(), 1.0, 316).expect("sphere mesh");
    let n = mesh.vertex_count() as u64;
    let positions = mesh.positions().to_vec();
    let triangles = mesh.triangles().to_vec();

    let mut g = c.benchmark_group("mesh_1M_sphere");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n));
    g.bench_function("connectivity", |b| {
        b.iter(|| TriMesh::new(black_box(positions.clone()), black_box(triangles.clone())))
    });
    g.bench_function("orient_consistently_already_consistent", |b| {
        b.iter(|| black_box(mesh.clone()).orient_consistently())
    });
    let params = MeshParams {
        method: MeshMethod::Operators,
        ..MeshParams::default()
    };
    g.bench_function("operators_H_K_k1_k2", |b| {
        b.iter(|| estimate(black_box(&mesh), &params, &NoProgress))
    });
    g.bench_function("operators_including_connectivity", |b| {
        b.iter(|| {
            let m = TriMesh::new(positions.clone(), triangles.clone()).expect("mesh");
            estimate(&m, &params, &NoProgress)
        })
    });
    let auto = MeshParams::default();
    g.bench_function("auto_default_all_well_shaped", |b| {
        b.iter(|| estimate(black_box(&mesh), &auto, &NoProgress))
    });
    let fit = MeshParams {
        method: MeshMethod::Fit,
        ..MeshParams::default()
    };
    g.bench_function("fit_default_60_vertices", |b| {
        b.iter(|| estimate(black_box(&mesh), &fit, &NoProgress))
    });
    let tensor = MeshParams {
        method: MeshMethod::Tensor,
        ..MeshParams::default()
    };
    g.bench_function("tensor_1ring_with_directions", |b| {
        b.iter(|| estimate(black_box(&mesh), &tensor, &NoProgress))
    });

    let dir = std::env::temp_dir().join(format!("curvkit-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("sphere-1M.ply");
    let data = PlyData {
        positions,
        faces: triangles,
        ..PlyData::default()
    };
    write_ply(&path, &data, PlyFormat::BinaryLittleEndian).expect("write PLY");
    g.bench_function("read_binary_ply", |b| b.iter(|| read_ply(black_box(&path))));
    g.finish();

    // A third of the vertices need the fit: a well-shaped sphere beside a sphere full of slivers.
    let mixed = two_spheres_one_irregular();
    let fitted = estimate(&mixed, &auto, &NoProgress)
        .expect("auto")
        .quality
        .iter()
        .filter(|q| q.contains(Quality::FITTED))
        .count();
    eprintln!(
        "mesh_1M_third_fitted: {fitted} of {} vertices fitted",
        mixed.vertex_count()
    );
    let mut g = c.benchmark_group("mesh_1M_third_fitted");
    g.sample_size(10);
    g.throughput(Throughput::Elements(mixed.vertex_count() as u64));
    g.bench_function("auto_default", |b| {
        b.iter(|| estimate(black_box(&mixed), &auto, &NoProgress))
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

/// An icosphere of 665,642 vertices and, beside it, one of 225,002 vertices with 75,000 edges
/// split near an end (300,002 vertices, its own component, fitted throughout: 31%).
fn two_spheres_one_irregular() -> TriMesh {
    let good = icosphere(Vec3::zeros(), 1.0, 258).expect("sphere mesh");
    let centre = Vec3::new(3.0, 0.0, 0.0);
    let base = icosphere(centre, 1.0, 150).expect("sphere mesh");
    let slivers = split_edges(&base, 75_000, 2e-3, 1, |p| {
        centre + (p - centre).normalize()
    })
    .expect("split edges");
    let (mut positions, mut triangles) = good.into_parts();
    let offset = positions.len() as u32;
    let (p, t) = slivers.into_parts();
    positions.extend(p);
    triangles.extend(t.into_iter().map(|f| f.map(|v| v + offset)));
    TriMesh::new(positions, triangles).expect("mesh")
}

criterion_group!(benches, mesh_benches);
criterion_main!(benches);
