//! Surface types, curvature feature flags and the normal-angle detector against analytic
//! surfaces whose classes and curvatures are known. Detection quality on shapes with sharp
//! features is in `tests/detection.rs`.

use curvkit::classify::{
    FeatureParams, NormalAngleParams, SurfaceType, SurfaceTypeParams, Threshold,
    curvature_features, normal_angle_features, surface_types,
};
use curvkit::convert::{ShapeGridParams, sparse_grid_from_shape};
use curvkit::curvature::{level_set, mesh, point_cloud};
use curvkit::shapes::{self, Cylinder, Plane, Shape3, Sphere, Torus, sample};
use curvkit::surface::point_cloud::PointCloud;
use curvkit::{CurvatureField, Error, NoProgress, Quality, Vec3};

fn level_set_field(shape: &dyn Shape3, h: f64) -> CurvatureField {
    let grid = sparse_grid_from_shape(shape, h, &ShapeGridParams::default()).unwrap();
    level_set::estimate(&grid, &Default::default(), &NoProgress).unwrap()
}

fn sphere_fields(r: f64) -> Vec<CurvatureField> {
    let sphere = Sphere::new(Vec3::new(0.01, -0.02, 0.03), r).unwrap();
    let icosphere = shapes::mesh::icosphere(Vec3::zeros(), r, 24).unwrap();
    let cloud = PointCloud::from_points(&sample::uniform(&sphere, 6000)).unwrap();
    vec![
        level_set_field(&sphere, r / 20.0),
        mesh::estimate(&icosphere, &Default::default(), &NoProgress).unwrap(),
        point_cloud::estimate(&cloud, &Default::default(), &NoProgress).unwrap(),
    ]
}

fn absolute(t: f64, gaussian_test: bool) -> FeatureParams {
    FeatureParams {
        threshold: Threshold::Absolute(t),
        gaussian_test,
        spacing: None,
    }
}

#[test]
fn a_sphere_is_flagged_nowhere_above_its_curvature_and_everywhere_below() {
    let r = 2.0;
    for field in sphere_fields(r) {
        let valid = field.valid_count();
        let above = curvature_features(&field, &absolute(1.05 / r, true)).unwrap();
        assert_eq!(above.flagged, 0, "{}", field.method);
        let below = curvature_features(&field, &absolute(0.95 / r, true)).unwrap();
        assert_eq!(below.flagged, valid, "{}", field.method);
        for (i, &f) in below.flags.iter().enumerate() {
            assert_eq!(
                f,
                field.quality[i].is_valid(),
                "invalid samples are never features"
            );
        }
    }
}

#[test]
fn the_gaussian_test_catches_a_saddle_where_h_vanishes() {
    // z = c(x² − y²)/2: κ = ±c, H = 0 at the centre; t = c/2 lies between |H| and √|K| near it
    let c = 1.0;
    let patch = shapes::mesh::saddle_patch(c, 0.3, 40).unwrap();
    let field = mesh::estimate(&patch, &Default::default(), &NoProgress).unwrap();
    let centre: Vec<usize> = (0..field.len())
        .filter(|&i| field.positions[i].xy().norm() < 0.1 && field.quality[i].is_good())
        .collect();
    assert!(centre.len() > 20);
    let with_k = curvature_features(&field, &absolute(0.5 * c, true)).unwrap();
    let without_k = curvature_features(&field, &absolute(0.5 * c, false)).unwrap();
    for &i in &centre {
        assert!(
            with_k.flags[i],
            "K test flags the saddle at {}",
            field.positions[i]
        );
        assert!(
            !without_k.flags[i],
            "H alone does not, at {}",
            field.positions[i]
        );
    }
}

#[test]
fn the_resolution_rule_flags_radii_below_n_spacings() {
    // a level-set sphere of radius 3 cells and one of 12: with N = 4, only the first
    let h = 0.1;
    for (radius_cells, flagged) in [(3.0, true), (12.0, false)] {
        let sphere = Sphere::new(Vec3::zeros(), radius_cells * h).unwrap();
        let field = level_set_field(&sphere, h);
        let flags = curvature_features(&field, &FeatureParams::default()).unwrap();
        assert_eq!(flags.spacing, Some(h));
        assert!((flags.threshold - 1.0 / (4.0 * h)).abs() < 1e-12);
        let expected = if flagged { field.valid_count() } else { 0 };
        assert_eq!(flags.flagged, expected, "radius {radius_cells} cells");
    }
}

#[test]
fn the_automatic_threshold_flags_no_smooth_sphere_at_any_radius() {
    for r in [0.5, 2.0, 8.0] {
        let sphere = Sphere::new(Vec3::zeros(), r).unwrap();
        let field = level_set_field(&sphere, 0.1);
        let params = FeatureParams {
            threshold: Threshold::Auto,
            ..Default::default()
        };
        let flags = curvature_features(&field, &params).unwrap();
        assert_eq!(
            flags.flagged, 0,
            "radius {r}: threshold {}",
            flags.threshold
        );
        assert!(flags.threshold > 1.0 / r);
    }
}

#[test]
fn analytic_surfaces_get_their_hk_classes() {
    let h = 0.05;
    let sphere = Sphere::new(Vec3::zeros(), 1.0).unwrap();
    let cylinder = Cylinder::new(0.8, 1.0).unwrap();
    let plane = Plane::new(Vec3::new(0.0, 0.0, 0.013), Vec3::new(0.1, 0.2, 1.0), 1.0).unwrap();
    let cases: [(&dyn Shape3, SurfaceType, f64); 3] = [
        (&sphere, SurfaceType::Peak, 1.0),
        (&cylinder, SurfaceType::Ridge, 0.5),
        (&plane, SurfaceType::Flat, 0.0),
    ];
    for (shape, class, shape_index) in cases {
        let field = level_set_field(shape, h);
        let types = surface_types(&field, &SurfaceTypeParams::Absolute(1e-2)).unwrap();
        let mut right = 0;
        for i in 0..field.len() {
            if !field.quality[i].is_valid() {
                assert_eq!(types.types[i], SurfaceType::Invalid);
                continue;
            }
            right += usize::from(types.types[i] == class);
            if class != SurfaceType::Flat {
                assert!(
                    (types.shape_index[i] - shape_index).abs() < 0.02,
                    "{}: S = {}",
                    shape.name(),
                    types.shape_index[i]
                );
            }
        }
        let valid = field.valid_count();
        assert!(
            right as f64 >= 0.99 * valid as f64,
            "{}: {right} of {valid}",
            shape.name()
        );
        assert_eq!(types.counts().iter().sum::<usize>(), field.len());
    }
}

#[test]
fn a_torus_has_peaks_outside_saddles_inside_and_curvedness_from_its_radii() {
    let torus = Torus::new(2.0, 0.5).unwrap();
    let field = level_set_field(&torus, 0.04);
    let types = surface_types(&field, &SurfaceTypeParams::default()).unwrap();
    for i in (0..field.len()).filter(|&i| field.quality[i].is_good()) {
        let p = field.positions[i];
        let rho = p.xy().norm();
        let exact = torus.curvature_at(torus.closest_point(p));
        let c = (0.5 * (exact.k1 * exact.k1 + exact.k2 * exact.k2)).sqrt();
        assert!((types.curvedness[i] - c).abs() < 0.02 * c, "C at {p}");
        if rho > 2.1 {
            assert_eq!(types.types[i], SurfaceType::Peak, "outer rim at {p}");
        } else if rho < 1.9 {
            assert_eq!(types.types[i], SurfaceType::SaddleRidge, "inner rim at {p}");
        }
    }
}

#[test]
fn a_cavity_is_a_pit_and_its_shape_index_is_minus_one() {
    let mesh = shapes::mesh::icosphere(Vec3::zeros(), 1.0, 16)
        .unwrap()
        .flipped()
        .unwrap();
    let field = mesh::estimate(&mesh, &Default::default(), &NoProgress).unwrap();
    let types = surface_types(&field, &SurfaceTypeParams::default()).unwrap();
    assert!(types.types.iter().all(|&t| t == SurfaceType::Pit));
    assert!(types.shape_index.iter().all(|&s| (s + 1.0).abs() < 0.05));
}

#[test]
fn normal_angles_on_a_smooth_sphere_stay_below_the_angle() {
    for field in sphere_fields(2.0) {
        let flags = normal_angle_features(&field, &NormalAngleParams::default()).unwrap();
        assert_eq!(flags.flagged, 0, "{}", field.method);
        // a small angle: every sample has a neighbour more than 0.1° away
        let tight = NormalAngleParams {
            angle_degrees: 0.1,
            ..Default::default()
        };
        let flags = normal_angle_features(&field, &tight).unwrap();
        assert!(
            flags.flagged as f64 > 0.9 * field.valid_count() as f64,
            "{}",
            field.method
        );
    }
}

#[test]
fn the_larger_box_sees_more_neighbours() {
    let sphere = Sphere::new(Vec3::zeros(), 1.0).unwrap();
    let field = level_set_field(&sphere, 0.05);
    // between the angle a box of 3 and a box of 5 spans on a sphere of 20 cells
    let angle = 6.0;
    let count = |box_size| {
        let params = NormalAngleParams {
            angle_degrees: angle,
            box_size,
        };
        normal_angle_features(&field, &params).unwrap().flagged
    };
    let (three, five) = (count(3), count(5));
    assert_eq!(three, 0);
    assert!(five as f64 > 0.9 * field.valid_count() as f64, "{five}");
}

#[test]
fn bad_parameters_and_fields_are_errors() {
    let field = &sphere_fields(1.0)[1];
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = curvature_features(field, &absolute(t, true)).unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{t}: {err}");
        let cells = FeatureParams {
            threshold: Threshold::Cells(t),
            ..Default::default()
        };
        assert!(curvature_features(field, &cells).is_err());
        assert!(surface_types(field, &SurfaceTypeParams::Absolute(t)).is_err());
    }
    for angle in [0.0, 180.0, -5.0, 200.0, f64::NAN] {
        let params = NormalAngleParams {
            angle_degrees: angle,
            ..Default::default()
        };
        assert!(normal_angle_features(field, &params).is_err(), "{angle}");
    }
    let bad_box = NormalAngleParams {
        box_size: 4,
        ..Default::default()
    };
    assert!(normal_angle_features(field, &bad_box).is_err());
    let empty = CurvatureField::default();
    assert!(matches!(
        curvature_features(&empty, &FeatureParams::default()),
        Err(Error::Empty(_))
    ));
    let mut invalid = field.clone();
    invalid.quality.fill(Quality::DEGENERATE);
    for result in [
        curvature_features(&invalid, &absolute(1.0, true)).map(|_| ()),
        surface_types(&invalid, &SurfaceTypeParams::default()).map(|_| ()),
        normal_angle_features(&invalid, &NormalAngleParams::default()).map(|_| ()),
    ] {
        let err = result.unwrap_err();
        assert!(err.to_string().contains("invalid"), "{err}");
    }
    // the resolution rule needs a spacing, which a hand-made field lacks
    let mut no_adjacency = field.clone();
    no_adjacency.adjacency = Default::default();
    assert!(curvature_features(&no_adjacency, &FeatureParams::default()).is_err());
    assert!(curvature_features(&no_adjacency, &absolute(1.0, true)).is_ok());
}
