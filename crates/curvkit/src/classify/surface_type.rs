//! Surface types from H and K (Besl and Jain 1986), shape index and curvedness (Koenderink and
//! van Doorn 1992).

use rayon::prelude::*;

use super::{no_valid_samples, sample_spacing};
use crate::{CurvatureField, Error, Quality, Result};

/// The HK class of a sample (Besl and Jain, "Invariant surface characteristics for 3D object
/// recognition in range images", CVGIP 1986), with curvkit's outward normals: a convex cap has
/// `H > 0`. The numeric values are what files store (`SurfaceType` point data) and never change.
///
/// | `K` \ `H` | `H < 0` | `H = 0` | `H > 0` |
/// | --- | --- | --- | --- |
/// | `K > 0` | pit | (impossible) | peak |
/// | `K = 0` | valley | flat | ridge |
/// | `K < 0` | saddle valley | minimal | saddle ridge |
///
/// Curves (2D fields) have only κ: ridge (κ > 0, convex), valley (κ < 0) or flat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum SurfaceType {
    /// The sample has an invalid [`Quality`] bit: no class is guessed.
    #[default]
    Invalid = 0,
    /// `K > 0`, `H > 0`: a convex cap.
    Peak = 1,
    /// `K = 0`, `H > 0`: convex in one direction, straight in the other (a rounded edge).
    Ridge = 2,
    /// `K < 0`, `H > 0`: a saddle bending mostly outward.
    SaddleRidge = 3,
    /// `K = 0`, `H = 0`: a plane.
    Flat = 4,
    /// `K < 0`, `H = 0`: a balanced saddle (minimal surface).
    Minimal = 5,
    /// `K < 0`, `H < 0`: a saddle bending mostly inward.
    SaddleValley = 6,
    /// `K = 0`, `H < 0`: concave in one direction, straight in the other (a rounded corner of
    /// a trench floor).
    Valley = 7,
    /// `K > 0`, `H < 0`: a concave cup.
    Pit = 8,
}

impl SurfaceType {
    /// Every class in code order, with the name files and summaries use.
    pub const NAMES: [(SurfaceType, &'static str); 9] = [
        (SurfaceType::Invalid, "invalid"),
        (SurfaceType::Peak, "peak"),
        (SurfaceType::Ridge, "ridge"),
        (SurfaceType::SaddleRidge, "saddle-ridge"),
        (SurfaceType::Flat, "flat"),
        (SurfaceType::Minimal, "minimal"),
        (SurfaceType::SaddleValley, "saddle-valley"),
        (SurfaceType::Valley, "valley"),
        (SurfaceType::Pit, "pit"),
    ];

    /// The class's name (`"saddle-ridge"`, …).
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize].1
    }

    /// The class of signs: `h` and `k` are −1, 0 or +1 (H and K after the tolerances).
    fn from_signs(h: i8, k: i8) -> SurfaceType {
        match (k, h) {
            (1, 1) => SurfaceType::Peak,
            (1, -1) => SurfaceType::Pit,
            // K > 0 with H = 0 cannot hold exactly (H² ≥ K); it only appears when the H
            // tolerance exceeds √K, so the sample is a weak cap or cup: H's sign decides, and
            // with H exactly 0 it is flat.
            (1, _) => SurfaceType::Flat,
            (0, 1) => SurfaceType::Ridge,
            (0, -1) => SurfaceType::Valley,
            (0, _) => SurfaceType::Flat,
            (_, 1) => SurfaceType::SaddleRidge,
            (_, -1) => SurfaceType::SaddleValley,
            _ => SurfaceType::Minimal,
        }
    }
}

/// Tolerances of the zero tests: |H| ≤ ε counts as H = 0; K counts as zero when a principal
/// curvature is within ε of zero (`min(|κ1|, |κ2|) ≤ ε`, the same unit as H's test, so that a
/// cylinder is a ridge at any radius).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SurfaceTypeParams {
    /// ε in inverse world units.
    Absolute(f64),
    /// ε = 1/(N·Δx): a curvature radius longer than N sample spacings counts as straight.
    Cells(f64),
}

impl Default for SurfaceTypeParams {
    /// `Cells(10⁴)`: only curvature radii beyond ten thousand sample spacings count as straight,
    /// so a sphere of any radius a grid can hold is a peak, while the rounding noise of flat
    /// parts (10⁻¹⁰/Δx and below for exact input) stays flat.
    fn default() -> Self {
        SurfaceTypeParams::Cells(1e4)
    }
}

/// Per-sample surface classification.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceTypes {
    /// The HK class of every sample.
    pub types: Vec<SurfaceType>,
    /// Koenderink's shape index `S = (2/π)·atan2(κ1 + κ2, κ1 − κ2)` in [−1, 1]: +1 a convex
    /// cap, ½ a ridge, 0 a symmetric saddle, −½ a valley, −1 a cup; 0 where the surface is flat
    /// (undefined there) or the sample invalid. The sign follows curvkit's outward normals.
    pub shape_index: Vec<f64>,
    /// Koenderink's curvedness `C = √((κ1² + κ2²)/2)`, inverse world units; 0 for invalid
    /// samples.
    pub curvedness: Vec<f64>,
    /// The tolerance ε used, inverse world units.
    pub tolerance: f64,
}

impl SurfaceTypes {
    /// How many samples fall in each class, in [`SurfaceType::NAMES`] order.
    pub fn counts(&self) -> [usize; 9] {
        let mut counts = [0; 9];
        for &t in &self.types {
            counts[t as usize] += 1;
        }
        counts
    }
}

/// Classifies every sample of `field` by the signs of H and K (see [`SurfaceType`]) and gives
/// its shape index and curvedness. Curves (2D fields) use κ with κ2 = 0.
///
/// Errors: a non-positive or non-finite tolerance; [`SurfaceTypeParams::Cells`] on a field
/// whose spacing is unknown; a field with no valid sample.
pub fn surface_types(field: &CurvatureField, params: &SurfaceTypeParams) -> Result<SurfaceTypes> {
    let tolerance = match *params {
        SurfaceTypeParams::Absolute(e) => e,
        SurfaceTypeParams::Cells(n) => {
            if !(n.is_finite() && n > 0.0) {
                return Err(Error::parameter(
                    "cells",
                    format!("must be a positive number, got {n}"),
                ));
            }
            1.0 / (n * sample_spacing(field, None)?)
        }
    };
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(Error::parameter(
            "tolerance",
            format!("must be a positive finite curvature, got {tolerance}"),
        ));
    }
    if field.valid_count() == 0 {
        return Err(no_valid_samples(field));
    }
    let curve = field.dimension == 2;
    let sign = |x: f64| {
        if x.abs() <= tolerance {
            0
        } else if x > 0.0 {
            1
        } else {
            -1
        }
    };
    let (types, (shape_index, curvedness)) = (0..field.len())
        .into_par_iter()
        .map(|i| {
            let q: Quality = field.quality[i];
            if !q.is_valid() {
                return (SurfaceType::Invalid, (0.0, 0.0));
            }
            let (k1, k2) = if curve {
                (field.mean[i], 0.0)
            } else {
                (field.principal_first[i], field.principal_second[i])
            };
            let h = sign(if curve { k1 } else { field.mean[i] });
            let k = if k1.abs() <= tolerance || k2.abs() <= tolerance {
                0
            } else {
                sign(k1) * sign(k2)
            };
            let kind = SurfaceType::from_signs(h, k);
            let shape_index = if kind == SurfaceType::Flat {
                0.0
            } else {
                std::f64::consts::FRAC_2_PI * (k1 + k2).atan2(k1 - k2)
            };
            (kind, (shape_index, (0.5 * (k1 * k1 + k2 * k2)).sqrt()))
        })
        .unzip();
    let out = SurfaceTypes {
        types,
        shape_index,
        curvedness,
        tolerance,
    };
    Ok(out)
}
