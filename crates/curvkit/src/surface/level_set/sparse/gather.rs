//! Gathering blocks from a sparse grid: each halo region is a plain converting copy from one
//! tile (inactive points are NaN in storage already), or NaN where there is no tile.

use super::{NO_TILE, SparseGrid, slots};
use crate::surface::level_set::{BLOCK, Block, Regions, TILE, block_len};

/// Block position and tile-local start and length covered by neighbour offset `d` ∈ {0, 1, 2}
/// (1 = the tile itself) on one axis.
#[inline]
fn halo_range(d: usize) -> (usize, usize, usize) {
    match d {
        0 => (0, TILE - 1, 1),
        1 => (1, 0, TILE),
        _ => (BLOCK - 1, 0, 1),
    }
}

impl<const D: usize> SparseGrid<D> {
    /// Copies the regions `regions` of tile `tile` into `block`; without a block, only
    /// prefetches the cache lines that the copy would read.
    pub(super) fn copy_regions(
        &self,
        tile: usize,
        regions: &Regions,
        mut block: Option<&mut Block>,
    ) {
        let Some(nb) = self.tile_neighbours(tile) else {
            if let Some(block) = block {
                block[..block_len(D)].fill(f64::NAN);
            }
            return;
        };
        let centre = (slots(D) - 1) / 2;
        for (n, &src) in nb.iter().enumerate() {
            if !regions.contains(n) {
                continue;
            }
            let (bx, sx, lx) = halo_range(n % 3);
            let (by, sy, ly) = halo_range((n / 3) % 3);
            // a 2D block is the plane z = 0 of a 3D one
            let (bz, sz, lz) = if D == 3 { halo_range(n / 9) } else { (0, 0, 1) };
            let src = if src == NO_TILE {
                None
            } else {
                self.tile_values(src as usize)
            };
            let (b, o) = ([bx, by, bz], [sx, sy, sz]);
            let z = if lz == TILE {
                regions.planes.clone()
            } else {
                0..1
            };
            let Some(block) = block.as_deref_mut() else {
                // one prefetch per row of 8 values (32 bytes: at most two cache lines, the
                // second the next row's first); the tile itself follows the one just gathered in
                // memory, which the hardware prefetcher already streams
                if let (Some(t), false) = (src, n == centre) {
                    for z in z {
                        for y in 0..ly {
                            prefetch(&t[sx + TILE * (sy + y + TILE * (sz + z))]);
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

/// Copies layers `z` of the `LX × LY` region of tile values `src` starting at local `s` into the
/// block at `b` (NaN when there is no tile).
#[inline(always)]
fn copy_region<const LX: usize, const LY: usize>(
    block: &mut Block,
    b: [usize; 3],
    src: Option<&[f32]>,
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
                    let values: &[f32; LX] = match t[from..from + LX].try_into() {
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
