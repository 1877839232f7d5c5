//! Queries of every point against the k-d tree
//! ([kiddo](https://docs.rs/kiddo) 6, immutable Eytzinger layout): radius queries (at most the
//! nearest [`MAX_NEIGHBOURS`]), and
//! k-nearest queries of clouds the cell grid does not fit.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

use super::CHUNK;
use super::key_sort::sort_by_key;
use super::neighbourhood::{FixedRows, MAX_NEIGHBOURS, Neighbourhood, Neighbours};
use crate::Progress;

/// The neighbourhood of every point of `pts`, in point order.
pub(super) fn query_all<const K: usize>(
    tree: &ImmutableKdTree<f64, K>,
    pts: &[[f64; K]],
    hood: &Neighbourhood,
    progress: &dyn Progress,
) -> Neighbours {
    let n = pts.len();
    if let Neighbourhood::Nearest { k } = *hood {
        // Fixed length. Queries run in Morton (Z-curve) order, so consecutive queries walk the
        // same tree branches and leaves (on a shuffled cloud, much faster than file order).
        // Each row goes straight to its point's place.
        let k = k.min(n);
        let kk = NonZeroUsize::new(k).unwrap_or(NonZeroUsize::MIN);
        let order = morton_order(pts);
        let rows = FixedRows::new(n, k);
        order.par_chunks(CHUNK).for_each_init(
            || Vec::with_capacity(k),
            |row, ids| {
                // A cancelled query's rows are never read (see `NeighbourIndex::query`).
                if progress.cancelled() {
                    return;
                }
                for &i in ids {
                    let found = tree
                        .query(&pts[i as usize])
                        .nearest_n::<SquaredEuclidean<f64>>(kk)
                        .execute();
                    row.clear();
                    row.extend(found.iter().map(|hit| hit.item));
                    put_self_first(row, i);
                    // `order` is a permutation and the chunks are disjoint: row `i` has this
                    // one writer.
                    rows.put(i as usize, row.iter().copied());
                }
                progress.advance(ids.len() as u64);
            },
        );
        return rows.into_neighbours();
    }
    // Variable length: every chunk fills its own buffer, concatenated in chunk order.
    let radius_cap = NonZeroUsize::new(MAX_NEIGHBOURS.min(n)).unwrap_or(NonZeroUsize::MIN);
    let chunks: Vec<(Vec<usize>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let range = c * CHUNK..((c + 1) * CHUNK).min(n);
            if progress.cancelled() {
                return (vec![0; range.len()], Vec::new());
            }
            let mut lens = Vec::with_capacity(range.len());
            let mut idx = Vec::with_capacity(range.len() * 24);
            let mut hits: Vec<(f64, u32)> = Vec::with_capacity(64);
            for i in range.clone() {
                let start = idx.len();
                match *hood {
                    Neighbourhood::Radius { radius } => {
                        // The nearest MAX_NEIGHBOURS at most, so that a radius spanning the
                        // cloud costs a bounded heap per point instead of every pair; ties by
                        // index, as the grid breaks them.
                        hits.clear();
                        let found = tree
                            .query(&pts[i])
                            .nearest_n::<SquaredEuclidean<f64>>(radius_cap)
                            .within(radius * radius)
                            .execute();
                        hits.extend(found.iter().map(|hit| (hit.distance, hit.item)));
                        hits.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                        idx.extend(hits.iter().map(|h| h.1));
                    }
                    Neighbourhood::NearestWithin { k, radius } => {
                        let kk = NonZeroUsize::new(k.min(n)).unwrap_or(NonZeroUsize::MIN);
                        let found = tree
                            .query(&pts[i])
                            .nearest_n::<SquaredEuclidean<f64>>(kk)
                            .within(radius * radius)
                            .execute();
                        idx.extend(found.iter().map(|h| h.item));
                    }
                    Neighbourhood::Nearest { .. } => unreachable!("handled above"),
                }
                put_self_first(&mut idx[start..], i as u32);
                lens.push(idx.len() - start);
            }
            progress.advance(range.len() as u64);
            (lens, idx)
        })
        .collect();
    let total = chunks.iter().map(|c| c.1.len()).sum();
    let mut offsets = Vec::with_capacity(n + 1);
    let mut indices = Vec::with_capacity(total);
    offsets.push(0);
    for (lens, idx) in chunks {
        for len in lens {
            offsets.push(offsets[offsets.len() - 1] + len);
        }
        indices.extend_from_slice(&idx);
    }
    Neighbours::compressed(offsets, indices)
}

/// Point indices sorted along a Z-order (Morton) curve over the bounding box, ties by index.
fn morton_order<const K: usize>(pts: &[[f64; K]]) -> Vec<u32> {
    let mut lo = [f64::INFINITY; K];
    let mut hi = [f64::NEG_INFINITY; K];
    for p in pts {
        for a in 0..K {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let bits = 63 / K as u32;
    let cells = f64::from((1u32 << bits) - 1);
    let mut scale = [0.0f64; K];
    for a in 0..K {
        if hi[a] > lo[a] {
            scale[a] = cells / (hi[a] - lo[a]);
        }
    }
    let code = |p: &[f64; K]| {
        let mut code = 0u64;
        let mut q = [0u64; K];
        for a in 0..K {
            q[a] = (((p[a] - lo[a]) * scale[a]) as u64).min(cells as u64);
        }
        for b in (0..bits).rev() {
            for qa in &q {
                code = (code << 1) | ((qa >> b) & 1);
            }
        }
        code
    };
    sort_by_key(pts, 1 << (bits * K as u32), code).1
}

/// Among exact duplicates the tree may return a copy before the point itself; estimators expect
/// the point first (its own distance is 0, so moving it keeps the list sorted).
#[inline]
fn put_self_first(row: &mut [u32], me: u32) {
    if row.first() == Some(&me) {
        return;
    }
    match row.iter().position(|&j| j == me) {
        Some(pos) => row[..=pos].rotate_right(1),
        // Not found only when more duplicates than k share the spot: the point replaces the
        // farthest of its copies.
        None => {
            if let Some(last) = row.len().checked_sub(1) {
                row[last] = me;
                row.rotate_right(1);
            }
        }
    }
}
