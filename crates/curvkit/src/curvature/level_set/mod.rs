//! Level-set curvature: General Formula, Shape Operator and Variation of Normal (chapter §3.4),
//! in 3D and for 2D curves (§3.4.4), on any grid behind [`Grid`]: one driver for both
//! dimensions, [`estimate`] and [`estimate_into`], with the finite-difference stencils of its `stencil` module.
//!
//! # Surface points
//! Under the default rule, [`Sampling::Crossing`], a grid point `p` is a *surface point* when
//! φ_p = 0 (the surface passes through it; `|φ_p| ≤ 10⁻⁹·Δx`, zero up to rounding), or when it has a star neighbour `q` (±x, ±y, ±z;
//! ±x, ±y in 2D) on the other side of the surface (exactly one of φ_p, φ_q is negative) and
//! `|φ_p| ≤ |φ_q|`: of the two ends of every grid edge the zero set crosses, the one nearer to
//! the surface. This gives one layer of points on each side of nothing — every crossing is
//! covered exactly once (twice on a tie) — and it only compares values, so it works for
//! level-set functions that are not distances too. Points without a value (outside the grid or
//! the band) never count as neighbours. The zeros matter where walls lie on grid planes, as in
//! process simulation: the grid points on a box's convex edge have φ = 0 and no negative star
//! neighbour. [`Sampling::Band`] is ViennaLS's rule, every point with `|φ| ≤ Δx/2`, for
//! comparing with it. [`surface_points`] lists them.
//!
//! # Curvature of the zero level set
//! A surface point sits up to about Δx/2 off φ = 0, and the stencils measure the level set
//! *through the grid point*, which biases every result by O(Δx/R). The estimators therefore
//! 1. project the sample onto the zero set, `x₀ = x − φ ∇φ/|∇φ|²` (one Newton step, exact for a
//!    plane; `positions` holds x₀, `sample_positions` the grid point), and
//! 2. where φ is a distance function — checked as `| |∇φ| − 1 | ≤ distance_tolerance` and, since
//!    that alone passes ViennaLS's distances along grid lines where the normal nears an axis,
//!    that the level sets are parallel (|Hess·n| small, and the Riccati equation ∂ₙHess = −Hess²
//!    of parallel surfaces on the axes nearly tangent to the surface; see `stencil`) — carry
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
//! dense block and the stencils run on it without lookups or allocation; only the halo regions
//! that the stencils of the tile's surface points read are gathered. The surface masks of all
//! tiles come first (kept in the grid's mask cache where it has one, so that a second evaluation
//! starts from them; sparse grids compute them from their sign masks, 64 points at a time);
//! their counts give every tile its own slice of the output arrays, which a parallel pass then
//! fills, so the output order (tiles in grid order, points x fastest within a tile) does not
//! depend on the number of threads. For repeated evaluations, [`estimate_into`] reuses the
//! output's memory.

pub(crate) mod stencil;
mod surface;

use std::borrow::Cow;

use nalgebra::SVector;
use rayon::prelude::*;

use crate::curvature::principal_from_mean_gaussian;
use crate::surface::level_set::{
    BLOCK, Block, Grid, IndexBox, STRIDE, TILE, TileMask, tile_planes, to_3d,
};
use crate::{
    CurvatureField, Error, FieldLayout, GridFrame, Parts, Progress, Quality, Result, Sample, Vec3,
};

use surface::{stencil_regions, surface_masks};

/// Name of the extra per-sample field holding φ at the grid point (world units; the signed
/// distance to the surface when φ is a distance function).
pub const LEVEL_SET_VALUE: &str = "LevelSetValue";

/// How many grid points along each axis the estimate of a sample reads around it, whatever the
/// method: the surface-point rule compares star neighbours, the stencils of all three methods
/// and the distance test read the 3×3(×3) cube, and the offset correction reads φ at the point
/// itself — the one-point halo every tile's block is gathered with. A grid split into pieces
/// that overlap by this many points gives each piece's interior samples exactly the values the
/// whole grid gives them (the Python module's Dask face relies on it).
pub const STENCIL_HALO: usize = (BLOCK - TILE) / 2;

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

/// Which grid points are the samples of a level set's surface (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sampling {
    /// Grid points with φ = 0 and the nearer end of every star edge the zero set crosses: one
    /// layer, for any level-set function.
    #[default]
    Crossing,
    /// Every grid point with `|φ| ≤ Δx/2` (φ in world units), ViennaLS's "active points": on a
    /// distance function the same layer almost everywhere, but it depends on |∇φ| = 1.
    Band,
}

impl Sampling {
    /// The rule's name on the command line: `crossing` or `viennals`.
    pub fn name(self) -> &'static str {
        match self {
            Sampling::Crossing => "crossing",
            Sampling::Band => "viennals",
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
    /// φ counts as a distance function at a sample when `| |∇φ| − 1 | ≤ distance_tolerance`
    /// and its level sets are parallel there (see the module docs).
    /// Default `0.05`: a central-difference gradient of an exact distance is within 10⁻³ of 1
    /// where the surface is resolved (|κ|Δx ≤ ½), while any other function is off by far more.
    pub distance_tolerance: f64,
    /// Add the extra field [`LEVEL_SET_VALUE`] (φ at each grid point). Default `true`.
    pub level_set_value: bool,
    /// Which grid points are samples. Default [`Sampling::Crossing`].
    pub sampling: Sampling,
    /// Only grid points in this box are samples; the points beyond it are still read by the
    /// stencils. Default [`IndexBox::ALL`]. A ViennaLS level set read with its reflective or
    /// periodic boundaries carries mirrored ghost points beyond its domain, and its domain
    /// here (`curvkit::io::lvst::LvstLevelSet::domain`).
    pub sample_box: IndexBox,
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
            sampling: Sampling::Crossing,
            sample_box: IndexBox::ALL,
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
pub(crate) struct Setup {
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

/// The field's columns for `params`: sample positions (the grid points), the grid indices as
/// adjacency and, when asked for, the level-set value.
fn layout(dimension: usize, params: &LevelSetParams, grid: GridFrame) -> FieldLayout {
    let prefix = if dimension == 2 {
        "level-set-2d"
    } else {
        "level-set"
    };
    FieldLayout {
        dimension: dimension as u8,
        method: format!("{prefix}/{}", params.method.name()),
        sample_positions: true,
        directions: false,
        extras: if params.level_set_value {
            vec![LEVEL_SET_VALUE]
        } else {
            Vec::new()
        },
        grid: Some(grid),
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

/// Block index of local point `l` (`[x, y, z]`, z = 0 in 2D) of a tile.
#[inline(always)]
fn block_index<const D: usize>(l: [usize; 3]) -> usize {
    (0..D).map(|a| (l[a] + 1) * STRIDE[a]).sum()
}

/// Calls `f` with the local coordinates `[x, y, z]` of every point set in `mask`, in row order
/// (x fastest).
#[inline(always)]
fn for_each_point<const D: usize>(mask: &TileMask, mut f: impl FnMut([usize; 3])) {
    for (z, &word) in mask.iter().enumerate().take(tile_planes(D)) {
        let mut word = word;
        while word != 0 {
            let bit = word.trailing_zeros() as usize;
            f([bit % TILE, bit / TILE, z]);
            word &= word - 1;
        }
    }
}

/// Grid index of local point `l` of the tile at `origin`, as the field's adjacency holds it
/// (k = 0 in 2D).
#[inline(always)]
fn grid_index<const D: usize>(origin: &[i64; D], l: [usize; 3]) -> [i64; 3] {
    std::array::from_fn(|a| if a < D { origin[a] + l[a] as i64 } else { 0 })
}

/// `masks` (one per tile of `grid`) without the points outside `sample_box`.
fn within<'a, const D: usize, G: Grid<D> + ?Sized>(
    grid: &G,
    masks: Cow<'a, [TileMask]>,
    sample_box: &IndexBox,
) -> Cow<'a, [TileMask]> {
    if sample_box.is_all() {
        return masks;
    }
    let mut masks = masks.into_owned();
    masks.par_iter_mut().enumerate().for_each(|(t, mask)| {
        if mask.iter().any(|&w| w != 0) {
            let inside = sample_box.tile_mask::<D>(&grid.tile_origin(t));
            for (word, keep) in mask.iter_mut().zip(inside) {
                *word &= keep;
            }
        }
    });
    Cow::Owned(masks)
}

/// Grid indices of the surface points of `grid` under `sampling` (see the module docs for the
/// rules), in the order the estimators report them.
pub fn surface_points<const D: usize, G: Grid<D> + ?Sized>(
    grid: &G,
    sampling: Sampling,
) -> Vec<[i64; D]> {
    let masks = surface_masks(grid, sampling);
    let mut out = Vec::new();
    for (t, mask) in masks.iter().enumerate() {
        let o = grid.tile_origin(t);
        for_each_point::<D>(mask, |l| {
            out.push(std::array::from_fn(|a| o[a] + l[a] as i64))
        });
    }
    out
}

/// Curvature of the zero level set of a 2D or 3D grid at its surface points, reporting progress
/// (two stages, counted in tiles); see the module docs. A 2D grid gives a curve in the z = 0
/// plane: as the field's docs say, `mean` and `principal_first` hold κ (positive on a circle with
/// outward normals), `gaussian` and `principal_second` are zero. The field's adjacency is
/// [`SampleAdjacency::Grid`](crate::SampleAdjacency::Grid), the grid index of every sample.
///
/// Errors: invalid parameters; [`Error::Empty`] when the grid has no surface point.
///
/// ```
/// use curvkit::convert::{ShapeGridParams, sparse_grid_from_curve};
/// use curvkit::curvature::level_set::{LevelSetMethod, LevelSetParams, estimate};
/// use curvkit::shapes::Circle;
/// use curvkit::{NoProgress, Vec2};
///
/// // a circle of radius 4 as a 2D signed-distance level set: κ = 1/4 at every sample
/// let circle = Circle::new(Vec2::zeros(), 4.0)?;
/// let grid = sparse_grid_from_curve(&circle, 0.1, &ShapeGridParams::default())?;
/// let params = LevelSetParams { method: LevelSetMethod::ShapeOperator, ..Default::default() };
/// let field = estimate(&grid, &params, &NoProgress)?;
/// assert_eq!(field.dimension, 2);
/// assert!(field.mean.iter().all(|kappa| (kappa - 0.25).abs() < 1e-3));
/// # Ok::<(), curvkit::Error>(())
/// ```
pub fn estimate<const D: usize, G: Grid<D> + ?Sized>(
    grid: &G,
    params: &LevelSetParams,
    progress: &dyn Progress,
) -> Result<CurvatureField> {
    let mut field = CurvatureField::default();
    estimate_into(grid, params, progress, &mut field)?;
    Ok(field)
}

/// [`estimate`] writing into `field`, whose allocations are reused: for repeated evaluations
/// (every time step of a simulation) this saves allocating and first-touching the output arrays,
/// a large part of the cost on big grids. `field` is overwritten entirely; on error its contents
/// are unspecified.
pub fn estimate_into<const D: usize, G: Grid<D> + ?Sized>(
    grid: &G,
    params: &LevelSetParams,
    progress: &dyn Progress,
    field: &mut CurvatureField,
) -> Result<()> {
    let setup = Setup::new(params, grid.spacing())?;
    progress.start("finding surface points", grid.tile_count() as u64);
    let masks = within(
        grid,
        surface_masks(grid, params.sampling),
        &params.sample_box,
    );
    progress.advance(masks.len() as u64);
    progress.finish();
    crate::progress::checkpoint(progress)?;
    let counts: Vec<usize> = masks
        .iter()
        .map(|m| m.iter().map(|w| w.count_ones() as usize).sum())
        .collect();
    let total: usize = counts.iter().sum();
    if total == 0 {
        return Err(no_surface());
    }
    let h = grid.spacing();
    let origin = grid.origin();
    let frame = GridFrame {
        origin: Vec3::from_fn(|a, _| if a < D { origin[a] } else { 0.0 }),
        spacing: h,
    };
    field.reset(&layout(D, params, frame), total);
    let sizes = group_sizes(&counts);
    let with_value = params.level_set_value;
    progress.start("level-set curvature", masks.len() as u64);
    field.par_fill(
        Parts::Sizes(&sizes),
        || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
        |block: &mut Box<Block>, g, rows| {
            if progress.cancelled() {
                return;
            }
            let tiles = group_tiles(g, counts.len());
            let mut n = 0;
            // the regions of the tile prefetched last, which is the next one gathered
            let mut prefetched = None;
            for t in tiles.clone() {
                if counts[t] == 0 {
                    continue;
                }
                let mask = &masks[t];
                let regions = match prefetched.take() {
                    Some((tile, regions)) if tile == t => regions,
                    _ => stencil_regions::<D>(mask),
                };
                // tiles are gathered in storage order: start loading what the next tile with
                // surface points reads while this one is evaluated
                if let Some(ahead) = counts[t + 1..].iter().position(|&c| c > 0) {
                    let ahead = t + 1 + ahead;
                    let ahead_regions = stencil_regions::<D>(&masks[ahead]);
                    grid.prefetch_regions(ahead, &ahead_regions);
                    prefetched = Some((ahead, ahead_regions));
                }
                grid.gather_regions(t, &regions, block);
                let o = grid.tile_origin(t);
                let base = origin + SVector::<f64, D>::from_fn(|a, _| o[a] as f64) * h;
                for_each_point::<D>(mask, |l| {
                    let c = block_index::<D>(l);
                    let p = to_3d(base + SVector::<f64, D>::from_fn(|a, _| l[a] as f64) * h);
                    rows.put(n, &stencil::evaluate::<D>(block, c, &setup, p));
                    rows.put_sample_position(n, p);
                    rows.put_grid_index(n, grid_index::<D>(&o, l));
                    if with_value {
                        rows.put_extra(0, n, block[c]);
                    }
                    n += 1;
                });
            }
            progress.advance(tiles.len() as u64);
        },
    );
    progress.finish();
    crate::progress::checkpoint(progress)?;
    debug_assert!(field.validate().is_ok());
    Ok(())
}

/// Offset correction and resolution bound of a surface: takes H and K of the level set through
/// the grid point (φ = `d` there; `distance`: φ passed the distance-function test) and returns
/// those of the zero level set with κ1, κ2 and the flags (position and normal left for the
/// stencil).
#[inline]
fn finish_surface(mean: f64, gaussian: f64, d: f64, distance: bool, setup: &Setup) -> Sample {
    let mut quality = Quality::GOOD;
    let (mut h, mut k) = (mean, gaussian);
    if d != 0.0 {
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
    Sample {
        mean: h,
        gaussian: k,
        k1,
        k2,
        quality,
        ..Sample::default()
    }
}

/// 2D version of [`finish_surface`]: κ₀ = κ/(1 − dκ).
#[inline]
fn finish_curve(kappa: f64, d: f64, distance: bool, setup: &Setup) -> Sample {
    let mut quality = Quality::GOOD;
    let mut kappa = kappa;
    if d != 0.0 {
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
    Sample {
        mean: kappa,
        gaussian: 0.0,
        k1: kappa,
        k2: 0.0,
        quality,
        ..Sample::default()
    }
}

#[cfg(test)]
mod tests;
