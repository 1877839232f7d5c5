//! Redistancing a narrow band: turning a level-set function that is not a distance into one with
//! |∇φ| ≈ 1 near the surface, which the Shape Operator needs (chapter §3.4.2, §4.1.2;
//! docs/methods.md erratum 8).
//!
//! This is a *local* redistancing, not a global eikonal solve: at every band point p the
//! distance to the zero set along the normal line is the root nearest zero of the second-order
//! Taylor model of φ along that line,
//! `φ(p − t n) ≈ φ − t |∇φ| + ½ t² nᵀ Hess(φ) n = 0`, with n = ∇φ/|∇φ| and central differences
//! on the 19-point plane stencil. It is exact where φ is quadratic along normal lines (e.g.
//! |x|² − R²) and has an O(|d|³) error otherwise — small on a band of a few Δx, which is all the
//! curvature stencils read. Far from the surface, where normal lines cross, a fast-marching or
//! fast-sweeping solve would be needed instead.

use crate::curvature::level_set::stencil::{Hessian, PAIRS, Plane, Star, norm_squared};
use crate::surface::level_set::{Block, SparseGrid};
use crate::{Error, Result};

/// φ along the normal line of a point: `φ(p − t n) ≈ value − t·slope + ½ t²·curvature`, with
/// slope |∇φ| and curvature nᵀ Hess(φ) n from central differences.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NormalLine {
    pub value: f64,
    pub slope: f64,
    pub curvature: f64,
}

impl NormalLine {
    /// The model at block index `c` of a `D`-dimensional block, `None` where the 19-point (9-point)
    /// stencil is incomplete or the gradient vanishes.
    pub fn at<const D: usize>(b: &Block, c: usize, h: f64) -> Option<NormalLine> {
        let star = Star::read::<D>(b, c);
        let g = star.gradient::<D>(0.5 / h);
        let slope = norm_squared::<D>(&g).sqrt();
        if !(slope.is_finite() && slope > 1e-12) {
            return None;
        }
        let n = g.map(|c| c / slope);
        let plane = Plane::read::<D>(b, c);
        let hess = Hessian::of::<D>(&star, &plane, 1.0 / (h * h));
        let mut curvature = 0.0;
        for (na, haa) in n.iter().zip(&hess.diagonal).take(D) {
            curvature += na * na * haa;
        }
        for (p, &(a, t)) in PAIRS.iter().enumerate().take(if D == 3 { 3 } else { 1 }) {
            curvature += 2.0 * n[a] * n[t] * hess.mixed[p];
        }
        (curvature.is_finite() && star.centre.is_finite()).then_some(NormalLine {
            value: star.centre,
            slope,
            curvature,
        })
    }

    /// The root nearest zero, in the cancellation-free form, falling back to the first-order
    /// value/slope where the parabola misses zero.
    pub fn root(&self) -> Option<f64> {
        let a = 0.5 * self.curvature;
        let disc = self.slope * self.slope - 4.0 * a * self.value;
        let t = if disc >= 0.0 {
            2.0 * self.value / (self.slope + disc.sqrt())
        } else {
            self.value / self.slope
        };
        t.is_finite().then_some(t)
    }
}

/// The local distance estimate at block index `c` of a `D`-dimensional block (see the module
/// docs), `None` where the stencil is incomplete or the gradient vanishes.
fn distance_at<const D: usize>(b: &Block, c: usize, h: f64) -> Option<f64> {
    NormalLine::at::<D>(b, c, h)?.root()
}

/// Redistances the active band of a 2D or 3D `grid` (see the module docs). Points whose 19-point
/// (9-point in 2D) stencil leaves the band or whose gradient vanishes become inactive, so the
/// band loses about one and a half layers (build it a layer wider than the curvature stencils
/// need); the sign of every point is kept.
///
/// Errors: [`Error::Empty`] when no point of the band could be redistanced.
pub fn redistance<const D: usize>(grid: &SparseGrid<D>) -> Result<SparseGrid<D>> {
    let h = grid.spacing();
    let out = grid.map_active(|b, c| distance_at::<D>(b, c, h));
    if out.active_count() == 0 {
        return Err(Error::Empty(
            "no band point has a complete stencil to redistance".into(),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NoProgress;
    use crate::Vec3;
    use crate::convert::{ShapeGridParams, ShapeValues, sparse_grid_from_shape};
    use crate::curvature::level_set::{LevelSetMethod, LevelSetParams, estimate};
    use crate::shapes::{Shape3, Sphere, Torus};

    /// A band one layer wider than the default: redistancing drops the outer layer.
    fn implicit() -> ShapeGridParams {
        ShapeGridParams {
            values: ShapeValues::Implicit,
            band_half_width: 4.0,
        }
    }

    fn shape_operator_errors(
        shape: &dyn Shape3,
        grid: &crate::surface::level_set::SparseGrid3,
    ) -> (f64, usize) {
        let f = estimate(
            grid,
            &LevelSetParams {
                method: LevelSetMethod::ShapeOperator,
                ..Default::default()
            },
            &NoProgress,
        )
        .unwrap();
        let mut max: f64 = 0.0;
        for i in 0..f.len() {
            if f.quality[i].is_valid() {
                let exact = shape.curvature_at(shape.closest_point(f.positions[i])).mean;
                max = max.max((f.mean[i] - exact).abs());
            }
        }
        (max, f.valid_count())
    }

    #[test]
    fn shape_operator_becomes_accurate_after_redistancing() {
        let s = Sphere::new(Vec3::new(0.0123, -0.0311, 0.0217), 1.0).unwrap();
        let h = 0.05;
        let raw = sparse_grid_from_shape(&s, h, &implicit()).unwrap();
        let (before, _) = shape_operator_errors(&s, &raw);
        let fixed = redistance(&raw).unwrap();
        assert!(fixed.active_count() < raw.active_count());
        // the redistanced values are the distances
        for ijk in [[20, 0, 0], [0, -21, 0], [0, 1, 19]] {
            if let Some(v) = fixed.probe(ijk) {
                let p = Vec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) * h;
                assert!((v - s.signed_distance(p)).abs() < 1e-5, "{v}");
            }
        }
        let (after, valid) = shape_operator_errors(&s, &fixed);
        eprintln!("sphere: before {before}, after {after}, {valid} valid");
        assert!(valid > 4000);
        assert!(before > 1.0, "{before}");
        assert!(after < 2e-3, "{after}");

        // a quartic implicit function: the Taylor model is no longer exact, still close
        let t = Torus::new(1.0, 0.4).unwrap();
        let raw = sparse_grid_from_shape(&t, 0.02, &implicit()).unwrap();
        let (before, _) = shape_operator_errors(&t, &raw);
        let (after, valid) = shape_operator_errors(&t, &redistance(&raw).unwrap());
        eprintln!("torus: before {before}, after {after}, {valid} valid");
        assert!(valid > 10000);
        assert!(
            before > 0.5 && after < 5e-3,
            "before {before}, after {after}"
        );
    }
}
