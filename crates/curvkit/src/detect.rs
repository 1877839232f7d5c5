//! The whole detection pipeline on a [`CurvatureField`]: feature flags (the curvature rule or
//! the normal-angle baseline), surface types, and the refinement regions built on the flags —
//! what `curvkit detect` runs and what its benchmark times.

use crate::classify::{
    FeatureFlags, FeatureParams, NormalAngleParams, SurfaceType, SurfaceTypeParams, SurfaceTypes,
    curvature_features, normal_angle_features, sample_spacing, surface_types,
};
use crate::field::LabelField;
use crate::regions::{RegionParams, Regions, find_regions};
use crate::{CurvatureField, Result, ScalarField};

/// Point-data name of the 0/1 feature flags (ViennaLS's name).
pub const FEATURE_MARKERS: &str = "FeatureMarkers";
/// Point-data name of the region each sample belongs to (0 = none, regions from 1).
pub const REGION_ID: &str = "RegionId";
/// Point-data name of the HK class ([`SurfaceType`] codes).
pub const SURFACE_TYPE: &str = "SurfaceType";
/// Point-data name of Koenderink's shape index.
pub const SHAPE_INDEX: &str = "ShapeIndex";
/// Point-data name of Koenderink's curvedness.
pub const CURVEDNESS: &str = "Curvedness";

/// Which detector flags the samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Detector {
    /// The curvature rule ([`curvature_features`]); the default.
    Curvature(FeatureParams),
    /// The normal-angle baseline ([`normal_angle_features`]).
    NormalAngle(NormalAngleParams),
}

impl Default for Detector {
    fn default() -> Self {
        Detector::Curvature(FeatureParams::default())
    }
}

/// Parameters of [`detect`], each part with its own documented defaults.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DetectParams {
    /// The detector and its threshold.
    pub detector: Detector,
    /// Tolerances of the surface types.
    pub surface_types: SurfaceTypeParams,
    /// Components, margin and boxes. Its `cells`, the N of the suggested spacing, should be the
    /// detector's N when the threshold is [`Threshold::Cells`](crate::classify::Threshold::Cells)
    /// (`curvkit detect --cells` sets both).
    pub regions: RegionParams,
}

/// What [`detect`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// The feature flags and the threshold that made them.
    pub features: FeatureFlags,
    /// The surface type, shape index and curvedness of every sample.
    pub types: SurfaceTypes,
    /// The refinement regions and boxes.
    pub regions: Regions,
}

/// Flags features, classifies every sample and builds the refinement regions of `field`.
///
/// Errors: those of the detector, of [`surface_types`] and of
/// [`find_regions`] — invalid parameters, an empty field, one
/// whose samples are all invalid, or one without the adjacency the chosen rule needs.
pub fn detect(field: &CurvatureField, params: &DetectParams) -> Result<Detection> {
    let features = match &params.detector {
        Detector::Curvature(p) => curvature_features(field, p)?,
        Detector::NormalAngle(p) => normal_angle_features(field, p)?,
    };
    // the sample spacing, found once: the flags may have found it already
    let spacing = match (features.spacing, &params.surface_types) {
        (Some(h), _) => Some(h),
        (None, SurfaceTypeParams::Cells(_)) => Some(sample_spacing(field, None)?),
        (None, SurfaceTypeParams::Absolute(_)) => None,
    };
    let type_params = match (params.surface_types, spacing) {
        (SurfaceTypeParams::Cells(n), Some(h)) if n.is_finite() && n > 0.0 => {
            SurfaceTypeParams::Absolute(1.0 / (n * h))
        }
        (other, _) => other,
    };
    let types = surface_types(field, &type_params)?;
    let regions = find_regions(field, &features.flags, &params.regions)?;
    Ok(Detection {
        features,
        types,
        regions,
    })
}

impl Detection {
    /// Adds the per-sample results to `field` for the writers: the labels [`FEATURE_MARKERS`],
    /// [`REGION_ID`] and [`SURFACE_TYPE`] (with the class names) and the scalars
    /// [`SHAPE_INDEX`] and [`CURVEDNESS`]. Columns of those names already in `field` are
    /// replaced.
    pub fn label(&self, field: &mut CurvatureField) {
        let names = [FEATURE_MARKERS, REGION_ID, SURFACE_TYPE];
        field.labels.retain(|l| !names.contains(&l.name.as_str()));
        field
            .extra
            .retain(|e| e.name != SHAPE_INDEX && e.name != CURVEDNESS);
        field.labels.push(LabelField {
            name: FEATURE_MARKERS.into(),
            values: self.features.markers(),
            classes: vec![(0, "not-feature"), (1, "feature")],
        });
        field.labels.push(LabelField {
            name: REGION_ID.into(),
            values: self.regions.region_id.clone(),
            classes: vec![(0, "no-region")],
        });
        field.labels.push(LabelField {
            name: SURFACE_TYPE.into(),
            values: self.types.types.iter().map(|&t| t as u32).collect(),
            classes: SurfaceType::NAMES
                .iter()
                .map(|&(t, name)| (t as u32, name))
                .collect(),
        });
        field.extra.push(ScalarField {
            name: SHAPE_INDEX.into(),
            values: self.types.shape_index.clone(),
        });
        field.extra.push(ScalarField {
            name: CURVEDNESS.into(),
            values: self.types.curvedness.clone(),
        });
    }
}
