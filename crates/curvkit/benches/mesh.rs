//! Mesh curvature on a ~1M-vertex geodesic sphere (frequency 316: 998 562 vertices, 1 997 120
//! faces): connectivity build, the discrete operators (H, K, κ1, κ2) with and without the
//! connectivity build, the curvature tensor, and reading the mesh back from a binary PLY.
//! Throughput is in vertices per second.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use curvkit::curvature::mesh::{MeshMethod, MeshParams, estimate};
use curvkit::io::ply::{PlyData, PlyFormat, read_ply, write_ply};
use curvkit::shapes::mesh::icosphere;
use curvkit::surface::mesh::TriMesh;
use curvkit::{NoProgress, Vec3};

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
    let params = MeshParams::default();
    g.bench_function("operators_H_K_k1_k2", |b| {
        b.iter(|| estimate(black_box(&mesh), &params, &NoProgress))
    });
    g.bench_function("operators_including_connectivity", |b| {
        b.iter(|| {
            let m = TriMesh::new(positions.clone(), triangles.clone()).expect("mesh");
            estimate(&m, &params, &NoProgress)
        })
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
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, mesh_benches);
criterion_main!(benches);
