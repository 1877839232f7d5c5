//! The feature-detection table of the validation run: precision, recall and flagged fraction
//! of the curvature rule and the normal-angle baseline, at three thresholds each, on shapes
//! whose edges and corners are known exactly (trench, box, step, via), aligned with the grid
//! and rotated, as level sets, meshes and point clouds (docs/validation.md, docs/detection.md).

use crate::classify::{
    FeatureFlags, FeatureParams, NormalAngleParams, Threshold, curvature_features,
    normal_angle_features,
};
use crate::convert::{ShapeGridParams, sparse_grid_from_shape};
use crate::curvature::{level_set, mesh, point_cloud};
use crate::shapes::FeatureShape;
use crate::surface::point_cloud::PointCloud;
use crate::{CurvatureField, NoProgress, Result, Vec3};

use super::Mode;

/// The sample spacing of every detection input: the shapes are about 2 units across.
pub const DETECTION_SPACING: f64 = 0.1;

/// Precision and recall of a set of flags.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// Flagged valid samples within 3h of a true edge or corner, over all flagged ones; 0 when
    /// none is flagged.
    pub precision: f64,
    /// Valid samples within h of a true edge or corner that are flagged, over all of them.
    pub recall: f64,
    /// Flagged valid samples over all valid samples.
    pub flagged_fraction: f64,
}

/// Scores `flags` on `field` for sample spacing `h` against the exact feature set whose
/// distance from a point is `feature_distance`: recall over the valid samples within h of an
/// edge or corner, precision counting a flag right within 3h of one (a flag one or two samples
/// off the exact edge still marks the place to refine). `None` when no valid sample lies near
/// a feature.
pub fn score(
    field: &CurvatureField,
    flags: &[bool],
    h: f64,
    feature_distance: impl Fn(Vec3) -> f64,
) -> Option<Score> {
    let (mut valid, mut near, mut found, mut flagged, mut right) = (0usize, 0, 0, 0, 0);
    for i in (0..field.len()).filter(|&i| field.quality[i].is_valid()) {
        let d = feature_distance(field.positions[i]);
        let f = flags.get(i).copied().unwrap_or(false);
        valid += 1;
        if d <= h {
            near += 1;
            found += usize::from(f);
        }
        if f {
            flagged += 1;
            right += usize::from(d <= 3.0 * h);
        }
    }
    (near > 0).then(|| Score {
        precision: if flagged == 0 {
            0.0
        } else {
            right as f64 / flagged as f64
        },
        recall: found as f64 / near as f64,
        flagged_fraction: flagged as f64 / valid as f64,
    })
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionRow {
    /// The shape and its orientation (`box oblique`).
    pub shape: String,
    /// `level set`, `mesh` or `points`.
    pub representation: &'static str,
    /// The detector and its threshold (`curvature, N = 4`).
    pub detector: String,
    /// True for the detector's default threshold.
    pub default: bool,
    /// The scores.
    pub score: Score,
}

impl DetectionRow {
    /// `shape / representation / detector`, the key of its bounds.
    pub fn name(&self) -> String {
        format!(
            "{} / {} / {}",
            self.shape, self.representation, self.detector
        )
    }
}

/// The shapes: name, exact shape.
fn shapes(mode: Mode) -> Result<Vec<(String, FeatureShape)>> {
    let mut base = vec![
        ("trench", FeatureShape::trench(1.2, 0.8, 2.0)?),
        ("box", FeatureShape::sharp_box(Vec3::new(1.0, 0.8, 0.6))?),
    ];
    if mode == Mode::Full {
        base.push(("step", FeatureShape::step(0.8, 2.0)?));
        base.push(("via", FeatureShape::via(0.6, 0.8, 2.0)?));
    }
    let mut out = Vec::new();
    for (name, shape) in base {
        out.push((format!("{name} 0°"), shape.clone()));
        if mode == Mode::Full {
            out.push((
                format!("{name} 30°"),
                shape.clone().rotated(Vec3::z(), 30.0)?,
            ));
        }
        // no face parallel to a grid plane
        let oblique = shape.rotated(Vec3::new(1.0, 2.0, 3.0), 30.0)?;
        out.push((format!("{name} oblique"), oblique));
    }
    Ok(out)
}

/// The curvature field of `shape` as one representation, with the defaults of each estimator.
fn field_of(shape: &FeatureShape, representation: &str) -> Result<CurvatureField> {
    let h = DETECTION_SPACING;
    match representation {
        "level set" => {
            let grid = sparse_grid_from_shape(shape, h, &ShapeGridParams::default())?;
            level_set::estimate(&grid, &Default::default(), &NoProgress)
        }
        "mesh" => mesh::estimate(&shape.mesh(h)?, &Default::default(), &NoProgress),
        _ => {
            let cloud = PointCloud::from_points(&shape.points(h)?)?;
            point_cloud::estimate(&cloud, &Default::default(), &NoProgress)
        }
    }
}

/// The detectors: name, whether it is the default, and how it flags a field.
type Flagger = Box<dyn Fn(&CurvatureField) -> Result<FeatureFlags>>;

fn detectors() -> Vec<(String, bool, Flagger)> {
    let mut out: Vec<(String, bool, Flagger)> = Vec::new();
    for cells in [2.0, 4.0, 8.0] {
        let params = FeatureParams {
            threshold: Threshold::Cells(cells),
            ..Default::default()
        };
        out.push((
            format!("curvature, N = {cells}"),
            params == FeatureParams::default(),
            Box::new(move |f| curvature_features(f, &params)),
        ));
    }
    for angle in [20.0, 30.0, 45.0] {
        let params = NormalAngleParams {
            angle_degrees: angle,
            ..Default::default()
        };
        out.push((
            format!("normal angle {angle}°"),
            params == NormalAngleParams::default(),
            Box::new(move |f| normal_angle_features(f, &params)),
        ));
    }
    out
}

/// The whole table of `mode`: every shape, representation and detector.
pub fn detection_table(mode: Mode) -> Result<Vec<DetectionRow>> {
    let detectors = detectors();
    let mut rows = Vec::new();
    for (name, shape) in shapes(mode)? {
        for representation in ["level set", "mesh", "points"] {
            let field = field_of(&shape, representation)?;
            for (detector, default, flag) in &detectors {
                let flags = flag(&field)?;
                let Some(score) = score(&field, &flags.flags, DETECTION_SPACING, |p| {
                    shape.feature_distance(p)
                }) else {
                    continue;
                };
                rows.push(DetectionRow {
                    shape: name.clone(),
                    representation,
                    detector: detector.clone(),
                    default: *default,
                    score,
                });
            }
        }
    }
    Ok(rows)
}
