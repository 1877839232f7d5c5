//! Closed-form eigen-decomposition of small symmetric matrices, in f64.
//!
//! PCA normals need the eigenvector of the smallest eigenvalue of a 3×3 covariance for every
//! point. An iterative solver in the hot loop costs more and, in nalgebra's `symmetric_eigen`,
//! has a reported case that does not terminate (nalgebra issue #1025). The trigonometric
//! solution of the characteristic cubic (O. K. Smith, "Eigenvalues of a symmetric 3 × 3 matrix",
//! Comm. ACM 4(4), 1961; the stable form of J. Kopp, "Efficient numerical diagonalization of
//! hermitian 3×3 matrices", Int. J. Mod. Phys. C 19, 2008) always terminates, and the
//! eigenvector follows from the cross product of two rows of `A − λI`.

use crate::{Vec2, Vec3};

/// Eigenvalues of a symmetric 3×3 matrix given by its upper triangle
/// `[a00, a01, a02, a11, a12, a22]`, ascending.
pub fn sym3_eigenvalues(a: [f64; 6]) -> [f64; 3] {
    let [a00, a01, a02, a11, a12, a22] = a;
    let m = (a00 + a11 + a22) / 3.0;
    let (b00, b11, b22) = (a00 - m, a11 - m, a22 - m);
    let off = a01 * a01 + a02 * a02 + a12 * a12;
    let p2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0;
    if p2 <= 0.0 {
        return [m; 3];
    }
    let p = p2.sqrt();
    // det(B / p) / 2, clamped against rounding.
    let det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02);
    let r = (det / (2.0 * p2 * p)).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let largest = m + 2.0 * p * phi.cos();
    let smallest = m + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    let middle = 3.0 * m - largest - smallest;
    // `max`/`min` rather than `clamp`: a non-finite input must give non-finite eigenvalues for
    // the caller to flag, never a panic.
    [smallest, middle.max(smallest).min(largest), largest]
}

/// A unit eigenvector of the symmetric 3×3 matrix `a` for the eigenvalue `lambda`, or `None`
/// when `lambda` is (numerically) a repeated eigenvalue and no single direction exists.
pub fn sym3_eigenvector(a: [f64; 6], lambda: f64) -> Option<Vec3> {
    let [a00, a01, a02, a11, a12, a22] = a;
    let r0 = Vec3::new(a00 - lambda, a01, a02);
    let r1 = Vec3::new(a01, a11 - lambda, a12);
    let r2 = Vec3::new(a02, a12, a22 - lambda);
    let candidates = [r0.cross(&r1), r0.cross(&r2), r1.cross(&r2)];
    let mut best = candidates[0];
    let mut best_norm = best.norm_squared();
    for c in &candidates[1..] {
        let n = c.norm_squared();
        if n > best_norm {
            best = *c;
            best_norm = n;
        }
    }
    // The rows span a plane when lambda is simple; their cross product vanishes (relative to
    // the matrix's scale) only when lambda is repeated.
    let scale = r0
        .norm_squared()
        .max(r1.norm_squared())
        .max(r2.norm_squared());
    if best_norm <= 1e-24 * scale * scale || best_norm == 0.0 {
        return None;
    }
    Some(best / best_norm.sqrt())
}

/// Eigenvalues (ascending) of the symmetric 2×2 matrix `[[a, b], [b, c]]` and the unit
/// eigenvector of the smaller one.
pub fn sym2_smallest(a: f64, b: f64, c: f64) -> ([f64; 2], Vec2) {
    let mean = 0.5 * (a + c);
    let half = 0.5 * (a - c);
    let d = (half * half + b * b).sqrt();
    // Angle of the larger eigenvalue's eigenvector; the smaller one is perpendicular.
    let theta = if d == 0.0 { 0.0 } else { 0.5 * b.atan2(half) };
    let big = Vec2::new(theta.cos(), theta.sin());
    ([mean - d, mean + d], Vec2::new(-big.y, big.x))
}

/// An orthonormal pair `(t1, t2)` with `t1 × t2 = n` for a unit `n`, without branches on a
/// chosen axis (Duff et al., "Building an orthonormal basis, revisited", JCGT 6(1), 2017).
#[inline]
pub fn tangent_basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0_f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t1 = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let t2 = Vec3::new(b, sign + n.y * n.y * a, -n.y);
    (t1, t2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    fn full(a: [f64; 6]) -> Matrix3<f64> {
        Matrix3::new(a[0], a[1], a[2], a[1], a[3], a[4], a[2], a[4], a[5])
    }

    #[test]
    fn eigenpairs_satisfy_the_definition() {
        let cases = [
            [2.0, 0.3, -0.1, 1.0, 0.2, 0.5],
            [1.0, 0.0, 0.0, 1.0, 0.0, 1e-9],
            [4.0, 1.0, 1.0, 4.0, 1.0, 5.0],
            [1e6, 2.0, 3.0, 1e-3, 0.0, 5.0],
        ];
        for a in cases {
            let l = sym3_eigenvalues(a);
            assert!(l[0] <= l[1] && l[1] <= l[2]);
            let m = full(a);
            assert!((l.iter().sum::<f64>() - m.trace()).abs() < 1e-9 * m.norm());
            let v = sym3_eigenvector(a, l[0]).expect("simple eigenvalue");
            assert!((m * v - l[0] * v).norm() < 1e-9 * m.norm(), "{a:?}");
        }
    }

    #[test]
    fn repeated_and_zero_eigenvalues_are_reported() {
        assert_eq!(sym3_eigenvalues([3.0, 0.0, 0.0, 3.0, 0.0, 3.0]), [3.0; 3]);
        // Eigenvalues 3, 3, 6: the smallest is double.
        let a = [4.0, 1.0, 1.0, 4.0, 1.0, 4.0];
        let l = sym3_eigenvalues(a);
        assert!((l[0] - 3.0).abs() < 1e-12 && (l[2] - 6.0).abs() < 1e-12);
        assert!(sym3_eigenvector(a, l[0]).is_none());
        // Collinear points: two zero eigenvalues, no unique normal.
        let a = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let l = sym3_eigenvalues(a);
        assert!(sym3_eigenvector(a, l[0]).is_none());
    }

    #[test]
    fn two_by_two_and_tangent_basis() {
        let (l, v) = sym2_smallest(2.0, 1.0, 2.0);
        assert!((l[0] - 1.0).abs() < 1e-12 && (l[1] - 3.0).abs() < 1e-12);
        assert!((v.x + v.y).abs() < 1e-12);
        for n in [Vec3::z(), -Vec3::z(), Vec3::new(1.0, 2.0, -3.0).normalize()] {
            let (t1, t2) = tangent_basis(n);
            assert!((t1.cross(&t2) - n).norm() < 1e-12);
            assert!(t1.dot(&n).abs() < 1e-12 && (t1.norm() - 1.0).abs() < 1e-12);
        }
    }
}
