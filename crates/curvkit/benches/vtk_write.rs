//! Writing a curvature `.vtp` of the ~1M-vertex geodesic sphere (frequency 316: 998 562
//! vertices, 1 997 120 triangles; the operators' field) with each compressor, to a file in the
//! temporary folder: the write stage of `curvkit curvature` on a mesh (issue 17).
//! Throughput is in vertices per second.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use curvkit::NoProgress;
use curvkit::Vec3;
use curvkit::curvature::mesh::{MeshMethod, MeshParams, estimate};
use curvkit::io::vtk::{Compressor, VtkWriteOptions, write_poly_data};
use curvkit::shapes::mesh::icosphere;

fn vtk_write(c: &mut Criterion) {
    let mesh = icosphere(Vec3::zeros(), 1.0, 316).expect("sphere mesh");
    let params = MeshParams {
        method: MeshMethod::Operators,
        ..MeshParams::default()
    };
    let field = estimate(&mesh, &params, &NoProgress).expect("curvature");
    let path = std::env::temp_dir().join(format!("curvkit-bench-{}.vtp", std::process::id()));
    let mut g = c.benchmark_group("vtp_write_1M_sphere");
    g.sample_size(10);
    g.throughput(Throughput::Elements(field.len() as u64));
    for (name, compression) in [
        ("zlib", Compressor::Zlib),
        ("lz4", Compressor::Lz4),
        ("none", Compressor::None),
    ] {
        let options = VtkWriteOptions {
            compression,
            ..VtkWriteOptions::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| write_poly_data(black_box(&path), &field, &options).expect("write"))
        });
    }
    g.finish();
    let _ = std::fs::remove_file(&path);
}

criterion_group!(benches, vtk_write);
criterion_main!(benches);
