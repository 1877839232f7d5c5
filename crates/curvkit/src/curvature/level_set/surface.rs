//! The estimator's surface-point rule (see the module docs of [`super`]) and what its stencils
//! read, per tile: on a gathered block for any grid, or 64 points per word operation from the
//! sign and activity masks of grids that keep them; the result is kept in the grid's
//! [`MaskCache`](crate::surface::level_set::MaskCache) where it has one.

use std::borrow::Cow;

use rayon::prelude::*;

use super::Sampling;
use crate::surface::level_set::{
    BLOCK, Block, Grid, Regions, STRIDE, TILE, TileMask, TileSigns, tile_planes,
};

impl Sampling {
    /// The key of this rule's masks in a grid's mask cache.
    fn cache_key(self) -> &'static str {
        match self {
            Sampling::Crossing => {
                "level-set surface points: zeros and nearer ends of crossing star edges"
            }
            Sampling::Band => "level-set surface points: |phi| <= dx/2",
        }
    }
}

/// A grid point with `|φ| ≤ ON_SURFACE·Δx` lies on the surface: zero up to the rounding of the
/// coordinates a level set is computed from (an exact distance to a corner evaluated at the
/// corner comes out as ±10⁻¹⁷, and a tiny negative value with zero neighbours crosses nothing).
const ON_SURFACE: f64 = 1e-9;

/// True when `q` is on the other side of the surface than `v` (exactly one is negative) and `v`
/// is at least as close to it: the surface-point rule. NaN on either side gives false.
#[inline(always)]
fn crosses(v: f64, q: f64) -> bool {
    ((v < 0.0) != (q < 0.0)) & (v.abs() <= q.abs())
}

/// The surface masks of every tile of `grid` under `sampling`, in tile order: from the grid's
/// cache (built on the first call) or computed in parallel.
pub(super) fn surface_masks<const D: usize, G: Grid<D> + ?Sized>(
    grid: &G,
    sampling: Sampling,
) -> Cow<'_, [TileMask]> {
    let compute = || {
        (0..grid.tile_count())
            .into_par_iter()
            .map_init(
                || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
                |block, t| tile_mask(grid, t, block, sampling),
            )
            .collect()
    };
    match grid.mask_cache() {
        Some(cache) => match cache.get_or_build(sampling.cache_key(), compute) {
            Some(masks) => Cow::Borrowed(masks),
            None => Cow::Owned(compute()),
        },
        None => Cow::Owned(compute()),
    }
}

/// The surface mask of tile `t` under `sampling`; `block` is scratch space.
pub(super) fn tile_mask<const D: usize, G: Grid<D> + ?Sized>(
    grid: &G,
    t: usize,
    block: &mut Block,
    sampling: Sampling,
) -> TileMask {
    match (sampling, grid.tile_signs(t)) {
        (Sampling::Crossing, Some(own)) => mask_of_signs::<D, G>(grid, t, own),
        (Sampling::Crossing, None) => {
            grid.gather(t, block);
            mask_of_block::<D>(block, ON_SURFACE * grid.spacing())
        }
        (Sampling::Band, _) => {
            grid.gather(t, block);
            band_mask_of_block::<D>(block, 0.5 * grid.spacing())
        }
    }
}

/// ViennaLS's rule on a gathered block: every point with `|φ| ≤ half_width` (NaN never).
fn band_mask_of_block<const D: usize>(b: &Block, half_width: f64) -> TileMask {
    let mut mask = [0u64; TILE];
    for (z, word) in mask.iter_mut().enumerate().take(tile_planes(D)) {
        for y in 0..TILE {
            let row = STRIDE[1] * (y + 1) + if D == 3 { STRIDE[2] * (z + 1) } else { 0 };
            for x in 0..TILE {
                let inside = b[row + x + 1].abs() <= half_width;
                *word |= (inside as u64) << (x + TILE * y);
            }
        }
    }
    mask
}

/// The surface-point rule on a gathered block: zeros (`|φ| ≤ zero`), and the nearer ends of
/// crossing edges.
pub(super) fn mask_of_block<const D: usize>(b: &Block, zero: f64) -> TileMask {
    let mut mask = [0u64; TILE];
    for (z, word) in mask.iter_mut().enumerate().take(tile_planes(D)) {
        for y in 0..TILE {
            let row = STRIDE[1] * (y + 1) + if D == 3 { STRIDE[2] * (z + 1) } else { 0 };
            let mut bits = 0u64;
            for x in 0..TILE {
                let c = row + x + 1;
                let v = b[c];
                let mut s = v.abs() <= zero;
                for stride in &STRIDE[..D] {
                    s |= crosses(v, b[c + stride]) | crosses(v, b[c - stride]);
                }
                bits |= (s as u64) << x;
            }
            *word |= bits << (TILE * y);
        }
    }
    mask
}

/// Bits of x = 0 and x = 7 in a row-major 8×8 word, and of y = 0 and y = 7.
const COL0: u64 = 0x0101_0101_0101_0101;
const COL7: u64 = COL0 << 7;
const ROW0: u64 = 0xff;
const ROW7: u64 = ROW0 << 56;

/// For each point of an 8×8 plane word `own`, the bit of its neighbour in direction `dir`
/// (0: +x, 1: −x, 2: +y, 3: −y), taking the row or column beyond the edge from `other`.
#[inline]
fn shift_plane(own: u64, other: u64, dir: usize) -> u64 {
    match dir {
        0 => ((own >> 1) & !COL7) | ((other & COL0) << 7),
        1 => ((own << 1) & !COL0) | ((other & COL7) >> 7),
        2 => (own >> 8) | ((other & ROW0) << 56),
        _ => (own << 8) | ((other & ROW7) >> 56),
    }
}

/// Local index of the neighbour of `(x, y)` (bit index in a plane) in direction `dir` ∈ 0..4,
/// and whether it lies in the neighbouring tile.
#[inline]
fn plane_step(bit: usize, dir: usize) -> (usize, bool) {
    let (x, y) = (bit % TILE, bit / TILE);
    match dir {
        0 if x == TILE - 1 => (bit - (TILE - 1), true),
        0 => (bit + 1, false),
        1 if x == 0 => (bit + TILE - 1, true),
        1 => (bit - 1, false),
        2 if y == TILE - 1 => (bit - TILE * (TILE - 1), true),
        2 => (bit + TILE, false),
        _ if y == 0 => (bit + TILE * (TILE - 1), true),
        _ => (bit - TILE, false),
    }
}

/// The surface-point rule from the sign and activity masks of tile `t` and its star
/// neighbours: a plane of 64 points is tested for sign changes per word operation, and only the
/// few crossing edges compare magnitudes. Same result as [`mask_of_block`].
fn mask_of_signs<const D: usize, G: Grid<D> + ?Sized>(
    grid: &G,
    t: usize,
    own: TileSigns<'_>,
) -> TileMask {
    const T2: usize = TILE * TILE;
    let mut out = [0u64; TILE];
    let centre = (3usize.pow(D as u32) - 1) / 2;
    let planes = tile_planes(D);
    let zero = (ON_SURFACE * grid.spacing()) as f32;
    for (z, word) in out.iter_mut().enumerate().take(planes) {
        *word = own.active[z] & zeros(&own.values[T2 * z..T2 * (z + 1)], zero);
    }
    // region numbers dx + 3dy + 9dz of the neighbours at +x, −x, +y, −y, +z, −z
    let steps = [1, 3, 9];
    for dir in 0..2 * D {
        let step = steps[dir / 2];
        let region = if dir % 2 == 0 {
            centre + step
        } else {
            centre - step
        };
        let other = grid
            .neighbour_tile(t, region)
            .and_then(|n| grid.tile_signs(n));
        for (z, word) in out.iter_mut().enumerate().take(planes) {
            let (a, n) = match dir {
                0..4 => {
                    let (oa, on) = other.map_or((0, 0), |o| (o.active[z], o.negative[z]));
                    (
                        shift_plane(own.active[z], oa, dir),
                        shift_plane(own.negative[z], on, dir),
                    )
                }
                4 if z + 1 < TILE => (own.active[z + 1], own.negative[z + 1]),
                4 => other.map_or((0, 0), |o| (o.active[0], o.negative[0])),
                _ if z > 0 => (own.active[z - 1], own.negative[z - 1]),
                _ => other.map_or((0, 0), |o| (o.active[TILE - 1], o.negative[TILE - 1])),
            };
            let mut crossing = own.active[z] & a & (own.negative[z] ^ n);
            while crossing != 0 {
                let bit = crossing.trailing_zeros() as usize;
                crossing &= crossing - 1;
                let q = match dir {
                    0..4 => {
                        let (b, outside) = plane_step(bit, dir);
                        let tile = if outside { other } else { Some(own) };
                        tile.map(|s| s.values[b + T2 * z])
                    }
                    4 if z + 1 < TILE => Some(own.values[bit + T2 * (z + 1)]),
                    4 => other.map(|s| s.values[bit]),
                    _ if z > 0 => Some(own.values[bit + T2 * (z - 1)]),
                    _ => other.map(|s| s.values[bit + T2 * (TILE - 1)]),
                };
                let v = own.values[bit + T2 * z];
                if q.is_some_and(|q| v.abs() <= q.abs()) {
                    *word |= 1 << bit;
                }
            }
        }
    }
    out
}

/// The bits of the values of an 8×8 plane within `zero` of zero.
#[inline]
fn zeros(plane: &[f32], zero: f32) -> u64 {
    plane
        .iter()
        .enumerate()
        .fold(0, |bits, (i, &v)| bits | (((v.abs() <= zero) as u64) << i))
}

/// The block regions that the curvature stencils (the 19-point plane stencil in 3D, 9-point in
/// 2D) of the points in `mask` read: a face or edge of the halo only when a masked point lies on
/// that side of the tile, never the 8 corners of a 3D halo, and of the regions spanning the tile
/// in z only the planes from one below the lowest masked point to one above the highest.
/// Neighbour tiles of a sparse grid lie far apart in memory and their faces are read with a
/// stride, so skipping regions saves most of the cache misses of a full gather.
pub(super) fn stencil_regions<const D: usize>(mask: &TileMask) -> Regions {
    let planes = tile_planes(D);
    let words = &mask[..planes];
    let (Some(lo), Some(hi)) = (
        words.iter().position(|&w| w != 0),
        words.iter().rposition(|&w| w != 0),
    ) else {
        return Regions {
            halo: 0,
            planes: 0..0,
        };
    };
    let mut halo = 0u32;
    for n in 0..3usize.pow(D as u32) {
        let (dx, dy, dz) = (n % 3, (n / 3) % 3, if D == 3 { n / 9 } else { 1 });
        let corner = D == 3 && dx != 1 && dy != 1 && dz != 1;
        if !corner && reaches(words, dx, dy, dz) {
            halo |= 1 << n;
        }
    }
    Regions {
        halo,
        planes: lo.saturating_sub(1)..(hi + 2).min(planes),
    }
}

/// Whether a point of `mask` has a stencil point in the halo region at neighbour offset
/// `(dx, dy, dz)` ∈ {0, 1, 2}³ (1 = this tile): the stencil steps out of the tile along an axis
/// only from the tile's first (offset 0) or last (offset 2) layer on that axis.
#[inline]
fn reaches(mask: &[u64], dx: usize, dy: usize, dz: usize) -> bool {
    let sx = match dx {
        0 => COL0,
        2 => COL7,
        _ => u64::MAX,
    };
    let sy = match dy {
        0 => ROW0,
        2 => ROW7,
        _ => u64::MAX,
    };
    let select = sx & sy;
    match dz {
        0 => mask[0] & select != 0,
        2 => mask[TILE - 1] & select != 0,
        _ => mask.iter().any(|&w| w & select != 0),
    }
}
