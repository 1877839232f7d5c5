//! Reinitialization: replacing the values of a level-set band by the signed distance to its
//! zero level set, in a new band of a chosen width, without moving the zero level set — what
//! the Shape Operator and the offset correction of the curvature estimators need (chapter
//! §4.1.2; docs/reinitialization.md).
//!
//! [`reinitialize`] with [`ReinitMethod::FastMarching`] works in three steps:
//! 1. *Interface.* Every band point next to a sign change (or with φ = 0), and every point
//!    within 2.5Δx of the zero set, gets its distance from a local fit of φ: the root of the
//!    second-order Taylor model along the normal line, as in
//!    [`redistance`](crate::convert::redistance). Its error is O(Δx³), so the zero level set
//!    stays where it was to a small fraction of a spacing, and smooth, so the curvature stencils
//!    of the surface points, which read only these points, converge. These points are fixed.
//! 2. *March.* Fast marching (Sethian 1996; Sethian 1999, ch. 8; Chopp 2001), first- or
//!    second-order upwind, carries the distance outwards on each side separately (the two sides
//!    in parallel) until it passes the new band's half-width. It runs on the tiles within reach
//!    of the interface tiles, so the band may grow past the old one or shrink; points of tiles
//!    the old grid did not store first take the side of the nearest stored points.
//! 3. *Band.* The new grid holds exactly the points with |d| ≤ W·Δx. Points outside it keep the
//!    side they had: the old grid's values and inside/outside masks tell it.
//!
//! [`ReinitMethod::Local`] is the local redistancing alone: fast, exact where φ is quadratic
//! along normal lines, but it cannot grow the band and shrinks it by the stencil.

mod axis_distances;
mod domain;
mod interface;
mod march;

use rayon::prelude::*;

use crate::convert::redistance::NormalLine;
use crate::curvature::level_set::stencil::{Star, norm_squared};
use crate::surface::level_set::{BLOCK, BandValue, Grid, STRIDE, SparseGrid, TILE, tile_len};
use crate::{Error, Result};

use domain::{Domain, INSIDE, OUTSIDE, UNKNOWN};

/// Order of the upwind differences of the fast marching.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReinitOrder {
    /// One-sided first differences: O(Δx) in the distance.
    First,
    /// One-sided second differences where two accepted points line up (Sethian 1999, eq. 8.6),
    /// first differences elsewhere.
    #[default]
    Second,
}

/// How [`reinitialize`] computes the distances.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReinitMethod {
    /// Fast marching from the interface points (see the module docs), in a band of any width.
    FastMarching(ReinitOrder),
    /// The local redistancing of [`redistance`](crate::convert::redistance): for a band that is
    /// already close to a distance (or quadratic along normal lines). The band only shrinks:
    /// points without a complete 19-point (9-point) stencil and points past the half-width drop
    /// out.
    Local,
}

impl Default for ReinitMethod {
    fn default() -> Self {
        ReinitMethod::FastMarching(ReinitOrder::Second)
    }
}

/// Parameters of [`reinitialize`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReinitParams {
    /// Distance computation. Default second-order fast marching.
    pub method: ReinitMethod,
    /// Half-width W of the new band in grid spacings: it holds the points with |d| ≤ W·Δx.
    /// In `1..=64`. Default 3: surface points lie within Δx of the zero set and their 19-point
    /// stencils reach √2·Δx farther, so W ≥ 1 + √2 ≈ 2.41 keeps every curvature stencil at a
    /// surface point complete; 3 leaves room for rounding, like OpenVDB's default.
    pub band_half_width: f64,
}

impl Default for ReinitParams {
    fn default() -> Self {
        ReinitParams {
            method: ReinitMethod::default(),
            band_half_width: 3.0,
        }
    }
}

/// How far a grid's values are from a distance function: ||∇φ| − 1| with central differences,
/// at the band points whose star (±1 along each axis) lies in the band.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EikonalError {
    /// Largest ||∇φ| − 1|; 0 when no point was measured.
    pub max: f64,
    /// Mean ||∇φ| − 1|; 0 when no point was measured.
    pub mean: f64,
    /// Band points measured.
    pub points: usize,
}

/// What a reinitialization did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReinitReport {
    /// [`eikonal_error`] of the input.
    pub before: EikonalError,
    /// [`eikonal_error`] of the output.
    pub after: EikonalError,
    /// Active points of the input.
    pub band_points_before: usize,
    /// Active points of the output.
    pub band_points_after: usize,
}

/// [`EikonalError`] of a 2D or 3D sparse grid (parallel over tiles).
pub fn eikonal_error<const D: usize>(grid: &SparseGrid<D>) -> EikonalError {
    let i2h = 0.5 / grid.spacing();
    let (max, sum, points) = (0..grid.tile_count())
        .into_par_iter()
        .map_init(
            || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
            |block, t| {
                grid.gather(t, block);
                let mut acc = (0.0f64, 0.0, 0usize);
                for l in 0..tile_len(D) {
                    let star = Star::read::<D>(block, block_index::<D>(l));
                    if star.centre.is_nan() || !star.is_complete::<D>() {
                        continue;
                    }
                    let e = (norm_squared::<D>(&star.gradient::<D>(i2h)).sqrt() - 1.0).abs();
                    acc = (acc.0.max(e), acc.1 + e, acc.2 + 1);
                }
                acc
            },
        )
        .reduce(
            || (0.0, 0.0, 0),
            |a, b| (a.0.max(b.0), a.1 + b.1, a.2 + b.2),
        );
    EikonalError {
        max,
        mean: if points > 0 { sum / points as f64 } else { 0.0 },
        points,
    }
}

/// Block index of local point `l` (x fastest) of a tile.
fn block_index<const D: usize>(l: usize) -> usize {
    (0..D)
        .map(|a| ((l / TILE.pow(a as u32)) % TILE + 1) * STRIDE[a])
        .sum()
}

/// Reinitializes a 2D or 3D sparse level set to the signed distance of its zero level set in a
/// band of half-width `params.band_half_width` spacings (see the module docs), with a report of
/// the eikonal error before and after.
///
/// Errors: a band half-width outside `1..=64`; [`Error::Empty`] when the band is empty or holds
/// no sign change (no zero level set to measure distances from).
///
/// ```
/// use curvkit::convert::{ReinitParams, ShapeGridParams, ShapeValues, reinitialize, sparse_grid_from_curve};
/// use curvkit::shapes::Circle;
/// use curvkit::Vec2;
///
/// // |x|² − R² is no distance; after reinitialization |∇φ| is 1 to a few per cent
/// let circle = Circle::new(Vec2::zeros(), 4.0)?;
/// let params = ShapeGridParams { values: ShapeValues::Implicit, ..Default::default() };
/// let grid = sparse_grid_from_curve(&circle, 0.1, &params)?;
/// let (distance, report) = reinitialize(&grid, &ReinitParams::default())?;
/// assert!(report.before.max > 1.0 && report.after.max < 0.05);
/// assert!(distance.active_count() > 0);
/// # Ok::<(), curvkit::Error>(())
/// ```
pub fn reinitialize<const D: usize>(
    grid: &SparseGrid<D>,
    params: &ReinitParams,
) -> Result<(SparseGrid<D>, ReinitReport)> {
    let w = params.band_half_width;
    if !(w.is_finite() && (1.0..=64.0).contains(&w)) {
        return Err(Error::parameter(
            "band_half_width",
            format!("must be in 1..=64 grid spacings, got {w}"),
        ));
    }
    if grid.active_count() == 0 {
        return Err(Error::Empty("the level-set band holds no point".into()));
    }
    let limit = w * grid.spacing();
    let out = match params.method {
        ReinitMethod::FastMarching(order) => fast_marching(grid, order, limit)?,
        ReinitMethod::Local => local(grid, limit)?,
    };
    let report = ReinitReport {
        before: eikonal_error(grid),
        after: eikonal_error(&out),
        band_points_before: grid.active_count(),
        band_points_after: out.active_count(),
    };
    Ok((out, report))
}

/// The local redistancing, keeping the points within `limit`.
fn local<const D: usize>(grid: &SparseGrid<D>, limit: f64) -> Result<SparseGrid<D>> {
    let h = grid.spacing();
    let out = grid.map_active(|b, c| {
        NormalLine::at::<D>(b, c, h)
            .and_then(|line| line.root())
            .filter(|d| d.abs() <= limit)
    });
    if out.active_count() == 0 {
        return Err(Error::Empty(
            "no band point has a complete stencil to redistance".into(),
        ));
    }
    Ok(out)
}

fn fast_marching<const D: usize>(
    grid: &SparseGrid<D>,
    order: ReinitOrder,
    limit: f64,
) -> Result<SparseGrid<D>> {
    let h = grid.spacing();
    let mut found = interface::interface_points(grid);
    refine_axis_distances(grid, &mut found);
    let interface = found.points;
    if !interface.iter().any(|p| p.2) {
        return Err(Error::Empty(
            "the level set has no sign change in its band: no zero level set to measure \
             distances from"
                .into(),
        ));
    }
    let mut seed_tiles: Vec<[i32; D]> = interface
        .iter()
        .map(|(index, ..)| index.map(|i| i.div_euclid(TILE as i64) as i32))
        .collect();
    seed_tiles.dedup();
    // every point within `limit` of an interface point lies within this many tiles of its tile
    let reach = ((limit / h + 1.0) / TILE as f64).ceil() as i32;
    let mut domain = Domain::around(grid, &seed_tiles, reach);
    let mut seeds = Vec::with_capacity(interface.len());
    for (index, d, _) in &interface {
        if let Some(p) = domain.point_at(*index) {
            if *d != 0.0 {
                domain.side[p] = if *d < 0.0 { INSIDE } else { OUTSIDE };
            }
            seeds.push((p, d.abs()));
        }
    }
    settle_unstored_sides(&mut domain);
    let arrivals = march::march(&domain, &seeds, h, order, limit);
    let domain = &domain;
    SparseGrid::from_fn(
        grid.origin(),
        h,
        limit,
        domain.coords.clone(),
        |index| match domain.point_at(index) {
            Some(p) if arrivals.accepted[p] && arrivals.distance[p] <= limit => {
                BandValue::Active(f64::from(domain.side[p]) * arrivals.distance[p])
            }
            Some(p) if domain.side[p] == INSIDE => BandValue::Inside,
            _ => BandValue::Outside,
        },
    )
}

/// Where a 3D band holds distances along grid lines, the interface distances from a fit to the
/// surface points those values name exactly (`axis_distances`); 2D bands, and bands of other
/// values, keep their Taylor roots.
fn refine_axis_distances<const D: usize>(
    grid: &SparseGrid<D>,
    interface: &mut interface::Interface<D>,
) {
    let grid: &dyn std::any::Any = grid;
    let interface: &mut dyn std::any::Any = interface;
    if let (Some(grid), Some(points)) = (
        grid.downcast_ref::<SparseGrid<3>>(),
        interface.downcast_mut::<interface::Interface<3>>(),
    ) {
        axis_distances::refine(grid, points);
    }
}

/// Gives every tile the old grid did not store, whole, the side of the stored (or already
/// settled) point next to one of its faces, before the march: the two sides can then march
/// apart.
///
/// Such a tile held no band point, while two face-neighbours on opposite sides of the zero set
/// both lie within Δx of it and so in any band over one spacing wide: no two neighbouring
/// points of the tile, and no point of it and a stored point next to it, lie on opposite sides.
/// So the tile lies on one side, that of any point next to it. Tiles settle in passes over the
/// unsettled ones (a tile next to a settled tile settles in the next pass at the latest), a
/// few per band width; the work is per tile, not per point.
fn settle_unstored_sides<const D: usize>(domain: &mut Domain<D>) {
    let len = tile_len(D);
    let mut unsettled: Vec<usize> = (0..domain.len() / len)
        .filter(|&t| domain.side[t * len] == UNKNOWN)
        .collect();
    while !unsettled.is_empty() {
        let before = unsettled.len();
        unsettled.retain(|&t| {
            let side = (0..2 * D).find_map(|face| {
                let (a, forward) = (face / 2, face % 2 == 1);
                // a point of the tile on that face: local 0, or the last along the axis
                let p = t * len
                    + if forward {
                        (TILE - 1) * TILE.pow(a as u32)
                    } else {
                        0
                    };
                let q = domain.neighbour(p, a, forward)?;
                (domain.side[q] != UNKNOWN).then_some(domain.side[q])
            });
            match side {
                Some(side) => {
                    domain.side[t * len..(t + 1) * len].fill(side);
                    false
                }
                None => true,
            }
        });
        // tiles cut off from every stored one keep no side; they hold no band point
        if unsettled.len() == before {
            break;
        }
    }
}

#[cfg(test)]
mod tests;
