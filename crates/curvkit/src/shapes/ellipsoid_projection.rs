//! Closest point on an axis-aligned ellipse or ellipsoid `Σ (xᵢ/eᵢ)² = 1`.
//!
//! The closest point `q` to `p` satisfies `qᵢ = eᵢ² pᵢ / (t + eᵢ²)` for the Lagrange multiplier `t`
//! that puts `q` on the surface, i.e. the root of `G(t) = Σ (eᵢ pᵢ / (t + eᵢ²))² − 1`. Working in the
//! first octant with the semi-axes sorted in decreasing order, `G` is convex and decreasing on
//! `t > −e_min²`, so a bracketed Newton iteration converges. When the component along the
//! smallest axis is zero the root may sit at the pole `t = −e_min²` (points near the centre of a
//! flat ellipsoid, whose closest point leaves the coordinate plane); that case is solved in closed
//! form, otherwise the problem drops one dimension. This is the classic robust construction
//! (D. Eberly, "Distance from a point to an ellipse, an ellipsoid, or a hyperellipsoid").

/// Closest point on the ellipsoid with the given semi-axes to `p`, in `N ≤ 3` dimensions.
pub(crate) fn closest_point<const N: usize>(semi_axes: [f64; N], p: [f64; N]) -> [f64; N] {
    let mut order: [usize; N] = std::array::from_fn(|i| i);
    order.sort_by(|&a, &b| semi_axes[b].total_cmp(&semi_axes[a]));
    let sorted_axes: [f64; N] = std::array::from_fn(|i| semi_axes[order[i]]);
    let sorted_point: [f64; N] = std::array::from_fn(|i| p[order[i]].abs());
    let mut sorted_closest = [0.0; N];
    closest_in_first_octant(&sorted_axes, &sorted_point, &mut sorted_closest);
    let mut closest = [0.0; N];
    for (i, &axis) in order.iter().enumerate() {
        closest[axis] = sorted_closest[i].copysign(p[axis]);
    }
    closest
}

/// `e` sorted decreasing, `y ≥ 0` componentwise; writes the closest point into `q`.
fn closest_in_first_octant(e: &[f64], y: &[f64], q: &mut [f64]) {
    let last = e.len() - 1;
    if last == 0 {
        q[0] = e[0];
        return;
    }
    if y[last] > 0.0 {
        let t = multiplier_root(e, y);
        for i in 0..=last {
            q[i] = e[i] * e[i] * y[i] / (t + e[i] * e[i]);
        }
        return;
    }
    let smallest_squared = e[last] * e[last];
    let mut off_plane_sum = 0.0;
    let mut off_plane_possible = true;
    for i in 0..last {
        let gap = e[i] * e[i] - smallest_squared;
        if gap > 0.0 {
            let scaled = e[i] * y[i] / gap;
            off_plane_sum += scaled * scaled;
        } else if y[i] > 0.0 {
            off_plane_possible = false;
        }
    }
    if off_plane_possible && off_plane_sum < 1.0 {
        for i in 0..last {
            let gap = e[i] * e[i] - smallest_squared;
            q[i] = if gap > 0.0 {
                e[i] * e[i] * y[i] / gap
            } else {
                0.0
            };
        }
        q[last] = e[last] * (1.0 - off_plane_sum).max(0.0).sqrt();
    } else {
        closest_in_first_octant(&e[..last], &y[..last], &mut q[..last]);
        q[last] = 0.0;
    }
}

/// The root of `G(t) = Σ (eᵢ yᵢ/(t + eᵢ²))² − 1` on `t > −e_last²`, where `y_last > 0`.
fn multiplier_root(e: &[f64], y: &[f64]) -> f64 {
    let g = |t: f64| -> (f64, f64) {
        let mut value = -1.0;
        let mut slope = 0.0;
        for (&ei, &yi) in e.iter().zip(y) {
            let ratio = ei * yi / (t + ei * ei);
            value += ratio * ratio;
            slope -= 2.0 * ratio * ratio / (t + ei * ei);
        }
        (value, slope)
    };
    let smallest_squared = e[e.len() - 1] * e[e.len() - 1];
    let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut lo = -smallest_squared;
    let mut hi = e[0] * norm;
    // Start on the left of the root, where Newton on a convex decreasing function is monotone.
    let mut t = -smallest_squared + e[e.len() - 1] * y[y.len() - 1];
    for _ in 0..200 {
        let (value, slope) = g(t);
        if value == 0.0 {
            return t;
        }
        if value > 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        let newton = t - value / slope;
        let next = if newton > lo && newton < hi && slope < 0.0 {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - t).abs() <= 1e-15 * (1.0 + next.abs()) {
            return next;
        }
        t = next;
    }
    t
}
