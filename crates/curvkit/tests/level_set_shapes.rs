//! Every level-set method against every analytic shape, on sparse signed-distance bands built
//! directly from the shapes. Bounds are stated relative to the shape's curvature scale and hold
//! for the resolutions used here (R/Δx ≈ 20).

mod level_set_common;

use curvkit::convert::{ShapeGridParams, sparse_grid_from_curve, sparse_grid_from_shape};
use curvkit::curvature::level_set::{LevelSetMethod, LevelSetParams, estimate};
use curvkit::shapes::{
    Circle, Cylinder, Ellipse, Ellipsoid, Plane, Saddle, Shape2, Shape3, Sphere, Torus,
};
use curvkit::{CurvatureField, NoProgress, Quality, Vec2, Vec3};
use level_set_common::{Cavity, Errors, compare2, compare3};

const METHODS: [LevelSetMethod; 3] = [
    LevelSetMethod::General,
    LevelSetMethod::ShapeOperator,
    LevelSetMethod::VariationOfNormal,
];

fn run3(shape: &dyn Shape3, h: f64, method: LevelSetMethod) -> CurvatureField {
    let grid = sparse_grid_from_shape(shape, h, &ShapeGridParams::default()).unwrap();
    let field = estimate(
        &grid,
        &LevelSetParams {
            method,
            ..Default::default()
        },
        &NoProgress,
    )
    .unwrap();
    assert_eq!(field.dimension, 3);
    assert!(field.validate().is_ok());
    field
}

fn report(shape: &str, method: LevelSetMethod, e: &Errors) {
    eprintln!("{shape:>10} {:>20}: {e:?}", method.name());
}

#[test]
fn sphere_all_methods() {
    let r = 1.0;
    let h = 0.05;
    let s = Sphere::new(Vec3::new(0.011, -0.023, 0.017), r).unwrap();
    for method in METHODS {
        let f = run3(&s, h, method);
        let e = compare3(&f, &s, |_| true);
        report("sphere", method, &e);
        assert_eq!(e.invalid, 0);
        assert!(e.samples > 4000);
        assert!(e.max_h * r < 2e-3, "{e:?}");
        assert!(e.max_k * r * r < 4e-3, "{e:?}");
        // κ1,2 = H ± √(H² − K): at an umbilic an error δ in H² − K moves κ by √δ. The General
        // Formula's H and K come from one Hessian and agree; the H-only methods pair their H
        // with eq. 3.22's K, so their κ1, κ2 carry the square root of the mismatch.
        let kappa_bound = if method == LevelSetMethod::General {
            5e-3
        } else {
            5e-2
        };
        assert!(
            e.max_k1 * r < kappa_bound && e.max_k2 * r < kappa_bound,
            "{e:?}"
        );
        assert!(e.max_normal < 2e-3, "{e:?}");
        assert!(e.max_position < 1e-3 * h, "{e:?}");
        // every sample is corrected back to the zero level set, signs convex
        assert!(
            f.quality
                .iter()
                .all(|q| !q.contains(Quality::NOT_CORRECTED_TO_SURFACE))
        );
        assert!(f.mean.iter().all(|&m| m > 0.0) && f.gaussian.iter().all(|&k| k > 0.0));
        // sample positions are grid points, positions their projections
        let samples = f.sample_positions.as_ref().unwrap();
        for (p, x) in samples.iter().zip(&f.positions).step_by(97) {
            let idx = p / h;
            assert!((idx - idx.map(f64::round)).norm() < 1e-9);
            assert!((p - x).norm() <= h);
        }
    }
}

#[test]
fn cavity_has_negative_mean_curvature() {
    let r = 0.9;
    let s = Cavity(Sphere::new(Vec3::zeros(), r).unwrap());
    for method in METHODS {
        let f = run3(&s, 0.045, method);
        let e = compare3(&f, &s, |_| true);
        report("cavity", method, &e);
        assert_eq!(e.invalid, 0);
        assert!(e.max_h * r < 2e-3 && e.max_k * r * r < 4e-3, "{e:?}");
        assert!(e.max_normal < 2e-3, "{e:?}");
        assert!(f.mean.iter().all(|&m| m < 0.0) && f.gaussian.iter().all(|&k| k > 0.0));
        assert!(f.principal_first.iter().all(|&k| k < 0.0));
    }
}

#[test]
fn torus_saddle_inside_convex_outside() {
    let (major, minor) = (1.0, 0.4);
    let t = Torus::new(major, minor).unwrap();
    for method in METHODS {
        let f = run3(&t, 0.02, method);
        let e = compare3(&f, &t, |_| true);
        report("torus", method, &e);
        assert_eq!(e.invalid, 0);
        // curvature scale 1/minor = 2.5; K up to 1/(minor (major − minor)) ≈ 4.2
        assert!(e.max_h * minor < 3e-3, "{e:?}");
        assert!(e.max_k * minor * minor < 6e-3, "{e:?}");
        assert!(e.max_k1 * minor < 6e-3 && e.max_k2 * minor < 6e-3, "{e:?}");
        // signs: K < 0 where the tube faces the axis, > 0 on the outer side
        let (mut inner, mut outer) = (0, 0);
        for (p, &k) in f.positions.iter().zip(&f.gaussian) {
            let rho = p.x.hypot(p.y);
            if rho < major - 0.1 {
                assert!(k < 0.0, "inner side K = {k} at {p}");
                inner += 1;
            } else if rho > major + 0.1 {
                assert!(k > 0.0, "outer side K = {k} at {p}");
                outer += 1;
            }
        }
        assert!(inner > 1000 && outer > 1000);
    }
}

#[test]
fn cylinder_and_plane_all_methods() {
    let r = 0.8;
    let c = Cylinder::new(r, 0.6).unwrap();
    let normal = Vec3::new(0.3, -0.5, 0.8).normalize();
    let p = Plane::new(Vec3::new(0.05, 0.02, -0.03), normal, 0.7).unwrap();
    for method in METHODS {
        let f = run3(&c, 0.04, method);
        // samples at the ends of the cut band have incomplete stencils and must say so
        let e = compare3(&f, &c, |_| true);
        report("cylinder", method, &e);
        assert!(e.invalid > 0 && e.samples > 10 * e.invalid, "{e:?}");
        assert!(
            f.quality
                .iter()
                .all(|q| q.is_valid() || q.contains(Quality::INCOMPLETE_STENCIL))
        );
        assert!(e.max_h * r < 2e-3 && e.max_k * r * r < 3e-3, "{e:?}");
        assert!(e.max_k1 * r < 3e-3 && e.max_k2 * r < 3e-3, "{e:?}");
        assert!(e.max_normal < 2e-3, "{e:?}");

        let f = run3(&p, 0.05, method);
        let e = compare3(&f, &p, |_| true);
        report("plane", method, &e);
        assert!(e.samples > 1000);
        // a linear φ is differentiated exactly: only f32 rounding remains
        assert!(e.max_h < 1e-4 && e.max_k < 1e-4 && e.max_k1 < 1e-4, "{e:?}");
        assert!(e.max_normal < 1e-5 && e.max_position < 1e-6, "{e:?}");
    }
}

#[test]
fn ellipsoid_all_methods() {
    let axes = Vec3::new(1.0, 0.75, 0.6);
    let s = Ellipsoid::new(axes).unwrap();
    // largest curvature a/c² ≈ 2.8 at the tips of the long axis
    let scale = 1.0 / 2.8;
    for method in METHODS {
        let f = run3(&s, 0.02, method);
        let e = compare3(&f, &s, |_| true);
        report("ellipsoid", method, &e);
        assert_eq!(e.invalid, 0);
        assert!(e.max_h * scale < 3e-3, "{e:?}");
        assert!(e.max_k * scale * scale < 6e-3, "{e:?}");
        assert!(e.max_k1 * scale < 1e-2 && e.max_k2 * scale < 1e-2, "{e:?}");
        assert!(e.max_normal < 3e-3, "{e:?}");
        assert!(f.mean.iter().all(|&m| m > 0.0) && f.gaussian.iter().all(|&k| k > 0.0));
    }
}

#[test]
fn saddle_has_negative_gaussian_curvature() {
    let c = 1.0;
    let s = Saddle::new(c, 0.6).unwrap();
    for method in METHODS {
        let f = run3(&s, 0.02, method);
        // away from the cut edges of the patch
        let e = compare3(&f, &s, |p| p.x.abs() < 0.4 && p.y.abs() < 0.4);
        report("saddle", method, &e);
        assert_eq!(e.invalid, 0);
        assert!(e.samples > 1000);
        assert!(e.max_h / c < 3e-3 && e.max_k / (c * c) < 6e-3, "{e:?}");
        assert!(e.max_k1 / c < 6e-3 && e.max_k2 / c < 6e-3, "{e:?}");
        for i in 0..f.len() {
            let p = f.positions[i];
            if p.x.abs() < 0.4 && p.y.abs() < 0.4 {
                assert!(f.gaussian[i] < 0.0, "K = {} at {p}", f.gaussian[i]);
                assert!(f.principal_first[i] > 0.0 && f.principal_second[i] < 0.0);
            }
        }
    }
}

fn run2(shape: &dyn Shape2, h: f64, method: LevelSetMethod) -> CurvatureField {
    let grid = sparse_grid_from_curve(shape, h, &ShapeGridParams::default()).unwrap();
    let field = estimate(
        &grid,
        &LevelSetParams {
            method,
            ..Default::default()
        },
        &NoProgress,
    )
    .unwrap();
    assert_eq!(field.dimension, 2);
    assert!(field.gaussian.iter().all(|&k| k == 0.0));
    assert!(field.positions.iter().all(|p| p.z == 0.0));
    field
}

#[test]
fn circle_and_ellipse_all_methods() {
    let r = 1.0;
    let c = Circle::new(Vec2::new(0.013, -0.007), r).unwrap();
    let el = Ellipse::new(Vec2::new(1.0, 0.6)).unwrap();
    for method in METHODS {
        let f = run2(&c, 0.05, method);
        let e = compare2(&f, &c);
        report("circle", method, &e);
        assert_eq!(e.invalid, 0);
        assert!(e.samples > 100);
        assert!(e.max_h * r < 2e-3 && e.max_normal < 2e-3, "{e:?}");
        assert!(e.max_position < 1e-3 * 0.05, "{e:?}");
        assert!(f.mean.iter().all(|&k| k > 0.0));

        // largest curvature a/b² ≈ 2.8
        let f = run2(&el, 0.01, method);
        let e = compare2(&f, &el);
        report("ellipse", method, &e);
        assert_eq!(e.invalid, 0);
        assert!(e.max_h / 2.8 < 3e-3 && e.max_normal < 3e-3, "{e:?}");
    }
}

#[test]
fn the_field_connects_each_sample_to_its_grid_neighbours_in_one_component() {
    let s = Sphere::new(Vec3::new(0.011, -0.023, 0.017), 0.8).unwrap();
    let h = 0.05;
    let grid = sparse_grid_from_shape(&s, h, &ShapeGridParams::default()).unwrap();
    let field = estimate(&grid, &LevelSetParams::default(), &NoProgress).unwrap();
    let Some(grid_samples) = field.adjacency.grid() else {
        panic!("level sets give grid adjacency, got {:?}", field.adjacency);
    };
    assert_eq!(grid_samples.frame.spacing, h);
    let indices = &grid_samples.indices;
    assert_eq!(indices.len(), field.len());
    let samples = field.sample_positions.as_ref().unwrap();
    for (ijk, p) in indices.iter().zip(samples) {
        let at = Vec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) * h;
        assert!((at - p).norm() < 1e-9, "{ijk:?} at {p}");
    }
    let graph = field.adjacency.graph(field.len()).unwrap();
    assert_eq!(graph.len(), field.len());
    for i in 0..graph.len() {
        assert!(!graph.of(i).is_empty(), "sample {i} has no neighbour");
        for &j in graph.of(i) {
            let (a, b) = (indices[i], indices[j as usize]);
            assert!((0..3).all(|k| (a[k] - b[k]).abs() <= 1), "{a:?} ~ {b:?}");
        }
    }
    let mut seen = vec![false; graph.len()];
    let mut stack = vec![0usize];
    seen[0] = true;
    let mut reached = 1;
    while let Some(i) = stack.pop() {
        for &j in graph.of(i) {
            if !seen[j as usize] {
                seen[j as usize] = true;
                reached += 1;
                stack.push(j as usize);
            }
        }
    }
    assert_eq!(
        reached,
        graph.len(),
        "the sphere's samples are one component"
    );
}
