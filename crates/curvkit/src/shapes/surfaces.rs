//! The analytic surfaces: sphere, plane, cylinder, torus, ellipsoid and saddle.

use super::{
    Shape3, curvature_from_implicit, ellipsoid_projection, require_finite_vector, require_positive,
    tangent_frame,
};
use crate::{Error, Quality, Result, Sample, Vec3};
use nalgebra::Matrix3;

/// A sphere: H = 1/R, K = 1/R² everywhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre, world units.
    pub center: Vec3,
    /// Radius R > 0, world units.
    pub radius: f64,
}

impl Sphere {
    /// A sphere; errors on a non-finite centre or a radius that is not positive and finite
    /// (within 1e±100).
    pub fn new(center: Vec3, radius: f64) -> Result<Self> {
        require_finite_vector("center", center.as_slice())?;
        Ok(Sphere {
            center,
            radius: require_positive("radius", radius)?,
        })
    }

    fn outward(&self, p: Vec3) -> Vec3 {
        let offset = p - self.center;
        let length = offset.norm();
        if length > 0.0 {
            offset / length
        } else {
            Vec3::x()
        }
    }
}

impl Shape3 for Sphere {
    fn name(&self) -> &'static str {
        "sphere"
    }
    fn implicit(&self, p: Vec3) -> f64 {
        (p - self.center).norm_squared() - self.radius * self.radius
    }
    fn signed_distance(&self, p: Vec3) -> f64 {
        (p - self.center).norm() - self.radius
    }
    fn closest_point(&self, p: Vec3) -> Vec3 {
        self.center + self.outward(p) * self.radius
    }
    fn curvature_at(&self, q: Vec3) -> Sample {
        let normal = self.outward(q);
        let (d1, d2) = tangent_frame(normal);
        let k = 1.0 / self.radius;
        Sample {
            position: q,
            normal,
            mean: k,
            gaussian: k * k,
            k1: k,
            k2: k,
            d1,
            d2,
            quality: Quality::GOOD,
        }
    }
    fn bounds(&self) -> (Vec3, Vec3) {
        let r = Vec3::repeat(self.radius);
        (self.center - r, self.center + r)
    }
}

/// A plane through `point` with unit `normal` (the side the normal points to is outside);
/// `half_extent` bounds the patch worth sampling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point of the plane.
    pub point: Vec3,
    /// Unit normal, pointing outside.
    pub normal: Vec3,
    /// Half the side of the square patch worth sampling, centred on `point`.
    pub half_extent: f64,
}

impl Plane {
    /// A plane; `normal` need not be unit length. Errors on non-finite input, a zero normal or
    /// a half-extent that is not positive.
    pub fn new(point: Vec3, normal: Vec3, half_extent: f64) -> Result<Self> {
        require_finite_vector("point", point.as_slice())?;
        if !normal.iter().all(|x| x.is_finite()) {
            return Err(Error::parameter(
                "normal",
                format!("must be finite, got {normal:?}"),
            ));
        }
        // Scaled by its largest component first: the norm of (1e200, 1e200, 0) overflows to
        // inf and that of (1e-320, 0, 0) underflows to 0, yet both are valid directions.
        let largest = normal.amax();
        if largest == 0.0 {
            return Err(Error::parameter("normal", "must not be the zero vector"));
        }
        let scaled = normal / largest;
        Ok(Plane {
            point,
            normal: scaled / scaled.norm(),
            half_extent: require_positive("half_extent", half_extent)?,
        })
    }
}

impl Shape3 for Plane {
    fn name(&self) -> &'static str {
        "plane"
    }
    fn implicit(&self, p: Vec3) -> f64 {
        self.normal.dot(&(p - self.point))
    }
    fn signed_distance(&self, p: Vec3) -> f64 {
        self.implicit(p)
    }
    fn closest_point(&self, p: Vec3) -> Vec3 {
        p - self.normal * self.implicit(p)
    }
    fn curvature_at(&self, q: Vec3) -> Sample {
        let (d1, d2) = tangent_frame(self.normal);
        Sample {
            position: q,
            normal: self.normal,
            mean: 0.0,
            gaussian: 0.0,
            k1: 0.0,
            k2: 0.0,
            d1,
            d2,
            quality: Quality::GOOD,
        }
    }
    fn bounds(&self) -> (Vec3, Vec3) {
        let h = Vec3::repeat(self.half_extent);
        (self.point - h, self.point + h)
    }
}

/// An infinite circular cylinder around the z axis: κ1 = 1/r around the axis, κ2 = 0 along it,
/// H = 1/(2r), K = 0. `half_length` bounds the part worth sampling (|z| ≤ half_length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Radius r > 0.
    pub radius: f64,
    /// Half the length of the part worth sampling, along z.
    pub half_length: f64,
}

impl Cylinder {
    /// A cylinder; errors on a radius or half-length that is not positive and finite.
    pub fn new(radius: f64, half_length: f64) -> Result<Self> {
        Ok(Cylinder {
            radius: require_positive("radius", radius)?,
            half_length: require_positive("half_length", half_length)?,
        })
    }

    fn radial(p: Vec3) -> Vec3 {
        let rho = p.x.hypot(p.y);
        if rho > 0.0 {
            Vec3::new(p.x / rho, p.y / rho, 0.0)
        } else {
            Vec3::x()
        }
    }
}

impl Shape3 for Cylinder {
    fn name(&self) -> &'static str {
        "cylinder"
    }
    fn implicit(&self, p: Vec3) -> f64 {
        p.x * p.x + p.y * p.y - self.radius * self.radius
    }
    fn signed_distance(&self, p: Vec3) -> f64 {
        p.x.hypot(p.y) - self.radius
    }
    fn closest_point(&self, p: Vec3) -> Vec3 {
        let radial = Self::radial(p) * self.radius;
        Vec3::new(radial.x, radial.y, p.z)
    }
    fn curvature_at(&self, q: Vec3) -> Sample {
        let normal = Self::radial(q);
        let k = 1.0 / self.radius;
        Sample {
            position: q,
            normal,
            mean: 0.5 * k,
            gaussian: 0.0,
            k1: k,
            k2: 0.0,
            d1: Vec3::z().cross(&normal),
            d2: Vec3::z(),
            quality: Quality::GOOD,
        }
    }
    fn bounds(&self) -> (Vec3, Vec3) {
        let h = Vec3::new(self.radius, self.radius, self.half_length);
        (-h, h)
    }
}

/// A ring torus around the z axis, centred at the origin, with tube centre radius `major` and
/// tube radius `minor` (`major > minor`). κ1 = 1/minor around the tube; κ2 = cos v/(major + minor
/// cos v) along the parallels, where v is the angle around the tube measured from the outer
/// equator, so K > 0 on the outer side and K < 0 on the inner side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torus {
    /// Distance from the centre to the tube's centre line.
    pub major: f64,
    /// Tube radius, smaller than `major`.
    pub minor: f64,
}

impl Torus {
    /// A ring torus; errors unless `major > minor > 0`, both finite.
    pub fn new(major: f64, minor: f64) -> Result<Self> {
        let major = require_positive("major", major)?;
        let minor = require_positive("minor", minor)?;
        if minor >= major {
            return Err(Error::parameter(
                "minor",
                format!(
                    "must be smaller than the major radius {major} (a ring torus), got {minor}"
                ),
            ));
        }
        Ok(Torus { major, minor })
    }

    /// The point of the tube's centre circle nearest to `p`.
    fn tube_centre(&self, p: Vec3) -> Vec3 {
        let rho = p.x.hypot(p.y);
        let (cos, sin) = if rho > 0.0 {
            (p.x / rho, p.y / rho)
        } else {
            (1.0, 0.0)
        };
        Vec3::new(self.major * cos, self.major * sin, 0.0)
    }

    fn tube_outward(&self, p: Vec3) -> Vec3 {
        let centre = self.tube_centre(p);
        let offset = p - centre;
        let length = offset.norm();
        if length > 0.0 {
            offset / length
        } else {
            centre / self.major
        }
    }
}

impl Shape3 for Torus {
    fn name(&self) -> &'static str {
        "torus"
    }
    fn implicit(&self, p: Vec3) -> f64 {
        let tube = p.x.hypot(p.y) - self.major;
        tube * tube + p.z * p.z - self.minor * self.minor
    }
    fn signed_distance(&self, p: Vec3) -> f64 {
        (p - self.tube_centre(p)).norm() - self.minor
    }
    fn closest_point(&self, p: Vec3) -> Vec3 {
        self.tube_centre(p) + self.tube_outward(p) * self.minor
    }
    fn curvature_at(&self, q: Vec3) -> Sample {
        let normal = self.tube_outward(q);
        let radial = self.tube_centre(q) / self.major;
        let cos_v = normal.dot(&radial);
        let k1 = 1.0 / self.minor;
        let k2 = cos_v / (self.major + self.minor * cos_v);
        let along_parallel = Vec3::z().cross(&radial);
        Sample {
            position: q,
            normal,
            mean: 0.5 * (k1 + k2),
            gaussian: k1 * k2,
            k1,
            k2,
            d1: along_parallel.cross(&normal),
            d2: along_parallel,
            quality: Quality::GOOD,
        }
    }
    fn bounds(&self) -> (Vec3, Vec3) {
        let outer = self.major + self.minor;
        let h = Vec3::new(outer, outer, self.minor);
        (-h, h)
    }
}

/// An axis-aligned ellipsoid centred at the origin, `Σ (xᵢ/aᵢ)² = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Semi-axes (a, b, c) along x, y and z, positive.
    pub semi_axes: Vec3,
}

impl Ellipsoid {
    /// An ellipsoid; errors on a semi-axis that is not positive and finite.
    pub fn new(semi_axes: Vec3) -> Result<Self> {
        for &a in semi_axes.iter() {
            require_positive("semi_axes", a)?;
        }
        Ok(Ellipsoid { semi_axes })
    }
}

impl Shape3 for Ellipsoid {
    fn name(&self) -> &'static str {
        "ellipsoid"
    }
    fn implicit(&self, p: Vec3) -> f64 {
        p.component_div(&self.semi_axes).norm_squared() - 1.0
    }
    fn closest_point(&self, p: Vec3) -> Vec3 {
        Vec3::from(ellipsoid_projection::closest_point(
            self.semi_axes.into(),
            p.into(),
        ))
    }
    fn curvature_at(&self, q: Vec3) -> Sample {
        let inverse_squares = self.semi_axes.map(|a| 1.0 / (a * a));
        let gradient = 2.0 * q.component_mul(&inverse_squares);
        curvature_from_implicit(
            q,
            gradient,
            &Matrix3::from_diagonal(&(2.0 * inverse_squares)),
        )
    }
    fn bounds(&self) -> (Vec3, Vec3) {
        (-self.semi_axes, self.semi_axes)
    }
}

/// The hyperbolic paraboloid `z = c(x² − y²)/2` with `φ = z − c(x² − y²)/2`, so the side above
/// (+z) is outside. At the origin κ1 = c (along y), κ2 = −c (along x), H = 0, K = −c².
/// `half_extent` bounds the patch |x|, |y| ≤ half_extent. No closed-form distance exists; the
/// closest point comes from a Newton solve, exact for points nearer than the focal distance 1/|c|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saddle {
    /// The saddle is z = c(x² − y²)/2: its principal curvatures at the centre are ±c.
    pub c: f64,
    /// Half the side of the square patch worth sampling.
    pub half_extent: f64,
}

impl Saddle {
    /// A saddle; errors on a `c` of zero or extreme magnitude, or a half-extent that is not
    /// positive and finite.
    pub fn new(c: f64, half_extent: f64) -> Result<Self> {
        if !super::MAGNITUDE.contains(&c.abs()) {
            return Err(Error::parameter(
                "c",
                format!("must be finite and non-zero, |c| within 1e±100, got {c}"),
            ));
        }
        Ok(Saddle {
            c,
            half_extent: require_positive("half_extent", half_extent)?,
        })
    }

    fn height(&self, x: f64, y: f64) -> f64 {
        0.5 * self.c * (x * x - y * y)
    }
}

impl Shape3 for Saddle {
    fn name(&self) -> &'static str {
        "saddle"
    }
    fn implicit(&self, p: Vec3) -> f64 {
        p.z - self.height(p.x, p.y)
    }
    fn closest_point(&self, p: Vec3) -> Vec3 {
        // Minimise D(u, v) = ½|(u, v, h(u, v)) − p|² from (p.x, p.y): Newton steps where the
        // Hessian is positive definite, gradient steps elsewhere, each shortened until D
        // decreases, so the iteration cannot diverge far from the surface (beyond the focal
        // distance it finds a local minimum, which may not be the global one).
        let c = self.c;
        let squared_distance = |u: f64, v: f64| {
            let w = self.height(u, v) - p.z;
            0.5 * ((u - p.x) * (u - p.x) + (v - p.y) * (v - p.y) + w * w)
        };
        let (mut u, mut v) = (p.x, p.y);
        let mut current = squared_distance(u, v);
        for _ in 0..100 {
            let w = self.height(u, v) - p.z;
            let (hu, hv) = (c * u, -c * v);
            let gu = (u - p.x) + w * hu;
            let gv = (v - p.y) + w * hv;
            let huu = 1.0 + hu * hu + w * c;
            let hvv = 1.0 + hv * hv - w * c;
            let huv = hu * hv;
            let det = huu * hvv - huv * huv;
            let (mut du, mut dv) = if det > 0.0 && huu > 0.0 {
                ((hvv * gu - huv * gv) / det, (huu * gv - huv * gu) / det)
            } else {
                let scale = 1.0 / (1.0 + huu.abs() + hvv.abs() + huv.abs());
                (gu * scale, gv * scale)
            };
            let mut accepted = false;
            for _ in 0..60 {
                let candidate = squared_distance(u - du, v - dv);
                if candidate <= current {
                    current = candidate;
                    accepted = true;
                    break;
                }
                du *= 0.5;
                dv *= 0.5;
            }
            if !accepted {
                break;
            }
            u -= du;
            v -= dv;
            if du.abs().max(dv.abs()) <= 1e-15 * (1.0 + u.abs().max(v.abs())) {
                break;
            }
        }
        Vec3::new(u, v, self.height(u, v))
    }
    fn curvature_at(&self, q: Vec3) -> Sample {
        let gradient = Vec3::new(-self.c * q.x, self.c * q.y, 1.0);
        curvature_from_implicit(
            q,
            gradient,
            &Matrix3::from_diagonal(&Vec3::new(-self.c, self.c, 0.0)),
        )
    }
    fn bounds(&self) -> (Vec3, Vec3) {
        let h = self.half_extent;
        let z = 0.5 * self.c.abs() * h * h;
        (Vec3::new(-h, -h, -z), Vec3::new(h, h, z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A normal whose squared length overflows or underflows f64 is still a direction.
    /// Sizes whose squares or reciprocal squares leave f64 are refused, not turned into
    /// infinite distances or curvatures.
    #[test]
    fn sizes_beyond_1e100_are_refused() {
        assert!(Sphere::new(Vec3::zeros(), 1e300).is_err());
        assert!(Sphere::new(Vec3::zeros(), 1e-200).is_err());
        assert!(Sphere::new(Vec3::new(1e200, 0.0, 0.0), 1.0).is_err());
        assert!(Saddle::new(1e200, 1.0).is_err());
        assert!(Torus::new(1e150, 1.0).is_err());
        let big = Sphere::new(Vec3::new(1e99, 0.0, 0.0), 1e99).unwrap();
        let k = big.curvature_at(Vec3::new(2e99, 0.0, 0.0)).gaussian;
        assert!(k.is_finite() && k > 0.0, "{k}");
        assert!(big.signed_distance(Vec3::zeros()).is_finite());
    }

    #[test]
    fn plane_normal_of_extreme_magnitude_is_unit() {
        for (normal, expected) in [
            (
                Vec3::new(1e200, 1e200, 0.0),
                Vec3::new(1.0, 1.0, 0.0).normalize(),
            ),
            (Vec3::new(0.0, -1e-320, 0.0), Vec3::new(0.0, -1.0, 0.0)),
        ] {
            let plane = Plane::new(Vec3::zeros(), normal, 1.0).unwrap();
            let n = plane.curvature_at(Vec3::zeros()).normal;
            assert!((n - expected).norm() < 1e-15, "{normal:?} gave {n:?}");
            assert!((plane.signed_distance(expected) - 1.0).abs() < 1e-15);
        }
    }
}
