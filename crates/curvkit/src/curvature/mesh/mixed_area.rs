//! What one face contributes to one of its corners: the cotangent weights of the Laplace–Beltrami
//! operator and the corner's share of the mixed Voronoi area (Meyer et al. 2003, Algorithm 1;
//! chapter §3.3).

use super::well_shaped::SLIVER_COT;
use crate::Vec3;

/// What one face contributes to one of its corners.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct CornerTerms {
    /// `½ (cot_k (x_i − x_j) + cot_j (x_i − x_k))`: this face's part of the cotangent Laplacian
    /// (the chapter's `½ Σ (cot α_ij + cot β_ij)(x_i − x_j)`, split by face).
    pub(super) laplacian: Vec3,
    /// This face's part of the mixed area (Algorithm 1).
    pub(super) area: f64,
    /// `(cos θ, sin θ)·|a||b|` of the interior angle θ at the corner: `(a·b, |a × b|)`.
    pub(super) angle_vector: (f64, f64),
    /// Unit face normal.
    pub(super) normal: Vec3,
    /// A cotangent was clamped.
    pub(super) clamped: bool,
    /// One of the face's angles is below
    /// [`WELL_SHAPED_MIN_ANGLE_DEGREES`](super::WELL_SHAPED_MIN_ANGLE_DEGREES).
    pub(super) sliver: bool,
}

/// Corner `i` of the (non-degenerate) triangle `(x_i, x_j, x_k)`. Always inlined, so that the
/// terms stay in registers in both callers (docs/performance.md, mesh curvature).
#[inline(always)]
pub(super) fn corner_terms(xi: Vec3, xj: Vec3, xk: Vec3, cot_limit: f64) -> CornerTerms {
    let a = xj - xi;
    let b = xk - xi;
    let c = xk - xj;
    let n = a.cross(&b);
    let twice_area = n.norm();
    let dot_i = a.dot(&b);
    let dot_j = -a.dot(&c);
    let dot_k = b.dot(&c);
    // One division per corner: cotangents and the unit normal share the reciprocal.
    let inv = 1.0 / twice_area;
    let cot_j = dot_j * inv;
    let cot_k = dot_k * inv;
    let clamped = cot_j.abs() > cot_limit || cot_k.abs() > cot_limit;
    let sliver = cot_j.max(cot_k).max(dot_i * inv) > SLIVER_COT;
    let (cj, ck) = (
        cot_j.clamp(-cot_limit, cot_limit),
        cot_k.clamp(-cot_limit, cot_limit),
    );
    let area = 0.5 * twice_area;
    let mixed = if dot_i < 0.0 {
        0.5 * area
    } else if dot_j < 0.0 || dot_k < 0.0 {
        0.25 * area
    } else {
        // Voronoi share of a non-obtuse triangle (chapter eq. 3.9 restricted to one face); exact
        // geometry, so the unclamped cotangents (both ≥ 0 here).
        0.125 * (cot_k * a.norm_squared() + cot_j * b.norm_squared())
    };
    CornerTerms {
        laplacian: -0.5 * (ck * a + cj * b),
        area: mixed,
        angle_vector: (dot_i, twice_area),
        normal: n * inv,
        clamped,
        sliver,
    }
}

/// The corner of triangle `t` at vertex `v` and the two vertices after it in face order.
#[inline]
pub(super) fn rotate_to(t: [u32; 3], v: u32) -> (usize, [u32; 3]) {
    if t[0] == v {
        (0, t)
    } else if t[1] == v {
        (1, [t[1], t[2], t[0]])
    } else {
        (2, [t[2], t[0], t[1]])
    }
}
