//! [`CurvatureField`]: the one result type every estimator produces.
//!
//! Struct of arrays, one entry per sample. Classification, regions and writers work on this type
//! alone and never know which representation the curvature came from.

use rayon::prelude::*;

use crate::{Error, Result, Vec3};

/// Per-sample quality: `0` is good, every other bit says what is wrong or notable.
///
/// Bits in [`Quality::INVALID`] mean the sample's curvature values are meaningless and have been
/// set to zero (never NaN). The other bits are warnings: the values are computed but the reader
/// should know something (a clamp was applied, the sample is on a mesh boundary, …).
///
/// The numeric values are part of the file formats (`Quality` point data) and never change.
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Quality(pub u32);

impl Quality {
    /// Nothing to report.
    pub const GOOD: Quality = Quality(0);
    /// Sample on an open boundary of the surface (mesh boundary vertex). Values use the boundary
    /// rule and must not raise features.
    pub const BOUNDARY: Quality = Quality(1 << 0);
    /// Degenerate neighbourhood: zero-area faces, coincident points, a zero-length edge.
    pub const DEGENERATE: Quality = Quality(1 << 1);
    /// `|∇φ|` too small to define a normal (level sets).
    pub const SMALL_GRADIENT: Quality = Quality(1 << 2);
    /// The finite-difference stencil reaches outside the grid or the narrow band.
    pub const INCOMPLETE_STENCIL: Quality = Quality(1 << 3);
    /// A curvature exceeded the largest value the discretization can represent (`1/Δx` on a
    /// grid); see the estimator's parameters for whether it was clamped.
    pub const BEYOND_RESOLUTION: Quality = Quality(1 << 4);
    /// `H² − K` was negative and clamped to zero to get real principal curvatures.
    pub const CLAMPED_DISCRIMINANT: Quality = Quality(1 << 5);
    /// Non-manifold edge or vertex in the neighbourhood.
    pub const NON_MANIFOLD: Quality = Quality(1 << 6);
    /// Fewer neighbours than the fit or operator needs.
    pub const TOO_FEW_NEIGHBOURS: Quality = Quality(1 << 7);
    /// The normal is ambiguous (flat or isotropic covariance) or its orientation is uncertain.
    pub const AMBIGUOUS_NORMAL: Quality = Quality(1 << 8);
    /// The least-squares fit is ill-conditioned.
    pub const ILL_CONDITIONED: Quality = Quality(1 << 9);
    /// A level-set value was off the zero set and the offset correction to the zero level set
    /// was not applied (φ is not a distance function there, or the correction would be unstable).
    pub const NOT_CORRECTED_TO_SURFACE: Quality = Quality(1 << 10);
    /// The input held a non-finite value (NaN or ±∞) in this sample's neighbourhood.
    pub const NON_FINITE_INPUT: Quality = Quality(1 << 11);

    /// Bits that make the sample's curvature values meaningless.
    pub const INVALID: Quality = Quality(
        Self::DEGENERATE.0
            | Self::SMALL_GRADIENT.0
            | Self::INCOMPLETE_STENCIL.0
            | Self::NON_MANIFOLD.0
            | Self::TOO_FEW_NEIGHBOURS.0
            | Self::NON_FINITE_INPUT.0,
    );

    /// Every bit with its name, for documentation, summaries and file metadata.
    pub const NAMES: [(Quality, &'static str); 12] = [
        (Self::BOUNDARY, "boundary"),
        (Self::DEGENERATE, "degenerate"),
        (Self::SMALL_GRADIENT, "small-gradient"),
        (Self::INCOMPLETE_STENCIL, "incomplete-stencil"),
        (Self::BEYOND_RESOLUTION, "beyond-resolution"),
        (Self::CLAMPED_DISCRIMINANT, "clamped-discriminant"),
        (Self::NON_MANIFOLD, "non-manifold"),
        (Self::TOO_FEW_NEIGHBOURS, "too-few-neighbours"),
        (Self::AMBIGUOUS_NORMAL, "ambiguous-normal"),
        (Self::ILL_CONDITIONED, "ill-conditioned"),
        (Self::NOT_CORRECTED_TO_SURFACE, "not-corrected-to-surface"),
        (Self::NON_FINITE_INPUT, "non-finite-input"),
    ];

    /// True when no bit is set.
    pub fn is_good(self) -> bool {
        self.0 == 0
    }

    /// True when the sample's values can be used (no bit of [`Quality::INVALID`] is set).
    pub fn is_valid(self) -> bool {
        self.0 & Self::INVALID.0 == 0
    }

    /// True when every bit of `other` is set in `self`.
    pub fn contains(self, other: Quality) -> bool {
        self.0 & other.0 == other.0
    }

    /// Sets the bits of `other`.
    pub fn insert(&mut self, other: Quality) {
        self.0 |= other.0;
    }

    /// The names of the set bits, in bit order.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        Self::NAMES
            .into_iter()
            .filter(move |(bit, _)| self.contains(*bit))
            .map(|(_, name)| name)
    }
}

impl std::ops::BitOr for Quality {
    type Output = Quality;
    fn bitor(self, rhs: Quality) -> Quality {
        Quality(self.0 | rhs.0)
    }
}

impl std::ops::BitOrAssign for Quality {
    fn bitor_assign(&mut self, rhs: Quality) {
        self.0 |= rhs.0;
    }
}

impl std::fmt::Debug for Quality {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_good() {
            return write!(f, "Quality(good)");
        }
        let names: Vec<&str> = self.names().collect();
        write!(f, "Quality({})", names.join("|"))
    }
}

/// Unit principal directions, tangent to the surface: `first[i]` belongs to κ1, `second[i]` to κ2.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PrincipalDirections {
    pub first: Vec<Vec3>,
    pub second: Vec<Vec3>,
}

/// An extra named per-sample scalar an estimator reports beside the standard fields (a vertex
/// area, an integrated curvature, a fit residual, a signed distance…). Writers emit it as point
/// data under `name`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarField {
    pub name: String,
    pub values: Vec<f64>,
}

/// Curvature at a set of surface samples, struct of arrays.
///
/// Every `Vec` has one entry per sample. In 2D (curves in the z = 0 plane) `mean` and
/// `principal_first` hold the curve curvature κ, `gaussian` and `principal_second` are zero.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CurvatureField {
    /// 2 for curves, 3 for surfaces.
    pub dimension: u8,
    /// Where the values apply: on the surface (for level sets, the grid point projected onto
    /// φ = 0).
    pub positions: Vec<Vec3>,
    /// Where each sample was taken when that differs from `positions` (the grid point of a level
    /// set); `None` when samples lie on the surface already (mesh vertices, cloud points).
    pub sample_positions: Option<Vec<Vec3>>,
    /// Unit outward normals.
    pub normals: Vec<Vec3>,
    /// Mean curvature H = (κ1 + κ2)/2, per unit length.
    pub mean: Vec<f64>,
    /// Gaussian curvature K = κ1 κ2, per unit area.
    pub gaussian: Vec<f64>,
    /// κ1, the larger principal curvature.
    pub principal_first: Vec<f64>,
    /// κ2, the smaller principal curvature.
    pub principal_second: Vec<f64>,
    /// Principal directions, when the estimator gives them.
    pub directions: Option<PrincipalDirections>,
    /// Per-sample quality flags.
    pub quality: Vec<Quality>,
    /// Extra named per-sample values.
    pub extra: Vec<ScalarField>,
    /// Which estimator made this field, for summaries and file metadata (e.g. `"level-set/general"`).
    pub method: String,
}

impl CurvatureField {
    /// An empty field of the given dimension, with room for `capacity` samples.
    pub fn with_capacity(dimension: u8, capacity: usize, method: impl Into<String>) -> Self {
        CurvatureField {
            dimension,
            positions: Vec::with_capacity(capacity),
            sample_positions: None,
            normals: Vec::with_capacity(capacity),
            mean: Vec::with_capacity(capacity),
            gaussian: Vec::with_capacity(capacity),
            principal_first: Vec::with_capacity(capacity),
            principal_second: Vec::with_capacity(capacity),
            directions: None,
            quality: Vec::with_capacity(capacity),
            extra: Vec::new(),
            method: method.into(),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Number of samples whose values can be used.
    pub fn valid_count(&self) -> usize {
        self.quality.iter().filter(|q| q.is_valid()).count()
    }

    /// The extra field called `name`, if the estimator produced one.
    pub fn extra(&self, name: &str) -> Option<&[f64]> {
        self.extra
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.values.as_slice())
    }

    /// Checks that every array has one entry per sample and that no value is NaN, so writers and
    /// classifiers can rely on the shape. Estimators call it before returning.
    pub fn validate(&self) -> Result<()> {
        let n = self.len();
        let lengths = [
            ("normals", self.normals.len()),
            ("mean", self.mean.len()),
            ("gaussian", self.gaussian.len()),
            ("principal_first", self.principal_first.len()),
            ("principal_second", self.principal_second.len()),
            ("quality", self.quality.len()),
        ];
        for (name, len) in lengths {
            if len != n {
                return Err(Error::InvalidInput(format!(
                    "curvature field has {n} positions but {len} {name}"
                )));
            }
        }
        if let Some(samples) = &self.sample_positions {
            if samples.len() != n {
                return Err(Error::InvalidInput(format!(
                    "curvature field has {n} positions but {} sample positions",
                    samples.len()
                )));
            }
        }
        if let Some(d) = &self.directions {
            if d.first.len() != n || d.second.len() != n {
                return Err(Error::InvalidInput(format!(
                    "curvature field has {n} positions but principal directions of length {}/{}",
                    d.first.len(),
                    d.second.len()
                )));
            }
        }
        for extra in &self.extra {
            if extra.values.len() != n {
                return Err(Error::InvalidInput(format!(
                    "curvature field has {n} positions but {} values of `{}`",
                    extra.values.len(),
                    extra.name
                )));
            }
        }
        let scalars = [
            &self.mean,
            &self.gaussian,
            &self.principal_first,
            &self.principal_second,
        ];
        if scalars.iter().any(|s| s.par_iter().any(|v| v.is_nan())) {
            return Err(Error::InvalidInput(
                "curvature field holds NaN; invalid samples must be flagged and zeroed".into(),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quality_bits_compose_and_name_themselves() {
        let q = Quality::BOUNDARY | Quality::CLAMPED_DISCRIMINANT;
        assert!(q.is_valid());
        assert!(!q.is_good());
        assert_eq!(
            q.names().collect::<Vec<_>>(),
            ["boundary", "clamped-discriminant"]
        );
        assert!(!(q | Quality::SMALL_GRADIENT).is_valid());
        assert_eq!(format!("{:?}", Quality::GOOD), "Quality(good)");
    }

    #[test]
    fn quality_bit_names_are_unique_and_cover_all_bits() {
        let mut all = 0u32;
        for (bit, _) in Quality::NAMES {
            assert_eq!(bit.0.count_ones(), 1);
            assert_eq!(all & bit.0, 0);
            all |= bit.0;
        }
        assert_eq!(all & Quality::INVALID.0, Quality::INVALID.0);
    }

    #[test]
    fn validate_catches_ragged_arrays_and_nan() {
        let mut field = CurvatureField::with_capacity(3, 1, "test");
        field.positions.push(Vec3::zeros());
        assert!(field.validate().is_err());
        field.normals.push(Vec3::z());
        field.mean.push(1.0);
        field.gaussian.push(1.0);
        field.principal_first.push(1.0);
        field.principal_second.push(1.0);
        field.quality.push(Quality::GOOD);
        assert!(field.validate().is_ok());
        field.mean[0] = f64::NAN;
        assert!(field.validate().is_err());
    }
}
