//! Building sparse grids: from a function of the grid index on candidate tiles, from the band of
//! a dense grid, and by recomputing the active values of an existing grid.

use nalgebra::SVector;
use rayon::prelude::*;

use super::{Masks, NO_TILE, SparseGrid, slots};
use crate::surface::level_set::{
    BLOCK, Block, DenseGrid, Grid, MaskCache, TILE, block_index, check_origin, check_spacing,
    local, tile_len,
};
use crate::{Error, Result};

/// What a sparse-grid builder knows about one grid point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BandValue {
    /// Inside the narrow band, with its value (world units).
    Active(f64),
    /// Outside the band on the inside (φ < 0) of the surface.
    Inside,
    /// Outside the band on the outside (φ > 0) of the surface.
    Outside,
}

/// Tiles filled per parallel batch while building: bounds the memory spent on candidate tiles
/// that turn out to hold no band point.
const BUILD_BATCH: usize = 4096;

/// Tile coordinates lie in `(-COORD_LIMIT, COORD_LIMIT - 1)` (about ±8·10⁶ grid points per
/// axis), so that they and their neighbours fit the Morton key.
const COORD_LIMIT: i32 = 1 << 20;

fn check_background(background: f64) -> Result<()> {
    if background.is_finite() && background > 0.0 {
        Ok(())
    } else {
        Err(Error::parameter(
            "band_half_width",
            format!("narrow-band half-width must be finite and positive, got {background}"),
        ))
    }
}

fn to_f32(v: f64, index: impl Fn() -> String) -> Result<f32> {
    let s = v as f32;
    if s.is_finite() {
        Ok(s)
    } else {
        Err(Error::InvalidInput(format!(
            "level-set value at grid index {} is {v} (values must be finite and fit in f32)",
            index()
        )))
    }
}

pub(super) fn check_coords<const D: usize>(candidates: &[[i32; D]]) -> Result<()> {
    match candidates
        .iter()
        .find(|c| c.iter().any(|&t| t <= -COORD_LIMIT || t >= COORD_LIMIT - 1))
    {
        None => Ok(()),
        Some(c) => Err(Error::InvalidInput(format!(
            "tile coordinate {c:?} is out of range (|tile| < {COORD_LIMIT})"
        ))),
    }
}

pub(super) fn in_range(c: &[i32]) -> bool {
    c.iter().all(|&t| t > -COORD_LIMIT && t < COORD_LIMIT)
}

/// Spreads the low 21 bits of `v` to every third bit.
fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// Spreads the low 32 bits of `v` to every second bit.
fn spread2(v: u64) -> u64 {
    let mut x = v & 0xffff_ffff;
    x = (x | x << 16) & 0x0000_ffff_0000_ffff;
    x = (x | x << 8) & 0x00ff_00ff_00ff_00ff;
    x = (x | x << 4) & 0x0f0f_0f0f_0f0f_0f0f;
    x = (x | x << 2) & 0x3333_3333_3333_3333;
    x = (x | x << 1) & 0x5555_5555_5555_5555;
    x
}

/// Morton (Z-curve) key of a tile: sorting by it keeps most of a tile's neighbours close in
/// memory, which the halo gather needs (it is bound by memory latency, not arithmetic).
pub(super) fn key<const D: usize>(c: &[i32; D]) -> u64 {
    let spread = if D == 3 { spread3 } else { spread2 };
    c.iter().enumerate().fold(0, |k, (a, &t)| {
        k | spread((t as i64 + COORD_LIMIT as i64) as u64) << a
    })
}

/// Stores the band values `band` of the tile at tile coordinates `c` into `out`; its masks, or
/// `None` when no point is active.
fn store_tile<const D: usize>(
    out: &mut [f32],
    c: &[i32; D],
    band: &[BandValue],
) -> Result<Option<Masks>> {
    let mut masks = Masks::default();
    for (l, (value, &b)) in out.iter_mut().zip(band).enumerate() {
        let p = local(l);
        let bit = 1u64 << (p[0] + TILE * p[1]);
        match b {
            BandValue::Active(v) => {
                let v = to_f32(v, || format!("{:?}", tile_index(c, l)))?;
                *value = v;
                masks.active[p[2]] |= bit;
                if v < 0.0 {
                    masks.negative[p[2]] |= bit;
                }
            }
            BandValue::Inside => masks.inside[p[2]] |= bit,
            BandValue::Outside => {}
        }
    }
    Ok(masks.active.iter().any(|&w| w != 0).then_some(masks))
}

/// Breadth-first spread of the signs in `side` (−1, +1; 0 for unknown) from the slots in
/// `queue` to every slot of a tile, one axis step at a time, so each unknown slot takes the
/// sign of its nearest known one.
fn spread_sides<const D: usize>(queue: &mut Vec<usize>, side: &mut [i8]) {
    let mut head = 0;
    while let Some(&l) = queue.get(head) {
        head += 1;
        for (a, &at) in local(l).iter().enumerate().take(D) {
            let stride = TILE.pow(a as u32);
            let below = (at > 0).then(|| l - stride);
            let above = (at + 1 < TILE).then(|| l + stride);
            for n in [below, above].into_iter().flatten() {
                if side[n] == 0 {
                    side[n] = side[l];
                    queue.push(n);
                }
            }
        }
    }
}

/// Grid index of point `l` (x fastest) of the tile at tile coordinates `c`.
fn tile_index<const D: usize>(c: &[i32; D], l: usize) -> [i64; D] {
    let p = local(l);
    std::array::from_fn(|a| c[a] as i64 * TILE as i64 + p[a] as i64)
}

/// Most cells of the lookup table [`neighbours`] builds over the tiles' bounding box (64 MiB);
/// a larger box (tiles spread over a 2048³ volume) takes the binary searches.
const MAX_NEIGHBOUR_TABLE: usize = 1 << 24;

/// The neighbour slots of every tile (see [`SparseGrid`]): through a lookup table over the
/// tiles' bounding box, one load per neighbour, where that table is small enough; else by
/// binary search in the tiles' sorted Morton keys ([`searched_neighbours`]). The searches took
/// a tenth of reading an OpenVDB sphere and a fifth of building the tiles of a dense volume.
pub(super) fn neighbours<const D: usize>(coords: &[[i32; D]]) -> Vec<u32> {
    let Some((lo, extent)) = table_box(coords) else {
        return searched_neighbours(coords);
    };
    let at = |c: [i32; D]| -> Option<usize> {
        let mut index = 0;
        for a in (0..D).rev() {
            let t = usize::try_from(i64::from(c[a]) - i64::from(lo[a]))
                .ok()
                .filter(|&t| t < extent[a])?;
            index = index * extent[a] + t;
        }
        Some(index)
    };
    let mut table = vec![NO_TILE; extent.iter().product()];
    for (t, c) in coords.iter().enumerate() {
        if let Some(i) = at(*c) {
            table[i] = t as u32;
        }
    }
    neighbour_slots(coords, |q| at(q).map(|i| table[i]))
}

/// Every tile's neighbour slots, slot `n` holding `find` of the tile `n` names (digits of `n`
/// in base 3 are the offsets −1, 0, 1 per axis, x first), or [`NO_TILE`] where `find` finds none.
fn neighbour_slots<const D: usize>(
    coords: &[[i32; D]],
    find: impl Fn([i32; D]) -> Option<u32> + Sync,
) -> Vec<u32> {
    let mut out = vec![NO_TILE; coords.len() * slots(D)];
    out.par_chunks_mut(slots(D))
        .zip(coords.par_iter())
        .for_each(|(row, c)| {
            for (n, slot) in row.iter_mut().enumerate() {
                let mut q = *c;
                let mut rest = n;
                for t in q.iter_mut() {
                    *t += (rest % 3) as i32 - 1;
                    rest /= 3;
                }
                if let Some(tile) = find(q) {
                    *slot = tile;
                }
            }
        });
    out
}

/// The lowest tile coordinates and the tiles per axis of the tiles' bounding box, when a table
/// over it has at most [`MAX_NEIGHBOUR_TABLE`] cells.
fn table_box<const D: usize>(coords: &[[i32; D]]) -> Option<([i32; D], [usize; D])> {
    let first = coords.first()?;
    let (mut lo, mut hi) = (*first, *first);
    for c in coords {
        for a in 0..D {
            lo[a] = lo[a].min(c[a]);
            hi[a] = hi[a].max(c[a]);
        }
    }
    let extent: [usize; D] =
        std::array::from_fn(|a| (i64::from(hi[a]) - i64::from(lo[a]) + 1) as usize);
    let cells = extent.iter().try_fold(1usize, |n, &e| n.checked_mul(e))?;
    (cells <= MAX_NEIGHBOUR_TABLE).then_some((lo, extent))
}

/// [`neighbours`] by binary search in the tiles' sorted Morton keys, computed once (searching
/// the coordinates recomputed a key at every probe).
fn searched_neighbours<const D: usize>(coords: &[[i32; D]]) -> Vec<u32> {
    let keys: Vec<u64> = coords.par_iter().map(key).collect();
    neighbour_slots(coords, |q| {
        keys.binary_search(&key(&q)).ok().map(|at| at as u32)
    })
}

impl<const D: usize> SparseGrid<D> {
    /// Builds a grid from the tiles `candidates` (tile coordinates, any order, duplicates
    /// allowed), asking `f` about every point of each (grid index → [`BandValue`]), in parallel.
    /// Tiles without an active point are dropped. `background` is the narrow-band half-width in
    /// world units: inactive points read as ±background.
    ///
    /// Errors: spacing or background not finite and positive, an active value that is not
    /// finite (the message names its index).
    pub fn from_fn(
        origin: SVector<f64, D>,
        spacing: f64,
        background: f64,
        candidates: Vec<[i32; D]>,
        f: impl Fn([i64; D]) -> BandValue + Sync,
    ) -> Result<Self> {
        let fill = |_: &mut (), c: &[i32; D], band: &mut [BandValue]| {
            for (l, b) in band.iter_mut().enumerate() {
                *b = f(tile_index(c, l));
            }
        };
        Self::from_tile_fn(origin, spacing, background, candidates, || (), fill)
    }

    /// Builds a grid like [`from_fn`](Self::from_fn), asking `f` about a whole tile at a time:
    /// `f(c, band)` fills the 8^D values of the tile at tile coordinates `c`, x fastest
    /// (point `x + 8y + 64z`). For builders that share work between the points of a tile (one
    /// spatial query per tile, a sign fill inside the tile). Every slot starts as
    /// [`BandValue::Outside`]. `scratch` makes the working memory each thread hands to `f`, so
    /// that filling a tile need not allocate.
    ///
    /// Errors: as [`from_fn`](Self::from_fn).
    pub fn from_tile_fn<S: Send>(
        origin: SVector<f64, D>,
        spacing: f64,
        background: f64,
        mut candidates: Vec<[i32; D]>,
        scratch: impl Fn() -> S + Sync + Send,
        f: impl Fn(&mut S, &[i32; D], &mut [BandValue]) + Sync,
    ) -> Result<Self> {
        check_spacing(spacing)?;
        check_background(background)?;
        check_origin(&origin)?;
        check_coords(&candidates)?;
        candidates.par_sort_unstable_by_key(key);
        candidates.dedup();
        let len = tile_len(D);
        let (mut coords, mut values, mut masks) = (Vec::new(), Vec::new(), Vec::new());
        let mut staged = Vec::new();
        for batch in candidates.chunks(BUILD_BATCH) {
            staged.clear();
            staged.resize(batch.len() * len, f32::NAN);
            let filled: Vec<Result<Option<Masks>>> = staged
                .par_chunks_mut(len)
                .zip(batch.par_iter())
                .map_init(
                    || (vec![BandValue::Outside; len], scratch()),
                    |(band, s), (out, c)| {
                        band.fill(BandValue::Outside);
                        f(s, c, band);
                        store_tile(out, c, band)
                    },
                )
                .collect();
            for ((c, tile), out) in batch.iter().zip(filled).zip(staged.chunks(len)) {
                if let Some(tile) = tile? {
                    coords.push(*c);
                    values.extend_from_slice(out);
                    masks.push(tile);
                }
            }
        }
        coords.shrink_to_fit();
        values.shrink_to_fit();
        masks.shrink_to_fit();
        let neighbours = neighbours(&coords);
        Ok(SparseGrid {
            origin,
            spacing,
            background,
            coords,
            values,
            masks,
            neighbours,
            cache: MaskCache::default(),
        })
    }

    /// Builds a grid from its active points alone, as files that list a band point by point
    /// store it (VTK exports of a narrow band): `points` are grid indices with world-unit values,
    /// in any order. An inactive point of a tile takes the side of the active point nearest to
    /// it inside the tile (in axis steps; ties go to the lower slot), which is its true side
    /// wherever the band is at least two points thick across the surface, as every narrow band
    /// is. `background` as in [`from_fn`](Self::from_fn).
    ///
    /// Errors: as [`from_fn`](Self::from_fn), an index beyond the tile range, an index given
    /// twice, no points ([`Error::Empty`]).
    pub fn from_points(
        origin: SVector<f64, D>,
        spacing: f64,
        background: f64,
        points: &[([i64; D], f64)],
    ) -> Result<Self> {
        if points.is_empty() {
            return Err(Error::Empty("the band has no points".into()));
        }
        let slot_of = |index: &[i64; D]| -> Result<([i32; D], usize)> {
            let mut tile = [0i32; D];
            let mut slot = 0;
            for a in (0..D).rev() {
                tile[a] = i32::try_from(index[a].div_euclid(TILE as i64)).map_err(|_| {
                    Error::InvalidInput(format!("grid index {index:?} is out of range"))
                })?;
                slot = slot * TILE + index[a].rem_euclid(TILE as i64) as usize;
            }
            Ok((tile, slot))
        };
        let mut placed = points
            .iter()
            .map(|(index, v)| slot_of(index).map(|(tile, slot)| (key(&tile), slot, tile, *v)))
            .collect::<Result<Vec<_>>>()?;
        check_coords(&placed.iter().map(|p| p.2).collect::<Vec<_>>())?;
        placed.par_sort_unstable_by_key(|p| (p.0, p.1));
        if let Some(pair) = placed
            .windows(2)
            .find(|w| (w[0].0, w[0].1) == (w[1].0, w[1].1))
        {
            return Err(Error::InvalidInput(format!(
                "grid index {:?} is given twice",
                tile_index(&pair[0].2, pair[0].1)
            )));
        }
        let candidates = placed.iter().map(|p| p.2).collect();
        let fill =
            |(queue, side): &mut (Vec<usize>, Vec<i8>), c: &[i32; D], band: &mut [BandValue]| {
                let k = key(c);
                let start = placed.partition_point(|p| p.0 < k);
                let end = placed.partition_point(|p| p.0 <= k);
                side.clear();
                side.resize(band.len(), 0);
                queue.clear();
                for &(_, slot, _, v) in &placed[start..end] {
                    band[slot] = BandValue::Active(v);
                    side[slot] = if v < 0.0 { -1 } else { 1 };
                    queue.push(slot);
                }
                spread_sides::<D>(queue, side);
                for (b, &s) in band.iter_mut().zip(side.iter()) {
                    if s < 0 && !matches!(b, BandValue::Active(_)) {
                        *b = BandValue::Inside;
                    }
                }
            };
        let scratch = || (Vec::new(), Vec::new());
        Self::from_tile_fn(origin, spacing, background, candidates, scratch, fill)
    }

    /// The narrow band of a dense grid: points with |φ| < `band_half_width` (world units) are
    /// active. Origin, spacing and indices are the dense grid's.
    pub fn from_dense(dense: &DenseGrid<D>, band_half_width: f64) -> Result<Self> {
        check_background(band_half_width)?;
        let dims = dense.dims();
        let tiles = dims.map(|n| n.div_ceil(TILE));
        let candidates = (0..tiles.iter().product())
            .map(|n: usize| {
                let mut rest = n;
                std::array::from_fn(|a| {
                    let t = rest % tiles[a];
                    rest /= tiles[a];
                    t as i32
                })
            })
            .collect();
        let values = dense.values();
        Self::from_fn(
            dense.origin(),
            dense.spacing(),
            band_half_width,
            candidates,
            |index| {
                // points past the far edge of the dense grid take the side of the nearest point
                let at = (0..D).rev().fold(0, |at, a| {
                    at * dims[a] + (index[a] as usize).min(dims[a] - 1)
                });
                let v = values[at];
                let inside_grid = (0..D).all(|a| (index[a] as usize) < dims[a]);
                if inside_grid && v.abs() < band_half_width {
                    BandValue::Active(v)
                } else if v < 0.0 {
                    BandValue::Inside
                } else {
                    BandValue::Outside
                }
            },
        )
    }

    /// A grid with the same tiles whose active values are recomputed from their neighbourhood:
    /// `f(block, c)` gets the gathered block of the point's tile and the point's block index and
    /// returns the new value, or `None` to make the point inactive (it keeps its side). Used by
    /// redistancing.
    pub fn map_active(&self, f: impl Fn(&Block, usize) -> Option<f64> + Sync) -> SparseGrid<D> {
        let len = tile_len(D);
        let mut values = vec![f32::NAN; self.values.len()];
        let masks = values
            .par_chunks_mut(len)
            .enumerate()
            .map_init(
                || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
                |block, (t, out)| {
                    self.gather(t, block);
                    let old = self.masks[t];
                    let mut masks = Masks {
                        inside: old.inside,
                        ..Masks::default()
                    };
                    let old_values = &self.values[t * len..(t + 1) * len];
                    for (l, (&v, new)) in old_values.iter().zip(out.iter_mut()).enumerate() {
                        if v.is_nan() {
                            continue;
                        }
                        let p = local(l);
                        let bit = 1u64 << (p[0] + TILE * p[1]);
                        match f(block, block_index::<D>(p)).map(|n| n as f32) {
                            Some(n) if n.is_finite() => {
                                *new = n;
                                masks.active[p[2]] |= bit;
                                if n < 0.0 {
                                    masks.negative[p[2]] |= bit;
                                }
                            }
                            _ if v < 0.0 => masks.inside[p[2]] |= bit,
                            _ => {}
                        }
                    }
                    masks
                },
            )
            .collect();
        SparseGrid {
            origin: self.origin,
            spacing: self.spacing,
            background: self.background,
            coords: self.coords.clone(),
            values,
            masks,
            neighbours: self.neighbours.clone(),
            cache: MaskCache::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lookup_table_gives_the_binary_searches_neighbours() {
        // two of every three tiles of a 7 × 5 × 6 box straddling the origin, in Morton order
        let mut coords: Vec<[i32; 3]> = (0..7 * 5 * 6)
            .filter(|n| n % 3 != 1)
            .map(|n| [n % 7 - 3, n / 7 % 5 - 2, n / 35])
            .collect();
        coords.sort_by_key(key);
        assert!(table_box(&coords).is_some());
        assert_eq!(neighbours(&coords), searched_neighbours(&coords));
        let mut flat: Vec<[i32; 2]> = (0..40).map(|n| [n % 8 - 4, n / 8]).collect();
        flat.sort_by_key(key);
        assert_eq!(neighbours(&flat), searched_neighbours(&flat));
        // tiles spread over a box too large for a table take the searches
        let mut far = coords.clone();
        far.push([COORD_LIMIT - 3, COORD_LIMIT - 3, 0]);
        far.sort_by_key(key);
        assert!(table_box(&far).is_none());
        assert_eq!(neighbours(&far), searched_neighbours(&far));
        assert!(neighbours::<3>(&[]).is_empty());
    }
}
