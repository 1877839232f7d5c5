//! Point-cloud curvature on a 1M-point sphere, k = 20, d = 2: each stage and the whole pipeline,
//! in points per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use curvkit::curvature::point_cloud::{
    Orientation, OrientationInputs, PointCloudCurvatureParams, estimate, fit_jets,
    jet::FitSettings, orient_normals, pca_normals,
};
use curvkit::shapes::Sphere;
use curvkit::shapes::sample::uniform;
use curvkit::spatial::{NeighbourIndex, Neighbourhood};
use curvkit::surface::point_cloud::PointCloud;
use curvkit::{NoProgress, Vec3};

const N: usize = 1_000_000;
const K: usize = 20;

fn bench(c: &mut Criterion) {
    let sphere = Sphere::new(Vec3::zeros(), 1.0).unwrap();
    let points = uniform(&sphere, N);
    let n = points.len();
    let cloud = PointCloud::from_points(&points).unwrap();
    let hood = Neighbourhood::Nearest { k: K };
    let index = NeighbourIndex::build(&cloud).unwrap();
    let nb = index.query(&hood, &NoProgress).unwrap();
    let pca = pca_normals(&points, 3, &nb, 0.5, &NoProgress);
    let mut oriented = pca.normals.clone();
    let mut quality = pca.quality.clone();
    let mst = Orientation::MinimumSpanningTree { graph_k: 8 };
    orient_normals(
        &points,
        &mut oriented,
        &mut quality,
        &nb,
        mst,
        OrientationInputs::default(),
        &NoProgress,
    )
    .unwrap();
    let settings = FitSettings {
        degree: 2,
        dimension: 3,
        max_condition: 1e6,
    };

    let mut g = c.benchmark_group("point_cloud_1M_sphere_k20");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("tree_build", |b| {
        b.iter(|| NeighbourIndex::build(&cloud).unwrap())
    });
    g.bench_function("knn_queries", |b| {
        b.iter(|| index.query(&hood, &NoProgress).unwrap())
    });
    g.bench_function("pca_normals", |b| {
        b.iter(|| pca_normals(&points, 3, &nb, 0.5, &NoProgress))
    });
    g.bench_function("mst_orientation", |b| {
        b.iter(|| {
            let mut normals = pca.normals.clone();
            let mut q = pca.quality.clone();
            orient_normals(
                &points,
                &mut normals,
                &mut q,
                &nb,
                mst,
                OrientationInputs::default(),
                &NoProgress,
            )
            .unwrap();
            normals
        })
    });
    g.bench_function("jet_fit_d2", |b| {
        b.iter(|| fit_jets(&points, &nb, &oriented, &quality, &settings, &NoProgress))
    });
    for (name, orientation) in [
        ("pipeline_mst", mst),
        (
            "pipeline_viewpoint",
            Orientation::TowardViewpoint(Vec3::zeros()),
        ),
    ] {
        let params = PointCloudCurvatureParams {
            neighbourhood: hood,
            degree: 2,
            orientation,
            ..Default::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| estimate(&cloud, &params, &NoProgress).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
