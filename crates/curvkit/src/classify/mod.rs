//! What the curvature says about the surface: surface types, feature flags and the normal-angle
//! baseline, read from a [`CurvatureField`] alone, so one pipeline serves
//! level sets, meshes and point clouds and the estimators know nothing of it.
//!
//! - [`surface_types`]: the eight HK classes of Besl and Jain (1986), Koenderink's shape index
//!   and curvedness (Koenderink and van Doorn 1992), per sample.
//! - [`curvature_features`]: the curvature feature flags of Lenz et al. (J Sci Comput 2023) —
//!   `|H| > t` or `|K| > t²` — with an absolute, a resolution-relative or an automatic threshold.
//! - [`normal_angle_features`]: the "intuitive" detector of the source chapter's §3.5, which
//!   compares the normals of neighbouring samples; the baseline the curvature method is measured
//!   against.
//!
//! Samples with an invalid [`Quality`](crate::Quality) bit are never features and get their own
//! surface type, [`SurfaceType::Invalid`]. The rules, their defaults and why are in
//! `docs/detection.md`.

mod features;
mod normal_angle;
mod surface_type;

pub use features::{
    DEFAULT_CELLS, FeatureFlags, FeatureParams, FeatureRule, Threshold, auto_threshold,
    curvature_features, extend_to_neighbours, feature_strength,
};
pub use normal_angle::{NormalAngleParams, normal_angle_features};
pub use surface_type::{SurfaceType, SurfaceTypeParams, SurfaceTypes, surface_types};

use crate::{CurvatureField, Error, Result};

/// The sample spacing Δx of `field` for resolution-relative rules: `given` when set (checked
/// positive and finite), else [`SampleAdjacency::spacing`](crate::SampleAdjacency::spacing) of
/// the field's sample positions (the grid points of a level set).
pub fn sample_spacing(field: &CurvatureField, given: Option<f64>) -> Result<f64> {
    if let Some(h) = given {
        return if h.is_finite() && h > 0.0 {
            Ok(h)
        } else {
            Err(Error::parameter(
                "spacing",
                format!("must be a positive finite length, got {h}"),
            ))
        };
    }
    let positions = field
        .sample_positions
        .as_deref()
        .unwrap_or(&field.positions);
    field.adjacency.spacing(positions).ok_or_else(|| {
        Error::InvalidInput(
            "the field's sample spacing is unknown (no grid, mesh or neighbour adjacency): give \
             an absolute threshold or the spacing"
                .into(),
        )
    })
}

/// The error for a field with no valid sample: nothing to classify.
fn no_valid_samples(field: &CurvatureField) -> Error {
    if field.is_empty() {
        Error::Empty("the curvature field has no samples".into())
    } else {
        Error::InvalidInput(format!(
            "all {} samples of the curvature field are invalid (see their Quality flags)",
            field.len()
        ))
    }
}
