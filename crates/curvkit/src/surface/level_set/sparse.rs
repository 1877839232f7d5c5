//! Block-sparse narrow-band level-set grids, in the spirit of OpenVDB's leaf nodes: the grid
//! stores only tiles of 8³ (8²) points near the surface, so memory grows with the surface area.
//!
//! Each stored point is either *active* (inside the narrow band, holding its value) or
//! *inactive* (outside the band, reading as ±background with the sign of its side). Inactive
//! points are stored as NaN (their side in a bit mask), so that gathering a block for the
//! stencils is a plain copy — NaN is exactly what a block holds where there is no value. Points
//! outside
//! every stored tile are outside the band too. Tiles are kept in Morton (Z-curve) order of their
//! tile coordinates, which keeps neighbouring tiles close in memory and fixes the order of every
//! tile loop, and so the output order of estimators.
//! Values are stored as `f32`, like OpenVDB: near the surface |φ| is a few Δx, so the rounding
//! (≈ 6·10⁻⁸ |φ|) stays far below the truncation error of the stencils, and memory halves.

use rayon::prelude::*;

use super::{
    BLOCK, Block2, Block3, DenseGrid2, DenseGrid3, LevelSetGrid2, LevelSetGrid3, TILE,
    check_spacing,
};
use crate::{Error, Result, Vec2, Vec3};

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

const NO_TILE: u32 = u32::MAX;
const T3: usize = TILE * TILE * TILE;
const T2: usize = TILE * TILE;
/// Tiles filled per parallel batch while building: bounds the memory spent on candidate tiles
/// that turn out to hold no band point.
const BUILD_BATCH: usize = 4096;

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

/// Block position and tile-local start and length covered by neighbour offset `d` ∈ {-1, 0, 1}
/// on one axis.
#[inline]
fn halo_range(d: usize) -> (usize, usize, usize) {
    match d {
        0 => (0, TILE - 1, 1),
        1 => (1, 0, TILE),
        _ => (BLOCK - 1, 0, 1),
    }
}

/// Index range (in grid points) of a tile-coordinate range: `(min, max)` inclusive.
fn tile_span(lo: i32, hi: i32) -> (i64, i64) {
    (lo as i64 * TILE as i64, (hi as i64 + 1) * TILE as i64 - 1)
}

/// Not aligned to cache lines on purpose: with `#[repr(align(64))]` the tile vectors grow by
/// copying instead of in place, which slows both the grid build and the estimators.
#[derive(Clone)]
struct Tile3 {
    /// NaN where the point is inactive.
    values: [f32; T3],
    /// Bit `x + 8y` of word `z` is set when point (x, y, z) is inactive on the inside (φ < 0).
    inside: [u64; TILE],
    /// Bit set when the point is active.
    active: [u64; TILE],
    /// Bit set when the point is active and φ < 0.
    negative: [u64; TILE],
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

/// A 3D block-sparse narrow-band level-set grid with 8³ tiles.
///
/// Grid index `(i, j, k)` (any sign) sits at `origin + (i, j, k)·spacing`; tile `(ti, tj, tk)`
/// holds indices `8·ti ..= 8·ti + 7` and so on.
#[derive(Clone)]
pub struct SparseGrid3 {
    origin: Vec3,
    spacing: f64,
    background: f64,
    coords: Vec<[i32; 3]>,
    tiles: Vec<Tile3>,
    /// For each tile, the tiles at offsets (dx, dy, dz) ∈ {-1, 0, 1}³, index
    /// `(dx+1) + 3(dy+1) + 9(dz+1)`, or `NO_TILE`.
    neighbours: Vec<[u32; 27]>,
    /// Surface-point mask of each tile (the rule of [`crate::curvature::level_set`]), computed
    /// once when the grid is built: the grid is immutable, and the estimators then start from
    /// the surface points without a pass over the band.
    surface: Vec<[u64; TILE]>,
}

impl std::fmt::Debug for SparseGrid3 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseGrid3")
            .field("origin", &self.origin)
            .field("spacing", &self.spacing)
            .field("background", &self.background)
            .field("tiles", &self.tiles.len())
            .field("active", &self.active_count())
            .finish()
    }
}

/// Tile coordinates lie in `(-COORD_LIMIT, COORD_LIMIT - 1)` (about ±8·10⁶ grid points per
/// axis), so that they and their neighbours fit the Morton key.
const COORD_LIMIT: i32 = 1 << 20;

fn check_coords(candidates: &[impl AsRef<[i32]>]) -> Result<()> {
    match candidates.iter().find(|c| {
        c.as_ref()
            .iter()
            .any(|&t| t <= -COORD_LIMIT || t >= COORD_LIMIT - 1)
    }) {
        None => Ok(()),
        Some(c) => Err(Error::InvalidInput(format!(
            "tile coordinate {:?} is out of range (|tile| < {COORD_LIMIT})",
            c.as_ref()
        ))),
    }
}

fn in_range(c: &[i32]) -> bool {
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

fn offset(t: i32) -> u64 {
    (t as i64 + COORD_LIMIT as i64) as u64
}

/// Morton (Z-curve) key of a tile: sorting by it keeps most of a tile's neighbours close in
/// memory, which the halo gather needs (it is bound by memory latency, not arithmetic).
fn key3(c: &[i32; 3]) -> u64 {
    spread3(offset(c[0])) | spread3(offset(c[1])) << 1 | spread3(offset(c[2])) << 2
}

impl SparseGrid3 {
    /// Builds a grid from the tiles `candidates` (tile coordinates, any order, duplicates
    /// allowed), asking `f` about every point of each (grid index → [`BandValue`]), in parallel.
    /// Tiles without an active point are dropped. `background` is the narrow-band half-width in
    /// world units: inactive points read as ±background.
    ///
    /// Errors: spacing or background not finite and positive, an active value that is not
    /// finite (the message names its index).
    pub fn from_fn(
        origin: Vec3,
        spacing: f64,
        background: f64,
        mut candidates: Vec<[i32; 3]>,
        f: impl Fn([i64; 3]) -> BandValue + Sync,
    ) -> Result<Self> {
        check_spacing(spacing)?;
        check_background(background)?;
        if !origin.iter().all(|c| c.is_finite()) {
            return Err(Error::parameter("origin", "grid origin must be finite"));
        }
        check_coords(&candidates)?;
        candidates.par_sort_unstable_by_key(key3);
        candidates.dedup();
        let mut coords = Vec::new();
        let mut tiles = Vec::new();
        for batch in candidates.chunks(BUILD_BATCH) {
            let filled: Vec<Result<Option<Tile3>>> = batch
                .par_iter()
                .map(|c| {
                    let mut tile = Tile3 {
                        values: [f32::NAN; T3],
                        inside: [0; TILE],
                        active: [0; TILE],
                        negative: [0; TILE],
                    };
                    let base = c.map(|t| t as i64 * TILE as i64);
                    for l in 0..T3 {
                        let (x, y, z) = (l % TILE, (l / TILE) % TILE, l / T2);
                        let ijk = [base[0] + x as i64, base[1] + y as i64, base[2] + z as i64];
                        match f(ijk) {
                            BandValue::Active(v) => {
                                let v = to_f32(v, || format!("{ijk:?}"))?;
                                tile.values[l] = v;
                                tile.active[z] |= 1 << (x + TILE * y);
                                tile.negative[z] |= ((v < 0.0) as u64) << (x + TILE * y);
                            }
                            BandValue::Inside => tile.inside[z] |= 1 << (x + TILE * y),
                            BandValue::Outside => {}
                        }
                    }
                    Ok(tile.active.iter().any(|&w| w != 0).then_some(tile))
                })
                .collect();
            for (c, tile) in batch.iter().zip(filled) {
                if let Some(tile) = tile? {
                    coords.push(*c);
                    tiles.push(tile);
                }
            }
        }
        coords.shrink_to_fit();
        tiles.shrink_to_fit();
        let neighbours = coords
            .par_iter()
            .map(|c| {
                let mut nb = [NO_TILE; 27];
                for (n, slot) in nb.iter_mut().enumerate() {
                    let d = [
                        (n % 3) as i32 - 1,
                        ((n / 3) % 3) as i32 - 1,
                        (n / 9) as i32 - 1,
                    ];
                    let q = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
                    if let Ok(at) = coords.binary_search_by_key(&key3(&q), key3) {
                        *slot = at as u32;
                    }
                }
                nb
            })
            .collect();
        let mut grid = SparseGrid3 {
            origin,
            spacing,
            background,
            coords,
            tiles,
            neighbours,
            surface: Vec::new(),
        };
        grid.surface = (0..grid.tiles.len())
            .into_par_iter()
            .map(|t| grid.compute_surface_mask(t))
            .collect();
        Ok(grid)
    }

    /// The narrow band of a dense grid: points with |φ| < `band_half_width` (world units) are
    /// active. Origin, spacing and indices are the dense grid's.
    pub fn from_dense(dense: &DenseGrid3, band_half_width: f64) -> Result<Self> {
        check_background(band_half_width)?;
        let dims = dense.dims();
        let t = dims.map(|n| n.div_ceil(TILE) as i32);
        let mut candidates = Vec::with_capacity((t[0] * t[1] * t[2]) as usize);
        for tk in 0..t[2] {
            for tj in 0..t[1] {
                for ti in 0..t[0] {
                    candidates.push([ti, tj, tk]);
                }
            }
        }
        let values = dense.values();
        Self::from_fn(
            dense.origin(),
            dense.spacing(),
            band_half_width,
            candidates,
            |ijk| {
                // points past the far edge of the dense grid take the side of the nearest point
                let c = [0, 1, 2].map(|a| (ijk[a] as usize).min(dims[a] - 1));
                let v = values[c[0] + dims[0] * (c[1] + dims[1] * c[2])];
                let inside_grid = (0..3).all(|a| (ijk[a] as usize) < dims[a]);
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

    /// A dense grid over the box of all stored tiles. Points outside the band get ±background:
    /// stored inactive points keep their side; points outside every tile take the side of the
    /// nearest known point along x, else along y, else along z (a sign flood fill, valid when
    /// the band covers every sign change).
    ///
    /// Errors: [`Error::Empty`] for a grid without tiles; dimensions that overflow.
    pub fn to_dense(&self) -> Result<DenseGrid3> {
        let (lo, hi) = self
            .index_bounds()
            .ok_or_else(|| Error::Empty("sparse grid has no tiles to convert".into()))?;
        let dims = [0, 1, 2].map(|a| (hi[a] - lo[a] + 1) as usize);
        let len = dims
            .iter()
            .try_fold(1usize, |acc, &n| acc.checked_mul(n))
            .ok_or_else(|| Error::InvalidInput(format!("dense dimensions {dims:?} overflow")))?;
        let mut values = vec![f64::NAN; len];
        for (c, tile) in self.coords.iter().zip(&self.tiles) {
            for l in 0..T3 {
                let (x, y, z) = (l % TILE, (l / TILE) % TILE, l / T2);
                let i = (c[0] as i64 * TILE as i64 + x as i64 - lo[0]) as usize;
                let j = (c[1] as i64 * TILE as i64 + y as i64 - lo[1]) as usize;
                let k = (c[2] as i64 * TILE as i64 + z as i64 - lo[2]) as usize;
                let v = tile.values[l] as f64;
                let inside = (tile.inside[z] >> (x + TILE * y)) & 1 == 1;
                values[i + dims[0] * (j + dims[1] * k)] = match (v.is_nan(), inside) {
                    (false, _) => v,
                    (true, true) => -self.background,
                    (true, false) => self.background,
                };
            }
        }
        sign_fill(&mut values, &dims, self.background);
        let origin =
            self.origin + Vec3::new(lo[0] as f64, lo[1] as f64, lo[2] as f64) * self.spacing;
        DenseGrid3::new(dims, origin, self.spacing, values)
    }

    /// World position of index (0, 0, 0).
    pub fn origin(&self) -> Vec3 {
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
        self.tiles.len()
    }

    /// Number of active (in-band) points.
    pub fn active_count(&self) -> usize {
        self.tiles
            .iter()
            .map(|t| t.values.iter().filter(|v| !v.is_nan()).count())
            .sum()
    }

    /// Tile coordinates of every stored tile, in Morton order.
    pub fn tile_coords(&self) -> &[[i32; 3]] {
        &self.coords
    }

    /// Inclusive index box `(min, max)` of the stored tiles, `None` when there are none.
    pub fn index_bounds(&self) -> Option<([i64; 3], [i64; 3])> {
        let first = self.coords.first()?;
        let (mut lo, mut hi) = (*first, *first);
        for c in &self.coords {
            for a in 0..3 {
                lo[a] = lo[a].min(c[a]);
                hi[a] = hi[a].max(c[a]);
            }
        }
        let span = [0, 1, 2].map(|a| tile_span(lo[a], hi[a]));
        Some((span.map(|s| s.0), span.map(|s| s.1)))
    }

    /// World-space box `(min, max)` of the stored tiles, `None` when there are none.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let (lo, hi) = self.index_bounds()?;
        Some((self.world(lo), self.world(hi)))
    }

    /// Value at index `ijk` when it is active (inside the band), else `None`.
    pub fn probe(&self, ijk: [i64; 3]) -> Option<f64> {
        let t = ijk.map(|i| {
            i.div_euclid(TILE as i64)
                .clamp(i32::MIN as i64, 0x7fff_ffff) as i32
        });
        if !in_range(&t) {
            return None;
        }
        let at = self.coords.binary_search_by_key(&key3(&t), key3).ok()?;
        let l = ijk.map(|i| i.rem_euclid(TILE as i64) as usize);
        let v = self.tiles[at].values[l[0] + TILE * (l[1] + TILE * l[2])];
        (!v.is_nan()).then_some(v as f64)
    }

    /// Surface-point masks of all tiles, in tile order: bit `x + 8y` of word `z` is set when
    /// local point (x, y, z) of the tile is a surface point.
    pub fn surface_masks(&self) -> &[[u64; TILE]] {
        &self.surface
    }

    /// The surface-point rule on tile `tile`, from the stored sign and activity masks: a plane of
    /// 64 points is tested for sign changes per word operation, and only the few crossing edges
    /// compare magnitudes. Same result as the rule on a gathered block
    /// ([`super::surface_mask_of_block3`]).
    fn compute_surface_mask(&self, tile: usize) -> [u64; TILE] {
        let mut out = [0u64; TILE];
        let (Some(own), Some(nb)) = (self.tiles.get(tile), self.neighbours.get(tile)) else {
            return out;
        };
        let get = |n: usize| {
            let at = nb[n];
            if at == NO_TILE {
                None
            } else {
                self.tiles.get(at as usize)
            }
        };
        // neighbour slots (dx+1) + 3(dy+1) + 9(dz+1) of +x, −x, +y, −y, +z, −z
        for (dir, slot) in [14, 12, 16, 10, 22, 4].into_iter().enumerate() {
            let other = get(slot);
            for (z, word) in out.iter_mut().enumerate() {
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
                            let t = if outside { other } else { Some(own) };
                            t.map(|t| t.values[b + T2 * z])
                        }
                        4 if z + 1 < TILE => Some(own.values[bit + T2 * (z + 1)]),
                        4 => other.map(|t| t.values[bit]),
                        _ if z > 0 => Some(own.values[bit + T2 * (z - 1)]),
                        _ => other.map(|t| t.values[bit + T2 * (TILE - 1)]),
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

    /// A grid with the same tiles whose active values are recomputed from their neighbourhood:
    /// `f(block, c)` gets the gathered block of the point's tile and the point's block index and
    /// returns the new value, or `None` to make the point inactive (it keeps its side). Used by
    /// redistancing.
    pub fn map_active(&self, f: impl Fn(&Block3, usize) -> Option<f64> + Sync) -> SparseGrid3 {
        let tiles: Vec<Tile3> = (0..self.tiles.len())
            .into_par_iter()
            .map_init(
                || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
                |block, t| {
                    self.gather(t, block);
                    let old = &self.tiles[t];
                    let mut tile = Tile3 {
                        values: [f32::NAN; T3],
                        inside: old.inside,
                        active: [0; TILE],
                        negative: [0; TILE],
                    };
                    for l in 0..T3 {
                        let v = old.values[l];
                        if v.is_nan() {
                            continue;
                        }
                        let (x, y, z) = (l % TILE, (l / TILE) % TILE, l / T2);
                        let bit = 1u64 << (x + TILE * y);
                        let c = (x + 1) + BLOCK * ((y + 1) + BLOCK * (z + 1));
                        match f(block, c).map(|n| n as f32) {
                            Some(n) if n.is_finite() => {
                                tile.values[l] = n;
                                tile.active[z] |= bit;
                                if n < 0.0 {
                                    tile.negative[z] |= bit;
                                }
                            }
                            _ if v < 0.0 => tile.inside[z] |= bit,
                            _ => {}
                        }
                    }
                    tile
                },
            )
            .collect();
        let mut grid = SparseGrid3 {
            origin: self.origin,
            spacing: self.spacing,
            background: self.background,
            coords: self.coords.clone(),
            tiles,
            neighbours: self.neighbours.clone(),
            surface: Vec::new(),
        };
        grid.surface = (0..grid.tiles.len())
            .into_par_iter()
            .map(|t| grid.compute_surface_mask(t))
            .collect();
        grid
    }

    /// Heap memory held by the grid, in bytes.
    pub fn memory_bytes(&self) -> usize {
        self.coords.capacity() * std::mem::size_of::<[i32; 3]>()
            + self.tiles.capacity() * std::mem::size_of::<Tile3>()
            + self.neighbours.capacity() * std::mem::size_of::<[u32; 27]>()
            + self.surface.capacity() * std::mem::size_of::<[u64; TILE]>()
    }
}

impl LevelSetGrid3 for SparseGrid3 {
    fn origin(&self) -> Vec3 {
        self.origin
    }

    /// The cached mask (see [`SparseGrid3::surface_masks`]).
    fn surface_mask(&self, tile: usize, _block: &mut Block3) -> [u64; TILE] {
        self.surface.get(tile).copied().unwrap_or([0; TILE])
    }

    fn cached_surface_masks(&self) -> Option<&[[u64; TILE]]> {
        Some(&self.surface)
    }

    fn spacing(&self) -> f64 {
        self.spacing
    }

    fn tile_count(&self) -> usize {
        self.tiles.len()
    }

    fn tile_origin(&self, tile: usize) -> [i64; 3] {
        self.coords
            .get(tile)
            .map_or([0; 3], |c| c.map(|t| t as i64 * TILE as i64))
    }

    fn gather(&self, tile: usize, block: &mut Block3) {
        self.gather_regions(tile, None, Some(block));
    }

    /// Copies only the neighbour regions that a masked point's stencil reaches (a face or edge
    /// of the halo only when a masked point lies on that side of the tile) and, of the regions
    /// spanning the tile in z, only the layers from one below the lowest masked point to one
    /// above the highest. Neighbour tiles are far apart in memory and their faces are read with
    /// a stride, so skipping them saves most of the cache misses of a full gather.
    ///
    /// Estimators gather tiles in storage order, so this also prefetches what the gather of the
    /// next tile with surface points will read: its neighbour tiles are mostly not in cache, and
    /// their misses would otherwise stall that gather one region after the other.
    fn gather_for(&self, tile: usize, mask: &[u64; TILE], block: &mut Block3) {
        let next = tile + 1;
        let ahead = self.surface.get(next..).and_then(|rest| {
            rest.iter()
                .position(|m| m.iter().any(|&w| w != 0))
                .map(|at| next + at)
        });
        if let Some(ahead) = ahead {
            self.gather_regions(ahead, self.surface.get(ahead), None);
        }
        self.gather_regions(tile, Some(mask), Some(block));
    }
}

impl SparseGrid3 {
    /// [`LevelSetGrid3::gather`] (`mask` = `None`) or [`LevelSetGrid3::gather_for`] into
    /// `block`; without a block, only prefetches the cache lines that the gather would read.
    fn gather_regions(
        &self,
        tile: usize,
        mask: Option<&[u64; TILE]>,
        mut block: Option<&mut Block3>,
    ) {
        let Some(nb) = self.neighbours.get(tile) else {
            if let Some(block) = block {
                block.fill(f64::NAN);
            }
            return;
        };
        // layers of the z-spanning regions to copy: those the stencils of masked points read
        let (z0, z1) = match mask {
            None => (0, TILE),
            Some(m) => match (
                m.iter().position(|&w| w != 0),
                m.iter().rposition(|&w| w != 0),
            ) {
                (Some(lo), Some(hi)) => (lo.saturating_sub(1), (hi + 2).min(TILE)),
                _ => return,
            },
        };
        // inactive points are NaN in storage already: every region is a plain converting copy
        for (n, &src) in nb.iter().enumerate() {
            let (dx, dy, dz) = (n % 3, (n / 3) % 3, n / 9);
            // the plane stencil never reads the 8 corners of the halo: NaN in a full gather
            let corner = dx != 1 && dy != 1 && dz != 1;
            if let Some(m) = mask {
                if corner || !reaches(m, dx, dy, dz) {
                    continue;
                }
            }
            let (bx, sx, lx) = halo_range(dx);
            let (by, sy, ly) = halo_range(dy);
            let (bz, sz, lz) = halo_range(dz);
            let src = if corner || src == NO_TILE {
                None
            } else {
                self.tiles.get(src as usize)
            };
            let (b, o) = ([bx, by, bz], [sx, sy, sz]);
            let z = if lz == TILE { z0..z1 } else { 0..1 };
            let Some(block) = block.as_deref_mut() else {
                // one prefetch per row of 8 values (32 bytes: at most two cache lines, the
                // second the next row's first); the tile itself follows the one just gathered in
                // memory, which the hardware prefetcher already streams
                if let (Some(t), false) = (src, n == 13) {
                    for z in z {
                        for y in 0..ly {
                            prefetch(&t.values[sx + TILE * (sy + y + TILE * (sz + z))]);
                        }
                    }
                }
                continue;
            };
            // region sizes are 1 or 8 along x and y: constant sizes let the copies unroll
            match (lx == TILE, ly == TILE) {
                (true, true) => copy_region::<TILE, TILE>(block, b, src, o, z),
                (true, false) => copy_region::<TILE, 1>(block, b, src, o, z),
                (false, true) => copy_region::<1, TILE>(block, b, src, o, z),
                (false, false) => copy_region::<1, 1>(block, b, src, o, z),
            }
        }
    }
}

/// Asks the CPU to bring the cache line holding `value` into its caches (a no-op off x86-64).
#[inline(always)]
fn prefetch(value: &f32) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is a hint that never faults nor changes memory, whatever the address;
    // this one even points at a live value
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>((value as *const f32).cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

/// Whether a point of `mask` has a stencil point in the halo region at neighbour offset
/// `(dx, dy, dz)` ∈ {0, 1, 2}³ (1 = this tile): the stencil steps out of the tile along an axis
/// only from the tile's first (offset 0) or last (offset 2) layer on that axis.
#[inline]
fn reaches(mask: &[u64; TILE], dx: usize, dy: usize, dz: usize) -> bool {
    const FIRST_X: u64 = 0x0101_0101_0101_0101;
    let sx = match dx {
        0 => FIRST_X,
        2 => FIRST_X << (TILE - 1),
        _ => u64::MAX,
    };
    let sy = match dy {
        0 => 0xFF,
        2 => 0xFF << (TILE * (TILE - 1)),
        _ => u64::MAX,
    };
    let select = sx & sy;
    match dz {
        0 => mask[0] & select != 0,
        2 => mask[TILE - 1] & select != 0,
        _ => mask.iter().any(|&w| w & select != 0),
    }
}

/// Copies layers `z` of the `LX × LY` region of tile `src` starting at local `s` into the block
/// at `b` (NaN when there is no tile).
#[inline(always)]
fn copy_region<const LX: usize, const LY: usize>(
    block: &mut Block3,
    b: [usize; 3],
    src: Option<&Tile3>,
    s: [usize; 3],
    z: std::ops::Range<usize>,
) {
    for z in z {
        for y in 0..LY {
            let dst = b[0] + BLOCK * (b[1] + y + BLOCK * (b[2] + z));
            let row = &mut block[dst..dst + LX];
            match src {
                None => row.fill(f64::NAN),
                Some(t) => {
                    let from = s[0] + TILE * (s[1] + y + TILE * (s[2] + z));
                    let values: &[f32; LX] = match t.values[from..from + LX].try_into() {
                        Ok(v) => v,
                        Err(_) => return,
                    };
                    for (out, v) in row.iter_mut().zip(values) {
                        *out = *v as f64;
                    }
                }
            }
        }
    }
}

/// Fills NaN entries of a dense x-fastest array with ±background, taking the sign of the nearest
/// known value along x; rows without one along y; planes without one along z.
fn sign_fill(values: &mut [f64], dims: &[usize], background: f64) {
    let nx = dims[0];
    let rows = values.len() / nx;
    debug_assert_eq!(rows % dims[1], 0);
    // 1: along x, per row; remember which rows knew nothing
    let mut row_sign: Vec<Option<bool>> = vec![None; rows];
    for (r, row) in values.chunks_mut(nx).enumerate() {
        let Some(first) = row.iter().find(|v| !v.is_nan()) else {
            continue;
        };
        let mut negative = *first < 0.0;
        row_sign[r] = Some(negative);
        for v in row.iter_mut() {
            if v.is_nan() {
                *v = if negative { -background } else { background };
            } else {
                negative = *v < 0.0;
            }
        }
    }
    // 2 and 3: unknown rows copy the nearest known row in y (within a plane), then unknown
    // planes copy the nearest known plane in z. Both are "fill lines of a 2D table".
    let ny = dims[1];
    let mut plane_sign: Vec<Option<usize>> = row_sign
        .chunks_mut(ny)
        .enumerate()
        .map(|(p, signs)| fill_lines(signs).then_some(p))
        .collect();
    fill_lines(&mut plane_sign);
    for (p, src) in plane_sign.iter().enumerate() {
        let src_plane = src.unwrap_or(p);
        for y in 0..ny {
            let r = p * ny + y;
            if values[r * nx].is_nan() {
                let negative = row_sign[src_plane * ny + y]
                    .or(row_sign[r])
                    .unwrap_or(false);
                let fill = if negative { -background } else { background };
                values[r * nx..(r + 1) * nx].fill(fill);
            }
        }
    }
}

/// Replaces `None` entries by the nearest `Some` before them (or the first one for leading
/// entries). Returns false when every entry was `None`.
fn fill_lines<T: Copy>(lines: &mut [Option<T>]) -> bool {
    let Some(first) = lines.iter().flatten().next().copied() else {
        return false;
    };
    let mut last = first;
    for line in lines.iter_mut() {
        match line {
            Some(v) => last = *v,
            None => *line = Some(last),
        }
    }
    true
}

#[derive(Clone)]
struct Tile2 {
    /// NaN where the point is inactive.
    values: [f32; T2],
    /// Bit `x + 8y` is set when point (x, y) is inactive on the inside (φ < 0).
    inside: u64,
}

/// A 2D block-sparse narrow-band level-set grid with 8² tiles; see [`SparseGrid3`].
#[derive(Clone)]
pub struct SparseGrid2 {
    origin: Vec2,
    spacing: f64,
    background: f64,
    coords: Vec<[i32; 2]>,
    tiles: Vec<Tile2>,
    /// Tiles at offsets (dx, dy) ∈ {-1, 0, 1}², index `(dx+1) + 3(dy+1)`, or `NO_TILE`.
    neighbours: Vec<[u32; 9]>,
}

impl std::fmt::Debug for SparseGrid2 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseGrid2")
            .field("origin", &self.origin)
            .field("spacing", &self.spacing)
            .field("background", &self.background)
            .field("tiles", &self.tiles.len())
            .field("active", &self.active_count())
            .finish()
    }
}

/// Morton key of a 2D tile; see [`key3`].
fn key2(c: &[i32; 2]) -> u64 {
    spread2(offset(c[0])) | spread2(offset(c[1])) << 1
}

impl SparseGrid2 {
    /// Builds a grid from candidate tiles; see [`SparseGrid3::from_fn`].
    pub fn from_fn(
        origin: Vec2,
        spacing: f64,
        background: f64,
        mut candidates: Vec<[i32; 2]>,
        f: impl Fn([i64; 2]) -> BandValue + Sync,
    ) -> Result<Self> {
        check_spacing(spacing)?;
        check_background(background)?;
        if !origin.iter().all(|c| c.is_finite()) {
            return Err(Error::parameter("origin", "grid origin must be finite"));
        }
        check_coords(&candidates)?;
        candidates.par_sort_unstable_by_key(key2);
        candidates.dedup();
        let filled: Vec<Result<Option<Tile2>>> = candidates
            .par_iter()
            .map(|c| {
                let mut tile = Tile2 {
                    values: [f32::NAN; T2],
                    inside: 0,
                };
                let base = c.map(|t| t as i64 * TILE as i64);
                for l in 0..T2 {
                    let ij = [base[0] + (l % TILE) as i64, base[1] + (l / TILE) as i64];
                    match f(ij) {
                        BandValue::Active(v) => tile.values[l] = to_f32(v, || format!("{ij:?}"))?,
                        BandValue::Inside => tile.inside |= 1 << l,
                        BandValue::Outside => {}
                    }
                }
                Ok(tile.values.iter().any(|v| !v.is_nan()).then_some(tile))
            })
            .collect();
        let mut coords = Vec::new();
        let mut tiles = Vec::new();
        for (c, tile) in candidates.iter().zip(filled) {
            if let Some(tile) = tile? {
                coords.push(*c);
                tiles.push(tile);
            }
        }
        let neighbours = coords
            .par_iter()
            .map(|c| {
                let mut nb = [NO_TILE; 9];
                for (n, slot) in nb.iter_mut().enumerate() {
                    let q = [c[0] + (n % 3) as i32 - 1, c[1] + (n / 3) as i32 - 1];
                    if let Ok(at) = coords.binary_search_by_key(&key2(&q), key2) {
                        *slot = at as u32;
                    }
                }
                nb
            })
            .collect();
        Ok(SparseGrid2 {
            origin,
            spacing,
            background,
            coords,
            tiles,
            neighbours,
        })
    }

    /// The narrow band of a dense grid: points with |φ| < `band_half_width` are active.
    pub fn from_dense(dense: &DenseGrid2, band_half_width: f64) -> Result<Self> {
        check_background(band_half_width)?;
        let dims = dense.dims();
        let t = dims.map(|n| n.div_ceil(TILE) as i32);
        let candidates = (0..t[1])
            .flat_map(|tj| (0..t[0]).map(move |ti| [ti, tj]))
            .collect();
        let values = dense.values();
        Self::from_fn(
            dense.origin(),
            dense.spacing(),
            band_half_width,
            candidates,
            |ij| {
                let c = [0, 1].map(|a| (ij[a] as usize).min(dims[a] - 1));
                let v = values[c[0] + dims[0] * c[1]];
                let inside_grid = (0..2).all(|a| (ij[a] as usize) < dims[a]);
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

    /// A dense grid over the box of all stored tiles; see [`SparseGrid3::to_dense`].
    pub fn to_dense(&self) -> Result<DenseGrid2> {
        let (lo, hi) = self
            .index_bounds()
            .ok_or_else(|| Error::Empty("sparse grid has no tiles to convert".into()))?;
        let dims = [0, 1].map(|a| (hi[a] - lo[a] + 1) as usize);
        let len = dims[0]
            .checked_mul(dims[1])
            .ok_or_else(|| Error::InvalidInput(format!("dense dimensions {dims:?} overflow")))?;
        let mut values = vec![f64::NAN; len];
        for (c, tile) in self.coords.iter().zip(&self.tiles) {
            for l in 0..T2 {
                let i = (c[0] as i64 * TILE as i64 + (l % TILE) as i64 - lo[0]) as usize;
                let j = (c[1] as i64 * TILE as i64 + (l / TILE) as i64 - lo[1]) as usize;
                let v = tile.values[l] as f64;
                let inside = (tile.inside >> l) & 1 == 1;
                values[i + dims[0] * j] = match (v.is_nan(), inside) {
                    (false, _) => v,
                    (true, true) => -self.background,
                    (true, false) => self.background,
                };
            }
        }
        // a 2D grid is one plane of the 3D fill
        sign_fill(&mut values, &[dims[0], dims[1], 1], self.background);
        let origin = self.origin + Vec2::new(lo[0] as f64, lo[1] as f64) * self.spacing;
        DenseGrid2::new(dims, origin, self.spacing, values)
    }

    /// World position of index (0, 0).
    pub fn origin(&self) -> Vec2 {
        self.origin
    }

    /// Grid spacing Δx in world units.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Value read outside the band (with the sign of the side), the band half-width.
    pub fn background(&self) -> f64 {
        self.background
    }

    /// Number of stored tiles.
    pub fn tile_count(&self) -> usize {
        self.tiles.len()
    }

    /// Number of active (in-band) points.
    pub fn active_count(&self) -> usize {
        self.tiles
            .iter()
            .map(|t| t.values.iter().filter(|v| !v.is_nan()).count())
            .sum()
    }

    /// Inclusive index box `(min, max)` of the stored tiles, `None` when there are none.
    pub fn index_bounds(&self) -> Option<([i64; 2], [i64; 2])> {
        let first = self.coords.first()?;
        let (mut lo, mut hi) = (*first, *first);
        for c in &self.coords {
            for a in 0..2 {
                lo[a] = lo[a].min(c[a]);
                hi[a] = hi[a].max(c[a]);
            }
        }
        let span = [0, 1].map(|a| tile_span(lo[a], hi[a]));
        Some((span.map(|s| s.0), span.map(|s| s.1)))
    }

    /// Value at index `ij` when it is active, else `None`.
    pub fn probe(&self, ij: [i64; 2]) -> Option<f64> {
        let t = ij.map(|i| {
            i.div_euclid(TILE as i64)
                .clamp(i32::MIN as i64, 0x7fff_ffff) as i32
        });
        if !in_range(&t) {
            return None;
        }
        let at = self.coords.binary_search_by_key(&key2(&t), key2).ok()?;
        let l = ij.map(|i| i.rem_euclid(TILE as i64) as usize);
        let bit = l[0] + TILE * l[1];
        let tile = &self.tiles[at];
        let v = tile.values[bit];
        (!v.is_nan()).then_some(v as f64)
    }
}

impl LevelSetGrid2 for SparseGrid2 {
    fn origin(&self) -> Vec2 {
        self.origin
    }

    fn spacing(&self) -> f64 {
        self.spacing
    }

    fn tile_count(&self) -> usize {
        self.tiles.len()
    }

    fn tile_origin(&self, tile: usize) -> [i64; 2] {
        self.coords
            .get(tile)
            .map_or([0; 2], |c| c.map(|t| t as i64 * TILE as i64))
    }

    fn gather(&self, tile: usize, block: &mut Block2) {
        let Some(nb) = self.neighbours.get(tile) else {
            block.fill(f64::NAN);
            return;
        };
        for (n, &src) in nb.iter().enumerate() {
            let (bx, sx, lx) = halo_range(n % 3);
            let (by, sy, ly) = halo_range(n / 3);
            let src = if src == NO_TILE {
                None
            } else {
                self.tiles.get(src as usize)
            };
            for y in 0..ly {
                let dst = bx + BLOCK * (by + y);
                let row = &mut block[dst..dst + lx];
                match src {
                    None => row.fill(f64::NAN),
                    Some(t) => {
                        let from = sx + TILE * (sy + y);
                        for (out, v) in row.iter_mut().zip(&t.values[from..from + lx]) {
                            *out = *v as f64;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere_dense(n: usize, h: f64, r: f64) -> DenseGrid3 {
        let c = (n - 1) as f64 * h / 2.0;
        DenseGrid3::from_fn([n; 3], Vec3::zeros(), h, |p| {
            (p - Vec3::repeat(c)).norm() - r
        })
        .unwrap()
    }

    #[test]
    fn sparse3_from_dense_keeps_the_band_and_round_trips() {
        let dense = sphere_dense(30, 0.1, 0.9);
        let w = 0.3;
        let sparse = SparseGrid3::from_dense(&dense, w).unwrap();
        let in_band = dense.values().iter().filter(|v| v.abs() < w).count();
        assert_eq!(sparse.active_count(), in_band);
        assert!(sparse.tile_count() < 4 * 4 * 4);
        // probe: active points match, others are None
        for (i, j, k) in [(15, 15, 6), (15, 15, 15), (3, 20, 7), (24, 15, 15)] {
            let v = dense.value(i, j, k).unwrap();
            let p = sparse.probe([i as i64, j as i64, k as i64]);
            if v.abs() < w {
                assert!((p.unwrap() - v).abs() < 1e-6, "{i} {j} {k}");
            } else {
                assert_eq!(p, None);
            }
        }
        let back = sparse.to_dense().unwrap();
        assert_eq!(back.origin(), dense.origin());
        for k in 0..30 {
            for j in 0..30 {
                for i in 0..30 {
                    let v = dense.value(i, j, k).unwrap();
                    let b = back.value(i, j, k).unwrap();
                    if v.abs() < w {
                        assert!((b - v).abs() < 1e-6);
                    } else {
                        assert_eq!(b, w.copysign(v), "sign at {i} {j} {k}");
                    }
                }
            }
        }
    }

    #[test]
    fn sparse3_gather_matches_dense_gather_inside_the_band() {
        let dense = sphere_dense(20, 0.1, 0.6);
        let w = 0.25;
        let sparse = SparseGrid3::from_dense(&dense, w).unwrap();
        let mut bs = [0.0; BLOCK * BLOCK * BLOCK];
        let mut bd = [0.0; BLOCK * BLOCK * BLOCK];
        let mut compared = 0;
        for t in 0..LevelSetGrid3::tile_count(&sparse) {
            let o = LevelSetGrid3::tile_origin(&sparse, t);
            let td = (o[0] / 8 + 3 * (o[1] / 8 + 3 * (o[2] / 8))) as usize;
            assert_eq!(dense.tile_origin(td), o);
            sparse.gather(t, &mut bs);
            dense.gather(td, &mut bd);
            assert_eq!(
                sparse.surface_mask(t, &mut bs),
                dense.surface_mask(td, &mut bd)
            );
            sparse.gather(t, &mut bs);
            dense.gather(td, &mut bd);
            for (at, (s, d)) in bs.iter().zip(&bd).enumerate() {
                let edge = |c: usize| c == 0 || c == BLOCK - 1;
                let (x, y, z) = (at % BLOCK, (at / BLOCK) % BLOCK, at / (BLOCK * BLOCK));
                if edge(x) && edge(y) && edge(z) {
                    // corners: the plane stencil never reads them, the sparse gather skips them
                    assert!(s.is_nan());
                } else if d.abs() < w {
                    assert!((s - d).abs() < 1e-6);
                    compared += 1;
                } else {
                    assert!(s.is_nan());
                }
            }
        }
        assert!(compared > 1000);
    }

    #[test]
    fn sparse3_gather_for_gives_every_value_the_masked_stencils_read() {
        let dense = sphere_dense(40, 0.1, 1.2);
        let sparse = SparseGrid3::from_dense(&dense, 0.35).unwrap();
        let mut full = [0.0; BLOCK * BLOCK * BLOCK];
        let mut part = [0.0; BLOCK * BLOCK * BLOCK];
        // single points on every face, edge and corner of the tile, and the surface points
        let edge = [0, 3, TILE - 1];
        let mut checked = 0;
        for t in 0..LevelSetGrid3::tile_count(&sparse) {
            let mut masks = vec![sparse.surface_mask(t, &mut full)];
            for &x in &edge {
                for &y in &edge {
                    for &z in &edge {
                        let mut m = [0; TILE];
                        m[z] = 1 << (x + TILE * y);
                        masks.push(m);
                    }
                }
            }
            sparse.gather(t, &mut full);
            for mask in &masks {
                part.fill(12345.0);
                sparse.gather_for(t, mask, &mut part);
                for (z, &word) in mask.iter().enumerate() {
                    for bit in (0..64).filter(|b| word >> b & 1 == 1) {
                        let (x, y) = (bit % TILE + 1, bit / TILE + 1);
                        let c = (x + BLOCK * (y + BLOCK * (z + 1))) as isize;
                        let (sx, sy, sz) = (1, BLOCK as isize, (BLOCK * BLOCK) as isize);
                        for a in [-1, 0, 1] {
                            for b in [-1, 0, 1] {
                                for d in [sx * a + sy * b, sx * a + sz * b, sy * a + sz * b] {
                                    let i = (c + d) as usize;
                                    assert_eq!(part[i].to_bits(), full[i].to_bits());
                                    checked += 1;
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 10_000);
    }

    #[test]
    fn sparse_grids_reject_bad_parameters_and_nan() {
        let f = |_: [i64; 3]| BandValue::Active(0.0);
        assert!(SparseGrid3::from_fn(Vec3::zeros(), 0.0, 1.0, vec![[0; 3]], f).is_err());
        assert!(SparseGrid3::from_fn(Vec3::zeros(), 1.0, -1.0, vec![[0; 3]], f).is_err());
        let err = SparseGrid3::from_fn(Vec3::zeros(), 1.0, 1.0, vec![[1, 0, 0]], |ijk| {
            if ijk == [9, 2, 3] {
                BandValue::Active(f64::NAN)
            } else {
                BandValue::Outside
            }
        })
        .unwrap_err();
        assert!(err.to_string().contains("[9, 2, 3]"), "{err}");
        let empty =
            SparseGrid3::from_fn(Vec3::zeros(), 1.0, 1.0, vec![[0; 3]], |_| BandValue::Inside)
                .unwrap();
        assert_eq!(empty.tile_count(), 0);
        assert!(matches!(empty.to_dense(), Err(Error::Empty(_))));
        let dense = DenseGrid2::new([3, 3], Vec2::zeros(), 1.0, vec![0.0; 9]).unwrap();
        assert!(SparseGrid2::from_dense(&dense, 0.0).is_err());
    }

    #[test]
    fn sparse2_round_trip_and_gather() {
        let dense =
            DenseGrid2::from_fn([40, 33], Vec2::new(-2.0, -1.5), 0.1, |p| p.norm() - 1.2).unwrap();
        let w = 0.35;
        let sparse = SparseGrid2::from_dense(&dense, w).unwrap();
        let in_band = dense.values().iter().filter(|v| v.abs() < w).count();
        assert_eq!(sparse.active_count(), in_band);
        let back = sparse.to_dense().unwrap();
        let (lo, _) = sparse.index_bounds().unwrap();
        let off = (back.origin() - dense.origin()) / 0.1;
        assert!((off - Vec2::new(lo[0] as f64, lo[1] as f64)).norm() < 1e-9);
        for j in 0..33 {
            for i in 0..40 {
                let v = dense.value(i, j).unwrap();
                let (bi, bj) = (i as i64 - lo[0], j as i64 - lo[1]);
                let Some(b) = back.value(bi as usize, bj as usize) else {
                    assert!(v.abs() >= w);
                    continue;
                };
                if v.abs() < w {
                    assert!((b - v).abs() < 1e-6);
                    assert_eq!(sparse.probe([i as i64, j as i64]), Some(b));
                } else {
                    assert_eq!(b, w.copysign(v), "sign at {i} {j}");
                }
            }
        }
        let mut bs = [0.0; BLOCK * BLOCK];
        let mut bd = [0.0; BLOCK * BLOCK];
        for t in 0..LevelSetGrid2::tile_count(&sparse) {
            let o = LevelSetGrid2::tile_origin(&sparse, t);
            let td = (o[0] / 8 + 5 * (o[1] / 8)) as usize;
            sparse.gather(t, &mut bs);
            dense.gather(td, &mut bd);
            assert_eq!(
                sparse.surface_mask(t, &mut bs),
                dense.surface_mask(td, &mut bd)
            );
            sparse.gather(t, &mut bs);
            dense.gather(td, &mut bd);
            for (s, d) in bs.iter().zip(&bd) {
                if d.abs() < w {
                    assert!((s - d).abs() < 1e-6);
                } else {
                    assert!(s.is_nan());
                }
            }
        }
    }

    #[test]
    fn sparse3_sign_fill_handles_open_surfaces() {
        // a plane z = 1.05 in a tall box: whole planes of tiles below and above the band
        let dense = DenseGrid3::from_fn([8, 8, 40], Vec3::zeros(), 0.1, |p| p.z - 1.05).unwrap();
        let sparse = SparseGrid3::from_dense(&dense, 0.2).unwrap();
        assert_eq!(sparse.tile_count(), 1);
        let back = sparse.to_dense().unwrap();
        assert!(back.values().iter().all(|v| v.abs() <= 0.2 + 1e-6));
        let (lo, hi) = sparse.index_bounds().unwrap();
        assert_eq!((lo, hi), ([0, 0, 8], [7, 7, 15]));
    }
}
