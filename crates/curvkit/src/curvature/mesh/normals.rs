//! Per-vertex sums over the incident faces: the angle-weighted vertex normal (Thürmer and
//! Wüthrich 1998), the mixed area, the exact sum of the corner angles and the cotangent
//! Laplacian, in one walk over each vertex's faces.

use std::f64::consts::PI;

use super::mixed_area::{corner_terms, rotate_to};
use crate::surface::mesh::TriMesh;
use crate::{Quality, Vec3};

/// Sums of a vertex's corner terms over its incident faces.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct VertexSums {
    pub(super) laplacian: Vec3,
    pub(super) area: f64,
    pub(super) angle: f64,
    pub(super) normal: Vec3,
    pub(super) flags: Quality,
    /// An incident face has an angle below
    /// [`WELL_SHAPED_MIN_ANGLE_DEGREES`](super::WELL_SHAPED_MIN_ANGLE_DEGREES).
    pub(super) sliver: bool,
}

/// The sums at vertex `v`, cotangents clamped to `±cot_limit`. Adds to the mesh's topology flags
/// [`Quality::DEGENERATE`] (a zero-area incident face, no mixed area) and
/// [`Quality::ILL_CONDITIONED`] (a cotangent was clamped); a vertex whose normal is undefined
/// gets a zero normal and [`Quality::DEGENERATE`] | [`Quality::AMBIGUOUS_NORMAL`].
pub(super) fn gather(mesh: &TriMesh, v: usize, cot_limit: f64) -> VertexSums {
    let triangles = mesh.triangles();
    let positions = mesh.positions();
    let degenerate = mesh.degenerate_faces();
    let mut s = VertexSums {
        flags: mesh.vertex_flags()[v],
        ..VertexSums::default()
    };
    let mut angles = AngleSum::default();
    for &f in mesh.faces_of(v) {
        if degenerate[f as usize] {
            s.flags.insert(Quality::DEGENERATE);
            continue;
        }
        let (_, [i, j, k]) = rotate_to(triangles[f as usize], v as u32);
        let c = corner_terms(
            positions[i as usize],
            positions[j as usize],
            positions[k as usize],
            cot_limit,
        );
        if c.clamped {
            s.flags.insert(Quality::ILL_CONDITIONED);
        }
        s.sliver |= c.sliver;
        s.laplacian += c.laplacian;
        s.area += c.area;
        angles.add(c.angle_vector);
        s.normal += approx_angle(c.angle_vector) * c.normal;
    }
    s.angle = angles.total();
    let len = s.normal.norm();
    if len > 1e-12 * s.angle.max(f64::MIN_POSITIVE) && len.is_finite() {
        s.normal /= len;
    } else {
        s.normal = Vec3::zeros();
        s.flags
            .insert(Quality::DEGENERATE | Quality::AMBIGUOUS_NORMAL);
    }
    if !(s.area > 0.0 && s.area.is_finite()) {
        s.flags.insert(Quality::DEGENERATE);
    }
    s
}

/// The angle-weighted unit normal of vertex `v` alone, bitwise as [`gather`] computes it, without
/// the operators' cotangents, mixed areas and angle sum; `None` where [`gather`] might find it
/// undefined (the caller then asks [`gather`]). The length test uses the sum of the approximate
/// angles, within 10⁻⁴ of the exact sum, at twice [`gather`]'s tolerance, so a normal this
/// accepts is one [`gather`] accepts.
pub(super) fn vertex_normal_only(mesh: &TriMesh, v: usize) -> Option<Vec3> {
    let triangles = mesh.triangles();
    let positions = mesh.positions();
    let degenerate = mesh.degenerate_faces();
    let mut normal = Vec3::zeros();
    let mut weights = 0.0f64;
    for &f in mesh.faces_of(v) {
        if degenerate[f as usize] {
            continue;
        }
        let (_, [i, j, k]) = rotate_to(triangles[f as usize], v as u32);
        let xi = positions[i as usize];
        let a = positions[j as usize] - xi;
        let b = positions[k as usize] - xi;
        let n = a.cross(&b);
        let twice_area = n.norm();
        let weight = approx_angle((a.dot(&b), twice_area));
        normal += weight * (n * (1.0 / twice_area));
        weights += weight;
    }
    let len = normal.norm();
    (len > 2e-12 * weights.max(f64::MIN_POSITIVE) && len.is_finite()).then(|| normal / len)
}

/// The angle-weighted unit normal of vertex `v`, `None` where it is undefined (isolated vertex,
/// zero-area faces, faces whose normals cancel): what mesh → point conversion attaches.
pub(crate) fn vertex_normal(mesh: &TriMesh, v: usize) -> Option<Vec3> {
    let sums = gather(mesh, v, f64::INFINITY);
    (!sums.flags.contains(Quality::AMBIGUOUS_NORMAL) && !mesh.faces_of(v).is_empty())
        .then_some(sums.normal)
}

/// The exact sum of a vertex's corner angles with one `atan2` per vertex instead of one per
/// corner (`atan2` is costly; docs/performance.md): the angles are multiplied as complex
/// numbers `a·b + i|a × b|`, each with argument in (0, π), and the full turns are counted as they
/// happen. The product is rescaled when its magnitude nears the ends of the f64 range; rounding is
/// a few ulps per corner, so Gauss–Bonnet holds to rounding.
#[derive(Debug, Clone, Copy)]
struct AngleSum {
    re: f64,
    im: f64,
    turns: u32,
}

impl Default for AngleSum {
    fn default() -> Self {
        AngleSum {
            re: 1.0,
            im: 0.0,
            turns: 0,
        }
    }
}

impl AngleSum {
    /// Argument in [0, π) ("upper"): `im > 0`, or on the positive real axis. Non-short-circuit
    /// `|`/`&`, so that it compiles to flag arithmetic: near a half or full turn the sign of
    /// `im` is a coin flip and a branch on it mispredicts.
    #[inline]
    fn upper(re: f64, im: f64) -> bool {
        (im > 0.0) | ((im == 0.0) & (re > 0.0))
    }

    /// Adds the angle `atan2(y, x)` with `y > 0`, given as `(x, y)`.
    #[inline]
    fn add(&mut self, (x, y): (f64, f64)) {
        let mut re = self.re * x - self.im * y;
        let mut im = self.re * y + self.im * x;
        // Only the argument matters; rescale (rarely) before the magnitude leaves f64's range.
        let size = re.abs() + im.abs();
        if !(1e-150..=1e150).contains(&size) {
            let scale = 1.0 / size;
            re *= scale;
            im *= scale;
        }
        // Each added angle is below π, so the running argument wraps past 2π exactly when it
        // moves from the lower half-plane into the upper one.
        self.turns += u32::from(!Self::upper(self.re, self.im) & Self::upper(re, im));
        self.re = re;
        self.im = im;
    }

    /// The sum of the added angles.
    #[inline]
    fn total(&self) -> f64 {
        let mut arg = self.im.atan2(self.re);
        if arg < 0.0 {
            arg += 2.0 * PI;
        }
        2.0 * PI * f64::from(self.turns) + arg
    }
}

/// `atan2(y, x)` for `y > 0` to about 1e-5 rad (Abramowitz and Stegun 4.4.47), used only as the
/// weight of the angle-weighted normal, where that accuracy is far more than enough (a relative
/// weight error of 1e-5 tilts a normal by at most 1e-5 of the spread of the face normals); the
/// angle deficit uses the exact [`AngleSum`].
#[inline]
fn approx_angle((x, y): (f64, f64)) -> f64 {
    // Reduce to t = min/max in [0, 1], then fold back into (0, π).
    let (ax, ay) = (x.abs(), y.abs());
    let (t, swapped) = if ay > ax {
        (ax / ay, true)
    } else {
        (ay / ax, false)
    };
    let t2 = t * t;
    let p = 0.999_866_0
        + t2 * (-0.330_299_5 + t2 * (0.180_141_0 + t2 * (-0.085_133_0 + t2 * 0.020_835_1)));
    let a = t * p;
    let a = if swapped { 0.5 * PI - a } else { a };
    if x < 0.0 { PI - a } else { a }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_sum_is_exact_past_full_turns() {
        let angles: [f64; 8] = [3.0, 2.5, 0.1, 3.1, 1e-9, 2.9, 1.0, PI - 1e-7];
        let mut s = AngleSum::default();
        let mut exact = 0.0;
        for (i, &a) in angles.iter().enumerate() {
            let r = 1.0 + i as f64;
            s.add((r * a.cos(), r * a.sin()));
            exact += a;
            assert!(
                (s.total() - exact).abs() < 1e-14 * exact.max(1.0),
                "{} vs {exact}",
                s.total()
            );
        }
        // Exactly π/2 steps land on the axes.
        let mut q = AngleSum::default();
        for k in 1..=9 {
            q.add((0.0, 2.0));
            assert!((q.total() - k as f64 * PI / 2.0).abs() < 1e-14);
        }
    }

    #[test]
    fn the_normal_alone_is_the_gathered_normal() {
        use crate::shapes::mesh::{icosphere, split_edges};
        let sphere = icosphere(Vec3::zeros(), 1.0, 8).unwrap();
        let count = sphere.face_count() / 3;
        let slivers = split_edges(&sphere, count, 1e-4, 3, |p| p.normalize()).unwrap();
        let mut accepted = 0;
        for v in 0..slivers.vertex_count() {
            let full = gather(&slivers, v, f64::INFINITY).normal;
            match vertex_normal_only(&slivers, v) {
                Some(n) => {
                    assert_eq!(n, full, "vertex {v}");
                    accepted += 1;
                }
                None => assert_eq!(full, Vec3::zeros(), "vertex {v}"),
            }
        }
        assert_eq!(accepted, slivers.vertex_count());
        // An isolated vertex has no normal.
        let lonely = TriMesh::new(
            vec![
                Vec3::zeros(),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(5.0, 5.0, 5.0),
            ],
            vec![[0, 1, 2]],
        )
        .unwrap();
        assert!(vertex_normal_only(&lonely, 0).is_some());
        assert_eq!(vertex_normal_only(&lonely, 3), None);
    }

    #[test]
    fn approximate_angle_is_within_its_bound() {
        for i in 1..2000 {
            let a = PI * i as f64 / 2000.0;
            let got = approx_angle((3.0 * a.cos(), 3.0 * a.sin()));
            assert!((got - a).abs() < 1.2e-5, "{a}: {got}");
        }
    }
}
