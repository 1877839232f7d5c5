//! Analytic surfaces with exact normals and curvatures, the ground truth for every test and
//! benchmark.
//!
//! Conventions: the implicit function is negative inside, normals point outward, and on a sphere
//! of radius R the mean curvature is `+1/R`.

use crate::Vec3;

/// Exact differential geometry at a surface point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactCurvature {
    /// Unit outward normal.
    pub normal: Vec3,
    /// Mean curvature (κ1 + κ2)/2.
    pub mean: f64,
    /// Gaussian curvature κ1 κ2.
    pub gaussian: f64,
    /// Larger principal curvature.
    pub k1: f64,
    /// Smaller principal curvature.
    pub k2: f64,
    /// Unit principal direction of κ1 (tangent). Arbitrary where κ1 = κ2.
    pub d1: Vec3,
    /// Unit principal direction of κ2 (tangent). Arbitrary where κ1 = κ2.
    pub d2: Vec3,
}

/// An analytic surface in 3D.
pub trait Shape3: Send + Sync {
    /// A short name for messages and file metadata (`"sphere"`, `"torus"`, …).
    fn name(&self) -> &'static str;
    /// An implicit function, negative inside, zero on the surface; not necessarily a distance.
    fn implicit(&self, p: Vec3) -> f64;
    /// The exact signed distance to the surface (negative inside).
    fn signed_distance(&self, p: Vec3) -> f64 {
        let q = self.closest_point(p);
        let d = (p - q).norm();
        if self.implicit(p) < 0.0 { -d } else { d }
    }
    /// The surface point closest to `p`.
    fn closest_point(&self, p: Vec3) -> Vec3;
    /// Exact normal and curvatures at the surface point `q` (which must lie on the surface).
    fn curvature_at(&self, q: Vec3) -> ExactCurvature;
    /// An axis-aligned box `(min, max)` that contains the part of the surface worth sampling.
    /// Unbounded surfaces (plane, cylinder, saddle) return the patch their constructor was given.
    fn bounds(&self) -> (Vec3, Vec3);
}

pub mod mesh;
