//! Neighbourhoods of every point of a cloud: k nearest, fixed radius, or k nearest within a
//! radius cap.
//!
//! k-nearest queries of all points run on a uniform cell grid ([`Grid`]: counting sort into
//! cells, shell-by-shell search, exact); radius queries, and clouds a grid does not fit (all
//! points in a few cells: identical points, a huge box holding few points), use a k-d tree
//! ([kiddo](https://docs.rs/kiddo) 6, immutable Eytzinger layout, built in parallel on first
//! need). [`NeighbourIndex`] keeps both so that several neighbourhood sizes (multi-scale
//! curvature, a smaller graph for orientation) reuse one build. Queries run in parallel over
//! fixed chunks of points and rows are gathered back to point order, so the result does not
//! depend on the number of threads.
//!
//! Every neighbourhood contains the point itself (at distance 0) and is sorted by distance, so a
//! k-nearest list of size `k_max` holds every smaller k-nearest list as a prefix. Grid rows
//! break distance ties by point index. Grid queries allocate nothing per query; the tree's
//! k-nearest query returns a small vector, and radius queries stream into a per-chunk buffer
//! through kiddo's unsorted visitor.

use std::num::NonZeroUsize;
use std::sync::OnceLock;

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

/// The points of one dimension with their search structures.
struct Inner<const D: usize> {
    pts: Vec<[f64; D]>,
    /// Answers `Nearest` queries where it fits the data.
    grid: Option<Grid<D>>,
    /// Built on first use: radius queries, and k-nearest queries where there is no grid.
    tree: OnceLock<ImmutableKdTree<f64, D>>,
}

impl<const D: usize> Inner<D> {
    fn new(pts: Vec<[f64; D]>) -> Self {
        let grid = Grid::build(&pts);
        Inner {
            pts,
            grid,
            tree: OnceLock::new(),
        }
    }

    fn tree(&self) -> Result<&ImmutableKdTree<f64, D>> {
        if let Some(tree) = self.tree.get() {
            return Ok(tree);
        }
        let tree = ImmutableKdTree::new_from_slice_parallel(&self.pts)
            .map_err(|e| Error::InvalidInput(format!("k-d tree construction: {e}")))?;
        Ok(self.tree.get_or_init(|| tree))
    }

    fn query(&self, hood: &Neighbourhood, progress: &dyn Progress) -> Result<Neighbours> {
        if let (Neighbourhood::Nearest { k }, Some(grid)) = (*hood, &self.grid) {
            return Ok(grid_nearest(grid, k, progress));
        }
        Ok(query_all(self.tree()?, &self.pts, hood, progress))
    }
}

enum Index {
    Plane(Inner<2>),
    Space(Inner<3>),
}

/// The search structures over a cloud's points, built once and queried for any
/// [`Neighbourhood`]: a uniform cell grid for k-nearest queries (see [`Grid`]), a k-d tree for
/// radius queries and for data a grid does not fit.
pub struct NeighbourIndex {
    index: Index,
}

/// Points per parallel task: large enough to amortise scheduling, small enough to balance.
const CHUNK: usize = 2048;

impl NeighbourIndex {
    /// Builds the cell grid (the k-d tree follows on first need).
    pub fn build(cloud: &PointCloud) -> Result<Self> {
        let flat = cloud.positions_flat();
        let index = match cloud.dimension() {
            2 => Index::Plane(Inner::new(
                flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
            )),
            _ => Index::Space(Inner::new(
                flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            )),
        };
        Ok(NeighbourIndex { index })
    }

    /// Number of points in the index.
    pub fn len(&self) -> usize {
        match &self.index {
            Index::Plane(i) => i.pts.len(),
            Index::Space(i) => i.pts.len(),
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
        let result = match &self.index {
            Index::Plane(i) => i.query(hood, progress),
            Index::Space(i) => i.query(hood, progress),
        };
        progress.finish();
        result
    }
}

/// k-nearest lists of every point from the grid. Queries run in cell order (neighbouring
/// queries read the same cells) in fixed chunks; rows are gathered back to point order.
fn grid_nearest<const D: usize>(grid: &Grid<D>, k: usize, progress: &dyn Progress) -> Neighbours {
    let n = grid.pts.len();
    let k = k.clamp(1, n);
    let mut by_order = vec![0u32; n * k];
    by_order
        .par_chunks_mut(CHUNK * k)
        .enumerate()
        .for_each(|(c, out)| {
            let mut buf = Best::new(k);
            for (j, row) in out.chunks_exact_mut(k).enumerate() {
                grid.nearest(c * CHUNK + j, row, &mut buf);
            }
            progress.advance((out.len() / k) as u64);
        });
    gather_rows(&by_order, &grid.ids, k)
}

/// Rows computed in the query order `order` (row `r` belongs to point `order[r]`), put back in
/// point order.
fn gather_rows(by_order: &[u32], order: &[u32], k: usize) -> Neighbours {
    let n = order.len();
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
    Neighbours { offsets, indices }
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
        return gather_rows(&by_order, &order, k);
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

/// Target for the point-weighted mean cell occupancy (Σ count² / n): a handful of points per
/// cell, so that the k = 20 neighbourhood of a surface sample spans about one shell of cells.
const TARGET_OCCUPANCY: f64 = 4.0;
/// Above this point-weighted occupancy (clustered or very anisotropic data, all points
/// identical) the grid would degrade towards brute force, and the k-d tree answers instead.
const MAX_OCCUPANCY: f64 = 64.0;
/// The grid holds at most this many cells per point (64 bytes of cell offsets per point, linear
/// in the cloud). A surface sample occupies few of a dense grid's cells, so the cap binds on
/// large surface clouds: on a 1M-point sphere 16 (rather than 8) cuts the distance evaluations
/// per k = 20 query from 76 to 53.
const CELLS_PER_POINT: usize = 16;

/// A uniform cell grid over the bounding box for all-points k-nearest queries.
///
/// Why a grid beats the k-d tree here: curvature clouds are surface samples of near-uniform
/// density and every point is queried. A counting sort puts the points in cell order, so a
/// query reads a few contiguous runs of memory (the cell and its shells) instead of walking
/// the tree from the root, and queries in cell order touch the same cache lines. The search is
/// exact: cells are visited shell by shell and it stops once the k-th distance is below the
/// distance to the unexplored shell; a run of cells is skipped when its box is farther than the
/// current k-th distance.
struct Grid<const D: usize> {
    lo: [f64; D],
    h: f64,
    dims: [usize; D],
    strides: [usize; D],
    /// `start[c]..start[c + 1]` are the cell-ordered positions of the points of cell `c`.
    start: Vec<u32>,
    /// Points in cell order (by index within a cell) and their original indices.
    pts: Vec<[f64; D]>,
    ids: Vec<u32>,
}

impl<const D: usize> Grid<D> {
    /// Sizes and fills the grid, or `None` where a grid would not pay off (see
    /// [`MAX_OCCUPANCY`]).
    fn build(pts: &[[f64; D]]) -> Option<Self> {
        let n = pts.len();
        if n == 0 || n >= u32::MAX as usize {
            return None;
        }
        let mut lo = [f64::INFINITY; D];
        let mut hi = [f64::NEG_INFINITY; D];
        for p in pts {
            for a in 0..D {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let ext: [f64; D] = std::array::from_fn(|a| hi[a] - lo[a]);
        let scale = ext.iter().fold(0.0f64, |m, &e| m.max(e));
        let active: Vec<f64> = ext.iter().copied().filter(|&e| e > scale * 1e-9).collect();
        if active.is_empty() || !scale.is_finite() {
            return None;
        }
        let m = active.len() as f64;
        let cap = (CELLS_PER_POINT * n + 64).min(u32::MAX as usize / 2) as f64;
        let cells_of = |h: f64| ext.iter().map(|&e| (e / h).floor() + 1.0).product::<f64>();
        // First guess: points filling the box; a surface sample then shows a higher occupancy
        // and the cell shrinks as h^(m-1) would predict.
        // The box volume relative to its longest side, so that tiny or huge coordinates (1e-300,
        // 1e300) neither underflow to h = 0 (the growth loop below would never end) nor overflow.
        let relative_volume = active.iter().map(|&e| e / scale).product::<f64>();
        let mut h = scale * (relative_volume * TARGET_OCCUPANCY / n as f64).powf(1.0 / m);
        if !(h.is_finite() && h > 0.0) {
            return None;
        }
        let mut counts = Vec::new();
        let mut keys = vec![0u32; n];
        let mut dims = [1usize; D];
        let mut strides = [1usize; D];
        for round in 0..5 {
            while cells_of(h) > cap {
                h *= 1.05;
            }
            for a in 0..D {
                dims[a] = (ext[a] / h).floor() as usize + 1;
            }
            for a in (0..D.saturating_sub(1)).rev() {
                strides[a] = strides[a + 1] * dims[a + 1];
            }
            let total = strides[0] * dims[0];
            keys.par_iter_mut()
                .zip(pts.par_iter())
                .for_each(|(key, p)| {
                    let mut c = 0usize;
                    for a in 0..D {
                        let q = (((p[a] - lo[a]) / h) as usize).min(dims[a] - 1);
                        c += q * strides[a];
                    }
                    *key = c as u32;
                });
            counts.clear();
            counts.resize(total, 0u32);
            for &key in &keys {
                counts[key as usize] += 1;
            }
            let weighted = counts.iter().map(|&c| f64::from(c).powi(2)).sum::<f64>() / n as f64;
            let capped = cells_of(h / 1.05) > cap;
            if weighted <= 1.5 * TARGET_OCCUPANCY || capped || round == 4 {
                if weighted > MAX_OCCUPANCY {
                    return None;
                }
                break;
            }
            h *= (TARGET_OCCUPANCY / weighted).powf(1.0 / (m - 1.0).max(1.0));
        }
        // Counting sort, stable: within a cell, points keep index order.
        let mut start = Vec::with_capacity(counts.len() + 1);
        let mut acc = 0u32;
        start.push(0);
        for &c in &counts {
            acc += c;
            start.push(acc);
        }
        let mut fill = counts;
        fill.copy_from_slice(&start[..start.len() - 1]);
        let mut ids = vec![0u32; n];
        for (i, &key) in keys.iter().enumerate() {
            let slot = &mut fill[key as usize];
            ids[*slot as usize] = i as u32;
            *slot += 1;
        }
        let sorted = ids.par_iter().map(|&i| pts[i as usize]).collect();
        Some(Grid {
            lo,
            h,
            dims,
            strides,
            start,
            pts: sorted,
            ids,
        })
    }

    fn cell_of(&self, p: &[f64; D]) -> [usize; D] {
        std::array::from_fn(|a| (((p[a] - self.lo[a]) / self.h) as usize).min(self.dims[a] - 1))
    }

    /// The `k` nearest points of the point at cell-order position `s`, written to `row` (length
    /// `k`, at most the number of points): the point itself first, then by distance, ties by
    /// index. `buf` is scratch reused across queries.
    fn nearest(&self, s: usize, row: &mut [u32], buf: &mut Best) {
        let p = self.pts[s];
        let me = self.ids[s];
        let cc = self.cell_of(&p);
        // The point itself sorts before everything, duplicates included.
        buf.reset(me);
        // Tiny relative slack on the pruning bounds guards against rounding in cell boundaries.
        let slack = 1.0 - 1e-9;
        let max_shell = (0..D).map(|a| cc[a].max(self.dims[a] - 1 - cc[a])).max();
        let max_shell = max_shell.unwrap_or(0);
        for shell in 0..=max_shell {
            let lo_c: [usize; D] = std::array::from_fn(|a| cc[a].saturating_sub(shell));
            let hi_c: [usize; D] = std::array::from_fn(|a| (cc[a] + shell).min(self.dims[a] - 1));
            // Odometer over the clipped shell box in the first D - 1 axes; along the last axis,
            // either the whole run (prefix on the shell) or its two end cells.
            let mut prefix = lo_c;
            loop {
                let on_shell = (0..D - 1).any(|a| prefix[a].abs_diff(cc[a]) == shell);
                let last = D - 1;
                let runs: [(usize, usize); 2] = if on_shell || shell == 0 {
                    [(lo_c[last], hi_c[last]), (1, 0)]
                } else {
                    let a = (cc[last] >= shell).then(|| cc[last] - shell);
                    let b = (cc[last] + shell < self.dims[last]).then(|| cc[last] + shell);
                    match (a, b) {
                        (Some(a), Some(b)) => [(a, a), (b, b)],
                        (Some(a), None) => [(a, a), (1, 0)],
                        (None, Some(b)) => [(b, b), (1, 0)],
                        (None, None) => [(1, 0), (1, 0)],
                    }
                };
                // Squared gap from p to the prefix's slab, then per cell along the last axis:
                // a cell farther than the current k-th distance is skipped.
                let mut prefix_gap2 = 0.0;
                for a in 0..last {
                    let b0 = self.lo[a] + prefix[a] as f64 * self.h;
                    let g = (b0 - p[a]).max(p[a] - b0 - self.h).max(0.0) * slack;
                    prefix_gap2 += g * g;
                }
                let base: usize = (0..last).map(|a| prefix[a] * self.strides[a]).sum();
                for (z0, z1) in runs {
                    for z in z0..=z1 {
                        let b0 = self.lo[last] + z as f64 * self.h;
                        let g = (b0 - p[last]).max(p[last] - b0 - self.h).max(0.0) * slack;
                        if prefix_gap2 + g * g > buf.worst {
                            continue;
                        }
                        let from = self.start[base + z] as usize;
                        let to = self.start[base + z + 1] as usize;
                        for t in from..to {
                            if t == s {
                                continue;
                            }
                            let q = &self.pts[t];
                            let mut d2 = 0.0;
                            for a in 0..D {
                                let d = q[a] - p[a];
                                d2 += d * d;
                            }
                            buf.push(d2, self.ids[t]);
                        }
                    }
                }
                // Next prefix (odometer over axes 0..D - 1).
                let mut done = true;
                let mut a = D - 1;
                while a > 0 {
                    a -= 1;
                    if prefix[a] < hi_c[a] {
                        prefix[a] += 1;
                        done = false;
                        break;
                    }
                    prefix[a] = lo_c[a];
                }
                if done {
                    break;
                }
            }
            if buf.worst.is_finite() {
                // Distance from p to the nearest face of the explored box that has cells beyond.
                let mut bound = f64::INFINITY;
                for a in 0..D {
                    if cc[a] > shell {
                        let face = self.lo[a] + (cc[a] - shell) as f64 * self.h;
                        bound = bound.min(p[a] - face);
                    }
                    if cc[a] + shell + 1 < self.dims[a] {
                        let face = self.lo[a] + (cc[a] + shell + 1) as f64 * self.h;
                        bound = bound.min(face - p[a]);
                    }
                }
                let bound = bound.max(0.0) * slack;
                if buf.worst < bound * bound {
                    break;
                }
            }
        }
        for (slot, hit) in row.iter_mut().zip(&buf.items[..buf.len]) {
            *slot = hit.1;
        }
    }
}

/// The best `k` candidates of one query, sorted by (squared distance, index): a fixed buffer
/// reused across queries, filled by insertion.
struct Best {
    items: Vec<(f64, u32)>,
    len: usize,
    /// The k-th squared distance once the buffer is full, infinite before.
    worst: f64,
}

impl Best {
    fn new(k: usize) -> Self {
        Best {
            items: vec![(0.0, 0); k.max(1)],
            len: 0,
            worst: f64::INFINITY,
        }
    }

    /// Empties the buffer and puts the query point `me` first (key −1 sorts before any
    /// distance, so it stays first even among exact duplicates).
    fn reset(&mut self, me: u32) {
        self.items[0] = (-1.0, me);
        self.len = 1;
        self.worst = if self.items.len() == 1 {
            -1.0
        } else {
            f64::INFINITY
        };
    }

    #[inline]
    fn push(&mut self, d2: f64, id: u32) {
        if d2 > self.worst {
            return;
        }
        let k = self.items.len();
        let less = |a: (f64, u32), b: (f64, u32)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
        let hit = (d2, id);
        let mut pos = if self.len == k {
            if !less(hit, self.items[k - 1]) {
                return;
            }
            k - 1
        } else {
            self.len += 1;
            self.len - 1
        };
        while pos > 0 && less(hit, self.items[pos - 1]) {
            self.items[pos] = self.items[pos - 1];
            pos -= 1;
        }
        self.items[pos] = hit;
        if self.len == k {
            self.worst = self.items[k - 1].0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::sample::SplitMix64;
    use crate::{NoProgress, Vec3};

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

    /// Exact rows: the point first, then by (distance, index), as the grid promises.
    fn check_exact(flat: Vec<f64>, dim: u8, k: usize, expect_grid: bool) {
        let cloud = PointCloud::from_flat(dim, flat).unwrap();
        let index = NeighbourIndex::build(&cloud).unwrap();
        let has_grid = match &index.index {
            Index::Plane(i) => i.grid.is_some(),
            Index::Space(i) => i.grid.is_some(),
        };
        assert_eq!(has_grid, expect_grid);
        let nb = index
            .query(&Neighbourhood::Nearest { k }, &NoProgress)
            .unwrap();
        let pts = cloud.points();
        for i in 0..pts.len() {
            let mut all: Vec<(f64, u32)> = (0..pts.len())
                .filter(|&j| j != i)
                .map(|j| ((pts[j] - pts[i]).norm_squared(), j as u32))
                .collect();
            all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut want = vec![i as u32];
            want.extend(all.iter().take(k.min(pts.len()) - 1).map(|h| h.1));
            if expect_grid {
                assert_eq!(nb.of(i), &want[..], "point {i}");
            } else {
                assert_eq!(nb.of(i).len(), want.len());
            }
        }
    }

    #[test]
    fn grid_rows_are_exact_with_index_tie_breaking() {
        let mut rng = SplitMix64(11);
        // A lattice: many equal distances.
        let lattice: Vec<f64> = (0..7 * 6 * 5)
            .flat_map(|i| [(i % 7) as f64, ((i / 7) % 6) as f64, (i / 42) as f64])
            .collect();
        check_exact(lattice, 3, 20, true);
        // A sphere sample (the surface case the grid is sized for) and a planar cloud.
        let sphere: Vec<f64> = (0..1500)
            .flat_map(|_| {
                let v = Vec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
                let v = v / v.norm();
                [v.x, v.y, v.z]
            })
            .collect();
        check_exact(sphere, 3, 20, true);
        let planar: Vec<f64> = (0..400)
            .flat_map(|_| [rng.unit(), rng.unit(), 0.0])
            .collect();
        check_exact(planar, 3, 9, true);
        let plane2: Vec<f64> = (0..400).map(|_| rng.unit()).collect();
        check_exact(plane2, 2, 7, true);
        // Fewer points than k.
        check_exact(
            vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.0, 0.0],
            3,
            10,
            true,
        );
        // A huge box holding few points: the capped grid would crowd them into one cell, so
        // the tree answers.
        let mut far: Vec<f64> = (0..300).map(|_| rng.unit()).collect();
        far.extend_from_slice(&[1e9, -1e9, 1e9]);
        check_exact(far, 3, 5, false);
        // All points identical: no grid, the tree answers.
        check_exact(vec![1.5; 3 * 40], 3, 5, false);
        // Tiny units: the grid is still sized and exact (its volume once underflowed to a zero
        // cell size and the sizing loop never ended).
        let tiny: Vec<f64> = (0..600).map(|_| rng.unit() * 1e-150).collect();
        check_exact(tiny, 3, 8, true);
    }

    #[test]
    fn queries_terminate_at_extreme_coordinate_scales() {
        let mut rng = SplitMix64(5);
        for scale in [1e-300, 1e300] {
            let flat: Vec<f64> = (0..300).map(|_| rng.unit() * scale).collect();
            let cloud = PointCloud::from_flat(3, flat).unwrap();
            let index = NeighbourIndex::build(&cloud).unwrap();
            let nb = index
                .query(&Neighbourhood::Nearest { k: 6 }, &NoProgress)
                .unwrap();
            assert_eq!(nb.of(0).len(), 6, "scale {scale}");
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
