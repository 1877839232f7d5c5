//! [`NeighbourIndex`]: the search structures over a cloud's points, built once, queried for any
//! [`Neighbourhood`].

use std::sync::OnceLock;

use kiddo::ImmutableKdTree;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

use super::grid::Grid;
use super::neighbourhood::{MAX_NEIGHBOURS, Neighbourhood, Neighbours};
use super::tree::query_all;
use crate::surface::point_cloud::PointCloud;
use crate::{Error, Progress, Result};

/// The neighbour count the grid of [`NeighbourIndex::build`] is sized for (the default
/// [`Neighbourhood`]); other counts stay exact, only slower.
const DEFAULT_SIZING_K: usize = 20;

/// The points of one dimension with their search structures.
struct Inner<const D: usize> {
    /// The indexed points: all of them, or those [`Crowd`] keeps.
    pts: Vec<[f64; D]>,
    /// Answers `Nearest` queries where it fits the data.
    grid: Option<Grid<D>>,
    /// Built on first use: radius queries, and k-nearest queries where there is no grid.
    tree: OnceLock<ImmutableKdTree<f64, D>>,
    /// Present where more than [`MAX_NEIGHBOURS`] points share one position.
    crowd: Option<Crowd>,
}

/// Coincident points beyond the first [`MAX_NEIGHBOURS`] copies of a position, left out of the
/// search structures. No neighbourhood holds more than `MAX_NEIGHBOURS` points and distance ties
/// go to the lower index, so the first copies answer every query exactly as all of them would;
/// and a left-out copy's neighbours are itself and the first copies. Without this, 200k
/// identical points made every k-d tree query visit every point (no branch can be pruned at
/// distance 0): quadratic time.
struct Crowd {
    /// The original index of every indexed point, ascending.
    kept: Vec<u32>,
    /// Per original point: its index among the kept points, or, for a left-out copy, the index
    /// of the first copy of its position with [`LEFT_OUT`] set.
    place: Vec<u32>,
}

/// Marks a left-out copy in [`Crowd::place`].
const LEFT_OUT: u32 = 1 << 31;

impl Crowd {
    /// The crowd of `pts`, or `None` where no position has more than [`MAX_NEIGHBOURS`] copies.
    fn find<const D: usize>(pts: &[[f64; D]]) -> Option<Crowd> {
        if pts.len() <= MAX_NEIGHBOURS || pts.len() >= LEFT_OUT as usize {
            return None;
        }
        // +0.0 and −0.0 are the same position.
        let key = |p: &[f64; D]| p.map(|c| (c + 0.0).to_bits());
        let mut copies: FxHashMap<[u64; D], (usize, u32)> = FxHashMap::default();
        let mut kept = Vec::with_capacity(pts.len());
        let mut place = Vec::with_capacity(pts.len());
        for (i, p) in pts.iter().enumerate() {
            let (count, first) = copies.entry(key(p)).or_insert((0, kept.len() as u32));
            *count += 1;
            if *count > MAX_NEIGHBOURS {
                place.push(*first | LEFT_OUT);
            } else {
                place.push(kept.len() as u32);
                kept.push(i as u32);
            }
        }
        (kept.len() < pts.len()).then_some(Crowd { kept, place })
    }

    /// The lists of every original point from the lists of the kept points.
    fn expand(&self, kept_lists: &Neighbours) -> Neighbours {
        let original = |r: &u32| self.kept[*r as usize];
        let mut offsets = Vec::with_capacity(self.place.len() + 1);
        let mut indices = Vec::with_capacity(self.place.len() * kept_lists.max_len());
        offsets.push(0);
        for (i, &place) in self.place.iter().enumerate() {
            if place & LEFT_OUT == 0 {
                indices.extend(kept_lists.of(place as usize).iter().map(original));
            } else {
                // The first copy's list starts with itself and the next copies, by index.
                let first = kept_lists.of((place & !LEFT_OUT) as usize);
                indices.push(i as u32);
                indices.extend(first[..first.len() - 1].iter().map(original));
            }
            offsets.push(indices.len());
        }
        match kept_lists.fixed_width() {
            Some(k) => Neighbours::fixed(indices, self.place.len(), k),
            None => Neighbours::compressed(offsets, indices),
        }
    }
}

impl<const D: usize> Inner<D> {
    fn new(pts: Vec<[f64; D]>, k: usize) -> Self {
        let grid = Grid::build(&pts, k);
        // A grid bounds the points per cell, so only clouds without one can hold a crowd.
        let crowd = if grid.is_none() {
            Crowd::find(&pts)
        } else {
            None
        };
        let Some(crowd) = crowd else {
            return Inner {
                pts,
                grid,
                tree: OnceLock::new(),
                crowd: None,
            };
        };
        let pts: Vec<[f64; D]> = crowd.kept.iter().map(|&i| pts[i as usize]).collect();
        Inner {
            grid: Grid::build(&pts, k),
            pts,
            tree: OnceLock::new(),
            crowd: Some(crowd),
        }
    }

    /// Number of points, those left out of the search structures included.
    fn len(&self) -> usize {
        self.crowd
            .as_ref()
            .map_or(self.pts.len(), |c| c.place.len())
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
        let lists = match (*hood, &self.grid) {
            (Neighbourhood::Nearest { k }, Some(grid)) => grid.nearest_all(k, progress),
            _ => query_all(self.tree()?, &self.pts, hood, progress),
        };
        Ok(match &self.crowd {
            Some(crowd) => crowd.expand(&lists),
            None => lists,
        })
    }
}

enum Index {
    Plane(Inner<2>),
    Space(Inner<3>),
}

/// The search structures over a cloud's points, built once and queried for any
/// [`Neighbourhood`]: a sparse uniform cell grid for k-nearest queries (see the
/// [module docs](crate::spatial)), a k-d tree for radius queries and for data a grid does not fit.
pub struct NeighbourIndex {
    index: Index,
}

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
            Index::Plane(i) => i.len(),
            Index::Space(i) => i.len(),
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
        crate::progress::checkpoint(progress)?;
        result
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

    /// Clouds for the grid-versus-tree property: uniform, on a lattice (many equal distances), or
    /// with every point repeated (ties at zero), in 2D or 3D.
    fn random_points(dim: usize, n: usize, seed: u64, kind: u8) -> Vec<Vec<f64>> {
        let mut rng = SplitMix64(seed);
        let mut pts: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..dim).map(|_| rng.unit()).collect())
            .collect();
        match kind {
            1 => pts
                .iter_mut()
                .flatten()
                .for_each(|c| *c = (*c * 5.0).floor()),
            2 => pts = pts.iter().flat_map(|p| [p.clone(), p.clone()]).collect(),
            _ => {}
        }
        pts
    }

    fn grid_against_tree<const D: usize>(pts: &[Vec<f64>], k: usize) {
        let pts: Vec<[f64; D]> = pts.iter().map(|p| std::array::from_fn(|a| p[a])).collect();
        let Some(grid) = Grid::build(&pts, k) else {
            return;
        };
        let from_grid = grid.nearest_all(k, &NoProgress);
        let tree = ImmutableKdTree::new_from_slice(&pts).unwrap();
        let from_tree = query_all(&tree, &pts, &Neighbourhood::Nearest { k }, &NoProgress);
        let distance = |i: usize, j: u32| -> f64 {
            (0..D)
                .map(|a| (pts[j as usize][a] - pts[i][a]).powi(2))
                .sum::<f64>()
        };
        for i in 0..pts.len() {
            let (g, t) = (from_grid.of(i), from_tree.of(i));
            assert_eq!(g.len(), t.len(), "point {i}");
            let gd: Vec<f64> = g.iter().map(|&j| distance(i, j)).collect();
            let td: Vec<f64> = t.iter().map(|&j| distance(i, j)).collect();
            assert_eq!(gd, td, "point {i}: same distances");
            // The grid breaks ties by index: its row is the brute-force order.
            let mut brute: Vec<(f64, u32)> = (0..pts.len() as u32)
                .filter(|&j| j as usize != i)
                .map(|j| (distance(i, j), j))
                .collect();
            brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let want: Vec<u32> = std::iter::once(i as u32)
                .chain(brute.iter().map(|h| h.1))
                .take(g.len())
                .collect();
            assert_eq!(g, &want[..], "point {i}: ties by index");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(48))]
        #[test]
        fn grid_rows_equal_the_tree_rows(
            dim in 2usize..=3,
            n in 20usize..300,
            k in 1usize..30,
            seed: u64,
            kind in 0u8..3,
        ) {
            let pts = random_points(dim, n, seed, kind);
            if dim == 2 {
                grid_against_tree::<2>(&pts, k.min(pts.len()));
            } else {
                grid_against_tree::<3>(&pts, k.min(pts.len()));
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
