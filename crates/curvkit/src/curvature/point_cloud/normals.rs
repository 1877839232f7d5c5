//! Normals of a point cloud: principal component analysis of each neighbourhood, then a
//! consistent orientation.
//!
//! PCA (Hoppe et al., "Surface reconstruction from unorganized points", SIGGRAPH 1992, §3.2;
//! thesis §2.1.1) takes the eigenvector of the smallest eigenvalue of the neighbourhood's
//! covariance. Its sign is arbitrary; [`Orientation`] chooses how to make it consistent.

use rayon::prelude::*;

use super::eigen::{sym2_smallest, sym3_eigenvalues, sym3_eigenvector};
use crate::spatial::Neighbours;
use crate::surface::point_cloud::Viewpoints;
use crate::{Error, Progress, Quality, Result, Vec3};

/// How PCA normals get a consistent sign.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    /// Leave the signs as PCA gives them (arbitrary per point).
    Unoriented,
    /// Flip each normal to agree with the normal given in the input cloud (scanner normals,
    /// a mesh's vertex normals). Errors when the cloud has none.
    AlignWithInput,
    /// Flip each normal to point toward a viewpoint (the scanner position for a single scan).
    TowardViewpoint(Vec3),
    /// Flip each normal to point toward the scanner that saw its point, from the cloud's
    /// [`Viewpoints`] (an E57 file's scans, each at its pose's translation). Errors when the
    /// cloud has none.
    TowardScanners,
    /// Propagate one sign over a minimum spanning tree of the neighbour graph weighted by
    /// `1 − |nᵢ·nⱼ|`, so that orientation crosses between nearly parallel normals first
    /// (Hoppe et al. 1992, §3.3). Each connected part then gets the sign that makes the flux
    /// Σ nᵢ·(pᵢ − c) about its own centroid c positive — outward on a closed surface, by the
    /// divergence theorem (the flux is 3 × the enclosed volume), and the convex side of a
    /// curved patch — whenever that flux is decisive (at least a fifth of Σ |nᵢ·(pᵢ − c)|).
    /// A vote over all points is what keeps a few far outliers, whose normals fit no surface,
    /// from deciding the sign of the whole part. Flat and saddle-like patches (flux ≈ 0) keep
    /// the sign of their seed: the point farthest from the cloud's centroid oriented away from
    /// it, or, when its normal is far from that direction, along the cloud's least-spread axis,
    /// signed to have a positive largest component.
    /// `graph_k` nearest neighbours of each point (symmetrised) form the graph.
    MinimumSpanningTree {
        /// Neighbours per point in the spanning tree's graph.
        graph_k: usize,
    },
}

impl Orientation {
    /// The orientation a caller who asked for none in particular gets: along the input's
    /// normals when the cloud carries them (a scanner's or a mesh's normals know the outside
    /// better than any propagation), else toward the scanners when the cloud knows them (E57
    /// scans), otherwise the spanning tree ([`Orientation::default`]). The command line's
    /// `--orient auto` and the Python module's `orient="auto"` are this.
    pub fn automatic(has_input_normals: bool, has_viewpoints: bool) -> Orientation {
        if has_input_normals {
            Orientation::AlignWithInput
        } else if has_viewpoints {
            Orientation::TowardScanners
        } else {
            Orientation::default()
        }
    }

    /// Errors when this orientation cannot run: no input normals to align with
    /// (`has_input_normals` false), no scanner positions to turn toward (`has_viewpoints`
    /// false), a non-finite viewpoint, or a spanning-tree graph of fewer than 2 neighbours.
    /// [`orient_normals`] checks it first; callers that do other work before orienting check it
    /// up front.
    pub fn check(&self, has_input_normals: bool, has_viewpoints: bool) -> Result<()> {
        match *self {
            Orientation::AlignWithInput if !has_input_normals => Err(Error::InvalidInput(
                "orientation from input normals needs a cloud that carries normals".into(),
            )),
            Orientation::TowardScanners if !has_viewpoints => Err(Error::InvalidInput(
                "orientation toward the scanners needs a cloud that knows them (E57 scans)".into(),
            )),
            Orientation::TowardViewpoint(view) if !view.iter().all(|v| v.is_finite()) => {
                Err(Error::parameter("viewpoint", "must be finite"))
            }
            Orientation::MinimumSpanningTree { graph_k } if graph_k < 2 => Err(Error::parameter(
                "graph_k",
                "the orientation graph needs at least 2 neighbours per point",
            )),
            _ => Ok(()),
        }
    }
}

impl Default for Orientation {
    /// `MinimumSpanningTree { graph_k: 8 }`: outward normals on closed surfaces without any
    /// extra input; 8 neighbours keep the graph connected on ordinary scans while keeping the
    /// propagation cheap.
    fn default() -> Self {
        Orientation::MinimumSpanningTree { graph_k: 8 }
    }
}

/// Per-point PCA normals with their quality.
#[derive(Debug, Clone, PartialEq)]
pub struct PcaNormals {
    /// Unit normals (z = 0 in 2D); zero where [`Quality::TOO_FEW_NEIGHBOURS`] or
    /// [`Quality::DEGENERATE`] is set.
    pub normals: Vec<Vec3>,
    /// [`Quality::AMBIGUOUS_NORMAL`], [`Quality::TOO_FEW_NEIGHBOURS`] or
    /// [`Quality::DEGENERATE`] where they apply.
    pub quality: Vec<Quality>,
    /// Surface variation `λ₀ / (λ₀ + λ₁ + λ₂)` (Pauly et al. 2002) — what PCL and Open3D call
    /// "curvature". Unitless, not a curvature; reported so users can compare.
    pub surface_variation: Vec<f64>,
}

/// PCA normals of every point over its neighbour list.
///
/// A normal is [`Quality::AMBIGUOUS_NORMAL`] when the two smallest covariance eigenvalues are
/// too close (`λ₀ > ambiguity_ratio · λ₁`: an isotropic blob, or a corner), or when the
/// neighbourhood is nearly collinear (`λ₁ ≤ 10⁻¹² λ₂`): the plane is not determined.
/// Fewer than `dimension` points give [`Quality::TOO_FEW_NEIGHBOURS`]; a neighbourhood of
/// coincident points gives [`Quality::DEGENERATE`].
pub fn pca_normals(
    points: &[Vec3],
    dimension: u8,
    neighbours: &Neighbours,
    ambiguity_ratio: f64,
    progress: &dyn Progress,
) -> PcaNormals {
    let n = points.len();
    progress.start("normals", n as u64);
    let mut normals = vec![Vec3::zeros(); n];
    let mut quality = vec![Quality::GOOD; n];
    let mut variation = vec![0.0; n];
    normals
        .par_chunks_mut(CHUNK)
        .zip(quality.par_chunks_mut(CHUNK))
        .zip(variation.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(c, ((nrm, q), var))| {
            if progress.cancelled() {
                return;
            }
            for j in 0..nrm.len() {
                let i = c * CHUNK + j;
                let (normal, quality, v) =
                    pca_one(points, neighbours.of(i), dimension, ambiguity_ratio);
                nrm[j] = normal;
                q[j] = quality;
                var[j] = v;
            }
            progress.advance(nrm.len() as u64);
        });
    progress.finish();
    PcaNormals {
        normals,
        quality,
        surface_variation: variation,
    }
}

const CHUNK: usize = 4096;

/// The PCA normal of one neighbourhood.
#[inline]
pub(crate) fn pca_one(
    points: &[Vec3],
    list: &[u32],
    dimension: u8,
    ambiguity_ratio: f64,
) -> (Vec3, Quality, f64) {
    if list.len() < usize::from(dimension) {
        return (Vec3::zeros(), Quality::TOO_FEW_NEIGHBOURS, 0.0);
    }
    // Centre on the first point before accumulating, so that large coordinates (georeferenced
    // scans) do not cancel catastrophically, and divide by the neighbourhood's extent, so that
    // the covariance neither overflows nor underflows whatever the cloud's units: the
    // eigenvectors and eigenvalue ratios, all that is used here, do not depend on that scale.
    let origin = points[list[0] as usize];
    let extent = list
        .iter()
        .map(|&j| (points[j as usize] - origin).amax())
        .fold(0.0f64, f64::max);
    if !(extent.is_finite() && extent > 0.0) {
        return (Vec3::zeros(), Quality::DEGENERATE, 0.0);
    }
    let inv_extent = 1.0 / extent;
    let mut sum = Vec3::zeros();
    let mut c = [0.0f64; 6];
    for &j in list {
        let d = (points[j as usize] - origin) * inv_extent;
        sum += d;
        c[0] += d.x * d.x;
        c[1] += d.x * d.y;
        c[2] += d.x * d.z;
        c[3] += d.y * d.y;
        c[4] += d.y * d.z;
        c[5] += d.z * d.z;
    }
    let inv = 1.0 / list.len() as f64;
    let m = sum * inv;
    let cov = [
        c[0] * inv - m.x * m.x,
        c[1] * inv - m.x * m.y,
        c[2] * inv - m.x * m.z,
        c[3] * inv - m.y * m.y,
        c[4] * inv - m.y * m.z,
        c[5] * inv - m.z * m.z,
    ];
    if dimension == 2 {
        let (l, v) = sym2_smallest(cov[0], cov[1], cov[3]);
        let total = l[0].max(0.0) + l[1];
        if l[1] <= 0.0 {
            return (Vec3::zeros(), Quality::DEGENERATE, 0.0);
        }
        let mut q = Quality::GOOD;
        if l[0] > ambiguity_ratio * l[1] {
            q = Quality::AMBIGUOUS_NORMAL;
        }
        return (Vec3::new(v.x, v.y, 0.0), q, l[0].max(0.0) / total);
    }
    let l = sym3_eigenvalues(cov);
    if !(l[2] > 0.0 && l.iter().all(|v| v.is_finite())) {
        return (Vec3::zeros(), Quality::DEGENERATE, 0.0);
    }
    let total = l[0].max(0.0) + l[1].max(0.0) + l[2];
    let variation = l[0].max(0.0) / total;
    let mut q = Quality::GOOD;
    if l[0] > ambiguity_ratio * l[1] || l[1] <= 1e-12 * l[2] {
        q = Quality::AMBIGUOUS_NORMAL;
    }
    let normal = match sym3_eigenvector(cov, l[0]) {
        Some(v) => v,
        None => {
            // A repeated smallest eigenvalue: any direction orthogonal to the largest
            // eigenvector is as good as another.
            q = Quality::AMBIGUOUS_NORMAL;
            match sym3_eigenvector(cov, l[2]) {
                Some(axis) => super::eigen::tangent_basis(axis).0,
                None => Vec3::z(),
            }
        }
    };
    (normal, q, variation)
}

/// What the input cloud tells [`orient_normals`] besides its points.
#[derive(Debug, Clone, Copy, Default)]
pub struct OrientationInputs<'a> {
    /// The normals given with the cloud, for [`Orientation::AlignWithInput`].
    pub normals: Option<&'a [Vec3]>,
    /// Where each point was seen from, for [`Orientation::TowardScanners`].
    pub viewpoints: Option<&'a Viewpoints>,
}

/// Gives `normals` consistent signs in place (zero normals stay zero). With
/// [`Orientation::MinimumSpanningTree`] points reached only across a nearly perpendicular edge
/// (|nᵢ·nⱼ| < cos 80°) get [`Quality::AMBIGUOUS_NORMAL`]: their sign is a guess.
pub fn orient_normals(
    points: &[Vec3],
    normals: &mut [Vec3],
    quality: &mut [Quality],
    neighbours: &Neighbours,
    orientation: Orientation,
    input: OrientationInputs<'_>,
    progress: &dyn Progress,
) -> Result<()> {
    orientation.check(input.normals.is_some(), input.viewpoints.is_some())?;
    match orientation {
        Orientation::Unoriented => Ok(()),
        Orientation::AlignWithInput => {
            if let Some(given) = input.normals {
                normals.par_iter_mut().zip(given).for_each(|(n, g)| {
                    if n.dot(g) < 0.0 {
                        *n = -*n;
                    }
                });
            }
            Ok(())
        }
        Orientation::TowardViewpoint(view) => {
            normals.par_iter_mut().zip(points).for_each(|(n, p)| {
                if n.dot(&(view - p)) < 0.0 {
                    *n = -*n;
                }
            });
            Ok(())
        }
        Orientation::TowardScanners => {
            if let Some(views) = input.viewpoints {
                normals
                    .par_iter_mut()
                    .zip(points)
                    .enumerate()
                    .for_each(|(i, (n, p))| {
                        if n.dot(&(views.of_point(i) - p)) < 0.0 {
                            *n = -*n;
                        }
                    });
            }
            Ok(())
        }
        Orientation::MinimumSpanningTree { graph_k } => {
            progress.start("orientation", points.len() as u64);
            let graph = Graph::symmetric(neighbours, graph_k);
            propagate(points, normals, quality, &graph, progress);
            progress.finish();
            crate::progress::checkpoint(progress)
        }
    }
}

/// The orientation graph: the union of the first `k` entries of every neighbour list and their
/// reverses, each undirected edge listed once at each end. The forward edges are read from the
/// neighbour lists in place; only the reverse of a one-way edge (j among the first `k` of i, i
/// not among the first `k` of j) is stored, in compressed rows. On a surface most edges run
/// both ways, so this holds a fraction of what a full symmetric copy would.
struct Graph<'a> {
    lists: &'a Neighbours,
    k: usize,
    back_offsets: Vec<usize>,
    back: Vec<u32>,
}

impl<'a> Graph<'a> {
    fn symmetric(lists: &'a Neighbours, k: usize) -> Self {
        let n = lists.len();
        let forward = |i: usize| lists.nearest(i, k);
        // One-way edges (i, j), found in parallel, in order of i.
        let one_way: Vec<Vec<(u32, u32)>> = (0..n)
            .into_par_iter()
            .chunks(CHUNK)
            .map(|rows| {
                let mut found = Vec::new();
                for i in rows {
                    let me = i as u32;
                    for &j in forward(i) {
                        // A fold rather than `contains`: where `me` sits in the list is
                        // random, so an early exit mispredicts.
                        let listed = forward(j as usize)
                            .iter()
                            .fold(false, |a, &x| a | (x == me));
                        if j != me && !listed {
                            found.push((j, me));
                        }
                    }
                }
                found
            })
            .collect();
        let mut back_offsets = vec![0usize; n + 1];
        for &(j, _) in one_way.iter().flatten() {
            back_offsets[j as usize + 1] += 1;
        }
        for i in 0..n {
            back_offsets[i + 1] += back_offsets[i];
        }
        let mut fill = back_offsets[..n].to_vec();
        let mut back = vec![0u32; back_offsets[n]];
        for &(j, i) in one_way.iter().flatten() {
            back[fill[j as usize]] = i;
            fill[j as usize] += 1;
        }
        Graph {
            lists,
            k,
            back_offsets,
            back,
        }
    }

    /// The neighbours of `i` in the graph; may include `i` itself.
    fn of(&self, i: usize) -> impl Iterator<Item = u32> + '_ {
        let back = &self.back[self.back_offsets[i]..self.back_offsets[i + 1]];
        self.lists.nearest(i, self.k).iter().chain(back).copied()
    }
}

/// The direction a seed normal should agree with. On a closed surface the point farthest from
/// the centroid has its outward normal along `away` (the surface touches the circumscribed
/// sphere there). When the normal is far from `away` (|cos| < 0.3) the part is an open patch —
/// a plane or saddle whose farthest points are on its rim — and the seed follows the cloud's
/// least-spread axis instead, signed so that its largest component is positive (for a patch
/// that is the side its normals mostly face; `Saddle` and `Plane` with a positive normal come
/// out on their outside).
fn seed_direction(away: Vec3, normal: Vec3, axis: Vec3) -> Vec3 {
    let len = away.norm();
    if len > 0.0 && normal.dot(&away).abs() >= 0.3 * len {
        away
    } else {
        axis
    }
}

/// The eigenvector of the smallest eigenvalue of the whole cloud's covariance, its largest
/// component made positive.
fn least_spread_axis(points: &[Vec3], centroid: Vec3) -> Vec3 {
    let mut c = [0.0f64; 6];
    for p in points {
        let d = p - centroid;
        c[0] += d.x * d.x;
        c[1] += d.x * d.y;
        c[2] += d.x * d.z;
        c[3] += d.y * d.y;
        c[4] += d.y * d.z;
        c[5] += d.z * d.z;
    }
    let l = super::eigen::sym3_eigenvalues(c);
    let axis = super::eigen::sym3_eigenvector(c, l[0]).unwrap_or(Vec3::z());
    let big = axis.iamax();
    if axis[big] < 0.0 { -axis } else { axis }
}

/// Number of priority levels of the bucket queue of [`Prim`].
const LEVELS: usize = 256;

/// [`Prim::state`] of a point already in the tree.
const IN_TREE: u16 = 0;

/// [`Prim::state`] of a point no tree edge has reached yet.
const UNREACHED: u16 = u16::MAX;

/// Orients `normals` over a minimum spanning tree of `graph` (see
/// [`Orientation::MinimumSpanningTree`]), one tree per connected part, each seeded at its point
/// farthest from the cloud's centroid (the smallest index among equally far ones), then gives each
/// part the sign of its flux.
fn propagate(
    points: &[Vec3],
    normals: &mut [Vec3],
    quality: &mut [Quality],
    graph: &Graph,
    progress: &dyn Progress,
) {
    let n = points.len();
    let centroid = points.iter().sum::<Vec3>() / n as f64;
    let axis = least_spread_axis(points, centroid);
    let distance = |i: usize| (points[i] - centroid).norm_squared();
    // Farther first, then lower index.
    let seed_order = |a: &(f64, u32), b: &(f64, u32)| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1));
    let mut prim = Prim::new(n);
    let mut grow = |prim: &mut Prim, seed: usize, normals: &mut [Vec3]| {
        let toward = seed_direction(points[seed] - centroid, normals[seed], axis);
        if normals[seed].dot(&toward) < 0.0 {
            normals[seed] = -normals[seed];
        }
        prim.grow(seed, normals, quality, graph, progress);
    };
    // Most clouds are one connected part: its seed is the farthest point overall, found without
    // sorting every point; only the points it leaves out are sorted into seeds.
    let farthest = (0..n)
        .into_par_iter()
        .map(|i| (distance(i), i as u32))
        .min_by(seed_order);
    if let Some((_, first)) = farthest {
        grow(&mut prim, first as usize, normals);
    }
    if progress.cancelled() {
        return;
    }
    if prim.reached < n {
        let mut rest: Vec<(f64, u32)> = (0..n)
            .filter(|&i| prim.state[i] != IN_TREE)
            .map(|i| (distance(i), i as u32))
            .collect();
        rest.sort_unstable_by(seed_order);
        for (_, seed) in rest {
            if prim.state[seed as usize] != IN_TREE {
                grow(&mut prim, seed as usize, normals);
            }
        }
    }
    orient_parts_by_flux(points, normals, prim.part.as_deref(), prim.parts);
    progress.advance(prim.reached as u64 % PROGRESS_STEP);
}

/// Points between two progress reports of the orientation.
const PROGRESS_STEP: u64 = 65536;

/// Prim's algorithm with a bucket queue over the edge weight `1 − |nᵢ·nⱼ|`, flipping each newly
/// reached normal to agree with the tree neighbour that reached it.
///
/// The key is quantised as `sqrt(1 − |nᵢ·nⱼ|)` (monotone, proportional to the angle for small
/// angles) into 256 levels, steps of 0.3° of angle near parallel normals to 0.45° at 90°; the tree
/// is a minimum spanning tree up to that resolution, which is all orientation needs (it decides
/// which edges cross a crease or a thin gap last, where the angles are tens of degrees), and costs
/// O(1) per edge instead of a heap's O(log E). Finer levels only order the near-parallel edges of
/// smooth regions among themselves, where any order orients alike; they cost more queue updates.
/// Ties are popped last-in first-out, so the
/// result is deterministic.
struct Prim {
    /// Per point: [`IN_TREE`], 1 + the key of its lightest edge to the tree so far, or
    /// [`UNREACHED`]. One array, so that the hot loop reads one value per edge.
    state: Vec<u16>,
    /// Per key level, the (point, tree neighbour) pairs pushed at that key. A pair is pushed
    /// only when it beats the point's key, so a point's first pair popped is its lightest.
    buckets: Vec<Vec<(u32, u32)>>,
    /// No bucket below this level holds a pair.
    cursor: usize,
    /// The connected part of each point in a tree, kept only once a second part starts: most
    /// clouds are one part, and the hot loop then touches no label array.
    part: Option<Vec<u32>>,
    parts: usize,
    reached: usize,
}

impl Prim {
    fn new(n: usize) -> Self {
        Prim {
            state: vec![UNREACHED; n],
            buckets: vec![Vec::new(); LEVELS],
            cursor: LEVELS,
            part: None,
            parts: 0,
            reached: 0,
        }
    }

    /// Marks point `i` as in the tree of the current part.
    fn take(&mut self, i: usize) {
        self.state[i] = IN_TREE;
        self.reached += 1;
        if let Some(part) = self.part.as_mut() {
            part[i] = self.parts as u32;
        }
    }

    /// Grows the tree of a new part from `seed` (already oriented) until the part is spanned.
    fn grow(
        &mut self,
        seed: usize,
        normals: &mut [Vec3],
        quality: &mut [Quality],
        graph: &Graph,
        progress: &dyn Progress,
    ) {
        if self.parts == 1 {
            let labels = self
                .state
                .iter()
                .map(|&s| if s == IN_TREE { 0 } else { u32::MAX });
            self.part = Some(labels.collect());
        }
        self.take(seed);
        let key = |a: &Vec3, b: &Vec3| -> usize {
            let w = (1.0 - a.dot(b).abs()).max(0.0).sqrt();
            ((w * (LEVELS - 1) as f64) as usize).min(LEVELS - 1)
        };
        let uncertain = (80.0f64).to_radians().cos();
        let mut frontier = seed;
        loop {
            // Relax the edges of the newest tree vertex.
            let nf = normals[frontier];
            for w in graph.of(frontier) {
                // No early exit for points in the tree ([`IN_TREE`] is below every key + 1):
                // that branch is as unpredictable as the comparison, and costs more than the
                // key.
                let k = key(&nf, &normals[w as usize]);
                if ((k + 1) as u16) < self.state[w as usize] {
                    self.state[w as usize] = (k + 1) as u16;
                    self.buckets[k].push((w, frontier as u32));
                    self.cursor = self.cursor.min(k);
                }
            }
            if self.reached as u64 % PROGRESS_STEP == 0 {
                progress.advance(PROGRESS_STEP);
                if progress.cancelled() {
                    break;
                }
            }
            let Some((v, from)) = self.pop() else { break };
            self.take(v);
            let dot = normals[from].dot(&normals[v]);
            if dot < 0.0 {
                normals[v] = -normals[v];
            }
            if dot.abs() < uncertain && normals[v] != Vec3::zeros() {
                quality[v].insert(Quality::AMBIGUOUS_NORMAL);
            }
            frontier = v;
        }
        self.parts += 1;
    }

    /// The lightest pair whose point is not in the tree yet, if any.
    fn pop(&mut self) -> Option<(usize, usize)> {
        while self.cursor < LEVELS {
            match self.buckets[self.cursor].pop() {
                Some((v, from)) if self.state[v as usize] != IN_TREE => {
                    return Some((v as usize, from as usize));
                }
                Some(_) => {}
                None => self.cursor += 1,
            }
        }
        None
    }
}

/// Flips the normals of each connected part (`part[i]`, `parts` of them; `None` when there is
/// one) whose flux Σ nᵢ·(pᵢ − c) about the part's centroid c is decisively negative (see
/// [`Orientation::MinimumSpanningTree`]). The flux must reach a fifth of Σ |nᵢ·(pᵢ − c)|, and
/// that sum a thousandth of Σ |pᵢ − c|, so that planes and saddles, whose flux is round-off or
/// cancels, keep their seed's sign. The sums run in point order, not tree order, so that they
/// stream through memory (tree order jumps around it).
fn orient_parts_by_flux(points: &[Vec3], normals: &mut [Vec3], part: Option<&[u32]>, parts: usize) {
    let part_of = |i: usize| part.map_or(0, |p| p[i] as usize);
    let mut centroid = vec![(Vec3::zeros(), 0usize); parts];
    for (i, p) in points.iter().enumerate() {
        let (sum, count) = &mut centroid[part_of(i)];
        *sum += p;
        *count += 1;
    }
    let centroid: Vec<Vec3> = centroid
        .into_iter()
        .map(|(sum, count)| sum / count as f64)
        .collect();
    // (flux, Σ |flux term|, Σ |pᵢ − c|) per part
    let mut sums = vec![[0.0f64; 3]; parts];
    for (i, (p, n)) in points.iter().zip(normals.iter()).enumerate() {
        let c = part_of(i);
        let offset = p - centroid[c];
        let along = n.dot(&offset);
        let s = &mut sums[c];
        s[0] += along;
        s[1] += along.abs();
        s[2] += offset.norm();
    }
    let flip: Vec<bool> = sums
        .iter()
        .map(|&[flux, absolute, spread]| flux < -0.2 * absolute && absolute > 1e-3 * spread)
        .collect();
    if flip.iter().any(|&f| f) {
        for (i, n) in normals.iter_mut().enumerate() {
            if flip[part_of(i)] {
                *n = -*n;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::sample::SplitMix64;

    fn all(n: usize) -> Vec<u32> {
        (0..n as u32).collect()
    }

    #[test]
    fn pca_finds_plane_normals_and_flags_blobs_and_lines() {
        let mut rng = SplitMix64(9);
        let n = Vec3::new(1.0, -2.0, 0.5).normalize();
        let (t1, t2) = super::super::eigen::tangent_basis(n);
        let plane: Vec<Vec3> = (0..30)
            .map(|_| t1 * rng.unit() + t2 * rng.unit() + Vec3::repeat(1e6))
            .collect();
        let (normal, q, variation) = pca_one(&plane, &all(30), 3, 0.5);
        assert!(q.is_good(), "{q:?}");
        assert!(normal.dot(&n).abs() > 1.0 - 1e-9, "{normal}");
        assert!(variation < 1e-12);
        let blob: Vec<Vec3> = (0..200)
            .map(|_| Vec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian()))
            .collect();
        assert_eq!(
            pca_one(&blob, &all(200), 3, 0.5).1,
            Quality::AMBIGUOUS_NORMAL
        );
        let line: Vec<Vec3> = (0..10).map(|i| Vec3::x() * f64::from(i)).collect();
        let (normal, q, _) = pca_one(&line, &all(10), 3, 0.5);
        assert_eq!(q, Quality::AMBIGUOUS_NORMAL);
        assert!(normal.x.abs() < 1e-12 && (normal.norm() - 1.0).abs() < 1e-12);
        assert_eq!(
            pca_one(&line, &all(2), 3, 0.5).1,
            Quality::TOO_FEW_NEIGHBOURS
        );
        let same = vec![Vec3::x(); 5];
        assert_eq!(pca_one(&same, &all(5), 3, 0.5).1, Quality::DEGENERATE);
        // 2D: points along a line in the plane have the perpendicular as normal.
        let curve: Vec<Vec3> = (0..10)
            .map(|i| Vec3::new(f64::from(i), 2.0 * f64::from(i), 0.0))
            .collect();
        let (normal, q, _) = pca_one(&curve, &all(10), 2, 0.5);
        assert!(q.is_good());
        assert!((normal.x + 2.0 * normal.y).abs() < 1e-12 && normal.z == 0.0);
    }

    #[test]
    fn pca_normals_do_not_depend_on_the_units_of_the_cloud() {
        // A tilted, slightly curved patch in metres, and the same patch in units 1e±150 and
        // 1e300 times larger: the covariance must neither underflow (everything "degenerate")
        // nor overflow (NaN eigenvalues, which once panicked in a clamp).
        let mut rng = SplitMix64(17);
        let n = Vec3::new(0.3, -0.2, 1.0).normalize();
        let (t1, t2) = super::super::eigen::tangent_basis(n);
        let patch: Vec<Vec3> = (0..40)
            .map(|_| {
                let (u, v) = (rng.unit(), rng.unit());
                t1 * u + t2 * v + n * (0.1 * (u * u + v * v))
            })
            .collect();
        let (reference, q, variation) = pca_one(&patch, &all(40), 3, 0.5);
        assert!(q.is_good());
        for scale in [1e-150, 1e150, 1e300] {
            let scaled: Vec<Vec3> = patch.iter().map(|p| p * scale).collect();
            let (normal, q_scaled, v_scaled) = pca_one(&scaled, &all(40), 3, 0.5);
            assert_eq!(q_scaled, q, "scale {scale}");
            assert!(
                normal.dot(&reference).abs() > 1.0 - 1e-9,
                "scale {scale}: {normal}"
            );
            assert!((v_scaled - variation).abs() < 1e-9 * variation.max(1e-12));
        }
        let with_nan = vec![
            Vec3::new(f64::NAN, 0.0, 0.0),
            Vec3::x(),
            Vec3::y(),
            Vec3::z(),
        ];
        assert_eq!(pca_one(&with_nan, &all(4), 3, 0.5).1, Quality::DEGENERATE);
    }

    #[test]
    fn orientation_errors_on_bad_parameters() {
        let pts = vec![Vec3::zeros(); 3];
        let nb = crate::spatial::NeighbourIndex::build(
            &crate::surface::point_cloud::PointCloud::from_points(&pts).unwrap(),
        )
        .unwrap()
        .query(
            &super::super::Neighbourhood::Nearest { k: 3 },
            &crate::NoProgress,
        )
        .unwrap();
        let mut normals = vec![Vec3::z(); 3];
        let mut q = vec![Quality::GOOD; 3];
        let p = &crate::NoProgress;
        let none = OrientationInputs::default();
        let mst = Orientation::MinimumSpanningTree { graph_k: 1 };
        assert!(orient_normals(&pts, &mut normals, &mut q, &nb, mst, none, p).is_err());
        let view = Orientation::TowardViewpoint(Vec3::repeat(f64::NAN));
        assert!(orient_normals(&pts, &mut normals, &mut q, &nb, view, none, p).is_err());
        let input = Orientation::AlignWithInput;
        assert!(orient_normals(&pts, &mut normals, &mut q, &nb, input, none, p).is_err());
        let scanners = Orientation::TowardScanners;
        assert!(orient_normals(&pts, &mut normals, &mut q, &nb, scanners, none, p).is_err());
        let views = Viewpoints::new(
            vec![Vec3::zeros(), Vec3::new(0.0, 0.0, 10.0)],
            vec![0, 1, 1],
        )
        .unwrap();
        let given = OrientationInputs {
            normals: None,
            viewpoints: Some(&views),
        };
        orient_normals(&pts, &mut normals, &mut q, &nb, scanners, given, p).unwrap();
        for (i, n) in normals.iter().enumerate() {
            assert!(
                n.dot(&(views.of_point(i) - pts[i])) >= 0.0,
                "normal {i} is {n}"
            );
        }
    }
}
