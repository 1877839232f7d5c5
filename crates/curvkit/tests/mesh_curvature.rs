//! Mesh curvature against analytic shapes: discrete operators (Meyer et al. 2003) and the
//! curvature tensor (Rusinkiewicz 2004). Bounds are stated per test; they are a few times the
//! errors measured when the test was written (noted beside each), so a regression shows.

use std::f64::consts::PI;

use curvkit::curvature::mesh::{
    INTEGRATED_GAUSSIAN_CURVATURE, INTEGRATED_MEAN_CURVATURE, MeshMethod, MeshParams, VERTEX_AREA,
    estimate,
};
use curvkit::shapes::mesh::{
    ellipsoid, icosphere, jittered_sphere, obtuse_sphere, open_cylinder, saddle_patch, torus,
    uv_sphere,
};
use curvkit::shapes::{Ellipsoid, Saddle, Shape3, Torus};
use curvkit::surface::mesh::TriMesh;
use curvkit::{CurvatureField, NoProgress, Quality, Vec3};

fn ops(mesh: &TriMesh) -> CurvatureField {
    let params = MeshParams {
        method: MeshMethod::Operators,
        integrated_measures: true,
        ..MeshParams::default()
    };
    estimate(mesh, &params, &NoProgress).unwrap()
}

fn tensor(mesh: &TriMesh, rings: usize) -> CurvatureField {
    let params = MeshParams {
        method: MeshMethod::Tensor,
        rings,
        ..MeshParams::default()
    };
    estimate(mesh, &params, &NoProgress).unwrap()
}

/// (max, mean) of |value − exact| / |exact| over valid samples.
fn rel_errors(values: &[f64], exact: f64, field: &CurvatureField) -> (f64, f64) {
    let mut max: f64 = 0.0;
    let mut sum = 0.0;
    let mut n = 0usize;
    for (v, q) in values.iter().zip(&field.quality) {
        if q.is_valid() {
            let e = (v - exact).abs() / exact.abs();
            max = max.max(e);
            sum += e;
            n += 1;
        }
    }
    (max, sum / n as f64)
}

fn sum_extra(field: &CurvatureField, name: &str) -> f64 {
    field.extra(name).unwrap().iter().sum()
}

fn no_nan(field: &CurvatureField) {
    field.validate().unwrap();
    for v in field.normals.iter() {
        assert!(v.iter().all(|c| c.is_finite()));
    }
}

#[test]
fn icosphere_h_k_and_gauss_bonnet() {
    let r = 2.5;
    let m = icosphere(Vec3::new(1.0, -2.0, 0.5), r, 16).unwrap();
    let f = ops(&m);
    no_nan(&f);
    assert_eq!(f.valid_count(), f.len());
    assert!(f.quality.iter().all(|q| !q.contains(Quality::BOUNDARY)));
    let (hmax, hmean) = rel_errors(&f.mean, 1.0 / r, &f);
    let (kmax, kmean) = rel_errors(&f.gaussian, 1.0 / (r * r), &f);
    eprintln!("icosphere: H max {hmax:e} mean {hmean:e}; K max {kmax:e} mean {kmean:e}");
    // Measured: H max 1.6e-6 mean 7.3e-7 (the geodesic sphere is nearly symmetric at every
    // vertex); K max 1.4e-3 mean 1.2e-3 (the deficits sum to 4π exactly, the mixed areas to the
    // polyhedron's area, a little less than 4πR²).
    assert!(
        hmax < 1e-5 && hmean < 5e-6,
        "H rel. error max {hmax:e} mean {hmean:e}"
    );
    assert!(
        kmax < 5e-3 && kmean < 3e-3,
        "K rel. error max {kmax:e} mean {kmean:e}"
    );
    for (n, p) in f.normals.iter().zip(&f.positions) {
        let exact = (p - Vec3::new(1.0, -2.0, 0.5)) / r;
        assert!(n.dot(&exact) > 0.999);
    }
    let deficit = sum_extra(&f, INTEGRATED_GAUSSIAN_CURVATURE);
    assert!(
        (deficit - 4.0 * PI).abs() < 1e-9,
        "total angle deficit {deficit}"
    );
    let area = sum_extra(&f, VERTEX_AREA);
    assert!((area - 4.0 * PI * r * r).abs() < 1e-2 * area, "area {area}");
    let integrated_h = sum_extra(&f, INTEGRATED_MEAN_CURVATURE);
    assert!((integrated_h - 4.0 * PI * r).abs() < 1e-2 * integrated_h);
    for (q, (k1, k2)) in f
        .quality
        .iter()
        .zip(f.principal_first.iter().zip(&f.principal_second))
    {
        assert!(k1 >= k2);
        assert!(!q.contains(Quality::CLAMPED_DISCRIMINANT) || (k1 - k2).abs() < 1e-12);
    }
}

#[test]
fn uv_sphere_h_k_within_bounds_and_gauss_bonnet() {
    let r = 1.0;
    let m = uv_sphere(Vec3::zeros(), r, 64, 32).unwrap();
    let f = ops(&m);
    no_nan(&f);
    let (hmax, hmean) = rel_errors(&f.mean, 1.0 / r, &f);
    let (kmax, kmean) = rel_errors(&f.gaussian, 1.0, &f);
    eprintln!("uv sphere: H max {hmax:e} mean {hmean:e}; K max {kmax:e} mean {kmean:e}");
    // Measured: H max 1.0e-3 mean 5.5e-4; K max 2.3e-3 mean 2.1e-3.
    assert!(
        hmax < 3e-3 && hmean < 2e-3,
        "H rel. error max {hmax:e} mean {hmean:e}"
    );
    assert!(
        kmax < 6e-3 && kmean < 5e-3,
        "K rel. error max {kmax:e} mean {kmean:e}"
    );
    let deficit = sum_extra(&f, INTEGRATED_GAUSSIAN_CURVATURE);
    assert!(
        (deficit - 4.0 * PI).abs() < 1e-9,
        "total angle deficit {deficit}"
    );
}

#[test]
fn mean_curvature_converges_under_refinement() {
    // Icosphere frequencies 4, 8, 16, 32 (h halves each time).
    let mut errors = Vec::new();
    for freq in [4, 8, 16, 32] {
        let m = icosphere(Vec3::zeros(), 1.0, freq).unwrap();
        let f = ops(&m);
        let (max, _) = rel_errors(&f.mean, 1.0, &f);
        errors.push(max);
    }
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("icosphere H convergence: errors {errors:?} orders {orders:?}");
    // Measured max errors 8.9e-5, 2.3e-5, 1.6e-6, 1.0e-7: orders 2.0, 3.8, 4.0 (at least
    // second order; the symmetric geodesic sphere superconverges).
    for o in &orders {
        assert!(*o > 1.5, "H errors {errors:?}, orders {orders:?}");
    }
    assert!(errors[3] < 1e-6, "{errors:?}");
}

#[test]
fn irregular_and_obtuse_sphere_errors_stay_bounded() {
    let jittered = jittered_sphere(Vec3::zeros(), 1.0, 16, 0.3, 11).unwrap();
    let f = ops(&jittered);
    no_nan(&f);
    let (hmax, hmean) = rel_errors(&f.mean, 1.0, &f);
    let (kmax, kmean) = rel_errors(&f.gaussian, 1.0, &f);
    eprintln!("jittered: H max {hmax:e} mean {hmean:e}; K max {kmax:e} mean {kmean:e}");
    // Irregular meshes do not converge pointwise (Xu 2004); the errors stay bounded.
    // Measured: H max 0.14 mean 4.6e-3; K max 0.14 mean 5.4e-3.
    assert!(
        hmax < 0.3 && hmean < 0.015,
        "jittered H max {hmax:e} mean {hmean:e}"
    );
    assert!(
        kmax < 0.3 && kmean < 0.015,
        "jittered K max {kmax:e} mean {kmean:e}"
    );
    let deficit = sum_extra(&f, INTEGRATED_GAUSSIAN_CURVATURE);
    assert!((deficit - 4.0 * PI).abs() < 1e-9);

    let obtuse = obtuse_sphere(Vec3::zeros(), 1.0, 24, 72).unwrap();
    let f = ops(&obtuse);
    no_nan(&f);
    let (hmax, hmean) = rel_errors(&f.mean, 1.0, &f);
    let (kmax, kmean) = rel_errors(&f.gaussian, 1.0, &f);
    eprintln!("obtuse: H max {hmax:e} mean {hmean:e}; K max {kmax:e} mean {kmean:e}");
    // Measured: H max 4.6e-2 mean 1.6e-2; K max 4.7e-2 mean 1.8e-2.
    assert!(
        hmax < 0.1 && hmean < 0.04,
        "obtuse H max {hmax:e} mean {hmean:e}"
    );
    assert!(
        kmax < 0.1 && kmean < 0.04,
        "obtuse K max {kmax:e} mean {kmean:e}"
    );
    // The mixed area tiles the surface exactly even with obtuse triangles (Algorithm 1).
    let area = sum_extra(&f, VERTEX_AREA);
    let faces: f64 = mesh_area(&obtuse);
    assert!((area - faces).abs() < 1e-9 * faces, "{area} vs {faces}");
    let deficit = sum_extra(&f, INTEGRATED_GAUSSIAN_CURVATURE);
    assert!((deficit - 4.0 * PI).abs() < 1e-9);
}

fn mesh_area(m: &TriMesh) -> f64 {
    let p = m.positions();
    m.triangles()
        .iter()
        .map(|t| {
            let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
            0.5 * (b - a).cross(&(c - a)).norm()
        })
        .sum()
}

#[test]
fn torus_gaussian_sign_and_total() {
    let (major, minor) = (3.0, 1.0);
    let m = torus(major, minor, 96, 48).unwrap();
    let shape = Torus::new(major, minor).unwrap();
    let f = ops(&m);
    no_nan(&f);
    let mut worst_k: f64 = 0.0;
    let mut worst_h: f64 = 0.0;
    for i in 0..f.len() {
        let p = f.positions[i];
        let exact = shape.curvature_at(p);
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        if rho < major - 0.1 {
            assert!(
                f.gaussian[i] < 0.0,
                "inner vertex {i} K = {}",
                f.gaussian[i]
            );
        } else if rho > major + 0.1 {
            assert!(
                f.gaussian[i] > 0.0,
                "outer vertex {i} K = {}",
                f.gaussian[i]
            );
        }
        worst_k = worst_k.max((f.gaussian[i] - exact.gaussian).abs());
        worst_h = worst_h.max((f.mean[i] - exact.mean).abs());
    }
    eprintln!(
        "torus: |ΔK| max {worst_k:e}, |ΔH| max {worst_h:e}, total deficit {:e}",
        sum_extra(&f, INTEGRATED_GAUSSIAN_CURVATURE)
    );
    // Measured: |ΔK| 8.0e-4, |ΔH| 2.8e-4 (|K| up to 0.5, H up to 0.75).
    assert!(worst_k < 4e-3, "K abs. error {worst_k:e}");
    assert!(worst_h < 2e-3, "H abs. error {worst_h:e}");
    let total = sum_extra(&f, INTEGRATED_GAUSSIAN_CURVATURE);
    assert!(total.abs() < 1e-9, "∫K = {total}");
}

#[test]
fn open_cylinder_is_flat_inside_and_flags_its_boundary() {
    let r = 0.5;
    let m = open_cylinder(r, 1.0, 48, 24).unwrap();
    let f = ops(&m);
    no_nan(&f);
    let mut boundary = 0;
    for i in 0..f.len() {
        let on_rim = (f.positions[i].z.abs() - 1.0).abs() < 1e-12;
        assert_eq!(f.quality[i].contains(Quality::BOUNDARY), on_rim);
        if on_rim {
            boundary += 1;
            assert!(
                f.quality[i].is_valid(),
                "boundary is a warning, not invalid"
            );
            // the rim's own turning is in the tangent plane: H is the cylinder's, ½ of 1/r up
            // to the one-sided ring (half the Voronoi area, all of the normal component)
            assert!(
                f.mean[i] > 0.0 && f.mean[i] < 1.1 / r,
                "boundary H = {}",
                f.mean[i]
            );
        } else {
            // A triangulated cylinder is developable: the angles sum to 2π exactly.
            assert!(f.gaussian[i].abs() < 1e-9, "K = {}", f.gaussian[i]);
            assert!((f.mean[i] - 0.5 / r).abs() < 2e-2 / r, "H = {}", f.mean[i]);
            assert!((f.principal_first[i] - 1.0 / r).abs() < 4e-2 / r);
            assert!(f.principal_second[i].abs() < 4e-2 / r);
        }
    }
    assert_eq!(boundary, 96);
}

#[test]
fn a_flat_patch_has_zero_mean_curvature_at_its_boundary_too() {
    // a 9 × 9 grid of points in z = 0, each quad split into two triangles
    let n = 9u32;
    let positions: Vec<Vec3> = (0..n * n)
        .map(|i| Vec3::new(f64::from(i % n) * 0.3, f64::from(i / n) * 0.2, 0.0))
        .collect();
    let mut triangles = Vec::new();
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let a = y * n + x;
            triangles.push([a, a + 1, a + n + 1]);
            triangles.push([a, a + n + 1, a + n]);
        }
    }
    let f = ops(&TriMesh::new(positions, triangles).unwrap());
    for i in 0..f.len() {
        assert!(f.mean[i].abs() < 1e-12, "vertex {i}: H = {}", f.mean[i]);
    }
}

#[test]
fn saddle_patch_has_negative_gaussian_curvature() {
    let c = 1.0;
    let m = saddle_patch(c, 0.5, 40).unwrap();
    let shape = Saddle::new(c, 0.5).unwrap();
    let f = ops(&m);
    no_nan(&f);
    let mut checked = 0;
    let (mut kmax, mut ksum, mut hmax): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for i in 0..f.len() {
        if f.quality[i].contains(Quality::BOUNDARY) {
            continue;
        }
        let exact = shape.curvature_at(f.positions[i]);
        assert!(f.gaussian[i] < 0.0, "K = {}", f.gaussian[i]);
        let e = (f.gaussian[i] - exact.gaussian).abs() / exact.gaussian.abs();
        kmax = kmax.max(e);
        ksum += e;
        hmax = hmax.max((f.mean[i] - exact.mean).abs());
        assert!(f.normals[i].z > 0.0);
        checked += 1;
    }
    let kmean = ksum / checked as f64;
    eprintln!("saddle: K rel. error max {kmax:e} mean {kmean:e}; H abs. error max {hmax:e}");
    // Measured: K rel. max 8.1e-2 (valence-4 vertices of the alternating grid), mean 2.5e-2;
    // H abs. max 2.7e-3.
    assert!(
        kmax < 0.15 && kmean < 0.06,
        "K rel. error max {kmax:e} mean {kmean:e}"
    );
    assert!(hmax < 1e-2, "H abs. error {hmax:e}");
    assert!(checked > 1400);
}

#[test]
fn flipped_orientation_flips_the_signs() {
    let m = icosphere(Vec3::zeros(), 1.0, 8).unwrap();
    let f = ops(&m);
    let g = ops(&m.flipped().unwrap());
    for i in 0..f.len() {
        assert!(f.mean[i] > 0.0 && g.mean[i] < 0.0);
        assert!((f.mean[i] + g.mean[i]).abs() < 1e-12);
        assert!(
            (f.gaussian[i] - g.gaussian[i]).abs() < 1e-12,
            "K keeps its sign"
        );
        assert!((f.normals[i] + g.normals[i]).norm() < 1e-12);
        assert!((f.principal_first[i] + g.principal_second[i]).abs() < 1e-9);
    }
    let t = tensor(&m, 1);
    let tf = tensor(&m.flipped().unwrap(), 1);
    for i in 0..t.len() {
        assert!(t.mean[i] > 0.0 && tf.mean[i] < 0.0);
        assert!((t.principal_first[i] + tf.principal_second[i]).abs() < 1e-9);
    }
}

#[test]
fn sliver_and_zero_area_faces_are_flagged_without_nan() {
    // A fan of four faces around vertex 0, one of which is a sliver, plus a zero-area face.
    let mut p = vec![
        Vec3::new(0.0, 0.0, 0.1),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(-1.0, 0.0, 0.0),
        Vec3::new(0.0, -1.0, 0.0),
        Vec3::new(0.0, -1.0 + 1e-5, 0.0),
    ];
    // Collinear points 6, 7, 8 make a zero-area face.
    p.push(Vec3::new(3.0, 0.0, 0.0));
    p.push(Vec3::new(4.0, 0.0, 0.0));
    p.push(Vec3::new(5.0, 0.0, 0.0));
    let t = vec![
        [0, 1, 2],
        [0, 2, 3],
        [0, 3, 4],
        [0, 4, 5],
        [0, 5, 1],
        [6, 7, 8],
    ];
    let m = TriMesh::new(p, t).unwrap();
    assert_eq!(m.report().degenerate_faces, 1);
    let f = ops(&m);
    no_nan(&f);
    // The sliver (0, 4, 5) has its tiny angle at vertex 0. Unclamped, the operator at vertex 0
    // is computed with the true cotangents and flagged for its sliver 1-ring.
    assert!(f.quality[0].contains(Quality::ILL_CONDITIONED));
    assert!(f.quality[0].is_valid() && f.mean[0] > 0.0);
    // The fan is open: its rim vertices take the fit.
    for v in 1..6 {
        assert!(
            f.quality[v].contains(Quality::BOUNDARY | Quality::FITTED),
            "{v}"
        );
    }
    // With the clamp, the cotangent of the sliver's angle at 0 weights edge (4, 5), which only
    // vertices 4 and 5 use: vertex 0 is not clamped.
    let clamped = MeshParams {
        method: MeshMethod::Operators,
        min_angle_degrees: Some(1.0),
        ..MeshParams::default()
    };
    let c = estimate(&m, &clamped, &NoProgress).unwrap();
    assert_eq!(c.mean[0], f.mean[0]);
    // Three collinear points: nothing to fit, no value, no NaN.
    for v in 6..9 {
        assert!(!f.quality[v].is_valid(), "{:?}", f.quality[v]);
        assert_eq!((f.mean[v], f.gaussian[v]), (0.0, 0.0));
    }
    let g = tensor(&m, 1);
    no_nan(&g);
    assert!(g.quality[6].contains(Quality::DEGENERATE));
}

#[test]
fn deterministic_regardless_of_thread_count() {
    let pool = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    };
    let (one, three) = (pool(1), pool(3));
    // Frequency 60 gives 36 002 vertices: several parallel work items per thread.
    for frequency in [24, 60] {
        let m = jittered_sphere(Vec3::zeros(), 1.0, frequency, 0.2, 3).unwrap();
        let a = three.install(|| ops(&m));
        let b = one.install(|| ops(&m));
        assert_eq!(a, b);
        let c = three.install(|| tensor(&m, 2));
        let d = one.install(|| tensor(&m, 2));
        assert_eq!(c, d);
    }
}

#[test]
fn adjacency_graph_is_the_mesh_edge_set() {
    let m = icosphere(Vec3::zeros(), 1.0, 6).unwrap();
    let mut edges: Vec<(u32, u32)> = m
        .triangles()
        .iter()
        .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    for field in [ops(&m), tensor(&m, 1)] {
        assert_eq!(field.adjacency.triangles(), Some(m.triangles()));
        let graph = field.adjacency.graph(field.len()).unwrap();
        assert_eq!(graph.len(), m.vertex_count());
        let mut from_graph = Vec::new();
        for i in 0..graph.len() {
            let degree = graph.of(i).len();
            assert!(
                degree == 5 || degree == 6,
                "vertex {i} has {degree} neighbours"
            );
            from_graph.extend(
                graph
                    .of(i)
                    .iter()
                    .filter(|&&j| j as usize > i)
                    .map(|&j| (i as u32, j)),
            );
        }
        assert_eq!(from_graph, edges);
        assert_eq!(graph.edge_count(), edges.len());
    }
}

#[test]
fn parameters_are_checked() {
    let m = icosphere(Vec3::zeros(), 1.0, 2).unwrap();
    let bad = MeshParams {
        min_angle_degrees: Some(0.0),
        ..MeshParams::default()
    };
    assert!(estimate(&m, &bad, &NoProgress).is_err());
    let bad = MeshParams {
        method: MeshMethod::Tensor,
        rings: 0,
        ..MeshParams::default()
    };
    assert!(estimate(&m, &bad, &NoProgress).is_err());
}

#[test]
fn tensor_on_sphere_gives_umbilic_curvatures() {
    let m = icosphere(Vec3::zeros(), 2.0, 16).unwrap();
    let f = tensor(&m, 1);
    no_nan(&f);
    let (k1max, _) = rel_errors(&f.principal_first, 0.5, &f);
    let (k2max, _) = rel_errors(&f.principal_second, 0.5, &f);
    eprintln!("tensor sphere: κ1 max {k1max:e} κ2 max {k2max:e}");
    // Measured: 1.4e-2 / 9.1e-3 (worst at the valence-5 vertices).
    assert!(k1max < 3e-2 && k2max < 3e-2, "{k1max:e} {k2max:e}");
    assert_eq!(f.method, "mesh/tensor");
    let d = f.directions.as_ref().unwrap();
    for i in 0..f.len() {
        assert!((d.first[i].norm() - 1.0).abs() < 1e-12);
        assert!(d.first[i].dot(&f.normals[i]).abs() < 1e-12);
        assert!((d.first[i].cross(&d.second[i]) - f.normals[i]).norm() < 1e-12);
    }
}

fn angle_deg(a: Vec3, b: Vec3) -> f64 {
    // Directions are lines: d and −d are the same direction.
    a.dot(&b).abs().min(1.0).acos().to_degrees()
}

#[test]
fn tensor_directions_on_cylinder_follow_the_circumference_and_the_axis() {
    let r = 0.5;
    let m = open_cylinder(r, 1.0, 64, 32).unwrap();
    let f = tensor(&m, 1);
    no_nan(&f);
    let d = f.directions.as_ref().unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..f.len() {
        if f.quality[i].contains(Quality::BOUNDARY) {
            continue;
        }
        let p = f.positions[i];
        let around = Vec3::new(-p.y, p.x, 0.0).normalize();
        worst = worst.max(angle_deg(d.first[i], around));
        worst = worst.max(angle_deg(d.second[i], Vec3::z()));
        assert!((f.principal_first[i] - 1.0 / r).abs() < 2e-2 / r);
        assert!(f.principal_second[i].abs() < 2e-2 / r);
    }
    eprintln!("tensor cylinder: worst direction error {worst}°");
    // Measured: 1.2e-6° (rounding) on this symmetric mesh.
    assert!(worst < 1e-2, "worst direction error {worst}°");
}

#[test]
fn tensor_directions_on_ellipsoid_match_the_analytic_ones() {
    let axes = Vec3::new(1.0, 1.5, 2.5);
    let m = ellipsoid(axes, 40).unwrap();
    let shape = Ellipsoid::new(axes).unwrap();
    for rings in [1, 2] {
        let f = tensor(&m, rings);
        no_nan(&f);
        let d = f.directions.as_ref().unwrap();
        let mut errors = Vec::new();
        let mut kerr: f64 = 0.0;
        for i in 0..f.len() {
            let exact = shape.curvature_at(f.positions[i]);
            // Directions are undefined at (and unstable near) the four umbilics.
            if exact.k1 - exact.k2 < 0.1 * exact.k1 {
                continue;
            }
            errors.push(angle_deg(d.first[i], exact.d1));
            kerr = kerr.max((f.principal_first[i] - exact.k1).abs() / exact.k1);
        }
        errors.sort_by(f64::total_cmp);
        let median = errors[errors.len() / 2];
        let p95 = errors[errors.len() * 95 / 100];
        let max = errors[errors.len() - 1];
        eprintln!(
            "tensor ellipsoid rings {rings}: direction median {median}° p95 {p95}° max {max}°, κ1 max rel {kerr}"
        );
        // Measured: rings 1 median 0.015°, 95% 0.16°, max 0.40°, κ1 rel. error 1.3e-2;
        // rings 2 median 0.023°, 95% 0.15°, max 0.81°, κ1 rel. error 9.2e-3.
        assert!(
            median < 0.1 && p95 < 0.5 && max < 2.0,
            "rings {rings}: {median} {p95} {max}"
        );
        assert!(kerr < 4e-2, "rings {rings}: κ1 rel. error {kerr}");
    }
}

#[test]
fn tensor_agrees_with_operators_on_torus() {
    let m = torus(3.0, 1.0, 96, 48).unwrap();
    let shape = Torus::new(3.0, 1.0).unwrap();
    let f = tensor(&m, 1);
    let mut worst: f64 = 0.0;
    for i in 0..f.len() {
        let exact = shape.curvature_at(f.positions[i]);
        worst = worst.max((f.gaussian[i] - exact.gaussian).abs());
        worst = worst.max((f.mean[i] - exact.mean).abs());
    }
    eprintln!("tensor torus: H/K abs. error {worst:e}");
    // Measured: 2.3e-3.
    assert!(worst < 1e-2, "tensor H/K abs. error on torus {worst:e}");
}

#[test]
fn tensor_on_saddle_has_opposite_principal_curvatures_along_the_axes() {
    let c = 1.0;
    let m = saddle_patch(c, 0.5, 40).unwrap();
    let shape = Saddle::new(c, 0.5).unwrap();
    let f = tensor(&m, 1);
    no_nan(&f);
    let d = f.directions.as_ref().unwrap();
    let (mut kerr, mut derr): (f64, f64) = (0.0, 0.0);
    for i in 0..f.len() {
        // Boundary normals are one-sided, so the first interior ring inherits their error; skip
        // two rings.
        let p = f.positions[i];
        if p.x.abs() > 0.45 || p.y.abs() > 0.45 {
            continue;
        }
        let exact = shape.curvature_at(p);
        assert!(f.gaussian[i] < 0.0);
        kerr = kerr.max((f.principal_first[i] - exact.k1).abs());
        kerr = kerr.max((f.principal_second[i] - exact.k2).abs());
        derr = derr.max(angle_deg(d.first[i], exact.d1));
    }
    eprintln!("tensor saddle: κ abs. error {kerr:e}, direction error max {derr}°");
    // Measured: κ abs. error 5.2e-4, direction error 1e-3° (with the first two rings next to
    // the boundary included, κ is off by up to 0.18: see the tensor's docs in `curvature::mesh`).
    assert!(kerr < 3e-3 && derr < 0.05, "{kerr} {derr}");
}
