//! The sparse uniform cell grid that answers the k-nearest queries of all points of a cloud.

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use super::CHUNK;
use super::key_sort::sort_by_key;
use super::neighbourhood::{FixedRows, Neighbours};
use crate::Progress;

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
pub(super) struct Grid<const D: usize> {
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
    pub(super) fn build(pts: &[[f64; D]], k: usize) -> Option<Self> {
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
    pub(super) fn nearest_all(&self, k: usize, progress: &dyn Progress) -> Neighbours {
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
        let rows = FixedRows::new(n, k);
        bounds.par_windows(2).for_each_init(
            || Scratch::new(k),
            |scratch, w| {
                // A cancelled query's rows are never read: `NeighbourIndex::query` returns
                // `Error::Cancelled` instead of them.
                if progress.cancelled() {
                    return;
                }
                self.nearest_cells(w[0]..w[1], k, &rows, scratch);
                progress.advance(u64::from(self.cell_start[w[1]] - self.cell_start[w[0]]));
            },
        );
        rows.into_neighbours()
    }

    /// The rows of the points of cells `range`, through `rows`.
    fn nearest_cells(
        &self,
        range: Range<usize>,
        k: usize,
        rows: &FixedRows,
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
                // Every point lies in exactly one cell (`ids` is a permutation) and the tasks'
                // cell ranges are disjoint: row `ids[s]` has this one writer.
                rows.put(
                    self.ids[s] as usize,
                    best.items[..best.len].iter().map(|hit| hit.1),
                );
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
}
