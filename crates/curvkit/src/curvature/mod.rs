//! Curvature estimators, one module per representation, all producing a
//! [`CurvatureField`](crate::CurvatureField).

pub mod level_set;
pub mod mesh;
pub mod point_cloud;

/// Principal curvatures from mean and Gaussian curvature: `κ1,2 = H ± sqrt(max(H² − K, 0))`.
///
/// Discrete H and K often give `H² − K` slightly below zero (docs/methods.md erratum 7); the clamp keeps
/// κ1, κ2 real. Returns `(κ1, κ2, clamped)` with `κ1 ≥ κ2`; `clamped` is true when the
/// discriminant was negative, so callers can set
/// [`Quality::CLAMPED_DISCRIMINANT`](crate::Quality::CLAMPED_DISCRIMINANT).
#[inline]
pub fn principal_from_mean_gaussian(mean: f64, gaussian: f64) -> (f64, f64, bool) {
    let discriminant = mean * mean - gaussian;
    let clamped = discriminant < 0.0;
    let root = discriminant.max(0.0).sqrt();
    (mean + root, mean - root, clamped)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn principal_curvatures_of_sphere_cylinder_and_saddle() {
        assert_eq!(principal_from_mean_gaussian(0.5, 0.25), (0.5, 0.5, false));
        assert_eq!(principal_from_mean_gaussian(0.5, 0.0), (1.0, 0.0, false));
        assert_eq!(principal_from_mean_gaussian(0.0, -4.0), (2.0, -2.0, false));
    }

    #[test]
    fn negative_discriminant_is_clamped_and_reported() {
        let (k1, k2, clamped) = principal_from_mean_gaussian(1.0, 1.0 + 1e-9);
        assert!(clamped);
        assert_eq!((k1, k2), (1.0, 1.0));
    }
}
