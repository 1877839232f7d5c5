//! Block-sparse narrow-band level-set grids, in the spirit of OpenVDB's leaf nodes: the grid
//! stores only tiles of 8³ (8²) points near the surface, so memory grows with the surface area.
//!
//! Each stored point is either *active* (inside the narrow band, holding its value) or
//! *inactive* (outside the band, reading as ±background with the sign of its side). Inactive
//! points are stored as NaN (their side in a bit mask), so that gathering a block for the
//! stencils is a plain copy — NaN is exactly what a block holds where there is no value. Points
//! outside every stored tile are outside the band too. Tiles are kept in Morton (Z-curve) order
//! of their tile coordinates, which keeps neighbouring tiles close in memory and fixes the order
//! of every tile loop, and so the output order of estimators.
//! Values are stored as `f32`, like OpenVDB: near the surface |φ| is a few Δx, so the rounding
//! (≈ 6·10⁻⁸ |φ|) stays far below the truncation error of the stencils, and memory halves.
//!
//! Building ([`SparseGrid::from_fn`], [`SparseGrid::map_active`]) is in `build`, building from
//! a dense volume read slab by slab ([`SparseGrid3::from_slabs`]) in `slabs`, the block gather in
//! `gather`, the conversion to a dense grid in `to_dense`.

mod build;
mod gather;
mod slabs;
mod to_dense;

use nalgebra::SVector;

use super::{Grid, MaskCache, TILE, TileMask, TileSigns, local, tile_len};

pub use build::BandValue;
pub use slabs::DenseSlabs;

const NO_TILE: u32 = u32::MAX;

/// The bit masks of one tile (bit `x + 8y` of word `z`).
#[derive(Debug, Clone, Copy, Default)]
struct Masks {
    /// Inactive on the inside (φ < 0).
    inside: TileMask,
    /// Active (holding a value).
    active: TileMask,
    /// Active and φ < 0.
    negative: TileMask,
}

/// The Morton key that orders a sparse grid's tiles: algorithms that keep their own tile lists
/// sort them the same way, for the same memory locality.
pub(crate) fn tile_key<const D: usize>(coords: &[i32; D]) -> u64 {
    build::key(coords)
}

/// A `D`-dimensional block-sparse narrow-band level-set grid with 8^D tiles.
///
/// Grid index `(i, j, k)` (any sign) sits at `origin + (i, j, k)·spacing`; tile `(ti, tj, tk)`
/// holds indices `8·ti ..= 8·ti + 7` and so on.
#[derive(Clone)]
pub struct SparseGrid<const D: usize> {
    origin: SVector<f64, D>,
    spacing: f64,
    background: f64,
    coords: Vec<[i32; D]>,
    /// [`tile_len`]`(D)` values per tile, x fastest, NaN where the point is inactive.
    values: Vec<f32>,
    masks: Vec<Masks>,
    /// For each tile, the `3^D` tiles at offsets (dx, dy, dz) ∈ {-1, 0, 1}^D, index
    /// `(dx+1) + 3(dy+1) + 9(dz+1)`, or `NO_TILE`.
    neighbours: Vec<u32>,
    /// Per-tile masks the algorithms reading the grid asked it to keep.
    cache: MaskCache,
}

/// A 3D block-sparse narrow-band level-set grid.
pub type SparseGrid3 = SparseGrid<3>;
/// A 2D block-sparse narrow-band level-set grid.
pub type SparseGrid2 = SparseGrid<2>;

/// Neighbour slots per tile in `D` dimensions.
const fn slots(d: usize) -> usize {
    3usize.pow(d as u32)
}

impl<const D: usize> std::fmt::Debug for SparseGrid<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseGrid")
            .field("dimension", &D)
            .field("origin", &self.origin)
            .field("spacing", &self.spacing)
            .field("background", &self.background)
            .field("tiles", &self.coords.len())
            .field("active", &self.active_count())
            .finish()
    }
}

impl<const D: usize> SparseGrid<D> {
    /// World position of index 0.
    pub fn origin(&self) -> SVector<f64, D> {
        self.origin
    }

    /// Grid spacing Δx in world units.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Value read outside the band (with the sign of the side): the band half-width in world
    /// units.
    pub fn background(&self) -> f64 {
        self.background
    }

    /// Number of stored tiles.
    pub fn tile_count(&self) -> usize {
        self.coords.len()
    }

    /// Number of active (in-band) points.
    pub fn active_count(&self) -> usize {
        self.values.iter().filter(|v| !v.is_nan()).count()
    }

    /// Every active point with its grid index and value: tile by tile in storage (Morton)
    /// order, x fastest within a tile. The one walk over the band that writers, conversions and
    /// tests share.
    pub fn active_points(&self) -> impl Iterator<Item = ([i64; D], f64)> + '_ {
        let len = tile_len(D);
        self.coords
            .iter()
            .zip(self.values.chunks_exact(len))
            .flat_map(|(c, tile)| {
                tile.iter()
                    .enumerate()
                    .filter(|(_, v)| !v.is_nan())
                    .map(move |(l, &v)| {
                        let p = local(l);
                        let index =
                            std::array::from_fn(|a| i64::from(c[a]) * TILE as i64 + p[a] as i64);
                        (index, f64::from(v))
                    })
            })
    }

    /// Tile coordinates of every stored tile, in Morton order.
    pub fn tile_coords(&self) -> &[[i32; D]] {
        &self.coords
    }

    /// Inclusive index box `(min, max)` of the stored tiles, `None` when there are none.
    pub fn index_bounds(&self) -> Option<([i64; D], [i64; D])> {
        let first = self.coords.first()?;
        let (mut lo, mut hi) = (*first, *first);
        for c in &self.coords {
            for a in 0..D {
                lo[a] = lo[a].min(c[a]);
                hi[a] = hi[a].max(c[a]);
            }
        }
        Some((
            lo.map(|t| t as i64 * TILE as i64),
            hi.map(|t| (t as i64 + 1) * TILE as i64 - 1),
        ))
    }

    /// World-space box `(min, max)` of the stored tiles, `None` when there are none.
    pub fn bounds(&self) -> Option<(SVector<f64, D>, SVector<f64, D>)> {
        let (lo, hi) = self.index_bounds()?;
        Some((self.world(lo), self.world(hi)))
    }

    /// Value at index `index` when it is active (inside the band), else `None`.
    pub fn probe(&self, index: [i64; D]) -> Option<f64> {
        let t = index.map(|i| {
            i.div_euclid(TILE as i64)
                .clamp(i32::MIN as i64, 0x7fff_ffff) as i32
        });
        if !build::in_range(&t) {
            return None;
        }
        let at = self
            .coords
            .binary_search_by_key(&build::key(&t), build::key)
            .ok()?;
        let l = index.map(|i| i.rem_euclid(TILE as i64) as usize);
        let local = (0..D).rev().fold(0, |acc, a| acc * TILE + l[a]);
        let v = self.values[at * tile_len(D) + local];
        (!v.is_nan()).then_some(v as f64)
    }

    /// Heap memory held by the grid, in bytes.
    pub fn memory_bytes(&self) -> usize {
        self.coords.capacity() * std::mem::size_of::<[i32; D]>()
            + self.values.capacity() * std::mem::size_of::<f32>()
            + self.masks.capacity() * std::mem::size_of::<Masks>()
            + self.neighbours.capacity() * std::mem::size_of::<u32>()
            + self.cache.memory_bytes()
    }

    /// Index of the stored tile at tile coordinates `coords`, `None` where there is none.
    pub(crate) fn tile_index(&self, coords: &[i32; D]) -> Option<usize> {
        if !build::in_range(coords) {
            return None;
        }
        self.coords
            .binary_search_by_key(&build::key(coords), build::key)
            .ok()
    }

    /// What the grid knows about local point `l` (x fastest) of stored tile `tile`: its value,
    /// or the side it lies on when it is outside the band; `None` for a tile that is not stored.
    pub(crate) fn band_value(&self, tile: usize, l: usize) -> Option<BandValue> {
        let v = *self.tile_values(tile)?.get(l)?;
        if !v.is_nan() {
            return Some(BandValue::Active(v as f64));
        }
        let p = super::local(l);
        let inside = self.masks.get(tile)?.inside[p[2]] >> (p[0] + TILE * p[1]) & 1 == 1;
        Some(if inside {
            BandValue::Inside
        } else {
            BandValue::Outside
        })
    }

    /// The values of tile `tile`.
    fn tile_values(&self, tile: usize) -> Option<&[f32]> {
        let len = tile_len(D);
        self.values.get(tile * len..(tile + 1) * len)
    }

    /// The neighbour slots of tile `tile`.
    fn tile_neighbours(&self, tile: usize) -> Option<&[u32]> {
        self.neighbours.get(tile * slots(D)..(tile + 1) * slots(D))
    }
}

impl<const D: usize> Grid<D> for SparseGrid<D> {
    fn origin(&self) -> SVector<f64, D> {
        self.origin
    }

    fn spacing(&self) -> f64 {
        self.spacing
    }

    fn tile_count(&self) -> usize {
        self.coords.len()
    }

    fn tile_origin(&self, tile: usize) -> [i64; D] {
        self.coords
            .get(tile)
            .map_or([0; D], |c| c.map(|t| t as i64 * TILE as i64))
    }

    fn gather_regions(&self, tile: usize, regions: &super::Regions, block: &mut super::Block) {
        self.copy_regions(tile, regions, Some(block));
    }

    fn prefetch_regions(&self, tile: usize, regions: &super::Regions) {
        self.copy_regions(tile, regions, None);
    }

    fn tile_signs(&self, tile: usize) -> Option<TileSigns<'_>> {
        let masks = self.masks.get(tile)?;
        Some(TileSigns {
            active: &masks.active,
            negative: &masks.negative,
            values: self.tile_values(tile)?,
        })
    }

    fn neighbour_tile(&self, tile: usize, region: usize) -> Option<usize> {
        let at = *self.tile_neighbours(tile)?.get(region)?;
        (at != NO_TILE).then_some(at as usize)
    }

    fn mask_cache(&self) -> Option<&MaskCache> {
        Some(&self.cache)
    }
}

#[cfg(test)]
mod tests;
