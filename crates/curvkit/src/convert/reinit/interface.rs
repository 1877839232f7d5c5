//! The distances near the interface, which fix the zero level set for the march: at the grid
//! points next to a sign change (*interface points*) and at the points within [`NEAR`] spacings
//! of the zero set, all that the curvature stencils of surface points read.
//!
//! Each one gets the root of the second-order Taylor model of φ along its normal line
//! ([`NormalLine`], the local redistancing's estimate): with central differences its error is
//! O(Δx³) where φ is smooth (exact where φ is quadratic along normal lines), against O(Δx²) for
//! the distance to the linearly interpolated edge crossings. Just as important, its error is a
//! smooth function of position, so second differences of it stay small; the march's O(Δx²)
//! error is not smooth (it follows which neighbours were upwind), and curvature stencils reading
//! marched values do not converge (docs/reinitialization.md). Where the 19-point stencil of an
//! interface point leaves the band, the crossings are used: the distance to the plane through
//! the crossing points θₐΔx along each crossed axis, Δx / √(Σ 1/θₐ²) (Chopp 2001, §3).

use rayon::prelude::*;

use crate::convert::redistance::NormalLine;
use crate::surface::level_set::{BLOCK, Block, Grid, STRIDE, SparseGrid, TILE, tile_len};

/// One point near the interface: its grid index, signed distance, and whether it is an
/// interface point.
pub(super) type InterfacePoint<const D: usize> = ([i64; D], f64, bool);

/// Local coordinates of point `l` of a tile, x fastest.
fn local<const D: usize>(l: usize) -> [usize; D] {
    std::array::from_fn(|a| (l / TILE.pow(a as u32)) % TILE)
}

/// A sign-change edge from grid point `index` one step along +`axis` whose ends' |φ| sum to Δx
/// (to single-precision rounding, [`CONSISTENT`]): where the values are distances along the
/// grid lines, the crossing lies exactly `offset` along it (see `axis_distances`). `rising`: φ
/// increases along the edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ConsistentEdge<const D: usize> {
    pub index: [i64; D],
    pub axis: usize,
    pub offset: f64,
    pub rising: bool,
}

/// Edges count as consistent when |φ(p)| + |φ(q)| is within this fraction of Δx of it: a few
/// rounding steps of the band's single-precision values (2⁻²⁴ relative each).
const CONSISTENT: f64 = 1e-6;

/// What the interface pass finds: the points near the interface, tile by tile in storage order,
/// the consistent sign-change edges, and the number of all sign-change edges.
pub(super) struct Interface<const D: usize> {
    pub points: Vec<InterfacePoint<D>>,
    pub consistent: Vec<ConsistentEdge<D>>,
    pub edges: usize,
}

/// The points of `grid` near the interface and its sign-change edges.
pub(super) fn interface_points<const D: usize>(grid: &SparseGrid<D>) -> Interface<D> {
    let h = grid.spacing();
    let tiles: Vec<Interface<D>> = (0..grid.tile_count())
        .into_par_iter()
        .map_init(
            || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
            |block, t| {
                grid.gather(t, block);
                let origin = grid.tile_origin(t);
                let mut out = Interface {
                    points: Vec::new(),
                    consistent: Vec::new(),
                    edges: 0,
                };
                for l in 0..tile_len(D) {
                    let p = local::<D>(l);
                    let c: usize = (0..D).map(|a| (p[a] + 1) * STRIDE[a]).sum();
                    let index = std::array::from_fn(|a| origin[a] + p[a] as i64);
                    if let Some((d, interface)) = interface_distance::<D>(block, c, h) {
                        out.points.push((index, d, interface));
                    }
                    sign_change_edges::<D>(block, c, h, index, &mut out);
                }
                out
            },
        )
        .collect();
    Interface {
        edges: tiles.iter().map(|t| t.edges).sum(),
        consistent: tiles
            .iter()
            .flat_map(|t| t.consistent.iter().copied())
            .collect(),
        points: tiles.into_iter().flat_map(|t| t.points).collect(),
    }
}

/// Counts the sign-change edges from block point `c` along +x, +y, +z and records the
/// consistent ones.
fn sign_change_edges<const D: usize>(
    b: &Block,
    c: usize,
    h: f64,
    index: [i64; D],
    out: &mut Interface<D>,
) {
    let v = b[c];
    for axis in 0..D {
        let w = b[c + STRIDE[axis]];
        if v.is_nan() || w.is_nan() || (v < 0.0) == (w < 0.0) {
            continue;
        }
        out.edges += 1;
        if ((v.abs() + w.abs()) - h).abs() <= CONSISTENT * h {
            out.consistent.push(ConsistentEdge {
                index,
                axis,
                offset: v.abs(),
                rising: w > v,
            });
        }
    }
}

/// How far from the zero set, in spacings, points take their Taylor root rather than the march:
/// surface points lie within Δx/2 of the zero set and their 19-point stencils reach √2·Δx
/// farther (1.91Δx), with a margin.
pub(super) const NEAR: f64 = 2.5;

/// The signed distance of block point `c` to the zero set when it is an interface point (φ = 0,
/// or a star neighbour on the other side) or its Taylor root puts it within [`NEAR`] spacings,
/// with whether it is an interface point; else `None` (left to the march).
fn interface_distance<const D: usize>(b: &Block, c: usize, h: f64) -> Option<(f64, bool)> {
    let v = b[c];
    if v.is_nan() {
        return None;
    }
    if v == 0.0 {
        return Some((0.0, true));
    }
    let crossings = crossing_fractions::<D>(b, c);
    let interface = crossings.iter().take(D).any(|&f| f <= 1.0);
    // the quadratic model is not trusted where the slope changes by more than half over one
    // spacing (a kink in the stencil, as on the mid-plane of a thin plate) nor where it puts an
    // interface point, which lies within Δx of the zero set, farther away
    let bound = if interface { h } else { NEAR * h };
    let taylor = NormalLine::at::<D>(b, c, h)
        .filter(|line| line.curvature.abs() * h <= 0.2 * line.slope)
        .and_then(|line| line.root())
        .filter(|d| d.signum() == v.signum() && d.abs() <= bound);
    match taylor {
        Some(d) => Some((d, interface)),
        None if interface => Some((v.signum() * plane_distance::<D>(&crossings, h), true)),
        None => None,
    }
}

/// Per axis, the fraction θ ∈ [0, 1] of the spacing at which the zero set crosses the nearer of
/// the two star edges (linear interpolation), or 2 where neither edge crosses.
fn crossing_fractions<const D: usize>(b: &Block, c: usize) -> [f64; 3] {
    let v = b[c];
    let mut out = [2.0f64; 3];
    for (a, f) in out.iter_mut().enumerate().take(D) {
        for q in [b[c + STRIDE[a]], b[c - STRIDE[a]]] {
            if !q.is_nan() && (q < 0.0) != (v < 0.0) {
                *f = f.min(v / (v - q));
            }
        }
    }
    out
}

/// Distance to the plane through the crossings: Δx / √(Σ 1/θₐ²) over the crossed axes.
fn plane_distance<const D: usize>(crossings: &[f64; 3], h: f64) -> f64 {
    let mut sum = 0.0;
    for &f in crossings.iter().take(D) {
        if f <= 1.0 {
            if f <= 0.0 {
                return 0.0;
            }
            sum += 1.0 / (f * f);
        }
    }
    h / sum.sqrt()
}
