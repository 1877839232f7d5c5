//! The analytic curves: circle and ellipse.

use super::{ExactCurve, Shape2, ellipsoid_projection, require_finite_vector, require_positive};
use crate::{Result, Vec2};

/// A circle: κ = 1/r.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre, world units.
    pub center: Vec2,
    /// Radius r > 0, world units.
    pub radius: f64,
}

impl Circle {
    /// A circle; errors on a non-finite centre or a radius that is not positive and finite
    /// (within 1e±100).
    pub fn new(center: Vec2, radius: f64) -> Result<Self> {
        require_finite_vector("center", center.as_slice())?;
        Ok(Circle {
            center,
            radius: require_positive("radius", radius)?,
        })
    }

    fn outward(&self, p: Vec2) -> Vec2 {
        let offset = p - self.center;
        let length = offset.norm();
        if length > 0.0 {
            offset / length
        } else {
            Vec2::x()
        }
    }
}

impl Shape2 for Circle {
    fn name(&self) -> &'static str {
        "circle"
    }
    fn implicit(&self, p: Vec2) -> f64 {
        (p - self.center).norm_squared() - self.radius * self.radius
    }
    fn signed_distance(&self, p: Vec2) -> f64 {
        (p - self.center).norm() - self.radius
    }
    fn closest_point(&self, p: Vec2) -> Vec2 {
        self.center + self.outward(p) * self.radius
    }
    fn curvature_at(&self, q: Vec2) -> ExactCurve {
        ExactCurve {
            normal: self.outward(q),
            curvature: 1.0 / self.radius,
        }
    }
    fn bounds(&self) -> (Vec2, Vec2) {
        let r = Vec2::repeat(self.radius);
        (self.center - r, self.center + r)
    }
}

/// An axis-aligned ellipse centred at the origin, `(x/a)² + (y/b)² = 1`; at `(a, 0)` the
/// curvature is `a/b²`, at `(0, b)` it is `b/a²`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// Semi-axes (a, b) along x and y, positive.
    pub semi_axes: Vec2,
}

impl Ellipse {
    /// An ellipse; errors on a semi-axis that is not positive and finite.
    pub fn new(semi_axes: Vec2) -> Result<Self> {
        for &a in semi_axes.iter() {
            require_positive("semi_axes", a)?;
        }
        Ok(Ellipse { semi_axes })
    }
}

impl Shape2 for Ellipse {
    fn name(&self) -> &'static str {
        "ellipse"
    }
    fn implicit(&self, p: Vec2) -> f64 {
        p.component_div(&self.semi_axes).norm_squared() - 1.0
    }
    fn closest_point(&self, p: Vec2) -> Vec2 {
        Vec2::from(ellipsoid_projection::closest_point(
            self.semi_axes.into(),
            p.into(),
        ))
    }
    fn curvature_at(&self, q: Vec2) -> ExactCurve {
        // κ = (φy² φxx − 2 φx φy φxy + φx² φyy)/|∇φ|³ (eq. 3.28) with φxy = 0.
        let (a2, b2) = (
            self.semi_axes.x * self.semi_axes.x,
            self.semi_axes.y * self.semi_axes.y,
        );
        let gradient = Vec2::new(2.0 * q.x / a2, 2.0 * q.y / b2);
        let length = gradient.norm();
        let curvature = (gradient.y * gradient.y * 2.0 / a2 + gradient.x * gradient.x * 2.0 / b2)
            / (length * length * length);
        ExactCurve {
            normal: gradient / length,
            curvature,
        }
    }
    fn bounds(&self) -> (Vec2, Vec2) {
        (-self.semi_axes, self.semi_axes)
    }
}
