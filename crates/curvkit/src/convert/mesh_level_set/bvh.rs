//! A compact bounding-volume hierarchy over the triangles of a mesh: axis-aligned boxes in one
//! flat `Vec` in depth-first order, traversed with a fixed stack, so a query allocates nothing.
//!
//! The tree splits at the median of the triangle centroids along the longest axis of their box,
//! which makes its shape (and so the node count of every subtree) a function of the triangle
//! count alone: each subtree's nodes can be written into a slice known in advance, and the two
//! halves are built in parallel. Leaves hold at most [`LEAF`] triangles. Each node also carries
//! the first-order multipole (area-weighted normal sum, centre, radius) that the fast winding
//! number of Barill et al. (2018) evaluates far from the node.

use rayon::prelude::*;

use super::triangle::{Feature, closest_point};
use crate::Vec3;

/// Most triangles in one leaf.
const LEAF: usize = 4;

/// Deepest possible tree: median splits halve the count, and counts fit in `u32`.
const MAX_DEPTH: usize = 64;

/// Triangle counts above which the two halves of a subtree are built in parallel.
const PARALLEL_BUILD: usize = 4096;

/// Far-field ratio β of the fast winding number: a node whose centre is farther than β times
/// its radius from the query uses its dipole term. With the first-order term alone the error
/// is a few percent at β = 2 (2 % at the centre of an icosphere), far below the ½ that
/// separates inside from outside, which is all the sign needs.
const FAR_FIELD: f64 = 2.0;

/// One node: its box, and either its triangles (`count > 0`: `first .. first + count` in the
/// tree's triangle order) or its children (`count == 0`: the left child follows the node, the
/// right one is node `first`).
#[derive(Debug, Clone, Copy)]
struct Node {
    lo: [f64; 3],
    hi: [f64; 3],
    first: u32,
    count: u32,
}

/// The far-field summary of a node's triangles (Barill et al. 2018, order 1).
#[derive(Debug, Clone, Copy, Default)]
struct Dipole {
    /// Area-weighted centroid.
    centre: Vec3,
    /// Sum of area × unit normal, i.e. half the sum of the edge cross products.
    area_normal: Vec3,
    /// Distance from the centre to the farthest corner of the node's box.
    radius: f64,
}

/// The nearest triangle found by a query.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Nearest {
    /// Index of the triangle in the mesh.
    pub(crate) face: u32,
    /// Squared distance.
    pub(crate) distance_squared: f64,
    /// Closest point on the triangle.
    pub(crate) point: Vec3,
    /// Feature of the triangle the closest point lies on.
    pub(crate) feature: Feature,
}

/// The hierarchy and the triangles' corners in its order.
#[derive(Debug)]
pub(crate) struct Bvh {
    nodes: Vec<Node>,
    dipoles: Vec<Dipole>,
    corners: Vec<[Vec3; 3]>,
    faces: Vec<u32>,
}

/// Number of nodes of a tree over `n ≥ 1` triangles.
fn node_count(n: usize) -> usize {
    if n <= LEAF {
        1
    } else {
        1 + node_count(n / 2) + node_count(n - n / 2)
    }
}

fn box_of(corners: &[[Vec3; 3]]) -> Box3 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for t in corners {
        for p in t {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
    }
    (lo, hi)
}

/// The centroid of a triangle: the tree splits by it, and tiles order their triangles by it.
pub(super) fn centroid(t: &[Vec3; 3]) -> Vec3 {
    (t[0] + t[1] + t[2]) / 3.0
}

/// Squared distance from `p` to the box `lo..hi` (0 inside).
#[inline]
fn box_distance_squared(p: &Vec3, lo: &[f64; 3], hi: &[f64; 3]) -> f64 {
    let mut d2 = 0.0;
    for a in 0..3 {
        let d = (lo[a] - p[a]).max(p[a] - hi[a]).max(0.0);
        d2 += d * d;
    }
    d2
}

/// A triangle while the tree is built: its centroid and mesh face index, moved together (the
/// corners stay put and are gathered into tree order at the end).
#[derive(Clone, Copy)]
struct Prim {
    centroid: [f64; 3],
    face: u32,
}

/// An axis-aligned box as its lower and upper corners.
type Box3 = ([f64; 3], [f64; 3]);

/// The box holding nothing: the identity of [`union`].
const EMPTY_BOX: Box3 = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);

/// The smallest box holding both boxes.
fn union(a: Box3, b: Box3) -> Box3 {
    (
        std::array::from_fn(|k| a.0[k].min(b.0[k])),
        std::array::from_fn(|k| a.1[k].max(b.1[k])),
    )
}

/// Builds the subtree over `prims` into `nodes`; `base` is the index of `nodes[0]` in the
/// whole tree and `offset` that of `prims[0]` in the triangle order. A leaf's box is that of its
/// corners, an inner node's the union of its children's.
fn build(
    nodes: &mut [Node],
    prims: &mut [Prim],
    corners: &[[Vec3; 3]],
    base: usize,
    offset: usize,
) {
    let n = prims.len();
    if n <= LEAF {
        let (lo, hi) = prims
            .iter()
            .map(|p| box_of(std::slice::from_ref(&corners[p.face as usize])))
            .fold(EMPTY_BOX, union);
        nodes[0] = Node {
            lo,
            hi,
            first: offset as u32,
            count: n as u32,
        };
        return;
    }
    let axis = longest_centroid_axis(prims);
    let mid = n / 2;
    prims.select_nth_unstable_by(mid, |p, q| p.centroid[axis].total_cmp(&q.centroid[axis]));
    let left_nodes = node_count(mid);
    let (node, rest) = nodes.split_at_mut(1);
    let (left, right) = rest.split_at_mut(left_nodes);
    let (lp, rp) = prims.split_at_mut(mid);
    let right_base = base + 1 + left_nodes;
    if n > PARALLEL_BUILD {
        rayon::join(
            || build(left, lp, corners, base + 1, offset),
            || build(right, rp, corners, right_base, offset + mid),
        );
    } else {
        build(left, lp, corners, base + 1, offset);
        build(right, rp, corners, right_base, offset + mid);
    }
    let (lo, hi) = union((left[0].lo, left[0].hi), (right[0].lo, right[0].hi));
    node[0] = Node {
        lo,
        hi,
        first: right_base as u32,
        count: 0,
    };
}

fn longest_centroid_axis(prims: &[Prim]) -> usize {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in prims {
        for a in 0..3 {
            lo[a] = lo[a].min(p.centroid[a]);
            hi[a] = hi[a].max(p.centroid[a]);
        }
    }
    Vec3::from_fn(|a, _| hi[a] - lo[a]).imax()
}

impl Bvh {
    /// The hierarchy over `corners` (triangle corner positions, indexed by mesh face), with
    /// the far-field dipoles of [`winding_number`](Self::winding_number) when `winding`.
    pub(crate) fn new(corners: Vec<[Vec3; 3]>, winding: bool) -> Bvh {
        let n = corners.len();
        let mut prims: Vec<Prim> = corners
            .par_iter()
            .enumerate()
            .map(|(face, t)| Prim {
                centroid: centroid(t).into(),
                face: face as u32,
            })
            .collect();
        let empty = Node {
            lo: [0.0; 3],
            hi: [0.0; 3],
            first: 0,
            count: 0,
        };
        let mut nodes = vec![empty; if n == 0 { 0 } else { node_count(n) }];
        if n > 0 {
            build(&mut nodes, &mut prims, &corners, 0, 0);
        }
        let mut bvh = Bvh {
            nodes,
            dipoles: Vec::new(),
            corners: prims.par_iter().map(|p| corners[p.face as usize]).collect(),
            faces: prims.par_iter().map(|p| p.face).collect(),
        };
        if winding {
            bvh.dipoles = bvh.dipoles();
        }
        bvh
    }

    /// The dipole of every node, children before parents (nodes are in depth-first order, so
    /// reverse order visits every child before its parent).
    fn dipoles(&self) -> Vec<Dipole> {
        let mut out = vec![Dipole::default(); self.nodes.len()];
        let mut areas = vec![0.0; self.nodes.len()];
        for i in (0..self.nodes.len()).rev() {
            let node = self.nodes[i];
            let (mut area_normal, mut moment, mut area) = (Vec3::zeros(), Vec3::zeros(), 0.0);
            if node.count > 0 {
                let start = node.first as usize;
                for t in &self.corners[start..start + node.count as usize] {
                    let n = (t[1] - t[0]).cross(&(t[2] - t[0])) * 0.5;
                    let a = n.norm();
                    area_normal += n;
                    moment += centroid(t) * a;
                    area += a;
                }
            } else {
                for child in [i + 1, node.first as usize] {
                    area_normal += out[child].area_normal;
                    moment += out[child].centre * areas[child];
                    area += areas[child];
                }
            }
            let box_centre = Vec3::from(node.lo).lerp(&Vec3::from(node.hi), 0.5);
            let centre = if area > 0.0 {
                moment / area
            } else {
                box_centre
            };
            let radius = (0..8)
                .map(|k| {
                    let corner = Vec3::new(
                        if k & 1 == 0 { node.lo[0] } else { node.hi[0] },
                        if k & 2 == 0 { node.lo[1] } else { node.hi[1] },
                        if k & 4 == 0 { node.lo[2] } else { node.hi[2] },
                    );
                    (corner - centre).norm()
                })
                .fold(0.0, f64::max);
            out[i] = Dipole {
                centre,
                area_normal,
                radius,
            };
            areas[i] = area;
        }
        out
    }

    /// Number of triangles.
    pub(crate) fn len(&self) -> usize {
        self.corners.len()
    }

    /// Corners of the triangle at position `i` of the tree's order.
    #[inline]
    pub(crate) fn corners(&self, i: u32) -> &[Vec3; 3] {
        &self.corners[i as usize]
    }

    /// Mesh face index of the triangle at position `i` of the tree's order.
    #[inline]
    pub(crate) fn face(&self, i: u32) -> u32 {
        self.faces[i as usize]
    }

    /// The nearest triangle to `p` closer than `sqrt(bound_squared)`, if any.
    pub(crate) fn nearest(&self, p: Vec3, bound_squared: f64) -> Option<Nearest> {
        let mut best: Option<Nearest> = None;
        let mut best_d2 = bound_squared;
        let mut stack = [0u32; MAX_DEPTH];
        let mut top = 0;
        if self.nodes.is_empty() {
            return None;
        }
        stack[0] = 0;
        top += 1;
        while top > 0 {
            top -= 1;
            let node = self.nodes[stack[top] as usize];
            if box_distance_squared(&p, &node.lo, &node.hi) >= best_d2 {
                continue;
            }
            if node.count > 0 {
                for i in node.first..node.first + node.count {
                    let [a, b, c] = self.corners[i as usize];
                    let (q, feature) = closest_point(p, a, b, c);
                    let d2 = (p - q).norm_squared();
                    if d2 < best_d2 {
                        best_d2 = d2;
                        best = Some(Nearest {
                            face: self.faces[i as usize],
                            distance_squared: d2,
                            point: q,
                            feature,
                        });
                    }
                }
                continue;
            }
            let left = stack[top] + 1;
            let right = node.first;
            let dl = self.box_distance(left, &p);
            let dr = self.box_distance(right, &p);
            // the nearer child is popped first, so it tightens the bound before the other
            let (near, far, d_far) = if dl <= dr {
                (left, right, dr)
            } else {
                (right, left, dl)
            };
            if d_far < best_d2 && top < MAX_DEPTH {
                stack[top] = far;
                top += 1;
            }
            if top < MAX_DEPTH {
                stack[top] = near;
                top += 1;
            }
        }
        best
    }

    fn box_distance(&self, node: u32, p: &Vec3) -> f64 {
        let n = &self.nodes[node as usize];
        box_distance_squared(p, &n.lo, &n.hi)
    }

    /// Appends to `out` (tree order) every triangle whose box meets the box `lo..hi`.
    pub(crate) fn overlapping(&self, lo: &[f64; 3], hi: &[f64; 3], out: &mut Vec<u32>) {
        let meets =
            |a_lo: &[f64; 3], a_hi: &[f64; 3]| (0..3).all(|k| a_lo[k] <= hi[k] && a_hi[k] >= lo[k]);
        let mut stack = [0u32; MAX_DEPTH];
        let mut top = usize::from(!self.nodes.is_empty());
        while top > 0 {
            top -= 1;
            let at = stack[top];
            let node = self.nodes[at as usize];
            if !meets(&node.lo, &node.hi) {
                continue;
            }
            if node.count > 0 {
                for i in node.first..node.first + node.count {
                    let (t_lo, t_hi) = box_of(std::slice::from_ref(&self.corners[i as usize]));
                    if meets(&t_lo, &t_hi) {
                        out.push(i);
                    }
                }
            } else if top + 2 <= MAX_DEPTH {
                stack[top] = node.first;
                stack[top + 1] = at + 1;
                top += 2;
            }
        }
    }

    /// The generalized winding number of the mesh at `p` (Jacobson et al. 2013): the sum of the
    /// triangles' signed solid angles over 4π, 1 inside a closed outward-oriented mesh and 0
    /// outside, and near those values off a small crack. Nodes far from `p` contribute their
    /// dipole term (Barill et al. 2018); near ones their triangles' exact solid angles.
    pub(crate) fn winding_number(&self, p: Vec3) -> f64 {
        let mut total = 0.0;
        let mut stack = [0u32; MAX_DEPTH];
        let mut top = usize::from(!self.nodes.is_empty());
        while top > 0 {
            top -= 1;
            let at = stack[top];
            let node = self.nodes[at as usize];
            let far = self.dipoles.get(at as usize).and_then(|d| {
                let r = d.centre - p;
                let dist = r.norm();
                (dist > FAR_FIELD * d.radius).then(|| d.area_normal.dot(&r) / (dist * dist * dist))
            });
            if let Some(term) = far {
                total += term;
            } else if node.count > 0 {
                for i in node.first..node.first + node.count {
                    total += solid_angle(p, &self.corners[i as usize]);
                }
            } else if top + 2 <= MAX_DEPTH {
                stack[top] = node.first;
                stack[top + 1] = at + 1;
                top += 2;
            }
        }
        total / (4.0 * std::f64::consts::PI)
    }
}

/// The signed solid angle of triangle `t` seen from `p`, positive when `p` is behind it (on the
/// side its normal points away from), by the formula of Van Oosterom and Strackee (1983):
/// `tan(Ω/2) = a·(b×c) / (|a||b||c| + (a·b)|c| + (a·c)|b| + (b·c)|a|)`.
fn solid_angle(p: Vec3, t: &[Vec3; 3]) -> f64 {
    let (a, b, c) = (t[0] - p, t[1] - p, t[2] - p);
    let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
    let numerator = a.dot(&b.cross(&c));
    let denominator = la * lb * lc + a.dot(&b) * lc + a.dot(&c) * lb + b.dot(&c) * la;
    2.0 * numerator.atan2(denominator)
}

/// The corner positions of every triangle, indexed by face: what [`Bvh::new`] takes.
pub(crate) fn corners_of(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<[Vec3; 3]> {
    triangles
        .par_iter()
        .map(|t| t.map(|v| positions[v as usize]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::mesh::{icosphere, torus};

    fn brute_nearest(corners: &[[Vec3; 3]], p: Vec3) -> f64 {
        corners
            .iter()
            .map(|t| (p - closest_point(p, t[0], t[1], t[2]).0).norm_squared())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn nearest_matches_brute_force_and_respects_the_bound() {
        let mesh = torus(1.0, 0.3, 80, 40).unwrap();
        let corners = corners_of(mesh.positions(), mesh.triangles());
        let bvh = Bvh::new(corners.clone(), false);
        assert_eq!(bvh.nodes.len(), node_count(corners.len()));
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 3.0 - 1.5
        };
        for _ in 0..300 {
            let p = Vec3::new(next(), next(), next());
            let exact = brute_nearest(&corners, p);
            let found = bvh.nearest(p, f64::INFINITY).unwrap();
            assert_eq!(found.distance_squared, exact, "{p:?}");
            let t = corners[found.face as usize];
            assert_eq!(
                (p - closest_point(p, t[0], t[1], t[2]).0).norm_squared(),
                exact
            );
            assert!(bvh.nearest(p, exact).is_none());
        }
    }

    #[test]
    fn winding_number_is_one_inside_and_zero_outside() {
        let mesh = icosphere(Vec3::zeros(), 1.0, 16).unwrap();
        let bvh = Bvh::new(corners_of(mesh.positions(), mesh.triangles()), true);
        for (p, expected) in [
            (Vec3::zeros(), 1.0),
            (Vec3::new(0.9, 0.1, 0.0), 1.0),
            (Vec3::new(0.0, -0.95, 0.05), 1.0),
            (Vec3::new(1.1, 0.0, 0.0), 0.0),
            (Vec3::new(5.0, 3.0, -2.0), 0.0),
        ] {
            let w = bvh.winding_number(p);
            assert!((w - expected).abs() < 0.05, "{p:?}: {w}");
        }
    }

    #[test]
    fn overlapping_finds_every_triangle_whose_box_meets_the_query() {
        let mesh = icosphere(Vec3::zeros(), 1.0, 8).unwrap();
        let corners = corners_of(mesh.positions(), mesh.triangles());
        let bvh = Bvh::new(corners.clone(), false);
        let (lo, hi) = ([0.2, -0.3, 0.5], [0.6, 0.1, 1.2]);
        let mut found = Vec::new();
        bvh.overlapping(&lo, &hi, &mut found);
        let mut faces: Vec<u32> = found.iter().map(|&i| bvh.face(i)).collect();
        faces.sort_unstable();
        let expected: Vec<u32> = (0..corners.len() as u32)
            .filter(|&f| {
                let (tl, th) = box_of(std::slice::from_ref(&corners[f as usize]));
                (0..3).all(|k| tl[k] <= hi[k] && th[k] >= lo[k])
            })
            .collect();
        assert!(!expected.is_empty());
        assert_eq!(faces, expected);
    }
}
