//! Neighbourhoods of every point of a cloud: k nearest, fixed radius, or k nearest within a
//! radius cap.
//!
//! k-nearest queries of all points run on a sparse uniform cell grid ([`Grid`]: points sorted
//! into occupied cells of about k/3 points, every cell's points queried together against the
//! block of cells around it, wider shells where that block does not settle a query; exact);
//! radius queries, and clouds a grid does not fit (all points in a few cells: identical points,
//! a huge box holding few points), use a k-d tree
//! ([kiddo](https://docs.rs/kiddo) 6, immutable Eytzinger layout, built in parallel on first
//! need). [`NeighbourIndex`] keeps both so that several neighbourhood sizes (multi-scale
//! curvature, a smaller graph for orientation) reuse one build. Queries run in parallel over
//! fixed chunks of cells (grid) or points (tree) and rows are gathered back to point order, so
//! the result does not depend on the number of threads.
//!
//! Every neighbourhood contains the point itself (at distance 0) and is sorted by distance, so a
//! k-nearest list of size `k_max` holds every smaller k-nearest list as a prefix. Grid rows
//! break distance ties by point index. Grid queries allocate nothing per query; the tree's
//! k-nearest query returns a small vector, and radius queries stream into a per-chunk buffer
//! through kiddo's unsorted visitor.

use std::num::NonZeroUsize;
use std::ops::Range;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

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

/// Neighbour lists of every point, nearest first, the point itself first of all: rows of one
/// length `k` (k-nearest queries) or compressed rows (radius queries), where the neighbours of
/// point `i` are `indices[offsets[i]..offsets[i + 1]]`. Fixed rows need no offsets, which spares
/// every pass over the lists a second array to read, and a random walk over the points (the
/// orientation's spanning tree) a dependent cache miss per point.
#[derive(Debug, Clone)]
pub struct Neighbours {
    rows: Rows,
    indices: Vec<u32>,
}

#[derive(Debug, Clone)]
enum Rows {
    Fixed { len: usize, k: usize },
    Compressed(Vec<usize>),
}

impl Neighbours {
    /// `n` rows of `k` each, back to back.
    fn fixed(indices: Vec<u32>, n: usize, k: usize) -> Self {
        debug_assert_eq!(indices.len(), n * k);
        Neighbours {
            rows: Rows::Fixed { len: n, k },
            indices,
        }
    }

    /// Rows of any length; `offsets` holds one more entry than there are rows.
    fn compressed(offsets: Vec<usize>, indices: Vec<u32>) -> Self {
        Neighbours {
            rows: Rows::Compressed(offsets),
            indices,
        }
    }

    /// Number of points that have a list.
    pub fn len(&self) -> usize {
        match &self.rows {
            Rows::Fixed { len, .. } => *len,
            Rows::Compressed(offsets) => offsets.len() - 1,
        }
    }

    /// True when there are no lists.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of point `i`, nearest first. Panics when `i` is out of range.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        match &self.rows {
            Rows::Fixed { len, k } => {
                assert!(i < *len, "point {i} of {len}");
                &self.indices[i * k..(i + 1) * k]
            }
            Rows::Compressed(offsets) => &self.indices[offsets[i]..offsets[i + 1]],
        }
    }

    /// The first (nearest) `k` neighbours of point `i`, or all of them where there are fewer.
    #[inline]
    pub fn nearest(&self, i: usize, k: usize) -> &[u32] {
        let list = self.of(i);
        &list[..list.len().min(k)]
    }

    /// The longest list.
    pub fn max_len(&self) -> usize {
        match &self.rows {
            Rows::Fixed { len, k } => {
                if *len == 0 {
                    0
                } else {
                    *k
                }
            }
            Rows::Compressed(offsets) => offsets.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0),
        }
    }

    /// The same lists cut to at most `k` entries each (a k-nearest list of a smaller k).
    pub fn truncated(&self, k: usize) -> Neighbours {
        let n = self.len();
        if let Rows::Fixed { k: width, .. } = self.rows {
            let keep = k.min(width);
            let mut indices = Vec::with_capacity(n * keep);
            for i in 0..n {
                indices.extend_from_slice(&self.of(i)[..keep]);
            }
            return Neighbours::fixed(indices, n, keep);
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut indices = Vec::with_capacity(n * k.min(self.max_len()));
        offsets.push(0);
        for i in 0..n {
            indices.extend_from_slice(self.nearest(i, k));
            offsets.push(indices.len());
        }
        Neighbours::compressed(offsets, indices)
    }
}

/// Equal when every point has the same list, however the rows are stored.
impl PartialEq for Neighbours {
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && (0..self.len()).all(|i| self.of(i) == other.of(i))
    }
}

impl Eq for Neighbours {}

/// The points of one dimension with their search structures.
struct Inner<const D: usize> {
    pts: Vec<[f64; D]>,
    /// Answers `Nearest` queries where it fits the data.
    grid: Option<Grid<D>>,
    /// Built on first use: radius queries, and k-nearest queries where there is no grid.
    tree: OnceLock<ImmutableKdTree<f64, D>>,
}

impl<const D: usize> Inner<D> {
    fn new(pts: Vec<[f64; D]>, k: usize) -> Self {
        let grid = Grid::build(&pts, k);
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
            return Ok(grid.nearest_all(k, progress));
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
    /// Builds the cell grid sized for the default neighbourhood, k = 20 (the k-d tree follows
    /// on first need).
    pub fn build(cloud: &PointCloud) -> Result<Self> {
        Self::build_for(cloud, DEFAULT_SIZING_K)
    }

    /// Builds the cell grid sized for k-nearest queries of about `k` points: any `k` gives
    /// exact lists, the one it was sized for the fastest.
    pub fn build_for(cloud: &PointCloud, k: usize) -> Result<Self> {
        let flat = cloud.positions_flat();
        let index = match cloud.dimension() {
            2 => Index::Plane(Inner::new(
                flat.par_chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
                k,
            )),
            _ => Index::Space(Inner::new(
                flat.par_chunks_exact(3)
                    .map(|c| [c[0], c[1], c[2]])
                    .collect(),
                k,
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

/// The point-ordered `k`-wide rows of a k-nearest query, written by parallel tasks: each
/// row goes straight to its place instead of through a copy in query order (80 MB for 1M
/// points and k = 20) and a permutation pass.
struct RowWriter<'a> {
    start: *mut u32,
    rows: usize,
    k: usize,
    _buffer: std::marker::PhantomData<&'a mut [u32]>,
}

// SAFETY: while the writer lives it holds the buffer's only (mutable) borrow and `write` is the
// only access; `write`'s contract (each row from one task only) keeps tasks off each other's
// elements.
unsafe impl Sync for RowWriter<'_> {}

impl<'a> RowWriter<'a> {
    fn new(buffer: &'a mut [u32], k: usize) -> Self {
        RowWriter {
            start: buffer.as_mut_ptr(),
            rows: buffer.len() / k.max(1),
            k,
            _buffer: std::marker::PhantomData,
        }
    }

    /// Row `point` from `values` (at most `k` of them; the rest of the row keeps its zeros).
    ///
    /// # Safety
    /// No other task may write row `point` while this writer lives: callers write the rows of
    /// a partition of the points (the grid's cells; the tree query's chunks of a permutation).
    #[inline]
    unsafe fn write(&self, point: usize, values: impl Iterator<Item = u32>) {
        assert!(point < self.rows, "row {point} of {}", self.rows);
        let mut written = 0;
        for (slot, value) in values.take(self.k).enumerate() {
            // SAFETY: `point < rows` and `slot < k` keep the element inside the borrowed
            // buffer; the caller guarantees that no other task writes this row.
            unsafe { self.start.add(point * self.k + slot).write(value) };
            written += 1;
        }
        debug_assert_eq!(written, self.k, "row {point} is short");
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
        // same tree branches and leaves (on a shuffled cloud, much faster than file order).
        // Each row goes straight to its point's place.
        let k = k.min(n);
        let kk = NonZeroUsize::new(k).unwrap_or(NonZeroUsize::MIN);
        let order = morton_order(pts);
        let mut indices = vec![0u32; n * k];
        let rows = RowWriter::new(&mut indices, k);
        order.par_chunks(CHUNK).for_each_init(
            || Vec::with_capacity(k),
            |row, ids| {
                for &i in ids {
                    let found = tree
                        .query(&pts[i as usize])
                        .nearest_n::<SquaredEuclidean<f64>>(kk)
                        .execute();
                    row.clear();
                    row.extend(found.iter().map(|hit| hit.item));
                    put_self_first(row, i);
                    // SAFETY: `order` is a permutation and the chunks are disjoint, so row `i`
                    // has this one writer.
                    unsafe { rows.write(i as usize, row.iter().copied()) };
                }
                progress.advance(ids.len() as u64);
            },
        );
        return Neighbours::fixed(indices, n, k);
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

/// Mean number of points per occupied cell the grid is sized for, per neighbour asked for.
///
/// Why k / 3: a ball of radius `h` (one cell) around a point holds about 4–5 times a cell's
/// occupancy whatever the sample's dimension (a surface crosses a cube in a mean area of
/// 2h²/3 — Cauchy–Crofton: volume over mean width — while the ball's disc has πh²; a volume
/// sample gives 4π/3), so `k / 3` points per cell put the k-th neighbour inside one cell's
/// distance for almost every point, and the block of 3^D cells around a cell answers its
/// queries without a second shell.
const OCCUPANCY_PER_NEIGHBOUR: f64 = 1.0 / 3.0;
/// Above this many times the target, the point-weighted occupancy (Σ count² / n: clustered or
/// very anisotropic data, all points identical) makes the grid degrade towards brute force (a
/// query scans about 9 cells' worth of points on a surface), and the k-d tree answers instead.
const MAX_OVER_TARGET: f64 = 8.0;
/// At most this many dense cells per point while sizing the grid (a bitmap of occupied cells,
/// 8 bytes per point); it bounds the cell size from below on clouds whose box is mostly empty.
const DENSE_CELLS_PER_POINT: usize = 64;
/// The neighbour count the grid of [`NeighbourIndex::build`] is sized for (the default
/// [`Neighbourhood`]); other counts stay exact, only slower.
const DEFAULT_SIZING_K: usize = 20;

/// A sparse uniform cell grid over the bounding box for all-points k-nearest queries.
///
/// Why a grid beats the k-d tree here: curvature clouds are surface samples of near-uniform
/// density and every point is queried. Points are sorted into cells (only occupied cells are
/// stored: a surface fills few of its box's cells), cells into columns along the axis with the
/// most cells, so the cells of one column with consecutive run coordinates are consecutive in
/// memory. All points of a cell share one candidate set, the 3^D block of cells around it,
/// copied once into a small buffer: each query then scans a short contiguous array instead of
/// walking a tree from the root. The search is exact: a query whose k-th distance exceeds its
/// distance to the block's outer faces goes on shell by shell (see [`Grid::widen`]).
///
/// Coordinates are stored with the axes permuted to key order (`axes[D - 1]`, the run axis,
/// last); distances do not depend on the order.
struct Grid<const D: usize> {
    lo: [f64; D],
    h: f64,
    /// Cells per axis, in key order.
    dims: [usize; D],
    /// Column strides over the first `D - 1` key axes (the last entry is unused).
    col_strides: [usize; D],
    /// `col_start[c]..col_start[c + 1]` are the occupied cells of column `c`.
    col_start: Vec<u32>,
    /// Run-axis coordinate of every occupied cell (ascending within a column).
    cell_z: Vec<u32>,
    /// `cell_start[j]..cell_start[j + 1]` are the cell-ordered positions of the points of cell `j`.
    cell_start: Vec<u32>,
    /// Coordinates in cell order, one array per key axis, and the original point indices.
    coords: [Vec<f64>; D],
    ids: Vec<u32>,
    /// Absolute rounding allowance on the distance from a point to a cell face.
    tol: f64,
}

/// Occupied cells of the dense grid of cell size `h`, counted with a bitmap.
fn occupied_cells<const D: usize>(
    pts: &[[f64; D]],
    lo: &[f64; D],
    h: f64,
    dims: &[usize; D],
    bits: &mut Vec<AtomicU64>,
) -> usize {
    let total: usize = dims.iter().product();
    bits.clear();
    bits.resize_with(total.div_ceil(64), || AtomicU64::new(0));
    pts.par_iter().for_each(|p| {
        let mut c = 0usize;
        for a in 0..D {
            c = c * dims[a] + (((p[a] - lo[a]) / h) as usize).min(dims[a] - 1);
        }
        bits[c / 64].fetch_or(1 << (c % 64), Ordering::Relaxed);
    });
    bits.par_iter()
        .map(|w| w.load(Ordering::Relaxed).count_ones() as usize)
        .sum()
}

impl<const D: usize> Grid<D> {
    /// Sizes and fills the grid for queries of about `k` neighbours, or `None` where a grid
    /// would not pay off (see [`MAX_OVER_TARGET`]).
    fn build(pts: &[[f64; D]], k: usize) -> Option<Self> {
        let n = pts.len();
        if n == 0 || n >= u32::MAX as usize {
            return None;
        }
        let (lo, hi) = pts
            .par_iter()
            .fold(
                || ([f64::INFINITY; D], [f64::NEG_INFINITY; D]),
                |(mut lo, mut hi), p| {
                    for a in 0..D {
                        lo[a] = lo[a].min(p[a]);
                        hi[a] = hi[a].max(p[a]);
                    }
                    (lo, hi)
                },
            )
            .reduce(
                || ([f64::INFINITY; D], [f64::NEG_INFINITY; D]),
                |(l1, h1), (l2, h2)| {
                    (
                        std::array::from_fn(|a| l1[a].min(l2[a])),
                        std::array::from_fn(|a| h1[a].max(h2[a])),
                    )
                },
            );
        let ext: [f64; D] = std::array::from_fn(|a| hi[a] - lo[a]);
        let scale = ext.iter().fold(0.0f64, |m, &e| m.max(e));
        let active: Vec<f64> = ext.iter().copied().filter(|&e| e > scale * 1e-9).collect();
        if active.is_empty() || !scale.is_finite() {
            return None;
        }
        let m = active.len() as f64;
        let target = (k as f64 * OCCUPANCY_PER_NEIGHBOUR).max(1.0);
        let cap = (DENSE_CELLS_PER_POINT * n + 4096) as f64;
        let dims_of =
            |h: f64| -> [usize; D] { std::array::from_fn(|a| (ext[a] / h).floor() as usize + 1) };
        let cells_of = |h: f64| ext.iter().map(|&e| (e / h).floor() + 1.0).product::<f64>();
        // First guess: points filling the box. The box volume is taken relative to its longest
        // side, so that tiny or huge coordinates (1e-300, 1e300) neither underflow to h = 0 nor
        // overflow.
        let relative_volume = active.iter().map(|&e| e / scale).product::<f64>();
        let mut h = scale * (relative_volume * target / n as f64).powf(1.0 / m);
        if !(h.is_finite() && h > 0.0) {
            return None;
        }
        // Secant search in log-log space for the occupancy `target`, starting from the slope of
        // a sample of dimension m - 1 (a surface in 3D, a curve in 2D).
        let mut slope = (m - 1.0).max(1.0);
        let mut last: Option<(f64, f64)> = None;
        let mut bits = Vec::new();
        for _ in 0..8 {
            let mut capped = false;
            while cells_of(h) > cap {
                h *= 1.05;
                capped = true;
            }
            let occupancy = n as f64 / occupied_cells(pts, &lo, h, &dims_of(h), &mut bits) as f64;
            if (occupancy / target - 1.0).abs() < 0.25 || (capped && occupancy < target) {
                break;
            }
            if let Some((h0, o0)) = last {
                let s = (occupancy / o0).ln() / (h / h0).ln();
                if s.is_finite() {
                    slope = s.clamp(0.5, m);
                }
            }
            last = Some((h, occupancy));
            h *= (target / occupancy).powf(1.0 / slope);
        }
        drop(bits);
        // Clustered data: the mean occupancy hides crowded cells, whose queries pay for every
        // point in them. Shrink the cells until the point-weighted occupancy (Σ count² / n, what
        // a query pays) is near its value for evenly spread points (Poisson: mean + 1).
        for attempt in 0..3 {
            while cells_of(h) > cap {
                h *= 1.05;
            }
            let (grid, weighted) = Self::fill(pts, &lo, &ext, h);
            let crowded = weighted / (target + 1.0);
            let shrunk = h * crowded.powf(-1.0 / slope);
            if crowded <= 1.5 || attempt == 2 || cells_of(shrunk) > cap {
                return (weighted <= MAX_OVER_TARGET * target).then_some(grid);
            }
            h = shrunk;
        }
        None
    }

    /// The grid of cell size `h` over the box from `lo` with extents `ext`, and its
    /// point-weighted occupancy.
    fn fill(pts: &[[f64; D]], lo: &[f64; D], ext: &[f64; D], h: f64) -> (Self, f64) {
        let n = pts.len();
        // Key axes: the axis with the most cells runs along the columns, so that the column
        // table stays small (a flat cloud has a single layer of cells along its normal).
        let raw_dims: [usize; D] = std::array::from_fn(|a| (ext[a] / h).floor() as usize + 1);
        let mut axes: [usize; D] = std::array::from_fn(|a| a);
        axes.sort_by_key(|&a| raw_dims[a]);
        let dims: [usize; D] = std::array::from_fn(|j| raw_dims[axes[j]]);
        let lo: [f64; D] = std::array::from_fn(|j| lo[axes[j]]);
        let mut col_strides = [0usize; D];
        let mut columns = 1usize;
        for j in (0..D - 1).rev() {
            col_strides[j] = columns;
            columns *= dims[j];
        }
        let run = dims[D - 1] as u64;
        let cell_key = |p: &[f64; D]| {
            let mut key = 0u64;
            for j in 0..D {
                let c = (((p[axes[j]] - lo[j]) / h) as usize).min(dims[j] - 1);
                key = key * dims[j] as u64 + c as u64;
            }
            key
        };
        let (keys, ids) = sort_by_key(pts, columns as u64 * run, cell_key);
        let mut col_start = vec![0u32; columns + 1];
        let mut cell_z = Vec::new();
        let mut cell_start = Vec::new();
        let mut weighted = 0.0f64;
        let mut prev = u64::MAX;
        for (s, &key) in keys.iter().enumerate() {
            if key != prev {
                if let Some(&from) = cell_start.last() {
                    weighted += f64::from(s as u32 - from).powi(2);
                }
                prev = key;
                col_start[(key / run) as usize + 1] += 1;
                cell_z.push((key % run) as u32);
                cell_start.push(s as u32);
            }
        }
        weighted += f64::from(n as u32 - cell_start.last().copied().unwrap_or(0)).powi(2);
        cell_start.push(n as u32);
        for c in 0..columns {
            col_start[c + 1] += col_start[c];
        }
        drop(keys);
        let coords: [Vec<f64>; D] = std::array::from_fn(|j| {
            let a = axes[j];
            ids.par_iter().map(|&i| pts[i as usize][a]).collect()
        });
        let magnitude = (0..D).fold(h, |m, j| {
            m.max(lo[j].abs()).max((lo[j] + ext[axes[j]]).abs())
        });
        let grid = Grid {
            lo,
            h,
            dims,
            col_strides,
            col_start,
            cell_z,
            cell_start,
            coords,
            ids,
            tol: magnitude * 1e-12,
        };
        (grid, weighted / n as f64)
    }
}

/// The keys (below `bound`) of `pts` in ascending order, with the point index of each, ties by
/// index: grid cells, and the Morton order of tree queries. Where key and index fit in 64 bits
/// together (grid cells of clouds below about 2²⁹ points) they are sorted as one packed integer,
/// half the bytes of a (key, index) pair to move.
fn sort_by_key<const D: usize>(
    pts: &[[f64; D]],
    bound: u64,
    key: impl Fn(&[f64; D]) -> u64 + Sync,
) -> (Vec<u64>, Vec<u32>) {
    let bits = |max: u64| u64::BITS - max.leading_zeros();
    let index_bits = bits(pts.len().saturating_sub(1) as u64);
    if bits(bound.saturating_sub(1)) + index_bits <= u64::BITS {
        let mut packed: Vec<u64> = pts
            .par_iter()
            .enumerate()
            .map(|(i, p)| (key(p) << index_bits) | i as u64)
            .collect();
        packed.par_sort_unstable();
        let mask = (1u64 << index_bits) - 1;
        let ids = packed.par_iter().map(|&v| (v & mask) as u32).collect();
        let keys = packed.par_iter().map(|&v| v >> index_bits).collect();
        return (keys, ids);
    }
    let mut keyed: Vec<(u64, u32)> = pts
        .par_iter()
        .enumerate()
        .map(|(i, p)| (key(p), i as u32))
        .collect();
    keyed.par_sort_unstable();
    keyed.into_par_iter().unzip()
}

/// Per-task scratch of the grid queries: one cell's candidates (struct of arrays) and their
/// squared distances to the current query.
struct Scratch<const D: usize> {
    cand: [Vec<f64>; D],
    cand_id: Vec<u32>,
    d2: Vec<f64>,
    /// Sort keys ([`sort_key`]) of the candidates within the query's threshold.
    pass: Vec<u64>,
    best: Best,
}

impl<const D: usize> Scratch<D> {
    fn new(k: usize) -> Self {
        Scratch {
            cand: std::array::from_fn(|_| Vec::with_capacity(256)),
            cand_id: Vec::with_capacity(256),
            d2: Vec::with_capacity(256),
            pass: Vec::with_capacity(256),
            best: Best::new(k),
        }
    }
}

impl<const D: usize> Grid<D> {
    /// Cell coordinates (key order) of the cell with run coordinate `z` in column `col`.
    fn cell_coords(&self, col: usize, z: u32) -> [usize; D] {
        let mut c = [0usize; D];
        let mut rest = col;
        for (cj, &stride) in c.iter_mut().zip(&self.col_strides[..D - 1]) {
            *cj = rest / stride;
            rest %= stride;
        }
        c[D - 1] = z as usize;
        c
    }

    /// The occupied cells of column `col` whose run coordinate lies in `z0..=z1`.
    #[inline]
    fn cells_in(&self, col: usize, z0: usize, z1: usize) -> Range<usize> {
        let from = self.col_start[col] as usize;
        let zs = &self.cell_z[from..self.col_start[col + 1] as usize];
        let a = zs.partition_point(|&z| (z as usize) < z0);
        let b = a + zs[a..].partition_point(|&z| z as usize <= z1);
        from + a..from + b
    }

    /// Distance from `p` (in cell `c`) to the nearest outer face of the box of cells within
    /// Chebyshev distance `shell` of `c` that has occupied space beyond it, less the rounding
    /// allowance; infinite when the box covers the grid.
    #[inline]
    fn margin(&self, c: &[usize; D], shell: usize, p: &[f64; D]) -> f64 {
        let mut bound = f64::INFINITY;
        for a in 0..D {
            if c[a] > shell {
                bound = bound.min(p[a] - (self.lo[a] + (c[a] - shell) as f64 * self.h));
            }
            if c[a] + shell + 1 < self.dims[a] {
                bound = bound.min(self.lo[a] + (c[a] + shell + 1) as f64 * self.h - p[a]);
            }
        }
        bound * (1.0 - 1e-9) - self.tol
    }

    /// True when no point beyond the box of `shell` can beat the current k-th distance (ties
    /// included: they would win on a smaller index).
    #[inline]
    fn settled(&self, c: &[usize; D], shell: usize, p: &[f64; D], worst: f64) -> bool {
        let m = self.margin(c, shell, p);
        m >= 0.0 && worst < m * m
    }

    /// k-nearest lists of every point, in point order.
    fn nearest_all(&self, k: usize, progress: &dyn Progress) -> Neighbours {
        let n = self.ids.len();
        let k = k.clamp(1, n);
        let cells = self.cell_z.len();
        // Tasks of whole cells, about CHUNK points each, each writing its own rows.
        let mut bounds = vec![0usize];
        let mut next = CHUNK;
        for j in 0..cells {
            let end = self.cell_start[j + 1] as usize;
            if end >= next || j + 1 == cells {
                bounds.push(j + 1);
                next = end + CHUNK;
            }
        }
        let mut indices = vec![0u32; n * k];
        let rows = RowWriter::new(&mut indices, k);
        bounds.par_windows(2).for_each_init(
            || Scratch::new(k),
            |scratch, w| {
                self.nearest_cells(w[0]..w[1], k, &rows, scratch);
                progress.advance(u64::from(self.cell_start[w[1]] - self.cell_start[w[0]]));
            },
        );
        Neighbours::fixed(indices, n, k)
    }

    /// The rows of the points of cells `range`, through `rows`.
    fn nearest_cells(
        &self,
        range: Range<usize>,
        k: usize,
        rows: &RowWriter,
        scratch: &mut Scratch<D>,
    ) {
        let mut guess = f64::INFINITY;
        let mut col = self
            .col_start
            .partition_point(|&s| s as usize <= range.start)
            - 1;
        for j in range {
            while self.col_start[col + 1] as usize <= j {
                col += 1;
            }
            let c = self.cell_coords(col, self.cell_z[j]);
            let own = self.cell_start[j] as usize..self.cell_start[j + 1] as usize;
            self.gather_block(col, j, &c, scratch);
            let Scratch {
                cand,
                cand_id,
                d2,
                pass,
                best,
            } = scratch;
            let nc = cand_id.len();
            d2.resize(nc, 0.0);
            for s in own.clone() {
                let p: [f64; D] = std::array::from_fn(|a| self.coords[a][s]);
                let me = s - own.start;
                for (d, &x) in d2.iter_mut().zip(&cand[0]) {
                    let t = x - p[0];
                    *d = t * t;
                }
                for a in 1..D {
                    for (d, &x) in d2.iter_mut().zip(&cand[a]) {
                        let t = x - p[a];
                        *d += t * t;
                    }
                }
                // The point itself is put first by `reset`, before any duplicate of it, so it
                // takes no part in the selection.
                d2[me] = f64::INFINITY;
                let t = threshold(d2, k - 1, guess);
                best.reset(self.ids[s]);
                if t.is_finite() && nc <= 1 << POSITION_BITS {
                    // Branch-free compaction: a data-dependent branch here mispredicts often.
                    pass.resize(nc, 0);
                    let mut m = 0;
                    for (position, &d) in d2.iter().enumerate() {
                        pass[m] = sort_key(d, position);
                        m += usize::from(d <= t);
                    }
                    let pass = &mut pass[..m];
                    pass.sort_unstable();
                    let exact = |key: u64| {
                        let position = key as usize & POSITION_MASK;
                        (d2[position], cand_id[position])
                    };
                    restore_exact_order(pass, exact);
                    best.fill_sorted(pass.iter().map(|&key| exact(key)));
                } else {
                    for (i, (&d, &id)) in d2.iter().zip(cand_id.iter()).enumerate() {
                        if i != me {
                            best.push(d, id);
                        }
                    }
                }
                if best.len == k {
                    guess = best.worst;
                }
                if !self.settled(&c, 1, &p, best.worst) {
                    self.widen(&c, &p, best);
                }
                // SAFETY: every point lies in exactly one cell (`ids` is a permutation) and the
                // tasks' cell ranges are disjoint, so row `ids[s]` has this one writer.
                unsafe {
                    rows.write(
                        self.ids[s] as usize,
                        best.items[..best.len].iter().map(|hit| hit.1),
                    );
                }
            }
        }
    }

    /// Copies the points of the 3^D block of cells around cell `j` (column `col`, coordinates
    /// `c`) into the scratch, those of cell `j` first.
    fn gather_block(&self, col: usize, j: usize, c: &[usize; D], scratch: &mut Scratch<D>) {
        for v in &mut scratch.cand {
            v.clear();
        }
        scratch.cand_id.clear();
        let mut take = |cells: Range<usize>| {
            if cells.is_empty() {
                return;
            }
            let from = self.cell_start[cells.start] as usize;
            let to = self.cell_start[cells.end] as usize;
            for (v, src) in scratch.cand.iter_mut().zip(&self.coords) {
                v.extend_from_slice(&src[from..to]);
            }
            scratch.cand_id.extend_from_slice(&self.ids[from..to]);
        };
        take(j..j + 1);
        let z = c[D - 1];
        let (z0, z1) = (z.saturating_sub(1), (z + 1).min(self.dims[D - 1] - 1));
        let lo_c: [usize; D] = std::array::from_fn(|a| c[a].saturating_sub(1));
        let hi_c: [usize; D] = std::array::from_fn(|a| (c[a] + 1).min(self.dims[a] - 1));
        let mut prefix = lo_c;
        loop {
            let other: usize = (0..D - 1).map(|a| prefix[a] * self.col_strides[a]).sum();
            let cells = self.cells_in(other, z0, z1);
            if other == col {
                take(cells.start..j);
                take(j + 1..cells.end);
            } else {
                take(cells);
            }
            if !odometer(&mut prefix, &lo_c, &hi_c) {
                break;
            }
        }
    }

    /// Continues the search of the point `p` of cell `c` shell by shell from shell 2, `best`
    /// holding the k best of the 3^D block, until no unexplored cell can hold a better point.
    fn widen(&self, c: &[usize; D], p: &[f64; D], best: &mut Best) {
        let max_shell = (0..D)
            .map(|a| c[a].max(self.dims[a] - 1 - c[a]))
            .max()
            .unwrap_or(0);
        let last = D - 1;
        let z = c[last];
        for shell in 2..=max_shell {
            let lo_c: [usize; D] = std::array::from_fn(|a| c[a].saturating_sub(shell));
            let hi_c: [usize; D] = std::array::from_fn(|a| (c[a] + shell).min(self.dims[a] - 1));
            let mut prefix = lo_c;
            loop {
                let on_shell = (0..last).any(|a| prefix[a].abs_diff(c[a]) == shell);
                let mut gap2 = 0.0;
                for a in 0..last {
                    gap2 += self.gap(a, prefix[a], p[a]).powi(2);
                }
                if gap2 <= best.worst {
                    let col: usize = (0..last).map(|a| prefix[a] * self.col_strides[a]).sum();
                    let runs = if on_shell {
                        [(lo_c[last], hi_c[last]), (1, 0)]
                    } else {
                        [
                            if z >= shell {
                                (z - shell, z - shell)
                            } else {
                                (1, 0)
                            },
                            if z + shell < self.dims[last] {
                                (z + shell, z + shell)
                            } else {
                                (1, 0)
                            },
                        ]
                    };
                    for (z0, z1) in runs {
                        if z0 > z1 {
                            continue;
                        }
                        for cell in self.cells_in(col, z0, z1) {
                            let g = self.gap(last, self.cell_z[cell] as usize, p[last]);
                            if gap2 + g * g > best.worst {
                                continue;
                            }
                            let from = self.cell_start[cell] as usize;
                            let to = self.cell_start[cell + 1] as usize;
                            for t in from..to {
                                let d2: f64 = self
                                    .coords
                                    .iter()
                                    .zip(p)
                                    .map(|(x, pa)| (x[t] - pa).powi(2))
                                    .sum();
                                best.push(d2, self.ids[t]);
                            }
                        }
                    }
                }
                if !odometer(&mut prefix, &lo_c, &hi_c) {
                    break;
                }
            }
            if self.settled(c, shell, p, best.worst) {
                break;
            }
        }
    }

    /// Distance along key axis `a` from coordinate `x` to the slab of cell coordinate `cell`
    /// (zero inside), shrunk by the rounding allowance.
    #[inline]
    fn gap(&self, a: usize, cell: usize, x: f64) -> f64 {
        let b0 = self.lo[a] + cell as f64 * self.h;
        ((b0 - x).max(x - b0 - self.h) * (1.0 - 1e-9) - self.tol).max(0.0)
    }
}

/// Bits of a [`sort_key`] that hold the candidate's position in the query's block.
const POSITION_BITS: u32 = 16;
const POSITION_MASK: usize = (1 << POSITION_BITS) - 1;

/// One integer that orders candidates by squared distance, the bits of a non-negative float
/// ordering like its value: the distance with its lowest [`POSITION_BITS`] mantissa bits
/// replaced by the candidate's `position` (below 2^16) in the block. Sorting a few dozen of these
/// with the standard library's small-slice sort beats inserting them one by one into the sorted
/// buffer (whose shifting loop mispredicts at every insertion), and 64-bit keys sort about twice
/// as fast as 128-bit (distance, index) keys. Distances within 2⁻³⁶ relative of each other may
/// come out of order; [`restore_exact_order`] puts them back.
#[inline]
fn sort_key(d2: f64, position: usize) -> u64 {
    (d2.to_bits() & !(POSITION_MASK as u64)) | position as u64
}

/// Sorts keys already sorted by their distance bits ([`sort_key`]) by the exact (squared
/// distance, index) of each, `exact(key)`: only runs of equal distance bits can be out of order,
/// and they are short (one key) but where points coincide or lie on a lattice, so each run of
/// two or more is sorted on its own.
#[inline]
fn restore_exact_order(keys: &mut [u64], exact: impl Fn(u64) -> (f64, u32)) {
    let same_bits = |a: u64, b: u64| (a ^ b) >> POSITION_BITS == 0;
    let mut start = 0;
    while start < keys.len() {
        let mut end = start + 1;
        while end < keys.len() && same_bits(keys[start], keys[end]) {
            end += 1;
        }
        if end - start > 1 {
            keys[start..end].sort_unstable_by(|&a, &b| {
                let ((da, ia), (db, ib)) = (exact(a), exact(b));
                da.total_cmp(&db).then(ia.cmp(&ib))
            });
        }
        start = end;
    }
}

/// A squared distance `t` with at least `k` of `d2` at or below it (infinite when no guess
/// gets there), close to the k-th smallest so that few candidates pass: the previous query's k-th
/// distance `guess`, rescaled by count (on a surface the count grows like the squared radius)
/// until enough pass. Only the candidates within `t` go through the sorted insertion, which is
/// what a query spends its time on.
#[inline]
fn threshold(d2: &[f64], k: usize, guess: f64) -> f64 {
    let mut t = guess;
    for _ in 0..3 {
        if !t.is_finite() {
            break;
        }
        let count = d2.iter().filter(|&&d| d <= t).count();
        if count >= k {
            return t;
        }
        t *= 1.25 * k as f64 / count.max(1) as f64;
    }
    f64::INFINITY
}

/// Steps `prefix` through the box `lo..=hi` over the first `D - 1` axes (the last is the run
/// axis); false once every prefix has been visited.
#[inline]
fn odometer<const D: usize>(prefix: &mut [usize; D], lo: &[usize; D], hi: &[usize; D]) -> bool {
    let mut a = D - 1;
    while a > 0 {
        a -= 1;
        if prefix[a] < hi[a] {
            prefix[a] += 1;
            return true;
        }
        prefix[a] = lo[a];
    }
    false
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

    /// After [`Best::reset`]: the first candidates of `sorted`, (squared distance, index)
    /// ascending.
    fn fill_sorted(&mut self, sorted: impl Iterator<Item = (f64, u32)>) {
        let k = self.items.len();
        let mut take = 0;
        for (slot, hit) in self.items[1..].iter_mut().zip(sorted) {
            *slot = hit;
            take += 1;
        }
        self.len = 1 + take;
        if self.len == k {
            self.worst = self.items[k - 1].0;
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

    #[test]
    fn key_sort_packs_keys_or_falls_back_to_pairs_alike() {
        let mut rng = SplitMix64(5);
        let pts: Vec<[f64; 3]> = (0..500)
            .map(|_| [rng.unit(), rng.unit(), rng.unit()])
            .collect();
        let key = |p: &[f64; 3]| (p[0] * 7.0) as u64 * 100 + (p[1] * 7.0) as u64;
        // 49 cells pack with the index; 2⁶⁴ cells leave no bits for it.
        let packed = sort_by_key(&pts, 700, key);
        let pairs = sort_by_key(&pts, u64::MAX, key);
        assert_eq!(packed, pairs);
        let mut want: Vec<(u64, u32)> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| (key(p), i as u32))
            .collect();
        want.sort();
        let (keys, ids): (Vec<u64>, Vec<u32>) = want.into_iter().unzip();
        assert_eq!(packed, (keys, ids));
    }

    #[test]
    fn keys_equal_in_their_distance_bits_are_put_in_exact_order() {
        // Distances one ulp apart, and equal distances, share their sort-key bits; the
        // position in the block (the low bits) then orders them wrongly.
        let d = 0.75f64;
        let up = f64::from_bits(d.to_bits() + 1);
        let d2 = [up, d, 2.0, d, up];
        let ids = [4u32, 9, 1, 3, 2];
        let mut keys: Vec<u64> = d2
            .iter()
            .enumerate()
            .map(|(p, &x)| sort_key(x, p))
            .collect();
        keys.sort_unstable();
        let exact = |key: u64| {
            let p = key as usize & POSITION_MASK;
            (d2[p], ids[p])
        };
        restore_exact_order(&mut keys, exact);
        let got: Vec<u32> = keys.iter().map(|&k| exact(k).1).collect();
        assert_eq!(got, [3, 9, 2, 4, 1]);
    }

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
        check_exact_sized(flat, dim, k, DEFAULT_SIZING_K, expect_grid);
    }

    /// [`check_exact`] on a grid sized for `sizing_k` neighbours: a small one sends most
    /// queries past their cell's block, a large one makes blocks hold many candidates.
    fn check_exact_sized(flat: Vec<f64>, dim: u8, k: usize, sizing_k: usize, expect_grid: bool) {
        let cloud = PointCloud::from_flat(dim, flat).unwrap();
        let index = NeighbourIndex::build_for(&cloud, sizing_k).unwrap();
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
    fn grid_rows_are_exact_on_clustered_anisotropic_and_duplicated_clouds() {
        let mut rng = SplitMix64(23);
        // Two blobs of very different density in a sparse background, queried on grids sized
        // for fewer, as many and more neighbours than asked for.
        let mut clustered = Vec::new();
        for _ in 0..1500 {
            clustered.extend([rng.unit(), rng.unit(), rng.unit()].map(|v| 0.3 + 0.2 * v));
        }
        for _ in 0..400 {
            clustered.extend([rng.unit(), rng.unit(), rng.unit()].map(|v| 0.6 + 0.3 * v));
        }
        for _ in 0..300 {
            clustered.extend([rng.unit(), rng.unit(), rng.unit()]);
        }
        for sizing in [2, 20, 60] {
            check_exact_sized(clustered.clone(), 3, 20, sizing, true);
        }
        // A thin needle: one axis 10⁴ times longer than the others.
        let needle: Vec<f64> = (0..800)
            .flat_map(|_| [100.0 * rng.unit(), 0.01 * rng.unit(), 0.01 * rng.unit()])
            .collect();
        check_exact_sized(needle, 3, 10, 10, true);
        // A lattice with every point three times: ties at zero and at every lattice distance.
        let tripled: Vec<f64> = (0..6 * 6 * 6)
            .flat_map(|i| {
                let p = [(i % 6) as f64, ((i / 6) % 6) as f64, (i / 36) as f64];
                [p, p, p].into_iter().flatten()
            })
            .collect();
        check_exact_sized(tripled.clone(), 3, 8, 8, true);
        check_exact_sized(tripled, 3, 30, 3, true);
        // A sphere sample with far outliers, whose searches run across many empty shells.
        let mut outliers: Vec<f64> = (0..2000)
            .flat_map(|_| {
                let v = Vec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
                let v = v / v.norm();
                [v.x, v.y, v.z]
            })
            .collect();
        outliers.extend_from_slice(&[3.0, 3.0, 3.0, -3.0, 0.0, 2.5, 0.0, -2.9, -2.9]);
        check_exact_sized(outliers, 3, 12, 12, true);
        // 2D, on a grid sized for far fewer neighbours than asked for.
        let plane: Vec<f64> = (0..1000).map(|_| rng.unit()).collect();
        check_exact_sized(plane, 2, 15, 2, true);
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
