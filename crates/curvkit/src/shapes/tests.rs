use super::*;
use approx::assert_relative_eq;
use nalgebra::Matrix3;

/// Deterministic pseudo-random points in a box, without a random-number dependency.
fn points_in(bounds: (Vec3, Vec3), margin: f64, count: usize) -> Vec<Vec3> {
    let (lo, hi) = (
        bounds.0 - Vec3::repeat(margin),
        bounds.1 + Vec3::repeat(margin),
    );
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            Vec3::new(
                lo.x + (hi.x - lo.x) * next(),
                lo.y + (hi.y - lo.y) * next(),
                lo.z + (hi.z - lo.z) * next(),
            )
        })
        .collect()
}

fn all_shapes() -> Vec<Box<dyn Shape3>> {
    vec![
        Box::new(Sphere::new(Vec3::new(1.0, -2.0, 0.5), 3.0).unwrap()),
        Box::new(Plane::new(Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 2.0, 2.0), 4.0).unwrap()),
        Box::new(Cylinder::new(2.0, 3.0).unwrap()),
        Box::new(Torus::new(3.0, 1.0).unwrap()),
        Box::new(Ellipsoid::new(Vec3::new(3.0, 2.0, 1.0)).unwrap()),
        Box::new(Saddle::new(0.5, 1.0).unwrap()),
    ]
}

/// Central-difference gradient and Hessian of a function, to check the analytic geometry
/// independently of how each shape computes it.
fn numeric_derivatives(f: &dyn Fn(Vec3) -> f64, p: Vec3, h: f64) -> (Vec3, Matrix3<f64>) {
    let e = [Vec3::x(), Vec3::y(), Vec3::z()];
    let mut gradient = Vec3::zeros();
    let mut hessian = Matrix3::zeros();
    for i in 0..3 {
        gradient[i] = (f(p + e[i] * h) - f(p - e[i] * h)) / (2.0 * h);
        for j in 0..3 {
            hessian[(i, j)] =
                (f(p + (e[i] + e[j]) * h) - f(p + (e[i] - e[j]) * h) - f(p - (e[i] - e[j]) * h)
                    + f(p - (e[i] + e[j]) * h))
                    / (4.0 * h * h);
        }
    }
    (gradient, hessian)
}

#[test]
fn closest_points_lie_on_the_surface_along_the_normal() {
    for shape in all_shapes() {
        // The saddle's closest point is exact within its focal distance 1/|c| = 2.
        let margin = if shape.name() == "saddle" { 0.5 } else { 1.0 };
        for p in points_in(shape.bounds(), margin, 400) {
            let q = shape.closest_point(p);
            let geometry = shape.curvature_at(q);
            assert!(
                shape.signed_distance(q).abs() < 1e-9,
                "{}: closest point {q:?} of {p:?} is off the surface",
                shape.name()
            );
            let offset = p - q;
            let along_normal = offset.dot(&geometry.normal);
            assert!(
                (offset - geometry.normal * along_normal).norm() < 1e-7 * (1.0 + offset.norm()),
                "{}: {p:?} − {q:?} is not along the normal",
                shape.name()
            );
            assert_relative_eq!(shape.signed_distance(p), along_normal, epsilon = 1e-7);
        }
    }
}

#[test]
fn signed_distance_is_negative_inside_and_has_unit_gradient() {
    for shape in all_shapes() {
        let margin = if shape.name() == "saddle" { 0.3 } else { 0.5 };
        for p in points_in(shape.bounds(), margin, 200) {
            let d = shape.signed_distance(p);
            assert_eq!(d < 0.0, shape.implicit(p) < 0.0, "{}", shape.name());
            // Away from the medial axis the distance is smooth with |∇d| = 1.
            let q = shape.closest_point(p);
            let g = shape.curvature_at(q);
            if d.abs() < 0.5 / g.k1.abs().max(g.k2.abs()).max(1e-3) && d.abs() > 1e-3 {
                let (gradient, _) = numeric_derivatives(&|x| shape.signed_distance(x), p, 1e-5);
                assert_relative_eq!(gradient.norm(), 1.0, epsilon = 1e-5);
            }
        }
    }
}

#[test]
fn exact_curvatures_match_derivatives_of_the_implicit_function() {
    for shape in all_shapes() {
        for p in points_in(shape.bounds(), 0.3, 100) {
            let q = shape.closest_point(p);
            let exact = shape.curvature_at(q);
            let (gradient, hessian) = numeric_derivatives(&|x| shape.implicit(x), q, 1e-4);
            let numeric = curvature_from_implicit(q, gradient, &hessian);
            let scale = 1.0 + exact.k1.abs().max(exact.k2.abs());
            for (a, b) in [
                (exact.mean, numeric.mean),
                (exact.gaussian, numeric.gaussian),
                (exact.k1, numeric.k1),
                (exact.k2, numeric.k2),
            ] {
                assert!(
                    (a - b).abs() < 1e-5 * scale * scale,
                    "{} at {q:?}: exact {exact:?} vs numeric {numeric:?}",
                    shape.name()
                );
            }
            assert_relative_eq!(exact.normal, numeric.normal, epsilon = 1e-6);
            assert_relative_eq!(exact.mean, 0.5 * (exact.k1 + exact.k2), epsilon = 1e-12);
            assert_relative_eq!(exact.gaussian, exact.k1 * exact.k2, epsilon = 1e-12);
            assert!(exact.k1 >= exact.k2);
            assert!(exact.d1.dot(&exact.normal).abs() < 1e-12);
            assert_relative_eq!(exact.d2, exact.normal.cross(&exact.d1), epsilon = 1e-12);
            // The principal directions diagonalise the shape operator where κ1 ≠ κ2.
            if exact.k1 - exact.k2 > 1e-3 {
                let length = gradient.norm();
                let shape_operator_d1 = (hessian * exact.d1) / length;
                let tangential =
                    shape_operator_d1 - exact.normal * exact.normal.dot(&shape_operator_d1);
                assert!(
                    (tangential - exact.d1 * exact.k1).norm() < 1e-5 * scale,
                    "{}: d1 is not the κ1 direction at {q:?}",
                    shape.name()
                );
            }
        }
    }
}

#[test]
fn known_values_and_signs() {
    let sphere = Sphere::new(Vec3::zeros(), 4.0).unwrap();
    let g = sphere.curvature_at(Vec3::new(0.0, 4.0, 0.0));
    assert_eq!((g.mean, g.gaussian), (0.25, 0.0625));
    assert_eq!(g.normal, Vec3::y());

    let torus = Torus::new(3.0, 1.0).unwrap();
    let outer = torus.curvature_at(Vec3::new(4.0, 0.0, 0.0));
    assert_relative_eq!(outer.k2, 0.25);
    assert!(outer.gaussian > 0.0);
    let inner = torus.curvature_at(Vec3::new(2.0, 0.0, 0.0));
    assert_relative_eq!(inner.k2, -0.5);
    assert!(inner.gaussian < 0.0);
    assert_relative_eq!(inner.normal, -Vec3::x());

    let saddle = Saddle::new(0.5, 1.0).unwrap();
    let origin = saddle.curvature_at(Vec3::zeros());
    assert_relative_eq!(origin.k1, 0.5);
    assert_relative_eq!(origin.k2, -0.5);
    assert_relative_eq!(origin.mean, 0.0);
    assert_relative_eq!(origin.gaussian, -0.25);
    assert_relative_eq!(origin.d1.y.abs(), 1.0);

    let cylinder = Cylinder::new(2.0, 1.0).unwrap();
    let side = cylinder.curvature_at(Vec3::new(0.0, 2.0, 0.3));
    assert_eq!(
        (side.k1, side.k2, side.mean, side.gaussian),
        (0.5, 0.0, 0.25, 0.0)
    );
    assert_relative_eq!(side.d2, Vec3::z());

    let ellipsoid = Ellipsoid::new(Vec3::new(3.0, 2.0, 1.0)).unwrap();
    let tip = ellipsoid.curvature_at(Vec3::new(3.0, 0.0, 0.0));
    // At the tip of the a axis the normal sections have curvatures a/b² and a/c².
    assert_relative_eq!(tip.k1, 3.0, epsilon = 1e-12);
    assert_relative_eq!(tip.k2, 0.75, epsilon = 1e-12);
}

#[test]
fn ellipsoid_with_equal_axes_is_a_sphere() {
    let ellipsoid = Ellipsoid::new(Vec3::repeat(2.0)).unwrap();
    let sphere = Sphere::new(Vec3::zeros(), 2.0).unwrap();
    for p in points_in(sphere.bounds(), 1.0, 200) {
        assert_relative_eq!(
            ellipsoid.signed_distance(p),
            sphere.signed_distance(p),
            epsilon = 1e-10
        );
        let q = ellipsoid.closest_point(p);
        assert_relative_eq!(ellipsoid.curvature_at(q).mean, 0.5, epsilon = 1e-10);
    }
}

#[test]
fn flat_ellipsoid_centre_projects_off_the_coordinate_plane() {
    // Near the centre of a flat ellipsoid the closest point is on the flat faces (±z), the
    // pole case of the projection.
    let ellipsoid = Ellipsoid::new(Vec3::new(4.0, 3.0, 0.5)).unwrap();
    let q = ellipsoid.closest_point(Vec3::new(0.1, -0.1, 0.0));
    assert_relative_eq!(ellipsoid.implicit(q), 0.0, epsilon = 1e-12);
    assert!(q.z.abs() > 0.4);
    assert_relative_eq!(
        ellipsoid.signed_distance(Vec3::new(0.1, -0.1, 0.0)),
        -(Vec3::new(0.1, -0.1, 0.0) - q).norm()
    );
    let centre = ellipsoid.signed_distance(Vec3::zeros());
    assert_relative_eq!(centre, -0.5, epsilon = 1e-12);
}

#[test]
fn torus_total_gaussian_curvature_vanishes() {
    // Gauss–Bonnet: ∫K dA = 2πχ = 0 for a torus; integrate the exact K over (u, v).
    let torus = Torus::new(3.0, 1.0).unwrap();
    let n = 400;
    let mut total = 0.0;
    for i in 0..n {
        let v = (i as f64 + 0.5) / n as f64 * std::f64::consts::TAU;
        let ring = torus.major + torus.minor * v.cos();
        let q = Vec3::new(ring, 0.0, torus.minor * v.sin());
        let area = torus.minor * ring * std::f64::consts::TAU * (std::f64::consts::TAU / n as f64);
        total += torus.curvature_at(q).gaussian * area;
    }
    assert!(total.abs() < 1e-9, "∫K = {total}");
}

#[test]
fn curves_have_exact_distance_and_curvature() {
    let circle = Circle::new(Vec2::new(1.0, 1.0), 2.0).unwrap();
    assert_relative_eq!(circle.signed_distance(Vec2::new(1.0, 4.0)), 1.0);
    assert_relative_eq!(circle.curvature_at(Vec2::new(3.0, 1.0)).curvature, 0.5);

    let ellipse = Ellipse::new(Vec2::new(3.0, 1.5)).unwrap();
    assert_relative_eq!(
        ellipse.curvature_at(Vec2::new(3.0, 0.0)).curvature,
        3.0 / 2.25
    );
    assert_relative_eq!(
        ellipse.curvature_at(Vec2::new(0.0, 1.5)).curvature,
        1.5 / 9.0
    );
    let mut state = 12345u32;
    for _ in 0..300 {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        let angle = state as f64 / u32::MAX as f64 * std::f64::consts::TAU;
        let radius = 0.2 + 4.0 * ((state >> 7) as f64 / (u32::MAX >> 7) as f64);
        let p = Vec2::new(radius * angle.cos(), radius * angle.sin());
        let q = ellipse.closest_point(p);
        assert_relative_eq!(ellipse.implicit(q), 0.0, epsilon = 1e-10);
        let normal = ellipse.curvature_at(q).normal;
        let offset = p - q;
        assert!((offset - normal * offset.dot(&normal)).norm() < 1e-9);
        // No curve point is nearer than the projected one.
        for k in 0..64 {
            let t = k as f64 / 64.0 * std::f64::consts::TAU;
            let other = Vec2::new(3.0 * t.cos(), 1.5 * t.sin());
            assert!((p - other).norm() >= (p - q).norm() - 1e-12);
        }
    }
}

#[test]
fn constructors_reject_bad_parameters() {
    assert!(Sphere::new(Vec3::zeros(), 0.0).is_err());
    assert!(Sphere::new(Vec3::new(f64::NAN, 0.0, 0.0), 1.0).is_err());
    assert!(Plane::new(Vec3::zeros(), Vec3::zeros(), 1.0).is_err());
    assert!(Cylinder::new(-1.0, 1.0).is_err());
    assert!(Torus::new(1.0, 2.0).is_err());
    assert!(Ellipsoid::new(Vec3::new(1.0, f64::INFINITY, 1.0)).is_err());
    assert!(Saddle::new(0.0, 1.0).is_err());
    assert!(Circle::new(Vec2::zeros(), f64::NAN).is_err());
    assert!(Ellipse::new(Vec2::new(1.0, 0.0)).is_err());
}

#[test]
fn saddle_distance_stays_finite_far_from_the_surface() {
    let saddle = Saddle::new(0.5, 2.0).unwrap();
    for p in points_in(saddle.bounds(), 6.0, 500) {
        let d = saddle.signed_distance(p);
        assert!(d.is_finite(), "distance at {p:?} is {d}");
        // Never farther than the vertical distance to the graph, a point on the surface.
        assert!(d.abs() <= saddle.implicit(p).abs() + 1e-9, "{p:?}: {d}");
        assert_eq!(d < 0.0, saddle.implicit(p) < 0.0);
    }
}
