//! Detection quality measured on shapes with exact feature sets (trench, box, step, via,
//! rounded trench), aligned and rotated, as level sets, meshes and point clouds, for the
//! curvature rule and the normal-angle baseline.
//!
//! Recall counts the valid samples within 1 Δx of a true edge or corner that are flagged;
//! precision the flagged samples that lie within 3 Δx of one (docs/detection.md). Run with
//! `--nocapture` to see the table.

use curvkit::classify::{
    FeatureFlags, FeatureParams, NormalAngleParams, Threshold, curvature_features,
    normal_angle_features,
};
use curvkit::convert::{ShapeGridParams, sparse_grid_from_shape};
use curvkit::curvature::{level_set, mesh, point_cloud};
use curvkit::shapes::FeatureShape;
use curvkit::surface::point_cloud::PointCloud;
use curvkit::{CurvatureField, NoProgress, Vec3};

use curvkit::validate::{Score, score as score_with};

/// The sample spacing every representation is built at.
const H: f64 = 0.1;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Representation {
    LevelSet,
    Mesh,
    Points,
}

const ALL: [Representation; 3] = [
    Representation::LevelSet,
    Representation::Mesh,
    Representation::Points,
];

fn field_of(shape: &FeatureShape, representation: Representation) -> CurvatureField {
    match representation {
        Representation::LevelSet => {
            let grid = sparse_grid_from_shape(shape, H, &ShapeGridParams::default()).unwrap();
            level_set::estimate(&grid, &Default::default(), &NoProgress).unwrap()
        }
        Representation::Mesh => {
            let m = shape.mesh(H).unwrap();
            mesh::estimate(&m, &Default::default(), &NoProgress).unwrap()
        }
        Representation::Points => {
            let cloud = PointCloud::from_points(&shape.points(H).unwrap()).unwrap();
            point_cloud::estimate(&cloud, &Default::default(), &NoProgress).unwrap()
        }
    }
}

/// Precision and recall of `flags` against the shape's exact feature set.
fn score(shape: &FeatureShape, field: &CurvatureField, flags: &FeatureFlags) -> Score {
    score_with(field, &flags.flags, H, |p| shape.feature_distance(p))
        .expect("samples near the shape's features")
}

/// Rotated about z (walls stay vertical, edges leave the grid planes), and for the oblique case
/// about (1, 2, 3) as well (no face parallel to a grid plane).
fn rotated(shape: FeatureShape, degrees: f64) -> FeatureShape {
    shape.rotated(Vec3::z(), degrees).unwrap()
}

fn oblique(shape: FeatureShape) -> FeatureShape {
    shape.rotated(Vec3::new(1.0, 2.0, 3.0), 30.0).unwrap()
}

fn shapes() -> Vec<(&'static str, FeatureShape)> {
    vec![
        ("trench", FeatureShape::trench(1.2, 0.8, 2.0).unwrap()),
        (
            "box",
            FeatureShape::sharp_box(Vec3::new(1.0, 0.8, 0.6)).unwrap(),
        ),
        ("step", FeatureShape::step(0.8, 2.0).unwrap()),
        ("via", FeatureShape::via(0.6, 0.8, 2.0).unwrap()),
    ]
}

/// Every (shape, rotation, representation) with both detectors' scores.
fn measure() -> Vec<(String, Representation, Score, Score)> {
    let mut rows = Vec::new();
    for (name, shape) in shapes() {
        let variants = [
            ("0°", shape.clone()),
            ("30°", rotated(shape.clone(), 30.0)),
            ("oblique", oblique(shape.clone())),
        ];
        for (how, shape) in variants {
            for representation in ALL {
                let field = field_of(&shape, representation);
                let curvature = curvature_features(&field, &FeatureParams::default()).unwrap();
                let angle = normal_angle_features(&field, &NormalAngleParams::default()).unwrap();
                let row = (
                    format!("{name} {how}"),
                    representation,
                    score(&shape, &field, &curvature),
                    score(&shape, &field, &angle),
                );
                println!(
                    "{:<12} {:<9} curvature P {:.3} R {:.3}   normal-angle P {:.3} R {:.3}",
                    row.0,
                    format!("{representation:?}"),
                    row.2.precision,
                    row.2.recall,
                    row.3.precision,
                    row.3.recall
                );
                rows.push(row);
            }
        }
    }
    rows
}

#[test]
fn detection_quality_on_sharp_shapes() {
    for (name, representation, curvature, angle) in measure() {
        let label = format!("{name} {representation:?}");
        // the bar for the default curvature rule on the sharp trench, held by every
        // shape; the normal-angle baseline (30°) measured at P ≥ 0.98, R = 1
        assert!(curvature.precision >= 0.95, "{label}: {curvature:?}");
        assert!(curvature.recall >= 0.95, "{label}: {curvature:?}");
        assert!(angle.precision >= 0.9, "{label}: {angle:?}");
        assert!(angle.recall >= 0.9, "{label}: {angle:?}");
    }
}

#[test]
fn the_rounded_trench_is_flagged_where_its_fillets_are_under_resolved() {
    // fillet radius 0.2 = 2 cells and 0.8 = 8 cells, against N = 4 cells
    for (radius, flagged) in [(0.2, true), (0.8, false)] {
        let shape = FeatureShape::rounded_trench(3.0, 2.4, radius, 3.5).unwrap();
        let shape = rotated(shape, 30.0);
        for representation in ALL {
            let field = field_of(&shape, representation);
            let flags = curvature_features(&field, &FeatureParams::default()).unwrap();
            let (mut on_fillet, mut hits, mut flat, mut false_hits) = (0, 0, 0, 0);
            for i in (0..field.len()).filter(|&i| field.quality[i].is_valid()) {
                let d = shape.feature_distance(field.positions[i]);
                if d < 0.25 * radius {
                    on_fillet += 1;
                    hits += usize::from(flags.flags[i]);
                } else if d > 3.0 * H {
                    flat += 1;
                    false_hits += usize::from(flags.flags[i]);
                }
            }
            let label = format!("r = {radius}, {representation:?}");
            let fraction = hits as f64 / on_fillet as f64;
            if flagged {
                assert!(
                    fraction > 0.9,
                    "{label}: {hits} of {on_fillet} fillet samples"
                );
            } else {
                assert!(
                    fraction < 0.05,
                    "{label}: {hits} of {on_fillet} fillet samples"
                );
            }
            assert!(
                (false_hits as f64) < 0.01 * flat as f64,
                "{label}: {false_hits} of {flat} flat samples flagged"
            );
        }
    }
}

#[test]
fn the_automatic_threshold_finds_the_edges_and_leaves_the_flats() {
    let shape = rotated(FeatureShape::trench(1.2, 0.8, 2.0).unwrap(), 30.0);
    for representation in ALL {
        let field = field_of(&shape, representation);
        let params = FeatureParams {
            threshold: Threshold::Auto,
            ..Default::default()
        };
        let flags = curvature_features(&field, &params).unwrap();
        let s = score(&shape, &field, &flags);
        assert!(
            s.precision >= 0.9 && s.recall >= 0.9,
            "{representation:?}: {s:?}"
        );
    }
}

#[test]
fn the_trench_gets_boxes_along_its_edges_and_none_on_its_flats() {
    use curvkit::detect::{DetectParams, detect};
    let shape = rotated(FeatureShape::trench(1.2, 0.8, 2.0).unwrap(), 30.0);
    for representation in ALL {
        let field = field_of(&shape, representation);
        let detection = detect(&field, &DetectParams::default()).unwrap();
        let boxes = &detection.regions.boxes;
        assert!(!boxes.is_empty(), "{representation:?}");
        let inside = |p: Vec3, b: &curvkit::regions::RefinementBox| {
            (0..3).all(|a| p[a] >= b.world_lower[a] && p[a] <= b.world_upper[a])
        };
        for i in (0..field.len()).filter(|&i| field.quality[i].is_valid()) {
            let p = field.positions[i];
            let d = shape.feature_distance(p);
            let covered = boxes.iter().any(|b| inside(p, b));
            if detection.features.flags[i] {
                assert!(
                    covered,
                    "{representation:?}: flagged sample at {p} in no box"
                );
            }
            // a box reaches at most one blocking block (8 refined = 4 base cells) and the
            // flags' own 3 Δx beyond an edge
            if d > 8.0 * H {
                assert!(
                    !covered,
                    "{representation:?}: flat sample at {p} ({d} from an edge) boxed"
                );
            }
        }
        for b in boxes {
            assert!(b.cluster_efficiency >= 0.7, "{representation:?}: {b:?}");
            for a in 0..3 {
                assert_eq!(b.lower[a].rem_euclid(8), 0, "{b:?}");
                assert_eq!((b.upper[a] + 1).rem_euclid(8), 0, "{b:?}");
                assert!(b.upper[a] - b.lower[a] < 64, "{b:?}");
            }
        }
    }
}

#[test]
fn detection_does_not_depend_on_the_thread_count() {
    use curvkit::detect::{DetectParams, detect};
    use curvkit::regions::RegionParams;
    let shape = oblique(FeatureShape::trench(1.2, 0.8, 2.0).unwrap());
    let params = DetectParams {
        regions: RegionParams {
            margin: 0.15,
            ..Default::default()
        },
        ..Default::default()
    };
    for representation in ALL {
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let field = field_of(&shape, representation);
                    detect(&field, &params).unwrap()
                })
        };
        let (one, three) = (run(1), run(3));
        assert_eq!(one, three, "{representation:?}");
        assert!(!one.regions.boxes.is_empty());
    }
}
