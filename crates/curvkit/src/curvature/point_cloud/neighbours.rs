//! Neighbourhoods of every point of a cloud: k nearest, fixed radius, or k nearest within a
//! radius cap.
//!
//! One k-d tree ([kiddo](https://docs.rs/kiddo) 6, immutable Eytzinger layout, built in
//! parallel) answers every query; [`NeighbourIndex`] keeps it so that several neighbourhood
//! sizes (multi-scale curvature, a smaller graph for orientation) reuse one build. Queries run in
//! parallel over fixed chunks of points and are concatenated in point order, so the result does
//! not depend on the number of threads.
//!
//! Every neighbourhood contains the point itself (at distance 0) and is sorted by distance, so a
//! k-nearest list of size `k_max` holds every smaller k-nearest list as a prefix. Per query, the
//! only allocation is the small result vector kiddo's k-nearest query returns; radius queries
//! stream into a per-chunk buffer through kiddo's unsorted visitor.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

use crate::surface::point_cloud::PointCloud;
use crate::{Error, Progress, Result};

/// Which points count as the neighbourhood of a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Neighbourhood {
    /// The `k` nearest points, the point itself included.
    Nearest { k: usize },
    /// Every point within `radius` (inclusive), the point itself included.
    Radius { radius: f64 },
    /// The `k` nearest points that lie within `radius`: adaptive where sampling is dense,
    /// bounded where it is sparse.
    NearestWithin { k: usize, radius: f64 },
}

impl Default for Neighbourhood {
    /// `Nearest { k: 20 }`, the usual size for a quadratic jet (CGAL's examples and the issue's
    /// benchmark use it): about three times the six unknowns of a degree-2 fit.
    fn default() -> Self {
        Neighbourhood::Nearest { k: 20 }
    }
}

impl Neighbourhood {
    /// Checks the parameters: `k ≥ 1`, `radius` finite and positive.
    pub fn validate(&self) -> Result<()> {
        let check_k = |k: usize| {
            if k == 0 {
                Err(Error::parameter("k", "must be at least 1"))
            } else if k > u32::MAX as usize {
                Err(Error::parameter("k", "is too large"))
            } else {
                Ok(())
            }
        };
        let check_r = |r: f64| {
            if r.is_finite() && r > 0.0 {
                Ok(())
            } else {
                Err(Error::parameter(
                    "radius",
                    format!("must be finite and positive, got {r}"),
                ))
            }
        };
        match *self {
            Neighbourhood::Nearest { k } => check_k(k),
            Neighbourhood::Radius { radius } => check_r(radius),
            Neighbourhood::NearestWithin { k, radius } => check_k(k).and(check_r(radius)),
        }
    }

    /// A short label for method strings and file metadata (`"k=20"`, `"r=0.5"`, `"k=20,r=0.5"`).
    pub fn label(&self) -> String {
        match *self {
            Neighbourhood::Nearest { k } => format!("k={k}"),
            Neighbourhood::Radius { radius } => format!("r={radius}"),
            Neighbourhood::NearestWithin { k, radius } => format!("k={k},r={radius}"),
        }
    }
}

/// Neighbour lists of every point, compressed-row: the neighbours of point `i` are
/// `indices[offsets[i]..offsets[i + 1]]`, nearest first, the point itself first of all.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Neighbours {
    offsets: Vec<usize>,
    indices: Vec<u32>,
}

impl Neighbours {
    /// Number of points that have a list.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// True when there are no lists.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of point `i`, nearest first. Panics when `i` is out of range.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }

    /// The longest list.
    pub fn max_len(&self) -> usize {
        self.offsets
            .windows(2)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or(0)
    }

    /// The same lists cut to at most `k` entries each (a k-nearest list of a smaller k).
    pub fn truncated(&self, k: usize) -> Neighbours {
        let mut offsets = Vec::with_capacity(self.offsets.len());
        let mut indices = Vec::with_capacity(self.len() * k.min(self.max_len()));
        offsets.push(0);
        for i in 0..self.len() {
            let list = self.of(i);
            indices.extend_from_slice(&list[..list.len().min(k)]);
            offsets.push(indices.len());
        }
        Neighbours { offsets, indices }
    }
}

enum Tree {
    Plane(ImmutableKdTree<f64, 2>, Vec<[f64; 2]>),
    Space(ImmutableKdTree<f64, 3>, Vec<[f64; 3]>),
}

/// A k-d tree over a cloud's points, built once and queried for any [`Neighbourhood`].
pub struct NeighbourIndex {
    tree: Tree,
}

/// Points per parallel task: large enough to amortise scheduling, small enough to balance.
const CHUNK: usize = 2048;

impl NeighbourIndex {
    /// Builds the tree (in parallel for large clouds).
    pub fn build(cloud: &PointCloud) -> Result<Self> {
        let flat = cloud.positions_flat();
        let tree = match cloud.dimension() {
            2 => {
                let pts: Vec<[f64; 2]> = flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
                let tree = ImmutableKdTree::new_from_slice_parallel(&pts)
                    .map_err(|e| Error::InvalidInput(format!("k-d tree construction: {e}")))?;
                Tree::Plane(tree, pts)
            }
            _ => {
                let pts: Vec<[f64; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                let tree = ImmutableKdTree::new_from_slice_parallel(&pts)
                    .map_err(|e| Error::InvalidInput(format!("k-d tree construction: {e}")))?;
                Tree::Space(tree, pts)
            }
        };
        Ok(NeighbourIndex { tree })
    }

    /// Number of points in the tree.
    pub fn len(&self) -> usize {
        match &self.tree {
            Tree::Plane(_, p) => p.len(),
            Tree::Space(_, p) => p.len(),
        }
    }

    /// Always false: a cloud has at least one point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbourhood of every point. For `Nearest { k }` with `k` above the number of points
    /// the lists simply hold every point; estimators flag what they cannot fit.
    pub fn query(&self, hood: &Neighbourhood, progress: &dyn Progress) -> Result<Neighbours> {
        hood.validate()?;
        progress.start("neighbours", self.len() as u64);
        let result = match &self.tree {
            Tree::Plane(tree, pts) => query_all(tree, pts, hood, progress),
            Tree::Space(tree, pts) => query_all(tree, pts, hood, progress),
        };
        progress.finish();
        Ok(result)
    }
}

fn query_all<const K: usize>(
    tree: &ImmutableKdTree<f64, K>,
    pts: &[[f64; K]],
    hood: &Neighbourhood,
    progress: &dyn Progress,
) -> Neighbours {
    let n = pts.len();
    if let Neighbourhood::Nearest { k } = *hood {
        // Fixed length. Queries run in Morton (Z-curve) order, so consecutive queries walk the
        // same tree branches and leaves; on a shuffled cloud this is 1.7× faster than file
        // order. Rows are written in that order and gathered back to point order after.
        let k = k.min(n);
        let kk = NonZeroUsize::new(k).unwrap_or(NonZeroUsize::MIN);
        let order = morton_order(pts);
        let mut by_order = vec![0u32; n * k];
        by_order
            .par_chunks_mut(CHUNK * k)
            .zip(order.par_chunks(CHUNK))
            .for_each(|(out, ids)| {
                for (row, &i) in out.chunks_exact_mut(k).zip(ids) {
                    let found = tree
                        .query(&pts[i as usize])
                        .nearest_n::<SquaredEuclidean<f64>>(kk)
                        .execute();
                    for (slot, hit) in row.iter_mut().zip(&found) {
                        *slot = hit.item;
                    }
                    put_self_first(row, i);
                }
                progress.advance(ids.len() as u64);
            });
        let mut rank = vec![0u32; n];
        for (r, &i) in order.iter().enumerate() {
            rank[i as usize] = r as u32;
        }
        let mut indices = vec![0u32; n * k];
        indices
            .par_chunks_mut(k)
            .zip(rank.par_iter())
            .for_each(|(row, &r)| {
                let r = r as usize;
                row.copy_from_slice(&by_order[r * k..r * k + k]);
            });
        let offsets = (0..=n).map(|i| i * k).collect();
        return Neighbours { offsets, indices };
    }
    // Variable length: every chunk fills its own buffer, concatenated in chunk order.
    let chunks: Vec<(Vec<usize>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let range = c * CHUNK..((c + 1) * CHUNK).min(n);
            let mut lens = Vec::with_capacity(range.len());
            let mut idx = Vec::with_capacity(range.len() * 24);
            let mut hits: Vec<(f64, u32)> = Vec::with_capacity(64);
            for i in range.clone() {
                let start = idx.len();
                match *hood {
                    Neighbourhood::Radius { radius } => {
                        hits.clear();
                        tree.query(&pts[i])
                            .within::<SquaredEuclidean<f64>>(radius * radius)
                            .unsorted()
                            .visit(|hit| hits.push((hit.distance, hit.item)));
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
    Neighbours { offsets, indices }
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
    let mut keyed: Vec<(u64, u32)> = pts
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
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
            (code, i as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NoProgress;
    use crate::shapes::sample::SplitMix64;

    /// Distances from point `i` to its listed neighbours, and the brute-force sorted distances.
    fn check(cloud: &PointCloud, nb: &Neighbours, hood: Neighbourhood) {
        let pts = cloud.points();
        for i in 0..pts.len() {
            let list = nb.of(i);
            assert_eq!(list[0] as usize, i, "point first");
            let got: Vec<f64> = list
                .iter()
                .map(|&j| (pts[j as usize] - pts[i]).norm())
                .collect();
            assert!(got.windows(2).all(|w| w[0] <= w[1]), "sorted by distance");
            let mut all: Vec<f64> = pts.iter().map(|q| (q - pts[i]).norm()).collect();
            all.sort_by(f64::total_cmp);
            let want: Vec<f64> = match hood {
                Neighbourhood::Nearest { k } => all[..k.min(all.len())].to_vec(),
                Neighbourhood::Radius { radius } => {
                    all.into_iter().filter(|&d| d <= radius).collect()
                }
                Neighbourhood::NearestWithin { k, radius } => {
                    all.into_iter().filter(|&d| d <= radius).take(k).collect()
                }
            };
            assert_eq!(got.len(), want.len(), "point {i} {hood:?}");
            for (a, b) in got.iter().zip(&want) {
                assert!((a - b).abs() < 1e-12, "point {i} {hood:?}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn queries_match_brute_force_in_2d_and_3d_with_duplicates() {
        let mut rng = SplitMix64(3);
        for dim in [2u8, 3] {
            let mut flat: Vec<f64> = (0..600 * usize::from(dim)).map(|_| rng.unit()).collect();
            // Exact duplicates, including more copies of one point than k.
            let first: Vec<f64> = flat[..usize::from(dim)].to_vec();
            for _ in 0..12 {
                flat.extend_from_slice(&first);
            }
            let cloud = PointCloud::from_flat(dim, flat).unwrap();
            let index = NeighbourIndex::build(&cloud).unwrap();
            for hood in [
                Neighbourhood::Nearest { k: 1 },
                Neighbourhood::Nearest { k: 10 },
                Neighbourhood::Radius { radius: 0.08 },
                Neighbourhood::NearestWithin { k: 8, radius: 0.05 },
            ] {
                let nb = index.query(&hood, &NoProgress).unwrap();
                assert_eq!(nb.len(), cloud.len());
                check(&cloud, &nb, hood);
                if let Neighbourhood::Nearest { k } = hood {
                    assert_eq!(nb.truncated(1).max_len(), 1.min(k));
                }
            }
        }
    }

    #[test]
    fn parameters_are_validated() {
        let cloud = PointCloud::from_flat(3, vec![0.0; 9]).unwrap();
        let index = NeighbourIndex::build(&cloud).unwrap();
        for bad in [
            Neighbourhood::Nearest { k: 0 },
            Neighbourhood::Radius { radius: 0.0 },
            Neighbourhood::Radius { radius: f64::NAN },
            Neighbourhood::NearestWithin { k: 3, radius: -1.0 },
        ] {
            assert!(index.query(&bad, &NoProgress).is_err(), "{bad:?}");
        }
        // k above the number of points: every point.
        let nb = index
            .query(&Neighbourhood::Nearest { k: 10 }, &NoProgress)
            .unwrap();
        assert_eq!(nb.max_len(), 3);
    }
}
