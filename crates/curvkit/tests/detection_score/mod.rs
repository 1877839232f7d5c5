//! The detection quality measure shared by the detection tests: recall over the valid samples
//! within 1 Δx of a true edge or corner, precision counting a flagged sample as right within
//! 3 Δx of one (docs/detection.md).

use curvkit::{CurvatureField, Vec3};

/// Precision and recall of a set of flags.
#[derive(Debug, Clone, Copy)]
pub struct Score {
    pub precision: f64,
    pub recall: f64,
}

/// Scores `flags` on `field` against the exact feature set whose distance from a point is
/// `feature_distance`, for sample spacing `h`.
pub fn score(
    field: &CurvatureField,
    flags: &[bool],
    h: f64,
    feature_distance: impl Fn(Vec3) -> f64,
) -> Score {
    let (mut near, mut found, mut flagged, mut right) = (0usize, 0usize, 0usize, 0usize);
    for i in (0..field.len()).filter(|&i| field.quality[i].is_valid()) {
        let d = feature_distance(field.positions[i]);
        let f = flags[i];
        if d <= h {
            near += 1;
            found += usize::from(f);
        }
        if f {
            flagged += 1;
            right += usize::from(d <= 3.0 * h);
        }
    }
    assert!(near > 0, "no sample near a feature");
    Score {
        precision: if flagged == 0 {
            0.0
        } else {
            right as f64 / flagged as f64
        },
        recall: found as f64 / near as f64,
    }
}
