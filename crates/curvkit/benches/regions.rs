//! Refinement regions on a level-set-like field: a plane z = 0 of 2000 × 2000 grid samples
//! (4·10⁶, in 8 × 8 tiles, tile by tile as the level-set estimators emit them) with every 20th
//! row of samples flagged (5%, 2·10⁵ flagged samples in 100 lines): components, statistics,
//! Berger–Rigoutsos boxes and tile levels, in samples per second. The `detect` pipeline's budget
//! is 10⁷ surface points/s end to end, most of it curvature.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use curvkit::regions::{RegionParams, find_regions};
use curvkit::{CurvatureField, GridFrame, GridSamples, Quality, SampleAdjacency, Vec3};

fn plane(side: i64) -> (CurvatureField, Vec<bool>) {
    let tile = 8;
    let mut indices = Vec::with_capacity((side * side) as usize);
    for ty in 0..side / tile {
        for tx in 0..side / tile {
            for y in 0..tile {
                for x in 0..tile {
                    indices.push([tx * tile + x, ty * tile + y, 0]);
                }
            }
        }
    }
    let n = indices.len();
    let flags: Vec<bool> = indices.iter().map(|ijk| ijk[1] % 20 == 0).collect();
    let frame = GridFrame {
        origin: Vec3::zeros(),
        spacing: 0.01,
    };
    let kappa: Vec<f64> = indices
        .iter()
        .map(|&[x, y, _]| {
            if y % 20 == 0 {
                1.0 + (x % 100) as f64
            } else {
                0.0
            }
        })
        .collect();
    let field = CurvatureField {
        dimension: 3,
        positions: indices
            .iter()
            .map(|&[x, y, z]| Vec3::new(x as f64, y as f64, z as f64) * frame.spacing)
            .collect(),
        normals: vec![Vec3::z(); n],
        mean: kappa.iter().map(|k| k / 2.0).collect(),
        gaussian: vec![0.0; n],
        principal_first: kappa,
        principal_second: vec![0.0; n],
        quality: vec![Quality::GOOD; n],
        method: "bench".into(),
        adjacency: SampleAdjacency::Grid(GridSamples { frame, indices }),
        ..CurvatureField::default()
    };
    (field, flags)
}

fn regions(c: &mut Criterion) {
    let (field, flags) = plane(2000);
    let mut group = c.benchmark_group("regions_plane_4M_5pct");
    group.sample_size(10);
    group.throughput(Throughput::Elements(field.len() as u64));
    for (name, margin) in [("margin-0", 0.0), ("margin-2dx", 0.02)] {
        let params = RegionParams {
            margin,
            ..Default::default()
        };
        let found = find_regions(&field, &flags, &params).expect("regions");
        eprintln!(
            "{name}: {} regions, {} boxes, {} tiles, {} members",
            found.regions.len(),
            found.boxes.len(),
            found.tiles.len(),
            found.summary.member_samples
        );
        group.bench_function(name, |b| {
            b.iter(|| find_regions(&field, &flags, &params).expect("regions"))
        });
    }
    group.finish();
}

criterion_group!(benches, regions);
criterion_main!(benches);
