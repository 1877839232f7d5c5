//! The validation run: every estimator on analytic shapes at a ladder of resolutions, with its
//! errors against the exact curvature, its measured convergence order and its speed, checked
//! against stored bounds so that an accuracy regression fails (docs/validation.md).
//!
//! A *family* is one shape, one representation and one method; its *rungs* are the
//! resolutions. Each rung builds its input, times only the estimator, and compares every valid
//! sample with the exact geometry at the closest surface point. The order of a family is the
//! least-squares slope of log(mean |ΔH|) against log(h) over its rungs, h being the grid
//! spacing, the mean edge length or the mean point spacing.

mod bounds;
mod detection;
mod families;
mod report;

use std::time::Instant;

pub use bounds::{Bound, Bounds, DetectionBound, Violation};
pub use detection::{DETECTION_SPACING, DetectionRow, Score, detection_table, score};
pub use families::families;

use crate::shapes::Shape3;
use crate::{CurvatureField, Result, Vec3};

/// How much to run: `Quick` (three coarse rungs per family, seconds) or `Full`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Three coarse rungs per family: what CI runs.
    Quick,
    /// Five rungs per family, up to the finest resolutions the report states.
    Full,
}

impl Mode {
    /// `"quick"` or `"full"`, as in the bounds file.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Quick => "quick",
            Mode::Full => "full",
        }
    }
}

/// The measurements of one rung.
#[derive(Debug, Clone, PartialEq)]
pub struct Rung {
    /// Resolution: grid spacing, mean edge length or mean point spacing (world units; the
    /// shapes have unit size).
    pub h: f64,
    /// Samples the estimator returned.
    pub samples: usize,
    /// Samples flagged invalid (left out of the errors).
    pub invalid: usize,
    /// Mean |H − H*| over the valid samples.
    pub mean_h: f64,
    /// Largest |H − H*|.
    pub max_h: f64,
    /// Mean |K − K*|.
    pub mean_k: f64,
    /// Largest |K − K*|.
    pub max_k: f64,
    /// Largest |κ1 − κ1*|.
    pub max_k1: f64,
    /// Largest |κ2 − κ2*|.
    pub max_k2: f64,
    /// Mean angle (degrees) between the estimated and exact direction of κ1, where the
    /// estimator gives directions and the exact κ1 and κ2 differ; `None` otherwise.
    pub mean_direction_degrees: Option<f64>,
    /// Wall time of the estimator alone, seconds.
    pub seconds: f64,
}

impl Rung {
    /// Samples per second of the estimator.
    pub fn samples_per_second(&self) -> f64 {
        self.samples as f64 / self.seconds.max(1e-9)
    }
}

/// One family's rungs and its fitted order.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyResult {
    /// `shape / representation / method`, the key of its bounds.
    pub name: String,
    /// The shape's name (`sphere`, `torus`).
    pub shape: &'static str,
    /// How the shape is given (`mesh, icosphere`, `level set, signed distance`, …).
    pub representation: &'static str,
    /// The method and its settings.
    pub method: String,
    /// The rungs, coarsest first.
    pub rungs: Vec<Rung>,
    /// Convergence order of the mean |ΔH| (see the module docs); `None` with fewer than two
    /// rungs whose error is above rounding.
    pub order: Option<f64>,
}

/// What an input builder gives a rung: the field and the rung's resolution.
pub struct Estimated {
    /// The estimator's output.
    pub field: CurvatureField,
    /// The rung's resolution (see [`Rung::h`]).
    pub h: f64,
    /// Wall time of the estimator, seconds.
    pub seconds: f64,
}

/// Runs `estimate` and times it.
pub fn timed(h: f64, estimate: impl FnOnce() -> Result<CurvatureField>) -> Result<Estimated> {
    let start = Instant::now();
    let field = estimate()?;
    Ok(Estimated {
        field,
        h,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Measures one rung: the errors of `estimated` against `shape`.
pub fn measure(shape: &dyn Shape3, estimated: &Estimated) -> Rung {
    let field = &estimated.field;
    let mut rung = Rung {
        h: estimated.h,
        samples: field.len(),
        invalid: 0,
        mean_h: 0.0,
        max_h: 0.0,
        mean_k: 0.0,
        max_k: 0.0,
        max_k1: 0.0,
        max_k2: 0.0,
        mean_direction_degrees: None,
        seconds: estimated.seconds,
    };
    let (mut valid, mut directions, mut direction_sum) = (0usize, 0usize, 0.0);
    for i in 0..field.len() {
        if !field.quality[i].is_valid() {
            rung.invalid += 1;
            continue;
        }
        let exact = shape.curvature_at(shape.closest_point(field.positions[i]));
        let dh = (field.mean[i] - exact.mean).abs();
        let dk = (field.gaussian[i] - exact.gaussian).abs();
        valid += 1;
        rung.mean_h += dh;
        rung.mean_k += dk;
        rung.max_h = rung.max_h.max(dh);
        rung.max_k = rung.max_k.max(dk);
        rung.max_k1 = rung.max_k1.max((field.principal_first[i] - exact.k1).abs());
        rung.max_k2 = rung
            .max_k2
            .max((field.principal_second[i] - exact.k2).abs());
        let distinct = (exact.k1 - exact.k2).abs() > 1e-6 * (exact.k1.abs() + exact.k2.abs());
        if let (Some(d), true) = (&field.directions, distinct) {
            direction_sum += direction_angle(d.first[i], exact.d1);
            directions += 1;
        }
    }
    if valid > 0 {
        rung.mean_h /= valid as f64;
        rung.mean_k /= valid as f64;
    }
    if directions > 0 {
        rung.mean_direction_degrees = Some(direction_sum / directions as f64);
    }
    rung
}

/// Angle in degrees between two directions taken up to sign.
fn direction_angle(a: Vec3, b: Vec3) -> f64 {
    let (na, nb) = (a.norm(), b.norm());
    if na == 0.0 || nb == 0.0 {
        return 90.0;
    }
    (a.dot(&b).abs() / (na * nb))
        .clamp(0.0, 1.0)
        .acos()
        .to_degrees()
}

/// Least-squares slope of log(error) against log(h) over the rungs with an error above
/// rounding; `None` with fewer than two.
pub fn convergence_order(rungs: &[Rung]) -> Option<f64> {
    let points: Vec<(f64, f64)> = rungs
        .iter()
        .filter(|r| r.mean_h > 1e-13 && r.h > 0.0)
        .map(|r| (r.h.ln(), r.mean_h.ln()))
        .collect();
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(sxy, sxx), p| {
        (sxy + (p.0 - mx) * (p.1 - my), sxx + (p.0 - mx).powi(2))
    });
    (sxx > 0.0).then(|| sxy / sxx)
}

/// A whole run: every family's results, in the order of [`families`].
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The mode that ran.
    pub mode: Mode,
    /// One result per family.
    pub families: Vec<FamilyResult>,
    /// The feature-detection table.
    pub detection: Vec<DetectionRow>,
}

/// Runs every family of `mode`, calling `done` after each one (for progress lines), then the
/// feature-detection table.
pub fn run(mode: Mode, mut done: impl FnMut(&FamilyResult)) -> Result<Report> {
    let mut results = Vec::new();
    for family in families(mode) {
        let mut rungs = Vec::new();
        for &level in &family.levels {
            let estimated = (family.estimate)(level)?;
            rungs.push(measure(family.shape.as_ref(), &estimated));
        }
        let result = FamilyResult {
            name: family.name(),
            shape: family.shape.name(),
            representation: family.representation,
            method: family.method.clone(),
            order: convergence_order(&rungs),
            rungs,
        };
        done(&result);
        results.push(result);
    }
    Ok(Report {
        mode,
        families: results,
        detection: detection_table(mode)?,
    })
}

#[cfg(test)]
mod tests;
