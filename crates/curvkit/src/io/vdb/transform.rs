//! A grid's transform (`Transform::read` in `openvdb/math/Transform.cc`, the maps' `read` in
//! `openvdb/math/Maps.h`): a map type name, then the map's own fields, all doubles.
//!
//! curvkit's grids have one spacing on every axis and no rotation, so only maps that are a
//! uniform scale and a translation are read: `UniformScaleMap`, `ScaleMap`, `TranslationMap`,
//! `UniformScaleTranslateMap`, `ScaleTranslateMap` with equal scales, and an `AffineMap` whose
//! matrix is such a scale and translation. OpenVDB maps index-space point *i* to world
//! position *i*·scale + translation, voxel centres at integer indices, which is a sparse grid's
//! index convention with the translation as origin.

use super::cursor::Cursor;
use crate::{Error, Result, Vec3};

/// Relative difference below which two scales count as one voxel size: OpenVDB stores the
/// scales it was given, so a uniform map holds three equal doubles, and a matrix built from a
/// uniform scale differs from it by rounding only.
const UNIFORM_TOLERANCE: f64 = 1e-9;

/// A uniform scale and a translation: index *i* sits at `translation + i·voxel_size`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VdbTransform {
    /// The voxel size Δx, world units.
    pub voxel_size: f64,
    /// The world position of index (0, 0, 0).
    pub translation: Vec3,
}

/// Reads a transform, refusing the maps a uniform grid cannot hold.
pub(super) fn read_transform(c: &mut Cursor<'_>) -> Result<VdbTransform> {
    let map = c.string("transform type")?;
    let (scale, translation) = match map.as_str() {
        // scale, voxel size, inverse scale, inverse squared scale, inverse twice the scale
        "UniformScaleMap" | "ScaleMap" => {
            let fields = c.f64s::<15>("scale map")?;
            ([fields[0], fields[1], fields[2]], [0.0; 3])
        }
        "TranslationMap" => ([1.0; 3], c.f64s::<3>("translation map")?),
        // translation, then the fields of a scale map
        "UniformScaleTranslateMap" | "ScaleTranslateMap" => {
            let fields = c.f64s::<18>("scale-translate map")?;
            (
                [fields[3], fields[4], fields[5]],
                [fields[0], fields[1], fields[2]],
            )
        }
        "AffineMap" => affine_scale_translation(&c.f64s::<16>("affine map")?)?,
        "UnitaryMap" => {
            return Err(refused(
                "a rotation (UnitaryMap); resample the grid to an axis-aligned transform",
            ));
        }
        "NonlinearFrustumMap" => return Err(refused("a frustum (NonlinearFrustumMap)")),
        other => return Err(refused(&format!("an unknown map `{other}`"))),
    };
    uniform(scale, translation)
}

fn refused(what: &str) -> Error {
    Error::Unsupported(format!(
        "the grid's transform is {what}: curvkit reads a uniform scale and a translation"
    ))
}

/// The scale and translation of an affine matrix stored row by row with the translation in the
/// last row (OpenVDB's row-vector convention), when it has no rotation or shear.
fn affine_scale_translation(m: &[f64; 16]) -> Result<([f64; 3], [f64; 3])> {
    let scale = [m[0], m[5], m[10]];
    let largest = scale.iter().fold(0.0f64, |a, s| a.max(s.abs()));
    let off_diagonal = [m[1], m[2], m[4], m[6], m[8], m[9]];
    let rotated = off_diagonal
        .iter()
        .any(|v| v.is_nan() || v.abs() > UNIFORM_TOLERANCE * largest);
    if rotated || m[3] != 0.0 || m[7] != 0.0 || m[11] != 0.0 || m[15] != 1.0 {
        return Err(refused(
            "an AffineMap with rotation, shear or projection; resample the grid to an \
             axis-aligned transform",
        ));
    }
    Ok((scale, [m[12], m[13], m[14]]))
}

/// The transform of a uniform scale, refusing scales that differ, are not positive or are not
/// finite.
fn uniform(scale: [f64; 3], translation: [f64; 3]) -> Result<VdbTransform> {
    let voxel_size = scale[0];
    let same = scale
        .iter()
        .all(|s| (s - voxel_size).abs() <= UNIFORM_TOLERANCE * voxel_size.abs());
    if !same {
        return Err(Error::Unsupported(format!(
            "the grid's voxel size {scale:?} differs between axes: curvkit's stencils need one \
             spacing; resample the grid to cubic voxels"
        )));
    }
    if let Some(problem) = crate::surface::level_set::spacing_problem(voxel_size) {
        return Err(Error::InvalidInput(format!(
            "the grid's voxel size: {problem}"
        )));
    }
    if translation.iter().any(|t| !t.is_finite()) {
        return Err(Error::InvalidInput(format!(
            "the grid's translation {translation:?} is not finite"
        )));
    }
    Ok(VdbTransform {
        voxel_size,
        translation: Vec3::new(translation[0], translation[1], translation[2]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn identity_with(scale: [f64; 3], translation: [f64; 3]) -> [f64; 16] {
        let mut m = [0.0; 16];
        (m[0], m[5], m[10], m[15]) = (scale[0], scale[1], scale[2], 1.0);
        m[12..15].copy_from_slice(&translation);
        m
    }

    #[test]
    fn an_axis_aligned_affine_matrix_is_a_scale_and_translation() {
        let m = identity_with([0.5; 3], [1.0, -2.0, 3.0]);
        let (scale, translation) = affine_scale_translation(&m).unwrap();
        let t = uniform(scale, translation).unwrap();
        assert_eq!(t.voxel_size, 0.5);
        assert_eq!(t.translation, Vec3::new(1.0, -2.0, 3.0));
    }

    #[test]
    fn rotation_and_unequal_scales_are_refused_by_name() {
        let mut rotated = identity_with([0.5; 3], [0.0; 3]);
        (rotated[1], rotated[4]) = (0.3, -0.3);
        let message = affine_scale_translation(&rotated).unwrap_err().to_string();
        assert!(message.contains("rotation"), "{message}");
        let message = uniform([0.5, 0.5, 0.25], [0.0; 3]).unwrap_err().to_string();
        assert!(message.contains("differs between axes"), "{message}");
        assert!(uniform([-0.5; 3], [0.0; 3]).is_err());
    }
}
