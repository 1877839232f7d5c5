//! Helpers shared by the level-set integration tests: error statistics against analytic shapes
//! and a cavity (inverted shape) wrapper.
#![allow(dead_code)]

use curvkit::shapes::{ExactCurve, Shape2, Shape3};
use curvkit::{CurvatureField, Sample, Vec2, Vec3};

/// Largest and mean absolute errors of the valid samples of a field against a shape.
#[derive(Debug, Default, Clone, Copy)]
pub struct Errors {
    pub samples: usize,
    pub invalid: usize,
    pub mean_h: f64,
    pub max_h: f64,
    pub max_k: f64,
    pub max_k1: f64,
    pub max_k2: f64,
    /// Largest angle between estimated and exact normal, radians.
    pub max_normal: f64,
    /// Largest |signed distance| of a projected position.
    pub max_position: f64,
}

fn angle(a: Vec3, b: Vec3) -> f64 {
    a.dot(&b).clamp(-1.0, 1.0).acos()
}

/// Compares valid samples whose position satisfies `keep` with the exact geometry at the
/// closest surface point.
pub fn compare3(field: &CurvatureField, shape: &dyn Shape3, keep: impl Fn(Vec3) -> bool) -> Errors {
    let mut e = Errors::default();
    let mut sum_h = 0.0;
    for i in 0..field.len() {
        let p = field.positions[i];
        if !keep(p) {
            continue;
        }
        if !field.quality[i].is_valid() {
            e.invalid += 1;
            continue;
        }
        let q = shape.closest_point(p);
        let x: Sample = shape.curvature_at(q);
        let dh = (field.mean[i] - x.mean).abs();
        e.samples += 1;
        sum_h += dh;
        e.max_h = e.max_h.max(dh);
        e.max_k = e.max_k.max((field.gaussian[i] - x.gaussian).abs());
        e.max_k1 = e.max_k1.max((field.principal_first[i] - x.k1).abs());
        e.max_k2 = e.max_k2.max((field.principal_second[i] - x.k2).abs());
        e.max_normal = e.max_normal.max(angle(field.normals[i], x.normal));
        e.max_position = e.max_position.max(shape.signed_distance(p).abs());
    }
    e.mean_h = sum_h / e.samples.max(1) as f64;
    e
}

/// 2D version of [`compare3`]: `mean_h`/`max_h` are the curvature κ errors.
pub fn compare2(field: &CurvatureField, shape: &dyn Shape2) -> Errors {
    let mut e = Errors::default();
    let mut sum = 0.0;
    for i in 0..field.len() {
        if !field.quality[i].is_valid() {
            e.invalid += 1;
            continue;
        }
        let p = Vec2::new(field.positions[i].x, field.positions[i].y);
        let q = shape.closest_point(p);
        let x: ExactCurve = shape.curvature_at(q);
        let dk = (field.mean[i] - x.curvature).abs();
        e.samples += 1;
        sum += dk;
        e.max_h = e.max_h.max(dk);
        e.max_k1 = e.max_k1.max((field.principal_first[i] - x.curvature).abs());
        let n = field.normals[i];
        e.max_normal = e
            .max_normal
            .max(angle(n, Vec3::new(x.normal.x, x.normal.y, 0.0)));
        e.max_position = e.max_position.max(shape.signed_distance(p).abs());
    }
    e.mean_h = sum / e.samples.max(1) as f64;
    e
}

/// The complement of a shape: inside and outside swapped, normals reversed, so a sphere becomes
/// a spherical cavity with H = −1/R.
pub struct Cavity<S>(pub S);

impl<S: Shape3> Shape3 for Cavity<S> {
    fn name(&self) -> &'static str {
        "cavity"
    }
    fn implicit(&self, p: Vec3) -> f64 {
        -self.0.implicit(p)
    }
    fn signed_distance(&self, p: Vec3) -> f64 {
        -self.0.signed_distance(p)
    }
    fn closest_point(&self, p: Vec3) -> Vec3 {
        self.0.closest_point(p)
    }
    fn curvature_at(&self, q: Vec3) -> Sample {
        let c = self.0.curvature_at(q);
        Sample {
            normal: -c.normal,
            mean: -c.mean,
            gaussian: c.gaussian,
            k1: -c.k2,
            k2: -c.k1,
            d1: c.d2,
            d2: c.d1,
            ..c
        }
    }
    fn bounds(&self) -> (Vec3, Vec3) {
        self.0.bounds()
    }
}
