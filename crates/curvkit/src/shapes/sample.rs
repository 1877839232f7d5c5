//! Deterministic point sampling of the analytic shapes, for tests and benchmarks.
//!
//! Every shape is parametrised over the unit square (curves over the unit interval) with a
//! known area (length) element. [`uniform`] places about `n` points by jittered stratification
//! with area-proportional acceptance, giving even, isotropic coverage; [`irregular`] draws
//! independent pseudo-random points whose density varies smoothly by a factor of four across the
//! parameter domain, the harder case for estimators that assume even spacing. The same
//! arguments always give the same points, on every platform.

use super::{Circle, Cylinder, Ellipse, Ellipsoid, Plane, Saddle, Sphere, Torus, tangent_frame};
use crate::{Vec2, Vec3};
use std::f64::consts::{PI, TAU};

/// A surface parametrised over `[0, 1]²`.
pub trait Parametric {
    /// The surface point of the parameters `(s, t)`.
    fn point(&self, s: f64, t: f64) -> Vec3;
    /// The area element `|∂p/∂s × ∂p/∂t|` at `(s, t)`, up to a constant factor.
    fn area_density(&self, s: f64, t: f64) -> f64;
    /// An upper bound of [`Parametric::area_density`] over the square.
    fn max_density(&self) -> f64;
}

/// A closed curve parametrised over `[0, 1)`.
pub trait Parametric2 {
    /// The curve point of the parameter `s`.
    fn point(&self, s: f64) -> Vec2;
    /// The length element `|dp/ds|` at `s`, up to a constant factor.
    fn length_density(&self, s: f64) -> f64;
    /// An upper bound of [`Parametric2::length_density`].
    fn max_density(&self) -> f64;
}

impl Parametric for Sphere {
    fn point(&self, s: f64, t: f64) -> Vec3 {
        // z uniform in [−1, 1] and longitude uniform: Archimedes' equal-area map.
        let z = 2.0 * s - 1.0;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = TAU * t;
        self.center + self.radius * Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
    fn area_density(&self, _s: f64, _t: f64) -> f64 {
        1.0
    }
    fn max_density(&self) -> f64 {
        1.0
    }
}

impl Parametric for Plane {
    fn point(&self, s: f64, t: f64) -> Vec3 {
        let (t1, t2) = tangent_frame(self.normal);
        let h = self.half_extent;
        self.point + t1 * (h * (2.0 * s - 1.0)) + t2 * (h * (2.0 * t - 1.0))
    }
    fn area_density(&self, _s: f64, _t: f64) -> f64 {
        1.0
    }
    fn max_density(&self) -> f64 {
        1.0
    }
}

impl Parametric for Cylinder {
    fn point(&self, s: f64, t: f64) -> Vec3 {
        let phi = TAU * s;
        Vec3::new(
            self.radius * phi.cos(),
            self.radius * phi.sin(),
            self.half_length * (2.0 * t - 1.0),
        )
    }
    fn area_density(&self, _s: f64, _t: f64) -> f64 {
        1.0
    }
    fn max_density(&self) -> f64 {
        1.0
    }
}

impl Parametric for Torus {
    fn point(&self, s: f64, t: f64) -> Vec3 {
        let (u, v) = (TAU * s, TAU * t);
        let rho = self.major + self.minor * v.cos();
        Vec3::new(rho * u.cos(), rho * u.sin(), self.minor * v.sin())
    }
    fn area_density(&self, _s: f64, t: f64) -> f64 {
        self.major + self.minor * (TAU * t).cos()
    }
    fn max_density(&self) -> f64 {
        self.major + self.minor
    }
}

impl Parametric for Ellipsoid {
    fn point(&self, s: f64, t: f64) -> Vec3 {
        let (theta, phi) = (PI * s, TAU * t);
        let a = self.semi_axes;
        Vec3::new(
            a.x * theta.sin() * phi.cos(),
            a.y * theta.sin() * phi.sin(),
            a.z * theta.cos(),
        )
    }
    fn area_density(&self, s: f64, t: f64) -> f64 {
        let (theta, phi) = (PI * s, TAU * t);
        let a = self.semi_axes;
        let (st, ct, sp, cp) = (theta.sin(), theta.cos(), phi.sin(), phi.cos());
        st * ((a.y * a.z * st * cp).powi(2)
            + (a.x * a.z * st * sp).powi(2)
            + (a.x * a.y * ct).powi(2))
        .sqrt()
    }
    fn max_density(&self) -> f64 {
        let a = self.semi_axes;
        ((a.y * a.z).powi(2) + (a.x * a.z).powi(2) + (a.x * a.y).powi(2)).sqrt()
    }
}

impl Parametric for Saddle {
    fn point(&self, s: f64, t: f64) -> Vec3 {
        let h = self.half_extent;
        let (x, y) = (h * (2.0 * s - 1.0), h * (2.0 * t - 1.0));
        Vec3::new(x, y, 0.5 * self.c * (x * x - y * y))
    }
    fn area_density(&self, s: f64, t: f64) -> f64 {
        let h = self.half_extent;
        let (x, y) = (h * (2.0 * s - 1.0), h * (2.0 * t - 1.0));
        (1.0 + self.c * self.c * (x * x + y * y)).sqrt()
    }
    fn max_density(&self) -> f64 {
        (1.0 + 2.0 * (self.c * self.half_extent).powi(2)).sqrt()
    }
}

impl Parametric2 for Circle {
    fn point(&self, s: f64) -> Vec2 {
        let phi = TAU * s;
        self.center + self.radius * Vec2::new(phi.cos(), phi.sin())
    }
    fn length_density(&self, _s: f64) -> f64 {
        1.0
    }
    fn max_density(&self) -> f64 {
        1.0
    }
}

impl Parametric2 for Ellipse {
    fn point(&self, s: f64) -> Vec2 {
        let phi = TAU * s;
        Vec2::new(self.semi_axes.x * phi.cos(), self.semi_axes.y * phi.sin())
    }
    fn length_density(&self, s: f64) -> f64 {
        let phi = TAU * s;
        (self.semi_axes.x * phi.sin()).hypot(self.semi_axes.y * phi.cos())
    }
    fn max_density(&self) -> f64 {
        self.semi_axes.x.max(self.semi_axes.y)
    }
}

/// About `n` evenly spread points on `shape` (within a few per cent of `n`): a jittered
/// stratification of the parameter square into cells of roughly square shape on the surface,
/// one candidate per cell, kept with probability proportional to the area element. Unlike a
/// lattice or a low-discrepancy sequence mapped through an anisotropic parametrisation, this
/// gives isotropic neighbourhoods; unlike independent random points it has no clumps.
pub fn uniform<S: Parametric + ?Sized>(shape: &S, n: usize) -> Vec<Vec3> {
    // Mean area element and mean lengths of ∂p/∂s and ∂p/∂t, on a grid of cell centres.
    const G: usize = 48;
    let eps = 1e-4;
    let (mut density, mut ls, mut lt) = (0.0, 0.0, 0.0);
    for i in 0..G {
        for j in 0..G {
            let (s, t) = ((i as f64 + 0.5) / G as f64, (j as f64 + 0.5) / G as f64);
            let p = shape.point(s, t);
            density += shape.area_density(s, t);
            ls += (shape.point(s + eps, t) - p).norm() / eps;
            lt += (shape.point(s, t + eps) - p).norm() / eps;
        }
    }
    let acceptance = (density / (G * G) as f64 / shape.max_density()).clamp(1e-3, 1.0);
    let cells = n as f64 / acceptance;
    let aspect = (ls / lt).clamp(1e-3, 1e3);
    let ns = (cells * aspect).sqrt().round().max(1.0) as usize;
    let nt = (cells / ns as f64).round().max(1.0) as usize;
    let max = shape.max_density();
    let mut rng = SplitMix64(0x5eed);
    let mut out = Vec::with_capacity(n + n / 8);
    for j in 0..nt {
        for i in 0..ns {
            let s = (i as f64 + rng.unit()) / ns as f64;
            let t = (j as f64 + rng.unit()) / nt as f64;
            if rng.unit() * max <= shape.area_density(s, t) {
                out.push(shape.point(s, t));
            }
        }
    }
    out
}

/// `n` independent pseudo-random points on `shape` whose density varies smoothly by a factor of
/// four (densest near `s = 0`), from `seed`.
pub fn irregular<S: Parametric + ?Sized>(shape: &S, n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = SplitMix64(seed);
    let max = shape.max_density();
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let (s, t, r) = (rng.unit(), rng.unit(), rng.unit());
        let modulation = 0.25 + 0.75 * (0.5 + 0.5 * (PI * s).cos());
        if r * max <= shape.area_density(s, t) * modulation {
            out.push(shape.point(s, t));
        }
    }
    out
}

/// `n` evenly spread points on a closed curve (quasi-random, length-uniform).
pub fn uniform_2d<S: Parametric2 + ?Sized>(shape: &S, n: usize) -> Vec<Vec2> {
    const G: f64 = 1.324_717_957_244_746; // plastic number, R₂
    let alpha = [1.0 / G, 1.0 / (G * G)];
    let max = shape.max_density();
    let mut out = Vec::with_capacity(n);
    let mut i = 0u64;
    while out.len() < n {
        i += 1;
        let x = i as f64;
        let [s, r] = alpha.map(|a| (0.5 + a * x).fract());
        if r * max <= shape.length_density(s) {
            out.push(shape.point(s));
        }
    }
    out
}

/// `n` pseudo-random points on a closed curve with a density varying by a factor of four.
pub fn irregular_2d<S: Parametric2 + ?Sized>(shape: &S, n: usize, seed: u64) -> Vec<Vec2> {
    let mut rng = SplitMix64(seed);
    let max = shape.max_density();
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let (s, r) = (rng.unit(), rng.unit());
        let modulation = 0.25 + 0.75 * (0.5 + 0.5 * (TAU * s).cos());
        if r * max <= shape.length_density(s) * modulation {
            out.push(shape.point(s));
        }
    }
    out
}

/// Adds isotropic Gaussian noise of standard deviation `sigma` to every coordinate.
pub fn add_noise(points: &mut [Vec3], sigma: f64, seed: u64) {
    let mut rng = SplitMix64(seed);
    for p in points {
        *p += Vec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian()) * sigma;
    }
}

/// SplitMix64 (Steele, Lea & Flood, OOPSLA 2014): tiny, fast and fully reproducible; public so
/// that tests and examples regenerate their random inputs the same way.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal (Box–Muller).
    pub fn gaussian(&mut self) -> f64 {
        let u = 1.0 - self.unit();
        let v = self.unit();
        (-2.0 * u.ln()).sqrt() * (TAU * v).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::Shape3;

    type Case = Box<dyn Fn() -> (Vec<Vec3>, Box<dyn Shape3>)>;

    #[test]
    fn samples_lie_on_their_shapes_and_repeat() {
        let shapes: Vec<Case> = vec![
            Box::new(|| {
                let s = Torus::new(2.0, 0.5).unwrap();
                (irregular(&s, 500, 7), Box::new(s))
            }),
            Box::new(|| {
                let s = Ellipsoid::new(Vec3::new(1.0, 2.0, 3.0)).unwrap();
                (uniform(&s, 500), Box::new(s))
            }),
            Box::new(|| {
                let s = Saddle::new(0.5, 1.0).unwrap();
                (uniform(&s, 500), Box::new(s))
            }),
        ];
        for make in &shapes {
            let (pts, shape) = make();
            assert!(pts.len().abs_diff(500) < 40, "{}", pts.len());
            for p in &pts {
                assert!(shape.implicit(*p).abs() < 1e-9, "{} {p}", shape.name());
            }
            assert_eq!(make().0, pts);
        }
    }

    #[test]
    fn uniform_sphere_fills_hemispheres_evenly() {
        let s = Sphere::new(Vec3::zeros(), 1.0).unwrap();
        let pts = uniform(&s, 10_000);
        let half = pts.len() as i64 / 2;
        let north = pts.iter().filter(|p| p.z > 0.0).count() as i64;
        let east = pts.iter().filter(|p| p.x > 0.0).count() as i64;
        assert!(pts.len().abs_diff(10_000) < 200, "{}", pts.len());
        assert!(
            (north - half).abs() < 100 && (east - half).abs() < 100,
            "{north} {east}"
        );
        let c = Circle::new(Vec2::zeros(), 2.0).unwrap();
        assert!(
            uniform_2d(&c, 100)
                .iter()
                .all(|p| (p.norm() - 2.0).abs() < 1e-12)
        );
    }
}
