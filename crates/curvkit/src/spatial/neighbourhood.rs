//! Which points count as a point's neighbourhood ([`Neighbourhood`]) and the lists a query
//! returns ([`Neighbours`]).

use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;

use crate::{Error, Result};

/// The most neighbours a neighbourhood may hold: `Nearest { k }` and `NearestWithin { k, .. }`
/// with a larger `k` are refused, and a `Radius` neighbourhood keeps its nearest
/// `MAX_NEIGHBOURS` points. The lists take 4 bytes per neighbour and point and every fit is
/// linear in them, so the bound is what keeps a typo (`-k 100000`, a radius the size of the
/// cloud) from asking for tens of gigabytes; it is the mesh fit's bound too
/// ([`MAX_FIT_VERTICES`](crate::curvature::mesh::MAX_FIT_VERTICES)), and ample for the widest
/// neighbourhood of a noisy scan (k = 500 in the noise tests).
pub const MAX_NEIGHBOURS: usize = 1024;

/// Which points count as the neighbourhood of a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Neighbourhood {
    /// The `k` nearest points, the point itself included.
    Nearest {
        /// Neighbours per point.
        k: usize,
    },
    /// Every point within `radius` (inclusive), the point itself included, at most the nearest
    /// [`MAX_NEIGHBOURS`].
    Radius {
        /// World units.
        radius: f64,
    },
    /// The `k` nearest points that lie within `radius`: adaptive where sampling is dense,
    /// bounded where it is sparse.
    NearestWithin {
        /// Neighbours per point at most.
        k: usize,
        /// World units.
        radius: f64,
    },
}

impl Default for Neighbourhood {
    /// `Nearest { k: 20 }`, the usual size for a quadratic jet (CGAL's examples and the issue's
    /// benchmark use it): about three times the six unknowns of a degree-2 fit.
    fn default() -> Self {
        Neighbourhood::Nearest { k: 20 }
    }
}

impl Neighbourhood {
    /// Checks the parameters: `1 ≤ k ≤ MAX_NEIGHBOURS`, `radius` finite and positive.
    pub fn validate(&self) -> Result<()> {
        let check_k = |k: usize| {
            if k == 0 {
                Err(Error::parameter("k", "must be at least 1"))
            } else if k > MAX_NEIGHBOURS {
                Err(Error::parameter(
                    "k",
                    format!("must be at most {MAX_NEIGHBOURS}, got {k}"),
                ))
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

    /// The most neighbours a list of this neighbourhood holds.
    pub fn max_len(&self) -> usize {
        match *self {
            Neighbourhood::Nearest { k } | Neighbourhood::NearestWithin { k, .. } => k,
            Neighbourhood::Radius { .. } => MAX_NEIGHBOURS,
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
    pub(super) fn fixed(indices: Vec<u32>, n: usize, k: usize) -> Self {
        debug_assert_eq!(indices.len(), n * k);
        Neighbours {
            rows: Rows::Fixed { len: n, k },
            indices,
        }
    }

    /// Rows of any length; `offsets` holds one more entry than there are rows.
    pub(super) fn compressed(offsets: Vec<usize>, indices: Vec<u32>) -> Self {
        Neighbours {
            rows: Rows::Compressed(offsets),
            indices,
        }
    }

    /// The length of every row, when all rows have one length by construction (a k-nearest
    /// query).
    pub(super) fn fixed_width(&self) -> Option<usize> {
        match self.rows {
            Rows::Fixed { k, .. } => Some(k),
            Rows::Compressed(_) => None,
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

/// The point-ordered `k`-wide rows of a k-nearest query, written by parallel tasks whose points
/// are not a contiguous range (the grid's cells, chunks of the tree's Morton order): each row
/// goes straight to its place instead of through a copy in query order (80 MB for 1M points and
/// k = 20) and a permutation pass. Relaxed stores are enough: tasks write disjoint rows, and the
/// end of the parallel loop orders every store before [`FixedRows::into_neighbours`] reads them.
pub(super) struct FixedRows {
    slots: Vec<AtomicU32>,
    len: usize,
    k: usize,
}

impl FixedRows {
    /// `len` rows of `k` zeros, first touched in parallel.
    pub(super) fn new(len: usize, k: usize) -> Self {
        let slots = (0..len * k)
            .into_par_iter()
            .map(|_| AtomicU32::new(0))
            .collect();
        FixedRows { slots, len, k }
    }

    /// Row `point` from `values` (at most `k` of them; the rest of the row keeps its zeros).
    /// Every row must come from one task only, or the lists mix.
    #[inline]
    pub(super) fn put(&self, point: usize, values: impl Iterator<Item = u32>) {
        let row = &self.slots[point * self.k..(point + 1) * self.k];
        let mut written = 0;
        for (slot, value) in row.iter().zip(values) {
            slot.store(value, Ordering::Relaxed);
            written += 1;
        }
        debug_assert_eq!(written, self.k, "row {point} is short");
    }

    /// The lists, converted in place.
    pub(super) fn into_neighbours(self) -> Neighbours {
        let indices = self.slots.into_iter().map(AtomicU32::into_inner).collect();
        Neighbours::fixed(indices, self.len, self.k)
    }
}
