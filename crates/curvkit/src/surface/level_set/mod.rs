//! Level-set grids, 2D and 3D: a dense grid for small inputs and array import, and a block-sparse
//! narrow-band grid whose memory grows with the surface area, not the volume.
//!
//! Conventions (docs/methods.md): values are in world units, negative inside the material and positive
//! outside; the surface is φ = 0. Spacing Δx is the same on every axis and grid index `(i, j, k)`
//! sits at world position `origin + (i, j, k)·Δx`.
//!
//! Every estimator reads a grid through one interface, [`LevelSetGrid3`] (or [`LevelSetGrid2`]):
//! the grid is cut into tiles of [`TILE`] points per axis and the estimator asks for one tile at a
//! time together with a one-point halo ([`Block3`], [`Block2`]). Points that the grid does not
//! hold (outside a dense grid, outside the narrow band of a sparse one) come back as NaN, which
//! is why grids reject NaN input: in a block, NaN means "no value here", never a value. Working on
//! a small dense block keeps the stencil loops free of lookups, allocations and branches on the
//! grid type.

mod dense;
mod sparse;

pub use dense::{DenseGrid2, DenseGrid3};
pub use sparse::{BandValue, SparseGrid2, SparseGrid3};

use crate::{Vec2, Vec3};

/// Grid points per tile edge: tiles are 8³ in 3D and 8² in 2D, like OpenVDB's leaf nodes.
pub const TILE: usize = 8;
/// Points per block edge: a tile plus a one-point halo on each side.
pub const BLOCK: usize = TILE + 2;
/// Values of a 3D block, x fastest: entry `(x, y, z)` (each in `0..BLOCK`, where `1..=TILE` is
/// the tile itself) is at `x + BLOCK·(y + BLOCK·z)`. NaN where the grid holds no value.
pub type Block3 = [f64; BLOCK * BLOCK * BLOCK];
/// Values of a 2D block, x fastest: entry `(x, y)` is at `x + BLOCK·y`. NaN where the grid holds
/// no value.
pub type Block2 = [f64; BLOCK * BLOCK];

/// Read access to a 3D level-set grid, tile by tile; implemented by [`DenseGrid3`] and
/// [`SparseGrid3`].
pub trait LevelSetGrid3: Sync {
    /// World position of grid index (0, 0, 0).
    fn origin(&self) -> Vec3;
    /// Grid spacing Δx in world units.
    fn spacing(&self) -> f64;
    /// Number of tiles the grid is cut into.
    fn tile_count(&self) -> usize;
    /// Grid index of the first point (minimum corner) of tile `tile`.
    fn tile_origin(&self, tile: usize) -> [i64; 3];
    /// Fills `block` with tile `tile` and a one-point halo; NaN where the grid holds no value
    /// (also for `tile >= tile_count()`). The 8 halo corners may be NaN too: no stencil reads
    /// them (the widest, the 19-point plane stencil, stays within the faces and edges).
    fn gather(&self, tile: usize, block: &mut Block3);
    /// Like [`gather`](Self::gather), but only the entries that the 19-point plane stencils of
    /// the points set in `mask` (bits as in [`surface_mask`](Self::surface_mask)) read are
    /// guaranteed; the others are unspecified. Grids whose full gather is costly skip the rest;
    /// the default gathers everything.
    fn gather_for(&self, tile: usize, mask: &[u64; TILE], block: &mut Block3) {
        let _ = mask;
        self.gather(tile, block);
    }
    /// Surface points of tile `tile`: bit `x + 8y` of word `z` is set when local point (x, y, z)
    /// is a surface point (see [`crate::curvature::level_set`] for the rule). `block` is scratch
    /// space; the default gathers into it and applies the rule there.
    fn surface_mask(&self, tile: usize, block: &mut Block3) -> [u64; TILE] {
        self.gather(tile, block);
        surface_mask_of_block3(block)
    }
    /// The surface masks of all tiles, in tile order, when the grid keeps them (as
    /// [`surface_mask`](Self::surface_mask) would return them); estimators then read them in
    /// place instead of collecting a copy. The default keeps none.
    fn cached_surface_masks(&self) -> Option<&[[u64; TILE]]> {
        None
    }
    /// World position of grid index `ijk`.
    fn world(&self, ijk: [i64; 3]) -> Vec3 {
        let h = self.spacing();
        self.origin() + Vec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) * h
    }
}

/// Read access to a 2D level-set grid, tile by tile; implemented by [`DenseGrid2`] and
/// [`SparseGrid2`].
pub trait LevelSetGrid2: Sync {
    /// World position of grid index (0, 0).
    fn origin(&self) -> Vec2;
    /// Grid spacing Δx in world units.
    fn spacing(&self) -> f64;
    /// Number of tiles the grid is cut into.
    fn tile_count(&self) -> usize;
    /// Grid index of the first point (minimum corner) of tile `tile`.
    fn tile_origin(&self, tile: usize) -> [i64; 2];
    /// Fills `block` with tile `tile` and a one-point halo; NaN where the grid holds no value
    /// (also for `tile >= tile_count()`).
    fn gather(&self, tile: usize, block: &mut Block2);
    /// Surface points of tile `tile` (bit `x + 8y`); see [`LevelSetGrid3::surface_mask`].
    fn surface_mask(&self, tile: usize, block: &mut Block2) -> u64 {
        self.gather(tile, block);
        surface_mask_of_block2(block)
    }
    /// World position of grid index `ij`.
    fn world(&self, ij: [i64; 2]) -> Vec2 {
        let h = self.spacing();
        self.origin() + Vec2::new(ij[0] as f64, ij[1] as f64) * h
    }
}

/// True when `q` is on the other side of the surface than `v` (exactly one is negative) and `v`
/// is at least as close to it: the surface-point rule. NaN on either side gives false.
#[inline(always)]
fn crosses(v: f64, q: f64) -> bool {
    ((v < 0.0) != (q < 0.0)) & (v.abs() <= q.abs())
}

/// The surface-point rule on a gathered 3D block: bit `x + 8y` of word `z`.
pub fn surface_mask_of_block3(b: &Block3) -> [u64; TILE] {
    const Y: usize = BLOCK;
    const Z: usize = BLOCK * BLOCK;
    let mut mask = [0u64; TILE];
    for (z, word) in mask.iter_mut().enumerate() {
        for y in 0..TILE {
            let row = 1 + Y * (y + 1) + Z * (z + 1);
            let mut bits = 0u64;
            for x in 0..TILE {
                let c = row + x;
                let v = b[c];
                let s = crosses(v, b[c + 1])
                    | crosses(v, b[c - 1])
                    | crosses(v, b[c + Y])
                    | crosses(v, b[c - Y])
                    | crosses(v, b[c + Z])
                    | crosses(v, b[c - Z]);
                bits |= (s as u64) << x;
            }
            *word |= bits << (TILE * y);
        }
    }
    mask
}

/// The surface-point rule on a gathered 2D block: bit `x + 8y`.
pub fn surface_mask_of_block2(b: &Block2) -> u64 {
    const Y: usize = BLOCK;
    let mut mask = 0u64;
    for y in 0..TILE {
        for x in 0..TILE {
            let c = (x + 1) + Y * (y + 1);
            let v = b[c];
            let s = crosses(v, b[c + 1])
                | crosses(v, b[c - 1])
                | crosses(v, b[c + Y])
                | crosses(v, b[c - Y]);
            mask |= (s as u64) << (x + TILE * y);
        }
    }
    mask
}

/// Checks a grid spacing: finite and positive.
fn check_spacing(spacing: f64) -> crate::Result<()> {
    if spacing.is_finite() && spacing > 0.0 {
        Ok(())
    } else {
        Err(crate::Error::parameter(
            "spacing",
            format!("grid spacing must be finite and positive, got {spacing}"),
        ))
    }
}
