//! Converting a sparse grid to a dense one: the band values, ±background elsewhere with the sign
//! flood-filled from the band.

use nalgebra::SVector;

use super::SparseGrid;
use crate::surface::level_set::{DenseGrid, TILE, local, tile_len};
use crate::{Error, Result};

impl<const D: usize> SparseGrid<D> {
    /// A dense grid over the box of all stored tiles. Points outside the band get ±background:
    /// stored inactive points keep their side; points outside every tile take the side of the
    /// nearest known point along x, else along y, else along z (a sign flood fill, valid when
    /// the band covers every sign change).
    ///
    /// Errors: [`Error::Empty`] for a grid without tiles; dimensions that overflow.
    pub fn to_dense(&self) -> Result<DenseGrid<D>> {
        let (lo, hi) = self
            .index_bounds()
            .ok_or_else(|| Error::Empty("sparse grid has no tiles to convert".into()))?;
        let dims: [usize; D] = std::array::from_fn(|a| (hi[a] - lo[a] + 1) as usize);
        let len = dims
            .iter()
            .try_fold(1usize, |acc, &n| acc.checked_mul(n))
            .ok_or_else(|| Error::InvalidInput(format!("dense dimensions {dims:?} overflow")))?;
        let mut values = vec![f64::NAN; len];
        let tl = tile_len(D);
        for (t, c) in self.coords.iter().enumerate() {
            let (tile, masks) = (&self.values[t * tl..(t + 1) * tl], &self.masks[t]);
            for (l, &v) in tile.iter().enumerate() {
                let p = local(l);
                let at = (0..D).rev().fold(0, |at, a| {
                    at * dims[a] + (c[a] as i64 * TILE as i64 + p[a] as i64 - lo[a]) as usize
                });
                let inside = (masks.inside[p[2]] >> (p[0] + TILE * p[1])) & 1 == 1;
                values[at] = match (v.is_nan(), inside) {
                    (false, _) => v as f64,
                    (true, true) => -self.background,
                    (true, false) => self.background,
                };
            }
        }
        // a 2D grid is one plane of the 3D fill
        let dims3 = [dims[0], dims[1], if D == 3 { dims[D - 1] } else { 1 }];
        sign_fill(&mut values, &dims3, self.background);
        let origin = self.origin + SVector::<f64, D>::from_fn(|a, _| lo[a] as f64) * self.spacing;
        DenseGrid::new(dims, origin, self.spacing, values)
    }
}

/// Fills NaN entries of a dense x-fastest array with ±background, taking the sign of the nearest
/// known value along x; rows without one along y; planes without one along z.
fn sign_fill(values: &mut [f64], dims: &[usize; 3], background: f64) {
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
