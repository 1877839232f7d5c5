//! Hostile inputs of issue 16 that reach the estimators, each regenerated here: neighbourhoods
//! that cannot be served, coincident points, a high-valence fan, meshes near the ends of the f64
//! range, and values beyond Float32. The timings are in `scripts/hostile/cases_estimators.py`.

use curvkit::curvature::mesh::{self, MeshMethod, MeshParams, VERTEX_AREA};
use curvkit::curvature::point_cloud::{
    NormalParams, PointCloudCurvatureParams, estimate, estimate_normals,
};
use curvkit::io::vtk::{VtkWriteOptions, write_poly_data};
use curvkit::shapes::Sphere;
use curvkit::shapes::mesh::icosphere;
use curvkit::shapes::sample;
use curvkit::spatial::{MAX_NEIGHBOURS, NeighbourIndex, Neighbourhood};
use curvkit::surface::mesh::TriMesh;
use curvkit::surface::point_cloud::PointCloud;
use curvkit::{CurvatureField, Error, NoProgress, Quality, Vec3};

// A small seeded generator, so that every input is regenerated the same way.
use curvkit::shapes::sample::SplitMix64 as Rng;

fn random_cloud(n: usize, seed: u64) -> PointCloud {
    let mut rng = Rng(seed);
    PointCloud::from_flat(3, (0..3 * n).map(|_| rng.unit()).collect()).unwrap()
}

/// `n` points on a sphere of `radius` about the origin: a unit sample scaled, so that radii
/// the shape itself refuses (1e-155) can be sampled too.
fn sphere_cloud(n: usize, radius: f64) -> PointCloud {
    let sphere = Sphere::new(Vec3::zeros(), 1.0).unwrap();
    let points: Vec<Vec3> = sample::uniform(&sphere, n)
        .iter()
        .map(|p| p * radius)
        .collect();
    PointCloud::from_points(&points).unwrap()
}

fn with_k(neighbourhood: Neighbourhood) -> PointCloudCurvatureParams {
    PointCloudCurvatureParams {
        neighbourhood,
        ..Default::default()
    }
}

#[test]
fn a_k_the_cloud_cannot_serve_is_a_parameter_error() {
    let cloud = random_cloud(400, 1);
    // k equal to the number of points (which once allocated n² entries), and k above the cap.
    for k in [400, MAX_NEIGHBOURS + 1, 100_000] {
        for hood in [
            Neighbourhood::Nearest { k },
            Neighbourhood::NearestWithin { k, radius: 0.5 },
        ] {
            let curvature = estimate(&cloud, &with_k(hood), &NoProgress).unwrap_err();
            assert!(
                matches!(curvature, Error::InvalidParameter { name: "k", .. }),
                "{hood:?}: {curvature}"
            );
            let params = NormalParams {
                neighbourhood: hood,
                ..Default::default()
            };
            let normals = estimate_normals(&cloud, &params, &NoProgress).unwrap_err();
            assert!(
                matches!(normals, Error::InvalidParameter { name: "k", .. }),
                "{hood:?}: {normals}"
            );
        }
    }
    assert!(
        estimate(
            &cloud,
            &with_k(Neighbourhood::Nearest { k: 200 }),
            &NoProgress
        )
        .is_ok()
    );
}

#[test]
fn a_radius_spanning_the_cloud_keeps_the_nearest_max_neighbours() {
    let cloud = random_cloud(1500, 2);
    let index = NeighbourIndex::build(&cloud).unwrap();
    let within = index
        .query(&Neighbourhood::Radius { radius: 10.0 }, &NoProgress)
        .unwrap();
    let nearest = index
        .query(&Neighbourhood::Nearest { k: MAX_NEIGHBOURS }, &NoProgress)
        .unwrap();
    let points = cloud.points();
    let distances = |i: usize, list: &[u32]| -> Vec<f64> {
        list.iter()
            .map(|&j| (points[j as usize] - points[i]).norm())
            .collect()
    };
    for i in 0..cloud.len() {
        assert_eq!(within.of(i).len(), MAX_NEIGHBOURS, "point {i}");
        assert_eq!(within.of(i)[0] as usize, i);
        assert_eq!(
            distances(i, within.of(i)),
            distances(i, nearest.of(i)),
            "point {i}"
        );
    }
    // A radius holding fewer points than the cap keeps them all.
    let small = index
        .query(&Neighbourhood::Radius { radius: 0.05 }, &NoProgress)
        .unwrap();
    for i in 0..cloud.len() {
        let inside = points
            .iter()
            .filter(|q| (*q - points[i]).norm() <= 0.05)
            .count();
        assert_eq!(small.of(i).len(), inside.min(MAX_NEIGHBOURS), "point {i}");
    }
}

/// A sphere sample with a pile of `copies` identical points on one of its points.
fn sphere_with_a_pile(copies: usize) -> (PointCloud, Vec3) {
    let mut points = sample::uniform(&Sphere::new(Vec3::zeros(), 1.0).unwrap(), 3000);
    let pile = points[17];
    points.extend(std::iter::repeat_n(pile, copies));
    (PointCloud::from_points(&points).unwrap(), pile)
}

#[test]
fn coincident_points_get_exact_lists_and_a_degenerate_flag() {
    let (cloud, pile) = sphere_with_a_pile(2 * MAX_NEIGHBOURS + 5);
    let points = cloud.points();
    let index = NeighbourIndex::build(&cloud).unwrap();
    for hood in [
        Neighbourhood::Nearest { k: 20 },
        Neighbourhood::Radius { radius: 0.2 },
        Neighbourhood::NearestWithin { k: 30, radius: 0.1 },
    ] {
        let lists = index.query(&hood, &NoProgress).unwrap();
        assert_eq!(lists.len(), cloud.len());
        for i in (0..cloud.len())
            .step_by(7)
            .chain(cloud.len() - 3..cloud.len())
        {
            let list = lists.of(i);
            assert_eq!(list[0] as usize, i, "{hood:?} point {i}: itself first");
            let mut brute: Vec<f64> = points.iter().map(|q| (q - points[i]).norm()).collect();
            brute.sort_by(f64::total_cmp);
            let (k, radius) = match hood {
                Neighbourhood::Nearest { k } => (k, f64::INFINITY),
                Neighbourhood::Radius { radius } => (MAX_NEIGHBOURS, radius),
                Neighbourhood::NearestWithin { k, radius } => (k, radius),
            };
            let want: Vec<f64> = brute.into_iter().filter(|&d| d <= radius).take(k).collect();
            let got: Vec<f64> = list
                .iter()
                .map(|&j| (points[j as usize] - points[i]).norm())
                .collect();
            assert_eq!(got, want, "{hood:?} point {i}");
        }
    }
    let field = estimate(&cloud, &PointCloudCurvatureParams::default(), &NoProgress).unwrap();
    for i in 3000..cloud.len() {
        assert_eq!(field.positions[i], pile);
        assert!(field.quality[i].contains(Quality::DEGENERATE), "copy {i}");
        assert_eq!(field.mean[i], 0.0);
    }
    let far_valid = (0..3000)
        .filter(|&i| (points[i] - pile).norm() > 0.3)
        .all(|i| field.quality[i].is_valid());
    assert!(far_valid, "the rest of the sphere is unaffected");

    let identical = PointCloud::from_flat(3, [0.5, 0.25, 0.125].repeat(5000)).unwrap();
    let field = estimate(
        &identical,
        &PointCloudCurvatureParams::default(),
        &NoProgress,
    )
    .unwrap();
    assert!(
        field
            .quality
            .iter()
            .all(|q| q.contains(Quality::DEGENERATE))
    );
    field.validate().unwrap();
}

/// A flat disc of `triangles` triangles around vertex 0, whose valence is `triangles`.
fn fan(triangles: usize) -> TriMesh {
    let angle = |i: usize| std::f64::consts::TAU * i as f64 / triangles as f64;
    let mut positions = vec![Vec3::zeros()];
    positions.extend((0..triangles).map(|i| Vec3::new(angle(i).cos(), angle(i).sin(), 0.0)));
    let faces = (0..triangles)
        .map(|i| [0, 1 + i as u32, 1 + ((i + 1) % triangles) as u32])
        .collect();
    TriMesh::new(positions, faces).unwrap()
}

#[test]
fn the_hub_of_a_wide_fan_is_a_manifold_vertex_of_a_plane() {
    let mesh = fan(5_000);
    let report = mesh.report();
    assert_eq!(report.non_manifold_vertices, 0);
    assert_eq!(report.duplicate_faces, 0);
    assert_eq!(report.boundary_edges, 5_000);
    assert_eq!(report.edges, 10_000);
    assert!(!mesh.vertex_flags()[0].contains(Quality::BOUNDARY));
    let (oriented, orientation) = mesh.clone().orient_consistently().unwrap();
    assert_eq!(orientation.faces_flipped, 0);
    for (method, rings) in [
        (MeshMethod::Auto, 1),
        (MeshMethod::Operators, 1),
        (MeshMethod::Fit, 1),
        (MeshMethod::Tensor, 1),
    ] {
        let params = MeshParams {
            method,
            rings,
            ..Default::default()
        };
        let field = mesh::estimate(&oriented, &params, &NoProgress).unwrap();
        field.validate().unwrap();
        // A plane: wherever a value is given, it is zero.
        let worst = field.mean.iter().map(|h| h.abs()).fold(0.0, f64::max);
        assert!(worst < 1e-6, "{method:?}: |H| up to {worst}");
    }
}

#[test]
fn meshes_near_the_ends_of_the_f64_range_give_the_unit_mesh_scaled() {
    let unit = icosphere(Vec3::zeros(), 1.0, 16).unwrap();
    let params = MeshParams {
        integrated_measures: true,
        ..Default::default()
    };
    let reference = mesh::estimate(&unit, &params, &NoProgress).unwrap();
    assert!(reference.quality.iter().all(|q| q.is_valid()));
    let area = |f: &CurvatureField| {
        f.extra
            .iter()
            .find(|e| e.name == VERTEX_AREA)
            .unwrap()
            .values
            .clone()
    };
    // The products of edge vectors overflow or underflow at all these scales; powers of two
    // scale exactly, the others to rounding (K at 1e155 is subnormal, 1e-310).
    let scales = [
        (2f64.powi(500), true),
        (2f64.powi(-500), true),
        (1e155, false),
        (1e-150, false),
    ];
    for (scale, exact) in scales {
        let (positions, triangles) = unit.clone().into_parts();
        let scaled =
            TriMesh::new(positions.iter().map(|p| p * scale).collect(), triangles).unwrap();
        assert_eq!(scaled.report().degenerate_faces, 0, "scale {scale}");
        let field = mesh::estimate(&scaled, &params, &NoProgress).unwrap();
        field.validate().unwrap();
        let close = |a: f64, b: f64| {
            if exact {
                a == b
            } else {
                (a - b).abs() <= 1e-9 * b.abs()
            }
        };
        let areas = area(&field);
        for (i, reference_area) in area(&reference).iter().enumerate() {
            assert_eq!(
                field.quality[i], reference.quality[i],
                "scale {scale} vertex {i}"
            );
            assert!(
                close(field.mean[i] * scale, reference.mean[i]),
                "scale {scale} H at {i}"
            );
            assert!(
                close(field.gaussian[i] * scale * scale, reference.gaussian[i]),
                "K at {i}"
            );
            assert!(
                close(areas[i] / scale / scale, *reference_area),
                "area at {i}"
            );
            assert_eq!(field.positions[i], scaled.positions()[i]);
        }
    }
}

#[test]
fn a_gaussian_curvature_beyond_f64_is_flagged_and_zeroed() {
    // R = 1e-155: H = 1e155 is a number, K = 1e310 is not.
    let cloud = sphere_cloud(3000, 1e-155);
    let field = estimate(&cloud, &PointCloudCurvatureParams::default(), &NoProgress).unwrap();
    field.validate().unwrap();
    assert!(
        field
            .quality
            .iter()
            .all(|q| q.contains(Quality::NON_FINITE_RESULT))
    );
    assert!(field.gaussian.iter().chain(&field.mean).all(|&v| v == 0.0));
    // At R = 1e-150 both are numbers, and right.
    let cloud = sphere_cloud(3000, 1e-150);
    let field = estimate(&cloud, &PointCloudCurvatureParams::default(), &NoProgress).unwrap();
    let valid: Vec<usize> = (0..field.len())
        .filter(|&i| field.quality[i].is_valid())
        .collect();
    assert!(valid.len() > 2900);
    for i in valid {
        assert!((field.mean[i] * 1e-150 - 1.0).abs() < 0.02, "H at {i}");
        assert!((field.gaussian[i] * 1e-300 - 1.0).abs() < 0.05, "K at {i}");
    }
}

#[test]
fn float32_output_refuses_values_beyond_its_range() {
    let dir = std::env::temp_dir().join(format!("curvkit-hostile-f32-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let field = estimate(&sphere_cloud(2000, 1e-40), &Default::default(), &NoProgress).unwrap();
    let float32 = VtkWriteOptions {
        float32: true,
        ..Default::default()
    };
    let path = dir.join("tiny.vtp");
    let e = write_poly_data(&path, &field, &float32).unwrap_err();
    assert!(e.to_string().contains("MeanCurvature"), "{e}");
    assert!(e.to_string().contains("Float32"), "{e}");
    write_poly_data(&path, &field, &VtkWriteOptions::default()).unwrap();
    // Within range, Float32 writes.
    let field = estimate(&sphere_cloud(2000, 1e-3), &Default::default(), &NoProgress).unwrap();
    write_poly_data(&path, &field, &float32).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}
