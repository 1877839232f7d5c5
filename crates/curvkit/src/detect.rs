//! The whole detection pipeline on a [`CurvatureField`]: feature flags (the curvature rule or
//! the normal-angle baseline), surface types, and the refinement regions built on the flags —
//! what `curvkit detect` runs and what its benchmark times.

use crate::classify::{
    FeatureFlags, FeatureParams, NormalAngleParams, SurfaceType, SurfaceTypeParams, SurfaceTypes,
    Threshold, curvature_features, normal_angle_features, sample_spacing, surface_types,
};
use crate::field::LabelField;
use crate::regions::{BoxParams, DEFAULT_CELLS, RegionParams, Regions, find_regions};
use crate::{CurvatureField, Error, Result, ScalarField};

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
    /// detector's N when the threshold is [`Threshold::Cells`]
    /// (`curvkit detect --cells` sets both).
    pub regions: RegionParams,
}

/// The detection settings as a user states them, one value per option of `curvkit detect` (and
/// keyword of the Python `curvkit.detect`), each `None` taking its documented default.
/// [`DetectOptions::params`] checks them together and builds the [`DetectParams`], so that both
/// faces accept, refuse and default alike.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectOptions {
    /// The normal-angle baseline instead of the curvature rule.
    pub normal_angle: bool,
    /// Curvature rule: an absolute threshold ([`Threshold::Absolute`]) or [`Threshold::Auto`].
    pub threshold: Option<Threshold>,
    /// Curvature rule: a radius of curvature below N sample spacings is a feature
    /// ([`Threshold::Cells`], N = [`DEFAULT_CELLS`] by default); also the N of the regions'
    /// suggested spacing.
    pub cells: Option<f64>,
    /// Curvature rule with a threshold: also flag |K| > T².
    pub gaussian_test: bool,
    /// Normal-angle baseline: the angle, degrees in (0, 180).
    pub angle: Option<f64>,
    /// Normal-angle baseline: the neighbourhood box, 3 or 5.
    pub box_size: Option<usize>,
    /// Surface types: the absolute flatness tolerance, inverse world units.
    pub flat_tolerance: Option<f64>,
    /// Surface types: a radius of curvature longer than N sample spacings is straight.
    pub flat_cells: Option<f64>,
    /// Regions: the smallest region kept, in samples.
    pub min_region: usize,
    /// Regions: the margin added around each region, world units.
    pub margin: f64,
    /// Boxes: [`BoxParams::efficiency`].
    pub box_efficiency: f64,
    /// Boxes: [`BoxParams::max_box_size`].
    pub max_box_size: u32,
    /// Boxes: [`BoxParams::blocking_factor`].
    pub blocking_factor: u32,
    /// Boxes: [`BoxParams::ratio`].
    pub ratio: u32,
    /// Boxes of meshes and point clouds: the base index space's cell size, world units.
    pub base_spacing: Option<f64>,
}

impl Default for DetectOptions {
    fn default() -> Self {
        let regions = RegionParams::default();
        DetectOptions {
            normal_angle: false,
            threshold: None,
            cells: None,
            gaussian_test: true,
            angle: None,
            box_size: None,
            flat_tolerance: None,
            flat_cells: None,
            min_region: regions.min_region,
            margin: regions.margin,
            box_efficiency: regions.boxes.efficiency,
            max_box_size: regions.boxes.max_box_size,
            blocking_factor: regions.boxes.blocking_factor,
            ratio: regions.boxes.ratio,
            base_spacing: regions.base_spacing,
        }
    }
}

impl DetectOptions {
    /// The parameters these options state. Options of the other detector are refused rather
    /// than ignored (ignoring `angle` under the curvature rule would let a user believe it took
    /// effect), as are a threshold given with `cells` and `gaussian_test = false` without a
    /// threshold (the cells rule tests the largest principal curvature, which has no separate
    /// Gaussian test). Errors: [`Error::InvalidParameter`] naming the option.
    pub fn params(&self) -> Result<DetectParams> {
        let detector = if self.normal_angle {
            self.normal_angle_detector()?
        } else {
            self.curvature_detector()?
        };
        let surface_types = match (self.flat_tolerance, self.flat_cells) {
            (Some(e), _) => SurfaceTypeParams::Absolute(e),
            (None, Some(n)) => SurfaceTypeParams::Cells(n),
            (None, None) => SurfaceTypeParams::default(),
        };
        Ok(DetectParams {
            detector,
            surface_types,
            regions: RegionParams {
                min_region: self.min_region,
                margin: self.margin,
                // the suggested spacing follows the same resolution rule as the flags
                cells: self.cells.unwrap_or(DEFAULT_CELLS),
                base_spacing: self.base_spacing,
                boxes: BoxParams {
                    efficiency: self.box_efficiency,
                    max_box_size: self.max_box_size,
                    blocking_factor: self.blocking_factor,
                    ratio: self.ratio,
                },
            },
        })
    }

    fn curvature_detector(&self) -> Result<Detector> {
        for (name, given) in [
            ("angle", self.angle.is_some()),
            ("box", self.box_size.is_some()),
        ] {
            if given {
                return Err(Error::parameter(
                    name,
                    "belongs to the normal-angle detector",
                ));
            }
        }
        if !self.gaussian_test && self.threshold.is_none() {
            return Err(Error::parameter(
                "gaussian_test",
                "switching the Gaussian test off needs a threshold (the cells rule tests the \
                 largest principal curvature, which has no separate Gaussian test)",
            ));
        }
        let threshold = match (self.threshold, self.cells) {
            (Some(_), Some(_)) => {
                return Err(Error::parameter(
                    "cells",
                    "give a threshold or cells, not both",
                ));
            }
            (Some(Threshold::Absolute(t)), None) if !(t.is_finite() && t > 0.0) => {
                return Err(Error::parameter(
                    "threshold",
                    format!("must be a positive curvature, got {t}"),
                ));
            }
            (Some(t), None) => t,
            (None, Some(n)) if n.is_finite() && n > 0.0 => Threshold::Cells(n),
            (None, Some(n)) => {
                return Err(Error::parameter(
                    "cells",
                    format!("must be a positive number, got {n}"),
                ));
            }
            (None, None) => Threshold::default(),
        };
        Ok(Detector::Curvature(FeatureParams {
            threshold,
            gaussian_test: self.gaussian_test,
            spacing: None,
        }))
    }

    fn normal_angle_detector(&self) -> Result<Detector> {
        for (name, given) in [
            ("threshold", self.threshold.is_some()),
            ("cells", self.cells.is_some()),
            ("gaussian_test", !self.gaussian_test),
        ] {
            if given {
                return Err(Error::parameter(name, "belongs to the curvature detector"));
            }
        }
        let defaults = NormalAngleParams::default();
        let angle = self.angle.unwrap_or(defaults.angle_degrees);
        if !(angle > 0.0 && angle < 180.0) {
            return Err(Error::parameter(
                "angle",
                format!("must be strictly between 0 and 180 degrees, got {angle}"),
            ));
        }
        let box_size = self.box_size.unwrap_or(defaults.box_size);
        if !matches!(box_size, 3 | 5) {
            return Err(Error::parameter(
                "box",
                format!("must be 3 or 5, got {box_size}"),
            ));
        }
        Ok(Detector::NormalAngle(NormalAngleParams {
            angle_degrees: angle,
            box_size,
        }))
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_options_are_the_default_parameters() {
        assert_eq!(
            DetectOptions::default().params().unwrap(),
            DetectParams::default()
        );
    }

    #[test]
    fn options_of_the_other_detector_and_bad_values_are_named() {
        let refused = |options: DetectOptions| match options.params() {
            Err(Error::InvalidParameter { name, .. }) => name,
            other => panic!("accepted: {other:?}"),
        };
        let base = DetectOptions::default();
        let angle = DetectOptions {
            angle: Some(20.0),
            ..base.clone()
        };
        assert_eq!(refused(angle), "angle");
        let both = DetectOptions {
            threshold: Some(Threshold::Absolute(1.0)),
            cells: Some(4.0),
            ..base.clone()
        };
        assert_eq!(refused(both), "cells");
        let negative = DetectOptions {
            threshold: Some(Threshold::Absolute(-1.0)),
            ..base.clone()
        };
        assert_eq!(refused(negative), "threshold");
        let no_test = DetectOptions {
            gaussian_test: false,
            ..base.clone()
        };
        assert_eq!(refused(no_test), "gaussian_test");
        let baseline = DetectOptions {
            normal_angle: true,
            ..base.clone()
        };
        let cells = DetectOptions {
            cells: Some(4.0),
            ..baseline.clone()
        };
        assert_eq!(refused(cells), "cells");
        let wide = DetectOptions {
            angle: Some(180.0),
            ..baseline.clone()
        };
        assert_eq!(refused(wide), "angle");
        let four = DetectOptions {
            box_size: Some(4),
            ..baseline.clone()
        };
        assert_eq!(refused(four), "box");
        assert!(matches!(
            baseline.params().unwrap().detector,
            Detector::NormalAngle(NormalAngleParams { box_size: 3, .. })
        ));
    }
}
