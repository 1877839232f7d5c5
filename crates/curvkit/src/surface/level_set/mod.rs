//! Level-set grids, 2D and 3D: a dense grid for small inputs and array import, and a block-sparse
//! narrow-band grid whose memory grows with the surface area, not the volume. Both are generic
//! over the dimension `D` (2 or 3), with the aliases [`DenseGrid2`], [`DenseGrid3`],
//! [`SparseGrid2`] and [`SparseGrid3`].
//!
//! Conventions (docs/methods.md): values are in world units, negative inside the material and positive
//! outside; the surface is φ = 0. Spacing Δx is the same on every axis and grid index `(i, j, k)`
//! sits at world position `origin + (i, j, k)·Δx`.
//!
//! Every whole-grid algorithm reads a grid through one interface, [`Grid`]: the grid is cut into
//! tiles of [`TILE`] points per axis and the algorithm asks for one tile at a time together with
//! a one-point halo ([`Block`]). Points that the grid does not hold (outside a dense grid,
//! outside the narrow band of a sparse one) come back as NaN, which is why grids reject NaN
//! input: in a block, NaN means "no value here", never a value. Working on a small dense block
//! keeps the stencil loops free of lookups, allocations and branches on the grid type.
//!
//! A grid knows values, tiles and which points are active or negative, nothing of the rules of
//! the algorithms that read it: those say which halo regions they need ([`Regions`]) and may keep
//! per-tile results in the grid's [`MaskCache`].

mod dense;
mod sparse;

pub use dense::{DenseGrid, DenseGrid2, DenseGrid3, MIN_POINTS_PER_AXIS};
pub(crate) use sparse::tile_key;
pub use sparse::{BandValue, DenseSlabs, SparseGrid, SparseGrid2, SparseGrid3};

use std::ops::Range;
use std::sync::OnceLock;

use nalgebra::SVector;

use crate::Vec3;

/// A box of grid indices, both ends included (unused axes of a 2D grid are ignored): the part
/// of a grid whose points may be samples. Why: a level set with reflective or periodic
/// boundaries (ViennaLS's) carries ghost points beyond its domain, mirrored or wrapped copies
/// that the stencils at the domain's sides read; they must not be samples themselves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IndexBox {
    /// The lowest index of each axis (`i64::MIN`: unbounded).
    pub lower: [i64; 3],
    /// The highest index of each axis (`i64::MAX`: unbounded).
    pub upper: [i64; 3],
}

impl IndexBox {
    /// Every index.
    pub const ALL: IndexBox = IndexBox {
        lower: [i64::MIN; 3],
        upper: [i64::MAX; 3],
    };

    /// Whether the box holds every index.
    pub fn is_all(&self) -> bool {
        *self == IndexBox::ALL
    }

    /// Whether the first `D` coordinates of `index` lie in the box.
    pub fn contains<const D: usize>(&self, index: &[i64; D]) -> bool {
        (0..D).all(|a| (self.lower[a]..=self.upper[a]).contains(&index[a]))
    }

    /// The points of the tile whose first point is `origin` that lie in the box, as a
    /// [`TileMask`] (bit `x + 8y` of word `z`).
    pub(crate) fn tile_mask<const D: usize>(&self, origin: &[i64; D]) -> TileMask {
        let mut mask = [0u64; TILE];
        for (z, word) in mask.iter_mut().enumerate().take(tile_planes(D)) {
            for y in 0..TILE {
                for x in 0..TILE {
                    let local = [x, y, z];
                    let index: [i64; D] = std::array::from_fn(|a| origin[a] + local[a] as i64);
                    if self.contains(&index) {
                        *word |= 1 << (x + TILE * y);
                    }
                }
            }
        }
        mask
    }
}

impl Default for IndexBox {
    fn default() -> Self {
        IndexBox::ALL
    }
}

/// Grid points per tile edge: tiles are 8³ in 3D and 8² in 2D, like OpenVDB's leaf nodes.
pub const TILE: usize = 8;
/// Points per block edge: a tile plus a one-point halo on each side.
pub const BLOCK: usize = TILE + 2;
/// Values of a gathered block, x fastest: entry `(x, y, z)` (each in `0..BLOCK`, where
/// `1..=TILE` is the tile itself) is at `x + BLOCK·(y + BLOCK·z)`; a 2D block uses the plane
/// z = 0, its first `BLOCK²` entries. NaN where the grid holds no value.
pub type Block = [f64; BLOCK * BLOCK * BLOCK];
/// One bit per point of a tile: bit `x + 8y` of word `z` (word 0 only in 2D).
pub type TileMask = [u64; TILE];

/// Block strides of the x, y and z axes.
#[doc(hidden)]
pub const STRIDE: [usize; 3] = [1, BLOCK, BLOCK * BLOCK];

/// Points per tile in `D` dimensions.
pub(crate) const fn tile_len(d: usize) -> usize {
    TILE.pow(d as u32)
}

/// Entries of a block that a `D`-dimensional gather fills.
pub(crate) const fn block_len(d: usize) -> usize {
    BLOCK.pow(d as u32)
}

/// Tile planes (words of a [`TileMask`]) in `D` dimensions: `TILE` in 3D, one in 2D.
#[doc(hidden)]
pub const fn tile_planes(d: usize) -> usize {
    if d == 3 { TILE } else { 1 }
}

/// The halo regions of a block that a gather copies: the tile and its `3^D` neighbours at offsets
/// `(dx, dy, dz)` ∈ {0, 1, 2}^D (1 = the tile itself), region `dx + 3dy + 9dz`, and, of the
/// regions spanning the tile in z, only the tile planes `planes`. The entries of regions left out
/// are unspecified after the gather.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Regions {
    /// Bit `dx + 3dy + 9dz` set for every region to copy.
    pub halo: u32,
    /// Tile planes of the regions that span the tile in z.
    pub planes: Range<usize>,
}

impl Regions {
    /// Every region of a `D`-dimensional block.
    pub fn all(d: usize) -> Regions {
        Regions {
            halo: (1u32 << 3usize.pow(d as u32)) - 1,
            planes: 0..tile_planes(d),
        }
    }

    /// Whether region `n` = `dx + 3dy + 9dz` is copied.
    #[inline]
    pub fn contains(&self, n: usize) -> bool {
        self.halo >> n & 1 == 1
    }
}

/// The active and negative points of one tile and the values it stores, as a grid keeps them:
/// what a whole-grid algorithm needs to test signs 64 points at a time instead of point by point.
#[derive(Debug, Clone, Copy)]
pub struct TileSigns<'a> {
    /// Bit set where the point holds a value (inside the band).
    pub active: &'a TileMask,
    /// Bit set where the point is active and φ < 0.
    pub negative: &'a TileMask,
    /// The tile's values, x fastest (NaN where inactive).
    pub values: &'a [f32],
}

/// Per-tile masks that an algorithm computed from a grid and asked the grid to keep, keyed by the
/// algorithm's rule: a grid is immutable, so a second evaluation starts from the masks without a
/// pass over the band. One rule at a time; a grid read under another rule computes afresh.
#[derive(Debug, Clone, Default)]
pub struct MaskCache {
    cell: OnceLock<(&'static str, Vec<TileMask>)>,
}

impl MaskCache {
    /// The masks kept under `rule`, built by `build` when none are kept yet; `None` when the
    /// cache holds another rule's masks.
    pub fn get_or_build(
        &self,
        rule: &'static str,
        build: impl FnOnce() -> Vec<TileMask>,
    ) -> Option<&[TileMask]> {
        let (key, masks) = self.cell.get_or_init(|| (rule, build()));
        (*key == rule).then_some(masks.as_slice())
    }

    /// Heap memory held, in bytes.
    pub fn memory_bytes(&self) -> usize {
        self.cell
            .get()
            .map_or(0, |(_, m)| m.capacity() * std::mem::size_of::<TileMask>())
    }
}

/// Read access to a `D`-dimensional level-set grid, tile by tile; implemented by [`DenseGrid`]
/// and [`SparseGrid`].
pub trait Grid<const D: usize>: Sync {
    /// World position of grid index 0.
    fn origin(&self) -> SVector<f64, D>;
    /// Grid spacing Δx in world units.
    fn spacing(&self) -> f64;
    /// Number of tiles the grid is cut into.
    fn tile_count(&self) -> usize;
    /// Grid index of the first point (minimum corner) of tile `tile`.
    fn tile_origin(&self, tile: usize) -> [i64; D];
    /// Fills the first `BLOCK^D` entries of `block` with the regions `regions` of tile
    /// `tile` and its one-point halo; NaN where the grid holds no value (also for
    /// `tile >= tile_count()`). Grids for which a full gather is cheap may copy more.
    fn gather_regions(&self, tile: usize, regions: &Regions, block: &mut Block);
    /// Fills `block` with tile `tile` and its whole halo.
    fn gather(&self, tile: usize, block: &mut Block) {
        self.gather_regions(tile, &Regions::all(D), block);
    }
    /// A hint that [`gather_regions`](Self::gather_regions) of `tile` follows soon: grids whose
    /// neighbour tiles lie far apart in memory start loading them. The default does nothing.
    fn prefetch_regions(&self, tile: usize, regions: &Regions) {
        let _ = (tile, regions);
    }
    /// The sign and activity masks of tile `tile`, for grids that keep them; `None` otherwise.
    fn tile_signs(&self, tile: usize) -> Option<TileSigns<'_>> {
        let _ = tile;
        None
    }
    /// The tile whose points fill halo region `region` (numbered as in [`Regions`]) of tile
    /// `tile`, for grids that keep [`tile_signs`](Self::tile_signs); `None` where the grid holds
    /// no tile there.
    fn neighbour_tile(&self, tile: usize, region: usize) -> Option<usize> {
        let _ = (tile, region);
        None
    }
    /// The grid's cache for per-tile masks of the algorithms that read it, if it keeps one.
    fn mask_cache(&self) -> Option<&MaskCache> {
        None
    }
    /// World position of grid index `index`.
    fn world(&self, index: [i64; D]) -> SVector<f64, D> {
        self.origin() + SVector::<f64, D>::from_fn(|a, _| index[a] as f64) * self.spacing()
    }
}

/// `p` as a 3D point, z = 0 for a 2D one: where 2D samples sit in a field.
#[inline]
pub(crate) fn to_3d<const D: usize>(p: SVector<f64, D>) -> Vec3 {
    Vec3::from_fn(|a, _| if a < D { p[a] } else { 0.0 })
}

/// Smallest grid spacing a grid accepts. The estimators work in world units and divide by Δx
/// and Δx² (and curvatures scale like 1/Δx, Gaussian curvature like 1/Δx²); from here up to
/// [`MAX_SPACING`] those factors are finite normal numbers (1/Δx² ≤ 1e300). A subnormal spacing
/// such as 1e-310 would make 1/Δx infinite and every normal and curvature NaN, so it is refused
/// where every grid is built instead of being repaired in each estimator.
pub const MIN_SPACING: f64 = 1e-150;

/// Largest grid spacing a grid accepts; beyond it 1/Δx² would underflow (see [`MIN_SPACING`]).
pub const MAX_SPACING: f64 = 1e150;

/// What is wrong with a grid spacing, `None` when it is usable: finite, positive, and within
/// [`MIN_SPACING`]`..=`[`MAX_SPACING`].
pub(crate) fn spacing_problem(spacing: f64) -> Option<String> {
    if !(spacing.is_finite() && spacing > 0.0) {
        Some(format!(
            "grid spacing must be finite and positive, got {spacing}"
        ))
    } else if !(MIN_SPACING..=MAX_SPACING).contains(&spacing) {
        Some(format!(
            "grid spacing {spacing:e} is outside {MIN_SPACING:e}..={MAX_SPACING:e}, where the \
             curvature stencils' 1/Δx² stays a finite number (rescale the coordinates)"
        ))
    } else {
        None
    }
}

/// Checks a grid spacing (see [`spacing_problem`]).
fn check_spacing(spacing: f64) -> crate::Result<()> {
    match spacing_problem(spacing) {
        None => Ok(()),
        Some(problem) => Err(crate::Error::parameter("spacing", problem)),
    }
}

/// Checks a grid origin: every coordinate finite.
fn check_origin<const D: usize>(origin: &SVector<f64, D>) -> crate::Result<()> {
    if origin.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(crate::Error::parameter(
            "origin",
            "grid origin must be finite",
        ))
    }
}

/// Local coordinates `[x, y, z]` of point `l` of a tile, x fastest (z = 0 in 2D).
#[inline]
fn local(l: usize) -> [usize; 3] {
    [l % TILE, (l / TILE) % TILE, l / (TILE * TILE)]
}

/// Block index of local point `l` (`[x, y, z]`, z = 0 in 2D) of a tile.
#[doc(hidden)]
#[inline(always)]
pub fn block_index<const D: usize>(l: [usize; 3]) -> usize {
    let mut c = 0;
    for a in 0..D {
        c += (l[a] + 1) * STRIDE[a];
    }
    c
}
