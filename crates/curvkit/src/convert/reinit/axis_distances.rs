//! Interface distances for level sets whose values are distances along grid lines (axis
//! distances), as ViennaLS's `MakeGeometry` writes them: φ at a point is the distance to the
//! surface along the axis whose grid line reaches it first. Such values have kinks wherever
//! that axis changes, and the Taylor roots of [`super::interface`] are not smooth there
//! (docs/reinitialization.md, "Grid-line distances").
//!
//! What such values do say exactly: on a sign-change edge along axis a whose ends both hold
//! distances along a, |φ(p)| + |φ(q)| = Δx, and the crossing p + |φ(p)|·eₐ lies on the surface.
//! The interface pass records these *consistent* edges; where they are a large
//! share of all sign-change edges, the band holds axis distances (on a general level set, and on
//! an exact distance except where the normal lies along an axis, the sum is below Δx). Each
//! point near the interface then takes its distance to a quadric height function fitted by
//! weighted least squares to the consistent crossings around its foot, in the frame of its
//! normal (a moving-least-squares surface, smooth in the point). The orientation of every
//! crossing (which way φ increases along its edge) must agree with the point's normal, so the
//! two faces of a thin sheet never mix.

use std::collections::HashMap;
use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::{Matrix6, Vector3, Vector6};
use rayon::prelude::*;

use super::interface::{ConsistentEdge, Interface, NEAR};
use crate::curvature::point_cloud::eigen::tangent_basis;
use crate::surface::level_set::{Grid, SparseGrid};

/// The band is taken for axis distances when at least this share of its sign-change edges is
/// consistent (about half are on the grid-line sphere, almost none on other level sets).
const MIN_SHARE: f64 = 0.3;
/// Radius of the fit, in spacings, about the point's foot. At 2.5Δx the patches where two axes
/// tie hold too few consistent crossings (docs/reinitialization.md).
const FIT_RADIUS: f64 = 3.5;
/// At most this many crossings enter one fit (the nearest).
const MAX_CROSSINGS: usize = 96;
/// A fitted distance may differ from the value it starts from (the Taylor root, or φ itself,
/// which exceeds the distance by up to √3) by at most this many spacings, else it is not used.
const MAX_MOVE: f64 = 0.8;
/// Fewer crossings than this leave the point's Taylor root as it is.
const MIN_CROSSINGS: usize = 12;

/// When the band holds axis distances, replaces `points` by the band points within
/// [`NEAR`] spacings of the fitted surface with their distances to it (interface points whose
/// fit fails keep their value); leaves them otherwise. Returns whether it did.
///
/// The candidates are the points with |φ| ≤ √3·[`NEAR`]·Δx: an axis distance is at least the
/// distance and at most √3 times it. Points the Taylor root had rejected (near the kinks, where
/// the second derivative of grid-line values is large) are among them; left to the march, their
/// error would not be smooth.
pub(super) fn refine(grid: &SparseGrid<3>, interface: &mut Interface<3>) -> bool {
    let h = grid.spacing();
    let found = interface.consistent.len();
    if found < MIN_CROSSINGS || (found as f64) < MIN_SHARE * interface.edges as f64 {
        return false;
    }
    let edges = &interface.consistent;
    let positions: Vec<[f64; 3]> = edges.iter().map(|e| crossing(grid, e)).collect();
    let points = &mut interface.points;
    let Ok(tree) = ImmutableKdTree::<f64, 3>::new_from_slice(&positions) else {
        return false;
    };
    let before: HashMap<[i64; 3], f64> = points
        .iter()
        .filter(|p| p.2)
        .map(|&(index, d, _)| (index, d))
        .collect();
    let reach = 3f64.sqrt() * NEAR * h;
    let candidates: Vec<([i64; 3], f64)> = grid
        .active_points()
        .filter(|(_, v)| v.abs() <= reach)
        .collect();
    *points = candidates
        .par_iter()
        .filter_map(|&(index, v)| {
            let interface = before.get(&index).copied();
            let start = interface.unwrap_or(v);
            match fitted_distance(grid, &tree, edges, &positions, index, start, h) {
                Some(d) if interface.is_some() || d.abs() <= NEAR * h => {
                    Some((index, d, interface.is_some()))
                }
                _ => interface.map(|d| (index, d, true)),
            }
        })
        .collect();
    true
}

/// The signed distance from grid point `index` (starting value `d`) to the quadric fitted to the
/// consistent crossings around its foot, or `None` where the fit is not possible (too few
/// crossings, a singular system, no normal) or moves the point by more than [`MAX_MOVE`]. The
/// first fit is in the frame of φ's central-difference gradient, which grid-line values tilt by
/// some degrees near their kinks; the second in the frame of the first quadric's normal at the
/// point's closest point on it.
fn fitted_distance(
    grid: &SparseGrid<3>,
    tree: &ImmutableKdTree<f64, 3>,
    edges: &[ConsistentEdge<3>],
    positions: &[[f64; 3]],
    index: [i64; 3],
    d: f64,
    h: f64,
) -> Option<f64> {
    let p: Vector3<f64> = grid.world(index);
    let mut normal = normal_at(grid, index)?;
    let mut foot = p - normal * d;
    let mut fitted = d;
    for _ in 0..2 {
        let frame = Frame::new(foot, normal, h);
        let quadric = fit(tree, edges, positions, &frame)?;
        let local = frame.local(&p);
        let (u, v, signed) = closest_on_quadric(&quadric, local)?;
        fitted = h * signed;
        let z = quadric_height(&quadric, u, v);
        foot = frame.world(&Vector3::new(u, v, z));
        let (zu, zv) = quadric_slopes(&quadric, u, v);
        normal = (frame.normal - frame.t1 * zu - frame.t2 * zv).try_normalize(0.0)?;
        if !(foot.iter().all(|c| c.is_finite()) && normal.iter().all(|c| c.is_finite())) {
            return None;
        }
    }
    ((fitted - d).abs() <= MAX_MOVE * h && (fitted == 0.0 || fitted.signum() == d.signum()))
        .then_some(fitted)
}

/// A local frame in units of the spacing: origin, tangents and normal.
struct Frame {
    origin: Vector3<f64>,
    t1: Vector3<f64>,
    t2: Vector3<f64>,
    normal: Vector3<f64>,
    h: f64,
}

impl Frame {
    fn new(origin: Vector3<f64>, normal: Vector3<f64>, h: f64) -> Frame {
        let (t1, t2) = tangent_basis(normal);
        Frame {
            origin,
            t1,
            t2,
            normal,
            h,
        }
    }

    fn local(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let x = (x - self.origin) / self.h;
        Vector3::new(x.dot(&self.t1), x.dot(&self.t2), x.dot(&self.normal))
    }

    fn world(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.origin + (self.t1 * x.x + self.t2 * x.y + self.normal * x.z) * self.h
    }
}

/// The coefficients of `z = c₀ + c₁u + c₂v + c₃u² + c₄uv + c₅v²` fitted in `frame` by weighted
/// least squares to the crossings within [`FIT_RADIUS`] of its origin that face its normal.
fn fit(
    tree: &ImmutableKdTree<f64, 3>,
    edges: &[ConsistentEdge<3>],
    positions: &[[f64; 3]],
    frame: &Frame,
) -> Option<Vector6<f64>> {
    let radius = FIT_RADIUS * frame.h;
    let query: [f64; 3] = frame.origin.into();
    let found = tree
        .query(&query)
        .nearest_n::<SquaredEuclidean<f64>>(NonZeroUsize::new(MAX_CROSSINGS)?)
        .within(radius * radius)
        .execute();
    let mut normal_matrix = Matrix6::zeros();
    let mut rhs = Vector6::zeros();
    let mut used = 0;
    for hit in found.iter() {
        let (edge, position) = (edges[hit.item as usize], positions[hit.item as usize]);
        // φ rises along the edge as along the normal: the same face of the surface
        if (frame.normal[edge.axis] > 0.0) != edge.rising {
            continue;
        }
        let x = frame.local(&Vector3::from(position));
        let r = x.norm() / FIT_RADIUS;
        let weight = (1.0 - r).max(0.0).powi(4) * (4.0 * r + 1.0);
        let basis = Vector6::new(1.0, x.x, x.y, x.x * x.x, x.x * x.y, x.y * x.y);
        normal_matrix += basis * basis.transpose() * weight;
        rhs += basis * (x.z * weight);
        used += 1;
    }
    if used < MIN_CROSSINGS {
        return None;
    }
    Some(normal_matrix.cholesky()?.solve(&rhs))
}

fn quadric_height(c: &Vector6<f64>, u: f64, v: f64) -> f64 {
    c[0] + c[1] * u + c[2] * v + c[3] * u * u + c[4] * u * v + c[5] * v * v
}

fn quadric_slopes(c: &Vector6<f64>, u: f64, v: f64) -> (f64, f64) {
    (
        c[1] + 2.0 * c[3] * u + c[4] * v,
        c[2] + c[4] * u + 2.0 * c[5] * v,
    )
}

/// The closest point `(u, v)` of the quadric to `x` and the signed distance (positive above
/// it): Newton's method on the squared distance, from the point's own `(u, v)`.
fn closest_on_quadric(c: &Vector6<f64>, x: Vector3<f64>) -> Option<(f64, f64, f64)> {
    let (mut u, mut v) = (x.x, x.y);
    for _ in 0..8 {
        let gap = quadric_height(c, u, v) - x.z;
        let (zu, zv) = quadric_slopes(c, u, v);
        let (gu, gv) = (u - x.x + gap * zu, v - x.y + gap * zv);
        let (a, b, e) = (
            1.0 + zu * zu + gap * 2.0 * c[3],
            zu * zv + gap * c[4],
            1.0 + zv * zv + gap * 2.0 * c[5],
        );
        let det = a * e - b * b;
        if !(det.is_finite() && det > 0.0) {
            return None;
        }
        u -= (e * gu - b * gv) / det;
        v -= (a * gv - b * gu) / det;
    }
    let gap = x.z - quadric_height(c, u, v);
    let distance = ((u - x.x).powi(2) + (v - x.y).powi(2) + gap * gap).sqrt();
    distance.is_finite().then(|| (u, v, distance.copysign(gap)))
}

/// Where the consistent edge `e` meets the surface, in world coordinates.
fn crossing(grid: &SparseGrid<3>, e: &ConsistentEdge<3>) -> [f64; 3] {
    let mut position: [f64; 3] = grid.world(e.index).into();
    position[e.axis] += e.offset;
    position
}

/// The unit gradient of φ at a grid point by central differences, where both neighbours on
/// every axis are stored.
fn normal_at(grid: &SparseGrid<3>, index: [i64; 3]) -> Option<Vector3<f64>> {
    let mut g = Vector3::zeros();
    for axis in 0..3 {
        let (mut up, mut down) = (index, index);
        up[axis] += 1;
        down[axis] -= 1;
        g[axis] = grid.probe(up)? - grid.probe(down)?;
    }
    let n = g.norm();
    (n > 0.0 && n.is_finite()).then(|| g / n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;
    use crate::convert::reinit::interface::interface_points;
    use crate::convert::{ShapeGridParams, ShapeValues, sparse_grid_from_shape};
    use crate::shapes::Sphere;

    /// Bands of exact distances, or of other implicit values, are left to the Taylor roots: on
    /// them almost no sign-change edge has |φ(p)| + |φ(q)| = Δx.
    #[test]
    fn distances_and_implicit_values_are_not_taken_for_axis_distances() {
        let sphere = Sphere::new(Vec3::new(0.013, -0.021, 0.007), 1.0).unwrap();
        for values in [ShapeValues::SignedDistance, ShapeValues::Implicit] {
            let params = ShapeGridParams {
                values,
                ..Default::default()
            };
            let grid = sparse_grid_from_shape(&sphere, 0.05, &params).unwrap();
            let mut interface = interface_points(&grid);
            let before = interface.points.clone();
            assert!(!refine(&grid, &mut interface), "{values:?}");
            assert_eq!(interface.points, before);
        }
    }
}
