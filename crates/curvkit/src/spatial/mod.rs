//! Neighbourhoods of every point of a cloud: k nearest, fixed radius, or k nearest within a
//! radius cap. Spatial search only, no curvature: the point-cloud estimators
//! ([`curvature::point_cloud`](crate::curvature::point_cloud)) query it, and a field's
//! [`SampleAdjacency::Neighbours`](crate::SampleAdjacency::Neighbours) carries its lists.
//!
//! k-nearest queries of all points run on a sparse uniform cell grid (points sorted into
//! occupied cells of about k/3 points, every cell's points queried together against the block of
//! cells around it, wider shells where that block does not settle a query; exact); radius
//! queries, and clouds a grid does not fit (all points in a few cells: identical points, a huge
//! box holding few points), use a k-d tree ([kiddo](https://docs.rs/kiddo) 6, immutable
//! Eytzinger layout, built in parallel on first need). [`NeighbourIndex`] keeps both so that
//! several neighbourhood sizes (multi-scale curvature, a smaller graph for orientation) reuse
//! one build. Queries run in parallel over fixed chunks of cells (grid) or points (tree) and
//! every row lands in its point's place, so the result does not depend on the number of
//! threads.
//!
//! Every neighbourhood contains the point itself (at distance 0) and is sorted by distance, so a
//! k-nearest list of size `k_max` holds every smaller k-nearest list as a prefix. Grid rows
//! break distance ties by point index. Grid queries allocate nothing per query; the tree's
//! k-nearest query returns a small vector, and radius queries stream into a per-chunk buffer
//! through kiddo's unsorted visitor.

mod grid;
mod index;
mod key_sort;
mod neighbourhood;
mod tree;

pub use index::NeighbourIndex;
pub use neighbourhood::{MAX_NEIGHBOURS, Neighbourhood, Neighbours};

/// Points per parallel task: large enough to amortise scheduling, small enough to balance.
const CHUNK: usize = 2048;
