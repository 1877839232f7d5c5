//! Level-set curvature: General Formula, Shape Operator and Variation of Normal (chapter §3.4),
//! in 3D and for 2D curves (§3.4.4), on any grid behind [`LevelSetGrid3`] / [`LevelSetGrid2`].
//!
//! # Surface points
//! A grid point `p` is a *surface point* when it has a star neighbour `q` (±x, ±y, ±z; ±x, ±y in
//! 2D) on the other side of the surface (exactly one of φ_p, φ_q is negative) and
//! `|φ_p| ≤ |φ_q|`: of the two ends of every grid edge the zero set crosses, the one nearer to
//! the surface. This gives one layer of points on each side of nothing — every crossing is
//! covered exactly once (twice on a tie) — and it only compares values, so it works for
//! level-set functions that are not distances too. Points without a value (outside the grid or
//! the band) never count as neighbours. [`surface_points_3d`] lists them.
//!
//! # Curvature of the zero level set
//! A surface point sits up to about Δx/2 off φ = 0, and the stencils measure the level set
//! *through the grid point*, which biases every result by O(Δx/R). The estimators therefore
//! 1. project the sample onto the zero set, `x₀ = x − φ ∇φ/|∇φ|²` (one Newton step, exact for a
//!    plane; `positions` holds x₀, `sample_positions` the grid point), and
//! 2. where φ is a distance function — checked as `| |∇φ| − 1 | ≤ distance_tolerance` — carry
//!    the principal curvatures of the offset surface at distance d = φ_p back to the surface:
//!    `κ₀ = κ/(1 − dκ)`. (With outward normals the parallel surface at distance d of a surface
//!    with curvature κ₀ has κ = κ₀/(1 + dκ₀); on a sphere φ = r − R, κ = 1/(R + d) gives back
//!    1/R, and on a cavity φ = R − r, κ = −1/(R − d) gives −1/R.) Written for H and K this is
//!    `H₀ = (H − dK)/Π`, `K₀ = K/Π` with `Π = 1 − 2dH + d²K = (1 − dκ1)(1 − dκ2)`, which needs no
//!    square root and so no discriminant clamp before the correction. It is applied only where
//!    `|d|·max|κ| ≤ ½` (far from a focal point); elsewhere, and where φ is not a distance, the
//!    sample keeps the offset surface's curvature and gets
//!    [`Quality::NOT_CORRECTED_TO_SURFACE`].
//!
//! # Flags
//! Invalid samples have zero curvatures, never NaN: [`Quality::INCOMPLETE_STENCIL`] when a
//! stencil point is outside the grid or band (the normal and projection are still given when the
//! 7-point star is complete), [`Quality::SMALL_GRADIENT`] when `|∇φ| < min_gradient` (normal
//! zero too). [`Quality::BEYOND_RESOLUTION`] marks |κ1| or |κ2| above 1/Δx, the largest
//! curvature a grid can represent (§3.4.1), optionally clamped. [`Quality::CLAMPED_DISCRIMINANT`]
//! as in [`principal_from_mean_gaussian`].
//!
//! # Performance
//! The grid is processed tile by tile: a tile and its one-point halo are gathered into a small
//! dense block and the stencils run on it without lookups or allocation. The surface masks of all
//! tiles come first ([`LevelSetGrid3::surface_mask`]: cached at build time by sparse grids,
//! computed on the fly by dense ones); their counts give every tile its own slice of the output
//! arrays, which a parallel pass then fills, so the output order (tiles in grid order, points x
//! fastest within a tile) does not depend on the number of threads. For repeated evaluations,
//! [`curvature_3d_into`] reuses the output's memory.

mod stencil;

use rayon::prelude::*;

use crate::curvature::principal_from_mean_gaussian;
use crate::surface::level_set::{BLOCK, Block2, Block3, LevelSetGrid2, LevelSetGrid3, TILE};
use crate::{
    CurvatureField, Error, FieldLayout, NoProgress, Parts, Progress, Quality, Result, Rows, Sample,
    Vec2, Vec3,
};

use stencil::{evaluate2, evaluate3};

/// Name of the extra per-sample field holding φ at the grid point (world units; the signed
/// distance to the surface when φ is a distance function).
pub const LEVEL_SET_VALUE: &str = "LevelSetValue";

/// Which formula gives the mean curvature (chapter §3.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LevelSetMethod {
    /// General Formula: H by eq. 3.18 (3.18's sign, not 3.16's: docs/methods.md erratum 1) and K by
    /// eq. 3.22 on the 19-point plane stencil; in 2D κ by eq. 3.28. Valid for any level-set
    /// function.
    #[default]
    General,
    /// Shape Operator, eq. 3.23: H = tr(Hess φ)/2 on the 7-point star (κ = tr Hess in 2D). Right
    /// only where |∇φ| = 1 (docs/methods.md erratum 8). K by eq. 3.22.
    ShapeOperator,
    /// Variation of Normal, eqs. 3.24–3.27: the divergence of the normal from forward/backward
    /// differences at the half-points; the 1/(2Δx) prefactor carries the ½ of H = ½∇·n
    /// (docs/methods.md erratum 2). In 2D κ = ∇·n, prefactor 1/Δx. K by eq. 3.22.
    VariationOfNormal,
}

impl LevelSetMethod {
    /// The method's name in [`CurvatureField::method`] and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            LevelSetMethod::General => "general",
            LevelSetMethod::ShapeOperator => "shape-operator",
            LevelSetMethod::VariationOfNormal => "variation-of-normal",
        }
    }
}

/// Parameters of the level-set curvature estimators.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelSetParams {
    /// Formula for H. Default [`LevelSetMethod::General`].
    pub method: LevelSetMethod,
    /// Samples with `|∇φ|` below this get [`Quality::SMALL_GRADIENT`] and zero values.
    /// Dimensionless (φ in world units, so a distance function has |∇φ| = 1). Default `1e-6`,
    /// well above the rounding noise of `f32` storage.
    pub min_gradient: f64,
    /// Clamp κ1, κ2 to ±1/Δx where they exceed it (H and K recomputed from the clamped values);
    /// the sample is flagged [`Quality::BEYOND_RESOLUTION`] either way. Default `false`.
    pub clamp_to_resolution: bool,
    /// Correct the curvature of the level set through the grid point to the zero level set
    /// where φ is a distance function (see the module docs). Default `true`.
    pub correct_offset: bool,
    /// φ counts as a distance function at a sample when `| |∇φ| − 1 | ≤ distance_tolerance`.
    /// Default `0.05`: a central-difference gradient of an exact distance is within 10⁻³ of 1
    /// where the surface is resolved (|κ|Δx ≤ ½), while any other function is off by far more.
    pub distance_tolerance: f64,
    /// Add the extra field [`LEVEL_SET_VALUE`] (φ at each grid point). Default `true`.
    pub level_set_value: bool,
}

impl Default for LevelSetParams {
    fn default() -> Self {
        LevelSetParams {
            method: LevelSetMethod::General,
            min_gradient: 1e-6,
            clamp_to_resolution: false,
            correct_offset: true,
            distance_tolerance: 0.05,
            level_set_value: true,
        }
    }
}

impl LevelSetParams {
    fn validate(&self) -> Result<()> {
        if !(self.min_gradient.is_finite() && self.min_gradient >= 0.0) {
            return Err(Error::parameter(
                "min_gradient",
                format!("must be finite and ≥ 0, got {}", self.min_gradient),
            ));
        }
        if !(self.distance_tolerance.is_finite() && (0.0..1.0).contains(&self.distance_tolerance)) {
            return Err(Error::parameter(
                "distance_tolerance",
                format!("must be in [0, 1), got {}", self.distance_tolerance),
            ));
        }
        Ok(())
    }
}

/// What one sample evaluation needs besides the block.
#[derive(Clone, Copy)]
struct Setup {
    method: LevelSetMethod,
    /// 1/Δx, also the resolution bound on |κ|; with 1/(2Δx) and 1/Δx² computed once here, not
    /// per sample.
    ih: f64,
    i2h: f64,
    ih2: f64,
    min_gradient: f64,
    clamp: bool,
    correct: bool,
    tolerance: f64,
}

impl Setup {
    fn new(params: &LevelSetParams, h: f64) -> Result<Self> {
        params.validate()?;
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::InvalidInput(format!(
                "grid spacing must be finite and positive, got {h}"
            )));
        }
        Ok(Setup {
            method: params.method,
            ih: 1.0 / h,
            i2h: 0.5 / h,
            ih2: 1.0 / (h * h),
            min_gradient: params.min_gradient,
            clamp: params.clamp_to_resolution,
            correct: params.correct_offset,
            tolerance: params.distance_tolerance,
        })
    }
}

/// The field's columns for `params`: sample positions (the grid points) and, when asked for, the
/// level-set value.
fn layout(dimension: u8, params: &LevelSetParams) -> FieldLayout {
    let prefix = if dimension == 2 {
        "level-set-2d"
    } else {
        "level-set"
    };
    FieldLayout {
        dimension,
        method: format!("{prefix}/{}", params.method.name()),
        sample_positions: true,
        directions: false,
        extras: if params.level_set_value {
            vec![LEVEL_SET_VALUE]
        } else {
            Vec::new()
        },
    }
}

impl stencil::Sample {
    /// The field's sample for the grid point `grid_point`.
    #[inline]
    fn at(&self, grid_point: Vec3) -> Sample {
        Sample {
            position: grid_point + self.displacement,
            normal: self.normal,
            mean: self.mean,
            gaussian: self.gaussian,
            k1: self.k1,
            k2: self.k2,
            quality: self.quality,
            ..Sample::default()
        }
    }
}

/// Writes the evaluated sample `s` of grid point `grid_point` (where φ is `phi`) as row `n`.
#[inline]
fn put(rows: &mut Rows<'_>, n: usize, grid_point: Vec3, s: &stencil::Sample, value: Option<f64>) {
    rows.put(n, &s.at(grid_point));
    rows.put_sample_position(n, grid_point);
    if let Some(phi) = value {
        rows.put_extra(0, n, phi);
    }
}

/// Tiles per parallel work item: a tile holds a few dozen surface points, too little work to
/// pay for its own task and output slices.
const GROUP: usize = 64;

/// Surface points per group of [`GROUP`] consecutive tiles: the work items of the fill.
fn group_sizes(counts: &[usize]) -> Vec<usize> {
    counts.chunks(GROUP).map(|c| c.iter().sum()).collect()
}

/// The tiles of group `g`.
fn group_tiles(g: usize, tiles: usize) -> std::ops::Range<usize> {
    g * GROUP..((g + 1) * GROUP).min(tiles)
}

fn no_surface() -> Error {
    Error::Empty(
        "the level set has no surface points: no sign change between neighbouring grid points \
         inside the grid or band"
            .into(),
    )
}

/// Per-tile surface masks of a 3D grid (bit `x + 8y` of word `z`), in parallel.
fn masks3<G: LevelSetGrid3 + ?Sized>(grid: &G) -> Vec<[u64; TILE]> {
    (0..grid.tile_count())
        .into_par_iter()
        .map_init(
            || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
            |block, t| grid.surface_mask(t, block),
        )
        .collect()
}

/// Grid indices of the surface points of a 3D grid (see the module docs for the definition), in
/// the order the estimators report them.
pub fn surface_points_3d<G: LevelSetGrid3 + ?Sized>(grid: &G) -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    for (t, mask) in masks3(grid).iter().enumerate() {
        let o = grid.tile_origin(t);
        for (z, &word) in mask.iter().enumerate() {
            for_each_bit(word, |bit| {
                out.push([
                    o[0] + (bit % TILE) as i64,
                    o[1] + (bit / TILE) as i64,
                    o[2] + z as i64,
                ])
            });
        }
    }
    out
}

#[inline]
fn for_each_bit(mut word: u64, mut f: impl FnMut(usize)) {
    while word != 0 {
        let bit = word.trailing_zeros() as usize;
        f(bit);
        word &= word - 1;
    }
}

/// Curvature of the zero level set of a 3D grid at its surface points; see the module docs.
///
/// Errors: invalid parameters; [`Error::Empty`] when the grid has no surface point.
pub fn curvature_3d<G: LevelSetGrid3 + ?Sized>(
    grid: &G,
    params: &LevelSetParams,
) -> Result<CurvatureField> {
    curvature_3d_with_progress(grid, params, &NoProgress)
}

/// [`curvature_3d`] reporting progress (two stages, counted in tiles).
pub fn curvature_3d_with_progress<G: LevelSetGrid3 + ?Sized>(
    grid: &G,
    params: &LevelSetParams,
    progress: &dyn Progress,
) -> Result<CurvatureField> {
    let mut field = CurvatureField::default();
    curvature_3d_into(grid, params, progress, &mut field)?;
    Ok(field)
}

/// [`curvature_3d_with_progress`] writing into `field`, whose allocations are reused: for
/// repeated evaluations (every time step of a simulation) this saves allocating and
/// first-touching the output arrays, a large part of the cost on big grids. `field` is
/// overwritten entirely; on error its contents are unspecified.
pub fn curvature_3d_into<G: LevelSetGrid3 + ?Sized>(
    grid: &G,
    params: &LevelSetParams,
    progress: &dyn Progress,
    field: &mut CurvatureField,
) -> Result<()> {
    let setup = Setup::new(params, grid.spacing())?;
    progress.start("finding surface points", grid.tile_count() as u64);
    let computed;
    let masks = match grid.cached_surface_masks() {
        Some(masks) => masks,
        None => {
            computed = masks3(grid);
            &computed
        }
    };
    progress.advance(masks.len() as u64);
    progress.finish();
    let counts: Vec<usize> = masks
        .iter()
        .map(|m| m.iter().map(|w| w.count_ones() as usize).sum())
        .collect();
    let total: usize = counts.iter().sum();
    if total == 0 {
        return Err(no_surface());
    }
    field.reset(&layout(3, params), total);
    let with_value = params.level_set_value;
    progress.start("level-set curvature", masks.len() as u64);
    let h = grid.spacing();
    let origin = grid.origin();
    field.par_fill(
        Parts::Sizes(&group_sizes(&counts)),
        || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
        |block: &mut Box<Block3>, g, rows| {
            let tiles = group_tiles(g, counts.len());
            let mut n = 0;
            for t in tiles.clone() {
                let mask = &masks[t];
                if counts[t] == 0 {
                    continue;
                }
                grid.gather_for(t, mask, block);
                let o = grid.tile_origin(t);
                let base = origin + Vec3::new(o[0] as f64, o[1] as f64, o[2] as f64) * h;
                for (z, &word) in mask.iter().enumerate() {
                    for_each_bit(word, |bit| {
                        let (x, y) = (bit % TILE, bit / TILE);
                        let c = (x + 1) + BLOCK * ((y + 1) + BLOCK * (z + 1));
                        let s = evaluate3(block, c, &setup);
                        let p = base + Vec3::new(x as f64, y as f64, z as f64) * h;
                        put(rows, n, p, &s, with_value.then_some(block[c]));
                        n += 1;
                    });
                }
            }
            progress.advance(tiles.len() as u64);
        },
    );
    progress.finish();
    debug_assert!(field.validate().is_ok());
    Ok(())
}

/// Per-tile surface masks of a 2D grid (bit `x + 8y`), in parallel.
fn masks2<G: LevelSetGrid2 + ?Sized>(grid: &G) -> Vec<u64> {
    (0..grid.tile_count())
        .into_par_iter()
        .map_init(
            || Box::new([0.0; BLOCK * BLOCK]),
            |block, t| grid.surface_mask(t, block),
        )
        .collect()
}

/// Grid indices of the surface points of a 2D grid, in the order the estimators report them.
pub fn surface_points_2d<G: LevelSetGrid2 + ?Sized>(grid: &G) -> Vec<[i64; 2]> {
    let mut out = Vec::new();
    for (t, &mask) in masks2(grid).iter().enumerate() {
        let o = grid.tile_origin(t);
        for_each_bit(mask, |bit| {
            out.push([o[0] + (bit % TILE) as i64, o[1] + (bit / TILE) as i64])
        });
    }
    out
}

/// Curvature of the zero level set of a 2D grid (a curve in the z = 0 plane) at its surface
/// points. As the field's docs say, `mean` and `principal_first` hold κ (positive on a circle
/// with outward normals), `gaussian` and `principal_second` are zero.
///
/// Errors: invalid parameters; [`Error::Empty`] when the grid has no surface point.
pub fn curvature_2d<G: LevelSetGrid2 + ?Sized>(
    grid: &G,
    params: &LevelSetParams,
) -> Result<CurvatureField> {
    curvature_2d_with_progress(grid, params, &NoProgress)
}

/// [`curvature_2d`] reporting progress (two stages, counted in tiles).
pub fn curvature_2d_with_progress<G: LevelSetGrid2 + ?Sized>(
    grid: &G,
    params: &LevelSetParams,
    progress: &dyn Progress,
) -> Result<CurvatureField> {
    let mut field = CurvatureField::default();
    curvature_2d_into(grid, params, progress, &mut field)?;
    Ok(field)
}

/// [`curvature_2d_with_progress`] writing into `field`, reusing its allocations; see
/// [`curvature_3d_into`].
pub fn curvature_2d_into<G: LevelSetGrid2 + ?Sized>(
    grid: &G,
    params: &LevelSetParams,
    progress: &dyn Progress,
    field: &mut CurvatureField,
) -> Result<()> {
    let setup = Setup::new(params, grid.spacing())?;
    progress.start("finding surface points", grid.tile_count() as u64);
    let masks = masks2(grid);
    progress.advance(masks.len() as u64);
    progress.finish();
    let counts: Vec<usize> = masks.iter().map(|m| m.count_ones() as usize).collect();
    let total: usize = counts.iter().sum();
    if total == 0 {
        return Err(no_surface());
    }
    field.reset(&layout(2, params), total);
    let with_value = params.level_set_value;
    progress.start("level-set curvature", masks.len() as u64);
    let h = grid.spacing();
    let origin = grid.origin();
    field.par_fill(
        Parts::Sizes(&group_sizes(&counts)),
        || Box::new([0.0; BLOCK * BLOCK]),
        |block: &mut Box<Block2>, g, rows| {
            let tiles = group_tiles(g, counts.len());
            let mut n = 0;
            for t in tiles.clone() {
                if counts[t] == 0 {
                    continue;
                }
                grid.gather(t, block);
                let o = grid.tile_origin(t);
                let base = origin + Vec2::new(o[0] as f64, o[1] as f64) * h;
                for_each_bit(masks[t], |bit| {
                    let (x, y) = (bit % TILE, bit / TILE);
                    let c = (x + 1) + BLOCK * (y + 1);
                    let s = evaluate2(block, c, &setup);
                    let p = base + Vec2::new(x as f64, y as f64) * h;
                    put(
                        rows,
                        n,
                        Vec3::new(p.x, p.y, 0.0),
                        &s,
                        with_value.then_some(block[c]),
                    );
                    n += 1;
                });
            }
            progress.advance(tiles.len() as u64);
        },
    );
    progress.finish();
    debug_assert!(field.validate().is_ok());
    Ok(())
}

/// Offset correction and resolution bound shared by 2D and 3D: takes H and K of the level set
/// through the grid point (φ = `d` there, `gradient_norm` = |∇φ|) and returns those of the zero
/// level set with κ1, κ2 and the flags.
#[inline]
fn finish(mean: f64, gaussian: f64, d: f64, gradient_norm: f64, setup: &Setup) -> stencil::Sample {
    let mut quality = Quality::GOOD;
    let (mut h, mut k) = (mean, gaussian);
    if d != 0.0 {
        let distance = (gradient_norm - 1.0).abs() <= setup.tolerance;
        // |dκ1|, |dκ2| ≤ ½ without the square root: dκ1,2 are the roots of t² − st + p with
        // s = 2dH, p = d²K; both lie in [−½, ½] iff |s| ≤ 1, p ≤ ¼ and t² − st + p ≥ 0 at ±½
        // (for complex roots, p ≤ ¼ bounds their modulus)
        let (s, p) = (2.0 * d * h, d * d * k);
        let stable = s.abs() <= 1.0 && p <= 0.25 && 0.25 - 0.5 * s.abs() + p >= 0.0;
        if setup.correct && distance && stable {
            let inv_pi = 1.0 / (1.0 - s + p);
            h = (h - d * k) * inv_pi;
            k *= inv_pi;
        } else {
            quality |= Quality::NOT_CORRECTED_TO_SURFACE;
        }
    }
    let (mut k1, mut k2, clamped) = principal_from_mean_gaussian(h, k);
    if clamped {
        quality |= Quality::CLAMPED_DISCRIMINANT;
    }
    let limit = setup.ih;
    if k1.abs() > limit || k2.abs() > limit {
        quality |= Quality::BEYOND_RESOLUTION;
        if setup.clamp {
            k1 = k1.clamp(-limit, limit);
            k2 = k2.clamp(-limit, limit);
            h = 0.5 * (k1 + k2);
            k = k1 * k2;
        }
    }
    stencil::Sample {
        normal: Vec3::zeros(),
        displacement: Vec3::zeros(),
        mean: h,
        gaussian: k,
        k1,
        k2,
        quality,
    }
}

/// 2D version of [`finish`]: κ₀ = κ/(1 − dκ).
#[inline]
fn finish2(kappa: f64, d: f64, gradient_norm: f64, setup: &Setup) -> stencil::Sample {
    let mut quality = Quality::GOOD;
    let mut kappa = kappa;
    if d != 0.0 {
        let distance = (gradient_norm - 1.0).abs() <= setup.tolerance;
        if setup.correct && distance && (d * kappa).abs() <= 0.5 {
            kappa /= 1.0 - d * kappa;
        } else {
            quality |= Quality::NOT_CORRECTED_TO_SURFACE;
        }
    }
    let limit = setup.ih;
    if kappa.abs() > limit {
        quality |= Quality::BEYOND_RESOLUTION;
        if setup.clamp {
            kappa = kappa.clamp(-limit, limit);
        }
    }
    stencil::Sample {
        normal: Vec3::zeros(),
        displacement: Vec3::zeros(),
        mean: kappa,
        gaussian: 0.0,
        k1: kappa,
        k2: 0.0,
        quality,
    }
}

#[cfg(test)]
mod tests;
