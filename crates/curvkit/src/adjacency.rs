//! How the samples of a [`CurvatureField`](crate::CurvatureField) connect: what region growing,
//! smoothing and the normal-angle detector need, handed over by the estimator that already knew
//! it, so that nothing downstream recomputes a neighbourhood.
//!
//! Each representation keeps its own natural form ([`SampleAdjacency`]): the integer grid index
//! of every level-set sample, the triangles of a mesh, the neighbour lists of a point cloud.
//! [`SampleAdjacency::graph`] turns any of them into one symmetric [`SampleGraph`].

use std::sync::Arc;

use rayon::prelude::*;

use crate::Vec3;
use crate::spatial::Neighbours;

/// Where a level set's grid lies in the world: grid index `(i, j, k)` is the point
/// `origin + (i, j, k)·spacing`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridFrame {
    /// World position of grid index `(0, 0, 0)` (`z = 0` in 2D).
    pub origin: Vec3,
    /// The grid spacing Δx, in world units.
    pub spacing: f64,
}

impl Default for GridFrame {
    fn default() -> Self {
        GridFrame {
            origin: Vec3::zeros(),
            spacing: 1.0,
        }
    }
}

/// The samples of a level set as grid points: every sample's integer index and the frame that
/// places the indices in the world.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GridSamples {
    /// Where the grid lies.
    pub frame: GridFrame,
    /// The grid index `(i, j, k)` of every sample (`k = 0` in 2D).
    pub indices: Vec<[i64; 3]>,
}

/// How many runs of items [`SampleAdjacency::spacing`] takes its median over, at most.
pub const SPACING_RUNS: usize = 256;
/// How many consecutive triangles or points a run of [`SampleAdjacency::spacing`] holds.
pub const SPACING_RUN: usize = 64;

/// The item numbers of at most [`SPACING_RUNS`] evenly spaced runs of [`SPACING_RUN`]
/// consecutive items out of `n` (all of them when `n` is small).
fn sampled_runs(n: usize) -> impl Iterator<Item = usize> {
    let (runs, step, run) = if n <= SPACING_RUNS * SPACING_RUN {
        (1, 0, n)
    } else {
        (SPACING_RUNS, n / SPACING_RUNS, SPACING_RUN)
    };
    (0..runs).flat_map(move |r| r * step..r * step + run)
}

/// How the samples of a field connect, in the form the estimator had.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum SampleAdjacency {
    /// Unknown: the field was assembled by hand or read from a file without connectivity.
    #[default]
    None,
    /// Level sets: the integer grid index `(i, j, k)` of every sample (`k = 0` in 2D), at
    /// `origin + (i, j, k)·Δx`. Samples are neighbours when their indices differ by at most one
    /// in every axis.
    Grid(GridSamples),
    /// Meshes: the triangles, over sample indices (the samples are the mesh's vertices).
    /// Samples are neighbours when they share an edge. Shared with the
    /// [`TriMesh`](crate::surface::mesh::TriMesh) the field came from, so estimating a mesh does
    /// not copy its faces.
    Triangles(Arc<Vec<[u32; 3]>>),
    /// Point clouds: each sample's neighbour list, itself first, nearest first, as the
    /// estimator queried it. Samples are neighbours when either lists the other.
    Neighbours(Neighbours),
}

impl SampleAdjacency {
    /// The symmetric neighbour graph over `len` samples (without self-loops), or `None` when the
    /// adjacency is unknown. Entries that name a sample at or beyond `len` are ignored.
    pub fn graph(&self, len: usize) -> Option<SampleGraph> {
        self.subgraph(len, None)
    }

    /// The graph among the samples `selected` marks (all when `None`): the edges of
    /// [`SampleAdjacency::graph`] whose two ends are both selected, over the same `len` sample
    /// numbers (unselected samples have no neighbours). Region growing needs only the flagged
    /// few percent of a field; this costs in proportion to them, not to the field.
    pub fn subgraph(&self, len: usize, selected: Option<&[bool]>) -> Option<SampleGraph> {
        let keep = |i: u32| selected.is_none_or(|s| s.get(i as usize).copied().unwrap_or(false));
        let mut edges = match self {
            SampleAdjacency::None => return None,
            SampleAdjacency::Grid(grid) => {
                let indices = &grid.indices[..grid.indices.len().min(len)];
                return Some(SampleGraph::from_directed_edges(
                    len,
                    grid_edges(indices, selected),
                ));
            }
            SampleAdjacency::Triangles(triangles) => match selected {
                // only the triangles with two selected corners hold a selected edge
                Some(_) => {
                    let touched: Vec<[u32; 3]> = triangles
                        .par_iter()
                        .filter(|t| t.iter().filter(|&&v| keep(v)).count() >= 2)
                        .copied()
                        .collect();
                    triangle_edges(&touched)
                }
                None => triangle_edges(triangles),
            },
            SampleAdjacency::Neighbours(lists) => list_edges(lists, selected),
        };
        if selected.is_some() {
            edges.retain(|&(a, b)| keep(a) && keep(b));
        }
        Some(SampleGraph::from_directed_edges(len, edges))
    }

    /// The typical distance between neighbouring samples, the Δx of resolution-relative
    /// thresholds and of refinement levels: the grid spacing of a level set, the median edge
    /// length of a mesh, the median distance from a point to its nearest neighbour in a cloud.
    /// `None` when the adjacency is unknown or gives no positive distance. `positions` are the
    /// field's sample positions (for meshes and clouds the vertices and points themselves).
    ///
    /// Large meshes and clouds take the median over [`SPACING_RUNS`] evenly spaced runs of
    /// [`SPACING_RUN`] consecutive triangles or points: a typical length needs no more, and
    /// consecutive items touch memory that lies together, where a plain stride misses the
    /// cache on every item.
    pub fn spacing(&self, positions: &[Vec3]) -> Option<f64> {
        let point = |i: u32| positions.get(i as usize);
        let mut lengths: Vec<f64> = match self {
            SampleAdjacency::None => return None,
            SampleAdjacency::Grid(grid) => return Some(grid.frame.spacing),
            SampleAdjacency::Triangles(triangles) => sampled_runs(triangles.len())
                .flat_map(|t| {
                    let [a, b, c] = triangles[t];
                    [(a, b), (b, c), (c, a)]
                })
                .filter_map(|(a, b)| Some((point(a)? - point(b)?).norm()))
                .collect(),
            SampleAdjacency::Neighbours(lists) => sampled_runs(lists.len())
                .filter_map(|i| {
                    let list = lists.of(i);
                    let nearest = list.iter().find(|&&j| j as usize != i)?;
                    Some((positions.get(i)? - point(*nearest)?).norm())
                })
                .collect(),
        };
        lengths.retain(|l| l.is_finite() && *l > 0.0);
        if lengths.is_empty() {
            return None;
        }
        let middle = lengths.len() / 2;
        let (_, median, _) = lengths.select_nth_unstable_by(middle, f64::total_cmp);
        Some(*median)
    }

    /// The grid samples, when the field came from a level set.
    pub fn grid(&self) -> Option<&GridSamples> {
        match self {
            SampleAdjacency::Grid(grid) => Some(grid),
            _ => None,
        }
    }

    /// The triangles, when the samples are the vertices of a mesh: what the writers put out as
    /// faces.
    pub fn triangles(&self) -> Option<&[[u32; 3]]> {
        match self {
            SampleAdjacency::Triangles(triangles) => Some(triangles),
            _ => None,
        }
    }
}

/// A symmetric graph over the samples of a field in compressed rows: the neighbours of sample
/// `i` are [`SampleGraph::of`]`(i)`, sorted, without `i` itself.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SampleGraph {
    offsets: Vec<usize>,
    targets: Vec<u32>,
}

impl SampleGraph {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when the graph has no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of sample `i`, in increasing order. Panics when `i` is out of range.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.targets[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Number of edges, each counted once.
    pub fn edge_count(&self) -> usize {
        self.targets.len() / 2
    }

    /// Builds the rows from directed edges `(from, to)`: both directions are added, duplicates,
    /// self-loops and ends at or beyond `len` dropped.
    fn from_directed_edges(len: usize, mut edges: Vec<(u32, u32)>) -> SampleGraph {
        let mirrored: Vec<(u32, u32)> = edges.par_iter().map(|&(a, b)| (b, a)).collect();
        edges.extend(mirrored);
        edges.retain(|&(a, b)| a != b && (a as usize) < len && (b as usize) < len);
        edges.par_sort_unstable();
        edges.dedup();
        let mut offsets = vec![0usize; len + 1];
        for &(a, _) in &edges {
            offsets[a as usize + 1] += 1;
        }
        for i in 0..len {
            offsets[i + 1] += offsets[i];
        }
        let targets = edges.into_par_iter().map(|(_, b)| b).collect();
        SampleGraph { offsets, targets }
    }
}

fn triangle_edges(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    triangles
        .par_iter()
        .flat_map_iter(|&[a, b, c]| [(a, b), (b, c), (c, a)])
        .collect()
}

/// The listed pairs, from the selected samples only when `selected` is given (the graph adds the
/// other direction, so a pair between two selected samples is found from either).
fn list_edges(lists: &Neighbours, selected: Option<&[bool]>) -> Vec<(u32, u32)> {
    (0..lists.len())
        .into_par_iter()
        .filter(|&i| selected.is_none_or(|s| s.get(i).copied().unwrap_or(false)))
        .flat_map_iter(|i| lists.of(i).iter().map(move |&j| (i as u32, j)))
        .collect()
}

/// Edges between samples whose grid indices differ by at most one in every axis. The indices are
/// sorted once; for each of the 13 "forward" offsets `d` of the 26 (the graph adds the other
/// direction) the sorted keys shifted by `d` keep their order, so the neighbours are found by one
/// linear merge of the sorted list with itself: each parallel chunk binary-searches its start
/// once and then walks. With `selected`, only the selected samples are sorted and merged.
///
/// Where the indices span fewer than 2²¹ − 2 values per axis (any grid that fits in memory), they
/// are packed into one `u64` key, `(x, y, z)` relative to the lowest index less one, 21 bits
/// each, so that sorting and merging compare one word; a shift by `d` is then the addition of a
/// constant, and the margin of one keeps every shifted key in range.
fn grid_edges(indices: &[[i64; 3]], selected: Option<&[bool]>) -> Vec<(u32, u32)> {
    let chosen = |i: usize| selected.is_none_or(|s| s.get(i).copied().unwrap_or(false));
    let forward: Vec<[i64; 3]> = (-1..=1)
        .flat_map(|dx| (-1..=1).flat_map(move |dy| (-1..=1).map(move |dz| [dx, dy, dz])))
        .filter(|&d| d > [0, 0, 0])
        .collect();
    let (lower, upper) = indices
        .par_iter()
        .enumerate()
        .filter(|&(i, _)| chosen(i))
        .map(|(_, &ijk)| (ijk, ijk))
        .reduce(
            || ([i64::MAX; 3], [i64::MIN; 3]),
            |(lo, hi), (a, b)| {
                (
                    [0, 1, 2].map(|k| lo[k].min(a[k])),
                    [0, 1, 2].map(|k| hi[k].max(b[k])),
                )
            },
        );
    const BITS: u32 = 21;
    let fits = (0..3).all(|k| (upper[k] as i128 - lower[k] as i128) < (1i128 << BITS) - 2);
    if !fits {
        return merge_edges(
            indices,
            &chosen,
            &forward,
            Some,
            |[x, y, z], [dx, dy, dz]| {
                Some([x.checked_add(dx)?, y.checked_add(dy)?, z.checked_add(dz)?])
            },
        );
    }
    let pack = move |ijk: [i64; 3]| -> Option<u64> {
        let p = |k: usize| (ijk[k] - lower[k] + 1) as u64;
        Some((p(0) << (2 * BITS)) | (p(1) << BITS) | p(2))
    };
    merge_edges(indices, &chosen, &forward, pack, |key, [dx, dy, dz]| {
        let shift = (dx << (2 * BITS)) + (dy << BITS) + dz;
        Some(key.wrapping_add(shift as u64))
    })
}

/// [`grid_edges`] over keys made by `key` (order-preserving) and shifted by `shift`, which
/// returns `None` where a shifted key cannot exist.
fn merge_edges<K, C, M, S>(
    indices: &[[i64; 3]],
    chosen: &C,
    forward: &[[i64; 3]],
    key: M,
    shift: S,
) -> Vec<(u32, u32)>
where
    K: Ord + Copy + Send + Sync,
    C: Fn(usize) -> bool + Sync,
    M: Fn([i64; 3]) -> Option<K> + Sync,
    S: Fn(K, [i64; 3]) -> Option<K> + Sync,
{
    let mut sorted: Vec<(K, u32)> = indices
        .par_iter()
        .enumerate()
        .filter(|&(i, _)| chosen(i))
        .filter_map(|(i, &ijk)| Some((key(ijk)?, i as u32)))
        .collect();
    sorted.par_sort_unstable();
    const CHUNK: usize = 4096;
    let sorted = &sorted;
    let shift = &shift;
    sorted
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            forward.iter().flat_map(move |&d| {
                // a key that overflows has no neighbour at this offset and is skipped; the
                // others keep their order, so one pointer walks forward through the list
                let first = chunk.iter().find_map(|&(k, _)| shift(k, d));
                let mut at = first.map_or(sorted.len(), |first| {
                    sorted.partition_point(|(k, _)| *k < first)
                });
                chunk.iter().filter_map(move |&(k, i)| {
                    let target = shift(k, d)?;
                    while at < sorted.len() && sorted[at].0 < target {
                        at += 1;
                    }
                    (at < sorted.len() && sorted[at].0 == target).then(|| (i, sorted[at].1))
                })
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_adjacency(indices: Vec<[i64; 3]>) -> SampleAdjacency {
        SampleAdjacency::Grid(GridSamples {
            frame: GridFrame::default(),
            indices,
        })
    }

    #[test]
    fn triangles_give_their_edges_once_in_both_directions() {
        // two triangles sharing the edge 1–2, and a vertex 4 that no triangle uses
        let adjacency = SampleAdjacency::Triangles(vec![[0, 1, 2], [2, 1, 3]].into());
        let graph = adjacency.graph(5).unwrap();
        assert_eq!(graph.len(), 5);
        assert_eq!(graph.of(0), [1, 2]);
        assert_eq!(graph.of(1), [0, 2, 3]);
        assert_eq!(graph.of(2), [0, 1, 3]);
        assert_eq!(graph.of(3), [1, 2]);
        assert!(graph.of(4).is_empty());
        assert_eq!(graph.edge_count(), 5);
    }

    #[test]
    fn grid_neighbours_are_the_samples_within_one_index_in_every_axis() {
        // a 3 × 3 patch of a plane z = 0 plus one sample two layers up
        let mut indices: Vec<[i64; 3]> = (0..9).map(|i| [i % 3, i / 3, 0]).collect();
        indices.push([1, 1, 2]);
        let graph = grid_adjacency(indices.clone())
            .graph(indices.len())
            .unwrap();
        assert_eq!(graph.of(4).len(), 8, "the centre touches the whole ring");
        assert_eq!(graph.of(0), [1, 3, 4]);
        assert!(graph.of(9).is_empty(), "two layers apart is not adjacent");
        for i in 0..graph.len() {
            for &j in graph.of(i) {
                assert!(graph.of(j as usize).contains(&(i as u32)));
                let (a, b) = (indices[i], indices[j as usize]);
                assert!((0..3).all(|axis| (a[axis] - b[axis]).abs() <= 1));
            }
        }
    }

    #[test]
    fn grid_neighbours_match_a_brute_force_search() {
        // about two thirds of the points of a 20³ box, in scrambled order, over several merge
        // chunks, near the origin, near the ends of the index range, and split in two halves
        // 2⁴⁰ apart (too far apart to pack the keys)
        let mut state = 0x853c_49e6_748f_ea9b_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for (base, split) in [
            ([-3, 0, 5], 0),
            ([i64::MAX - 19, i64::MIN, 0], 0),
            ([0; 3], 1 << 40),
        ] {
            let mut indices: Vec<(u64, [i64; 3])> = (0..8000)
                .map(|v| (next(), [v % 20, v / 20 % 20, v / 400]))
                .filter(|(r, _)| r % 3 != 0)
                .map(|(r, ijk)| (r, [0, 1, 2].map(|a| base[a] + ijk[a])))
                .map(|(r, [x, y, z])| (r, [x + split * (y % 2), y, z]))
                .collect();
            indices.sort_unstable();
            let indices: Vec<[i64; 3]> = indices.into_iter().map(|(_, ijk)| ijk).collect();
            let selected: Vec<bool> = (0..indices.len()).map(|i| i % 7 != 3).collect();
            let graph = grid_adjacency(indices.clone())
                .subgraph(indices.len(), Some(&selected))
                .unwrap();
            for i in (0..indices.len()).step_by(97) {
                let expected: Vec<u32> = (0..indices.len())
                    .filter(|&j| j != i && selected[i] && selected[j])
                    .filter(|&j| (0..3).all(|a| indices[i][a].abs_diff(indices[j][a]) <= 1))
                    .map(|j| j as u32)
                    .collect();
                assert_eq!(graph.of(i), expected, "sample {i}");
            }
        }
    }

    #[test]
    fn extreme_grid_indices_do_not_overflow() {
        let indices = vec![[i64::MAX, i64::MAX, 0], [i64::MAX - 1, i64::MAX, 0]];
        let graph = grid_adjacency(indices).graph(2).unwrap();
        assert_eq!(graph.of(0), [1]);
        assert_eq!(graph.of(1), [0]);
    }

    #[test]
    fn unknown_adjacency_has_no_graph_and_out_of_range_entries_are_ignored() {
        assert!(SampleAdjacency::None.graph(3).is_none());
        let graph = SampleAdjacency::Triangles(vec![[0, 1, 7]].into())
            .graph(2)
            .unwrap();
        assert_eq!(graph.of(0), [1]);
        assert_eq!(graph.edge_count(), 1);
    }

    #[test]
    fn a_subgraph_keeps_the_edges_between_selected_samples_only() {
        // a row of five grid points; samples 0, 1 and 3, 4 selected: two pieces
        let indices: Vec<[i64; 3]> = (0..5).map(|i| [i, 0, 0]).collect();
        let selected = [true, true, false, true, true];
        for adjacency in [
            grid_adjacency(indices),
            SampleAdjacency::Triangles(vec![[0, 1, 2], [2, 3, 4]].into()),
        ] {
            let graph = adjacency.subgraph(5, Some(&selected)).unwrap();
            assert_eq!(graph.of(0), [1]);
            assert_eq!(graph.of(1), [0], "{adjacency:?}");
            assert!(graph.of(2).is_empty());
            assert_eq!(graph.of(3), [4]);
            assert_eq!(graph.edge_count(), 2);
        }
    }

    #[test]
    fn spacing_is_the_grid_step_or_the_median_edge() {
        let grid = SampleAdjacency::Grid(GridSamples {
            frame: GridFrame {
                origin: Vec3::zeros(),
                spacing: 0.25,
            },
            indices: vec![[0, 0, 0]],
        });
        assert_eq!(grid.spacing(&[Vec3::zeros()]), Some(0.25));
        // a right triangle with legs 1 and 2 and a second one sharing the long leg
        let positions = [
            Vec3::zeros(),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(-3.0, 0.0, 0.0),
        ];
        let mesh = SampleAdjacency::Triangles(vec![[0, 1, 2], [0, 2, 3]].into());
        // edges 1, √5, 2, 2 (shared, counted once per triangle), √13, 3: median of six is the 4th
        let spacing = mesh.spacing(&positions).unwrap();
        assert!((spacing - 5f64.sqrt()).abs() < 1e-12, "{spacing}");
        assert_eq!(SampleAdjacency::None.spacing(&positions), None);
    }
}
