//! The working domain of a reinitialization: the tiles within reach of the new band, flat
//! per-point arrays over them, and the star neighbours of a point across tile faces.

use rustc_hash::{FxHashMap, FxHashSet};

use crate::surface::level_set::{BandValue, SparseGrid, TILE, tile_key, tile_len};

/// No tile on that face.
const NONE: u32 = u32::MAX;

/// Side of a point: not yet known (a tile the old grid did not store), inside, outside.
pub(super) const UNKNOWN: i8 = 0;
pub(super) const INSIDE: i8 = -1;
pub(super) const OUTSIDE: i8 = 1;

/// Tiles, their face neighbours and the points' sides.
pub(super) struct Domain<const D: usize> {
    /// Tile coordinates, in the sparse grid's Morton order.
    pub coords: Vec<[i32; D]>,
    /// Tile coordinates → position in `coords` (a hash lookup is several times cheaper than a
    /// binary search over Morton keys, and the output build asks once per point).
    lookup: FxHashMap<[i32; D], u32>,
    /// Per tile, the tiles at −x, +x, −y, +y (, −z, +z), or [`NONE`].
    faces: Vec<u32>,
    /// Per point (`tile · 8^D + local`), its side.
    pub side: Vec<i8>,
}

/// Offset of the next point along axis `a` within a tile.
const fn tile_stride(a: usize) -> usize {
    TILE.pow(a as u32)
}

impl<const D: usize> Domain<D> {
    /// The tiles within `reach` tiles (Chebyshev) of the tiles `seeds`, with the sides the old
    /// grid knows.
    pub fn around(grid: &SparseGrid<D>, seeds: &[[i32; D]], reach: i32) -> Domain<D> {
        let mut set = FxHashSet::default();
        let offsets = (2 * reach + 1).pow(D as u32);
        for s in seeds {
            for n in 0..offsets {
                let mut rest = n;
                let c: [i32; D] = std::array::from_fn(|a| {
                    let d = rest % (2 * reach + 1);
                    rest /= 2 * reach + 1;
                    s[a].saturating_add(d - reach)
                });
                set.insert(c);
            }
        }
        let mut coords: Vec<[i32; D]> = set.into_iter().collect();
        coords.sort_unstable_by_key(tile_key);
        let lookup: FxHashMap<[i32; D], u32> = coords
            .iter()
            .enumerate()
            .map(|(i, c)| (*c, i as u32))
            .collect();
        let faces = coords
            .iter()
            .flat_map(|c| {
                let lookup = &lookup;
                (0..2 * D).map(move |f| {
                    let mut q = *c;
                    q[f / 2] = q[f / 2].saturating_add(if f % 2 == 0 { -1 } else { 1 });
                    lookup.get(&q).copied().unwrap_or(NONE)
                })
            })
            .collect();
        let side = coords
            .iter()
            .flat_map(|c| {
                let old = grid.tile_index(c);
                (0..tile_len(D)).map(move |l| match old.and_then(|t| grid.band_value(t, l)) {
                    Some(BandValue::Active(v)) if v < 0.0 => INSIDE,
                    Some(BandValue::Inside) => INSIDE,
                    Some(_) => OUTSIDE,
                    None => UNKNOWN,
                })
            })
            .collect();
        Domain {
            coords,
            lookup,
            faces,
            side,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.side.len()
    }

    /// The point of the domain at grid index `index`, if the domain holds its tile.
    pub fn point_at(&self, index: [i64; D]) -> Option<usize> {
        let t = index.map(|i| i.div_euclid(TILE as i64) as i32);
        let tile = *self.lookup.get(&t)? as usize;
        let l = (0..D).rev().fold(0, |acc, a| {
            acc * TILE + index[a].rem_euclid(TILE as i64) as usize
        });
        Some(tile * tile_len(D) + l)
    }

    /// The star neighbour of point `p` along axis `a` (`forward`: +1, else −1), `None` past the
    /// domain's edge.
    #[inline]
    pub fn neighbour(&self, p: usize, a: usize, forward: bool) -> Option<usize> {
        let len = tile_len(D);
        let (tile, l) = (p / len, p % len);
        let s = tile_stride(a);
        let x = (l / s) % TILE;
        match (forward, x) {
            (true, x) if x + 1 < TILE => Some(p + s),
            (false, x) if x > 0 => Some(p - s),
            _ => {
                let n = self.faces[tile * 2 * D + 2 * a + usize::from(forward)];
                if n == NONE {
                    return None;
                }
                let wrapped = if forward {
                    l - (TILE - 1) * s
                } else {
                    l + (TILE - 1) * s
                };
                Some(n as usize * len + wrapped)
            }
        }
    }
}
