//! Analytic surfaces and curves with exact normals and curvatures: the ground truth for every
//! test and benchmark.
//!
//! Conventions (docs/methods.md): the implicit function is negative inside, normals point outward
//! (`n = ∇φ/|∇φ|`), and `H = ½ ∇·n`, so a sphere of radius R has `H = +1/R`.
//!
//! Every shape gives an implicit function (not necessarily a distance), the exact signed distance
//! (closed form where one exists, otherwise through a converged closest-point solve), the closest
//! surface point, and the exact differential geometry at any surface point.

mod curves;
mod ellipsoid_projection;
pub mod features;
pub mod mesh;
pub mod sample;
mod surfaces;

pub use curves::{Circle, Ellipse};
pub use features::{Feature, FeatureKind, FeatureShape};
pub use surfaces::{Cylinder, Ellipsoid, Plane, Saddle, Sphere, Torus};

use crate::{Error, Quality, Result, Sample, Vec2, Vec3};
use nalgebra::Matrix3;

/// An analytic surface in 3D.
pub trait Shape3: Send + Sync {
    /// A short name for messages and file metadata (`"sphere"`, `"torus"`, …).
    fn name(&self) -> &'static str;
    /// An implicit function, negative inside, zero on the surface; not necessarily a distance
    /// (for the sphere it is `|x − c|² − R²`, the classic non-distance level set).
    fn implicit(&self, p: Vec3) -> f64;
    /// The exact signed distance to the surface (negative inside).
    fn signed_distance(&self, p: Vec3) -> f64 {
        let distance = (p - self.closest_point(p)).norm();
        if self.implicit(p) < 0.0 {
            -distance
        } else {
            distance
        }
    }
    /// The surface point closest to `p`. Where the closest point is not unique (the medial axis)
    /// one of them is returned.
    fn closest_point(&self, p: Vec3) -> Vec3;
    /// Exact normal and curvatures at the surface point `q`, as the [`Sample`] an estimator
    /// would report there: position `q`, quality [`Quality::GOOD`], `d2 = n × d1` (`d1`
    /// arbitrary where κ1 = κ2). `q` should lie on the surface (use [`Shape3::closest_point`]
    /// first); off the surface the result belongs to the level set of the implicit function
    /// through `q`.
    fn curvature_at(&self, q: Vec3) -> Sample;
    /// An axis-aligned box `(min, max)` that contains the part of the surface worth sampling.
    /// Unbounded surfaces (plane, cylinder, saddle) return the patch their constructor was given.
    fn bounds(&self) -> (Vec3, Vec3);
}

/// Exact geometry at a point of a curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactCurve {
    /// Unit outward normal.
    pub normal: Vec2,
    /// Signed curvature, positive on a convex curve with outward normals (circle: `+1/r`).
    pub curvature: f64,
}

/// An analytic closed curve in 2D.
pub trait Shape2: Send + Sync {
    /// A short name (`"circle"`, `"ellipse"`).
    fn name(&self) -> &'static str;
    /// An implicit function, negative inside; not necessarily a distance.
    fn implicit(&self, p: Vec2) -> f64;
    /// The exact signed distance to the curve (negative inside).
    fn signed_distance(&self, p: Vec2) -> f64 {
        let distance = (p - self.closest_point(p)).norm();
        if self.implicit(p) < 0.0 {
            -distance
        } else {
            distance
        }
    }
    /// The curve point closest to `p`.
    fn closest_point(&self, p: Vec2) -> Vec2;
    /// Exact normal and curvature at the curve point `q`.
    fn curvature_at(&self, q: Vec2) -> ExactCurve;
    /// An axis-aligned box `(min, max)` containing the curve.
    fn bounds(&self) -> (Vec2, Vec2);
}

/// A unit vector perpendicular to `n`, chosen continuously away from the poles of the axis `n` is
/// least aligned with, and the third vector of the right-handed frame `(t1, t2, n)`.
pub fn tangent_frame(n: Vec3) -> (Vec3, Vec3) {
    let helper = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        Vec3::x()
    } else if n.y.abs() <= n.z.abs() {
        Vec3::y()
    } else {
        Vec3::z()
    };
    let t1 = (helper - n * n.dot(&helper)).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

/// Exact geometry of the level set of φ through `position`, from φ's gradient and Hessian there.
///
/// The shape operator is the tangential part of `Hess(φ)/|∇φ|` (eq. 3.21; docs/methods.md erratum 2);
/// its eigenvalues in an orthonormal tangent basis are κ1 ≥ κ2 and its eigenvectors the principal
/// directions. With `n = ∇φ/|∇φ|` this gives `H = ½∇·n`, so a sphere is positive.
pub fn curvature_from_implicit(position: Vec3, gradient: Vec3, hessian: &Matrix3<f64>) -> Sample {
    let length = gradient.norm();
    let normal = gradient / length;
    let (t1, t2) = tangent_frame(normal);
    let a = t1.dot(&(hessian * t1)) / length;
    let b = t1.dot(&(hessian * t2)) / length;
    let d = t2.dot(&(hessian * t2)) / length;
    let mean = 0.5 * (a + d);
    let half_gap = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let angle = 0.5 * (2.0 * b).atan2(a - d);
    let d1 = t1 * angle.cos() + t2 * angle.sin();
    Sample {
        position,
        normal,
        mean,
        gaussian: a * d - b * b,
        k1: mean + half_gap,
        k2: mean - half_gap,
        d1,
        d2: normal.cross(&d1),
        quality: Quality::GOOD,
    }
}

/// The sizes and coordinates shapes accept: within 10^±100, so that squares, sums of squares
/// (distances) and curvatures such as 1/R² stay finite and non-zero in f64. A sphere of radius
/// 1e300 had |p| overflow to inf at every grid point; one of radius 1e-200 had K = inf.
const MAGNITUDE: std::ops::RangeInclusive<f64> = 1e-100..=1e100;

fn require_positive(name: &'static str, value: f64) -> Result<f64> {
    if MAGNITUDE.contains(&value) {
        Ok(value)
    } else {
        Err(Error::parameter(
            name,
            format!("must be a positive finite number within 1e±100, got {value}"),
        ))
    }
}

/// A position: finite, every coordinate at most 1e100 in magnitude (see [`MAGNITUDE`]).
fn require_finite_vector(name: &'static str, v: &[f64]) -> Result<()> {
    if v.iter().all(|x| x.abs() <= *MAGNITUDE.end()) {
        Ok(())
    } else {
        Err(Error::parameter(
            name,
            format!("must be finite, each coordinate within ±1e100, got {v:?}"),
        ))
    }
}

#[cfg(test)]
mod tests;
