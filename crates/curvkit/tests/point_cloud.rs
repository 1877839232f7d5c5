//! Point-cloud curvature against the analytic shapes: accuracy, convergence, noise, orientation,
//! invariance and bad input.

use curvkit::curvature::point_cloud::jet::FitSettings;
use curvkit::curvature::point_cloud::{
    NormalParams, Orientation, PointCloudCurvatureParams, estimate, estimate_multi_scale,
    estimate_normals, fit_jets, pca_normals,
};
use curvkit::shapes::sample::{
    Parametric, add_noise, irregular, irregular_2d, uniform, uniform_2d,
};
use curvkit::shapes::{
    Circle, Cylinder, Ellipse, Ellipsoid, Plane, Saddle, Shape2, Shape3, Sphere, Torus,
};
use curvkit::spatial::{NeighbourIndex, Neighbourhood};
use curvkit::surface::point_cloud::PointCloud;
use curvkit::{CurvatureField, Error, NoProgress, Quality, SampleAdjacency, Vec2, Vec3};

/// Error statistics of a field against the exact curvature of `shape`, over valid points that
/// `keep` accepts (to leave out the rim of open patches).
#[derive(Debug)]
struct Errors {
    mean_h: f64,
    max_h: f64,
    mean_k: f64,
    max_k: f64,
    max_k1: f64,
    valid: f64,
    flipped: usize,
}

fn errors(field: &CurvatureField, shape: &dyn Shape3, keep: impl Fn(Vec3) -> bool) -> Errors {
    let (mut sh, mut mh, mut sk, mut mk, mut m1, mut count, mut flipped) =
        (0.0, 0.0f64, 0.0, 0.0f64, 0.0f64, 0usize, 0usize);
    let mut considered = 0usize;
    for i in 0..field.len() {
        let p = field.positions[i];
        if !keep(p) {
            continue;
        }
        considered += 1;
        if !field.quality[i].is_valid() {
            continue;
        }
        let exact = shape.curvature_at(shape.closest_point(p));
        let eh = (field.mean[i] - exact.mean).abs();
        let ek = (field.gaussian[i] - exact.gaussian).abs();
        let e1 = (field.principal_first[i] - exact.k1)
            .abs()
            .max((field.principal_second[i] - exact.k2).abs());
        sh += eh;
        sk += ek;
        mh = mh.max(eh);
        mk = mk.max(ek);
        m1 = m1.max(e1);
        count += 1;
        if field.normals[i].dot(&exact.normal) < 0.0 {
            flipped += 1;
        }
    }
    Errors {
        mean_h: sh / count as f64,
        max_h: mh,
        mean_k: sk / count as f64,
        max_k: mk,
        max_k1: m1,
        valid: count as f64 / considered as f64,
        flipped,
    }
}

fn cloud(points: &[Vec3]) -> PointCloud {
    PointCloud::from_points(points).unwrap()
}

fn params(k: usize, degree: usize) -> PointCloudCurvatureParams {
    PointCloudCurvatureParams {
        neighbourhood: Neighbourhood::Nearest { k },
        degree,
        ..Default::default()
    }
}

fn run(points: &[Vec3], p: &PointCloudCurvatureParams) -> CurvatureField {
    estimate(&cloud(points), p, &NoProgress).unwrap()
}

fn sphere() -> Sphere {
    Sphere::new(Vec3::new(0.3, -0.2, 0.1), 1.0).unwrap()
}

type Keep = Box<dyn Fn(Vec3) -> bool>;

/// (name, shape, sampler, keep, bounds) with bounds = [(degree, k, mean |ΔH|, max |ΔH|)].
#[allow(clippy::type_complexity)]
fn cases() -> Vec<(
    &'static str,
    Box<dyn Shape3>,
    Box<dyn Parametric>,
    Keep,
    [(usize, usize, f64, f64); 2],
)> {
    let t = Torus::new(1.0, 0.4).unwrap();
    let e = Ellipsoid::new(Vec3::new(1.0, 0.7, 0.5)).unwrap();
    let c = Cylinder::new(0.5, 1.0).unwrap();
    let sa = Saddle::new(1.0, 1.0).unwrap();
    let pl = Plane::new(Vec3::zeros(), Vec3::new(1.0, 0.5, 1.0), 1.0).unwrap();
    let s = sphere();
    // Bounds: about twice the errors measured at n = 5000 (uniform and irregular alike).
    vec![
        (
            "sphere",
            Box::new(s),
            Box::new(s),
            Box::new(|_| true),
            [(2, 20, 8e-3, 4e-2), (4, 30, 1.5e-4, 2e-3)],
        ),
        (
            "torus",
            Box::new(t),
            Box::new(t),
            Box::new(|_| true),
            [(2, 20, 7e-2, 0.5), (4, 30, 5e-3, 0.12)],
        ),
        (
            "ellipsoid",
            Box::new(e),
            Box::new(e),
            Box::new(|_| true),
            [(2, 20, 3e-2, 0.3), (4, 30, 1.2e-3, 2e-2)],
        ),
        (
            "cylinder",
            Box::new(c),
            Box::new(c),
            Box::new(|p: Vec3| p.z.abs() < 0.8),
            [(2, 20, 1.2e-2, 5e-2), (4, 30, 2e-4, 2.5e-3)],
        ),
        (
            "saddle",
            Box::new(sa),
            Box::new(sa),
            Box::new(|p: Vec3| p.x.abs().max(p.y.abs()) < 0.8),
            [(2, 20, 8e-3, 4e-2), (4, 30, 1.5e-5, 3e-4)],
        ),
        (
            "plane",
            Box::new(pl),
            Box::new(pl),
            Box::new(|_| true),
            [(2, 20, 1e-10, 1e-9), (4, 30, 1e-10, 1e-9)],
        ),
    ]
}

#[test]
fn analytic_shapes_within_bounds_uniform_and_irregular() {
    for (name, shape, sampler, keep, bounds) in cases() {
        for (sampling, pts) in [
            ("uniform", uniform(sampler.as_ref(), 5000)),
            ("irregular", irregular(sampler.as_ref(), 5000, 3)),
        ] {
            for (degree, k, mean_bound, max_bound) in bounds {
                let field = run(&pts, &params(k, degree));
                let e = errors(&field, shape.as_ref(), &keep);
                let what = format!("{name} {sampling} d={degree}: {e:?}");
                assert!(e.mean_h < mean_bound && e.max_h < max_bound, "{what}");
                // K and the principal curvatures carry the same relative accuracy.
                assert!(
                    e.mean_k < 3.0 * mean_bound
                        && e.max_k < 3.0 * max_bound
                        && e.max_k1 < 2.5 * max_bound,
                    "{what}"
                );
                assert_eq!(e.valid, 1.0, "{what}");
                assert_eq!(e.flipped, 0, "{what}");
                field.validate().unwrap();
            }
        }
    }
}

#[test]
fn principal_directions_follow_the_cylinder_axis() {
    let c = Cylinder::new(0.5, 1.0).unwrap();
    let field = run(&uniform(&c, 5000), &params(20, 2));
    let dirs = field.directions.as_ref().unwrap();
    let mut worst = 0.0f64;
    for i in 0..field.len() {
        if field.positions[i].z.abs() < 0.8 {
            // κ2 = 0 along the axis; κ1 = 2 around it.
            worst = worst.max(1.0 - dirs.second[i].z.abs());
            assert!(dirs.first[i].dot(&field.normals[i]).abs() < 1e-9);
        }
    }
    assert!(
        worst < 2e-3,
        "direction of κ2 off the axis by 1 − |cos| = {worst}"
    );
}

#[test]
fn jets_fitted_before_orientation_match_jets_fitted_in_oriented_frames() {
    // The pipeline fits each jet in the frame of the unoriented PCA normal and re-signs it once
    // orientation is done; that must equal a fit in the oriented frame: normal, H, κ1 ≥ κ2 and
    // their directions (d2 = n × d1), with about half of the PCA normals flipped.
    let e = Ellipsoid::new(Vec3::new(1.0, 0.7, 0.5)).unwrap();
    let points = irregular(&e, 4000, 3);
    let c = cloud(&points);
    let hood = Neighbourhood::Nearest { k: 20 };
    let field = estimate(&c, &params(20, 2), &NoProgress).unwrap();
    let oriented = estimate_normals(
        &c,
        &NormalParams {
            neighbourhood: hood,
            ..Default::default()
        },
        &NoProgress,
    )
    .unwrap();
    let nb = NeighbourIndex::build(&c)
        .unwrap()
        .query(&hood, &NoProgress)
        .unwrap();
    let raw = pca_normals(&points, 3, &nb, 0.5, &NoProgress);
    let settings = FitSettings {
        degree: 2,
        dimension: 3,
        max_condition: 1e6,
    };
    let jets = fit_jets(
        &points,
        &nb,
        &oriented.normals,
        &oriented.quality,
        &settings,
        &NoProgress,
    );
    let dirs = field.directions.as_ref().unwrap();
    let mut flipped = 0;
    for (i, jet) in jets.iter().enumerate() {
        assert_eq!(field.quality[i], jet.quality | oriented.quality[i], "{i}");
        if raw.normals[i].dot(&oriented.normals[i]) < 0.0 {
            flipped += 1;
        }
        if !field.quality[i].is_valid() {
            continue;
        }
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
        assert!(
            (field.normals[i] - jet.normal).norm() < 1e-9,
            "{i}: normal {} vs {}",
            field.normals[i],
            jet.normal
        );
        for (got, want) in [
            (field.mean[i], jet.mean),
            (field.gaussian[i], jet.gaussian),
            (field.principal_first[i], jet.k1),
            (field.principal_second[i], jet.k2),
        ] {
            assert!(close(got, want), "{i}: {got} vs {want}");
        }
        assert!((dirs.second[i] - field.normals[i].cross(&dirs.first[i])).norm() < 1e-9);
        if jet.k1 - jet.k2 > 0.05 {
            assert!(dirs.first[i].dot(&jet.d1).abs() > 1.0 - 1e-6, "{i}");
        }
    }
    assert!(
        flipped > points.len() / 4 && flipped < 3 * points.len() / 4,
        "{flipped} of {} PCA normals flipped",
        points.len()
    );
}

/// Least-squares slope of log(error) against log(spacing), spacing ∝ n^(−1/2).
fn order(ns: &[usize], errs: &[f64]) -> f64 {
    let xs: Vec<f64> = ns.iter().map(|&n| -0.5 * (n as f64).ln()).collect();
    let ys: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let (mx, my) = (xs.iter().sum::<f64>() / 3.0, ys.iter().sum::<f64>() / 3.0);
    let cov: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let var: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    cov / var
}

#[test]
fn convergence_order_grows_with_jet_degree() {
    // Ellipsoid, irregular sampling (no symmetric cancellation), fixed k, so the neighbourhood
    // radius h shrinks like n^(−1/2). Cazals & Pouget (2005): the curvature of a degree-d jet
    // converges like h^(d−1).
    let e = Ellipsoid::new(Vec3::new(1.0, 0.7, 0.5)).unwrap();
    let ns = [3000, 12000, 48000];
    let mut orders = Vec::new();
    for (degree, k) in [(2, 20), (3, 30), (4, 30)] {
        let errs: Vec<f64> = ns
            .iter()
            .map(|&n| {
                let f = run(&irregular(&e, n, 11), &params(k, degree));
                errors(&f, &e, |_| true).mean_h
            })
            .collect();
        let o = order(&ns, &errs);
        println!("d = {degree}: mean |ΔH| {errs:?}, order {o:.2}");
        orders.push(o);
    }
    assert!(orders[0] > 0.8, "d = 2 order {:.2}", orders[0]);
    assert!(orders[1] > orders[0] + 0.5, "orders {orders:?}");
    assert!(orders[2] > orders[1] + 0.5, "orders {orders:?}");
}

#[test]
fn gaussian_noise_degrades_gracefully() {
    // Noise σ as a fraction of the radius R = 1; a larger neighbourhood averages it out.
    // Measured mean |ΔH|/H: 1.0 % clean (k = 100, the d = 2 bias at that radius), 1.6 % at
    // σ = 0.1 % (k = 100), 4.6 % at σ = 1 % (k = 500). Bounds about twice that.
    let s = sphere();
    let clean = uniform(&s, 10000);
    for (sigma, k, bound) in [(0.0, 100, 2e-2), (1e-3, 100, 3.5e-2), (1e-2, 500, 0.1)] {
        let mut pts = clean.clone();
        add_noise(&mut pts, sigma, 99);
        let field = run(&pts, &params(k, 2));
        let e = errors(&field, &s, |_| true);
        println!("σ = {sigma}: {e:?}");
        assert!(e.mean_h < bound, "σ = {sigma}: {e:?}");
        assert_eq!(e.flipped, 0);
    }
}

#[test]
fn normals_are_oriented_outward_on_torus_and_sphere() {
    let t = Torus::new(1.0, 0.3).unwrap();
    let s = sphere();
    let shapes: [(&dyn Shape3, Vec<Vec3>); 4] = [
        (&t, uniform(&t, 8000)),
        (&t, irregular(&t, 8000, 5)),
        (&s, uniform(&s, 4000)),
        (&s, irregular(&s, 4000, 5)),
    ];
    for (shape, pts) in shapes {
        let est = estimate_normals(&cloud(&pts), &NormalParams::default(), &NoProgress).unwrap();
        let mut worst = 1.0f64;
        for (p, n) in pts.iter().zip(&est.normals) {
            let exact = shape.curvature_at(shape.closest_point(*p)).normal;
            worst = worst.min(n.dot(&exact));
        }
        assert!(
            worst > 0.9,
            "{}: worst cos to the outward normal {worst}",
            shape.name()
        );
    }
    // The other orientations.
    let pts = uniform(&s, 2000);
    let inward = NormalParams {
        orientation: Orientation::TowardViewpoint(s.center),
        ..Default::default()
    };
    let est = estimate_normals(&cloud(&pts), &inward, &NoProgress).unwrap();
    assert!(
        est.normals
            .iter()
            .zip(&pts)
            .all(|(n, p)| n.dot(&(p - s.center)) < 0.0)
    );
    let given: Vec<Vec3> = pts.iter().map(|p| -(p - s.center)).collect();
    let with_normals = cloud(&pts).with_normals(&given).unwrap();
    let align = NormalParams {
        orientation: Orientation::AlignWithInput,
        jet_degree: Some(2),
        ..Default::default()
    };
    let est = estimate_normals(&with_normals, &align, &NoProgress).unwrap();
    for (n, g) in est.normals.iter().zip(&given) {
        assert!(n.dot(g) > 0.999_99, "jet normal {n} vs {g}");
    }
    assert!(estimate_normals(&cloud(&pts), &align, &NoProgress).is_err());
}

/// A few far outliers are the points farthest from the centroid, so the orientation starts at
/// one of them, whose normal fits no surface: the sign of the whole surface must not follow it.
#[test]
fn far_outliers_do_not_flip_a_closed_surface() {
    let s = sphere();
    let outlier_sets: [&[Vec3]; 3] = [
        &[Vec3::new(10.0, 0.0, 0.0), Vec3::new(-9.0, 3.0, 0.0)],
        &[Vec3::new(0.3, -0.2, 8.0)],
        &[
            Vec3::new(6.0, 6.0, 6.0),
            Vec3::new(-5.0, 7.0, -2.0),
            Vec3::new(4.0, -8.0, 1.0),
            Vec3::new(-7.0, -7.0, 5.0),
            Vec3::new(0.0, 9.0, -9.0),
        ],
    ];
    for outliers in outlier_sets {
        let surface = uniform(&s, 3000);
        let mut pts = surface.clone();
        pts.extend_from_slice(outliers);
        let est = estimate_normals(&cloud(&pts), &NormalParams::default(), &NoProgress).unwrap();
        let outward = surface
            .iter()
            .zip(&est.normals)
            .filter(|(p, n)| n.dot(&(*p - s.center)) > 0.0)
            .count();
        assert_eq!(outward, surface.len(), "{} outliers", outliers.len());
        let field = run(&pts, &params(20, 2));
        let mean_h = field.mean[..surface.len()].iter().sum::<f64>() / surface.len() as f64;
        assert!((mean_h - 1.0).abs() < 0.05, "mean H {mean_h}");
    }
    // Two separate spheres (two parts of the graph), each with an outlier beyond it: each part
    // gets its own sign.
    let far = Sphere::new(Vec3::new(6.0, 0.0, 0.0), 1.5).unwrap();
    let (near_pts, far_pts) = (uniform(&s, 2500), uniform(&far, 4000));
    let mut pts = near_pts.clone();
    pts.extend_from_slice(&far_pts);
    pts.push(Vec3::new(-6.0, 0.0, 0.0));
    pts.push(Vec3::new(6.0, 0.0, 9.0));
    let est = estimate_normals(&cloud(&pts), &NormalParams::default(), &NoProgress).unwrap();
    for (shape, range) in [(&s, 0..2500), (&far, 2500..6500)] {
        let inward = range
            .filter(|&i| est.normals[i].dot(&(pts[i] - shape.center)) <= 0.0)
            .count();
        assert_eq!(inward, 0, "sphere at {}", shape.center);
    }
}

#[test]
fn multi_scale_shares_one_tree_and_matches_single_scale() {
    let e = Ellipsoid::new(Vec3::new(1.0, 0.7, 0.5)).unwrap();
    let pts = uniform(&e, 4000);
    let base = params(20, 2);
    let scales = [
        Neighbourhood::Nearest { k: 12 },
        Neighbourhood::Nearest { k: 20 },
        Neighbourhood::Nearest { k: 60 },
        Neighbourhood::Radius { radius: 0.15 },
        Neighbourhood::NearestWithin { k: 40, radius: 0.1 },
    ];
    let fields = estimate_multi_scale(&cloud(&pts), &base, &scales, &NoProgress).unwrap();
    assert_eq!(fields.len(), scales.len());
    assert_eq!(fields[1], run(&pts, &base));
    let mean_radius = |f: &CurvatureField| {
        f.extra("NeighbourhoodRadius").unwrap().iter().sum::<f64>() / f.len() as f64
    };
    assert!(mean_radius(&fields[0]) < mean_radius(&fields[1]));
    assert!(mean_radius(&fields[1]) < mean_radius(&fields[2]));
    assert!(
        fields[3]
            .extra("NeighbourhoodRadius")
            .unwrap()
            .iter()
            .all(|&r| r <= 0.15)
    );
    assert!(
        fields[4]
            .extra("NeighbourhoodRadius")
            .unwrap()
            .iter()
            .all(|&r| r <= 0.1)
    );
    for (f, hood) in fields.iter().zip(&scales) {
        assert!(f.method.ends_with(&hood.label()), "{}", f.method);
        let err = errors(f, &e, |_| true);
        assert!(err.mean_h < 0.1, "{}: {err:?}", f.method);
    }
}

#[test]
fn adjacency_holds_the_neighbour_lists_of_the_fit() {
    let pts = uniform(&sphere(), 2000);
    let k = 20;
    let field = run(&pts, &params(k, 2));
    let graph = field.adjacency.graph(field.len()).unwrap();
    assert_eq!(graph.len(), pts.len());
    for i in 0..pts.len() {
        for &j in graph.of(i) {
            assert!(
                graph.of(j as usize).binary_search(&(i as u32)).is_ok(),
                "{i} – {j}"
            );
        }
        let mut others: Vec<(f64, u32)> = (0..pts.len())
            .filter(|&j| j != i)
            .map(|j| ((pts[j] - pts[i]).norm_squared(), j as u32))
            .collect();
        others.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(_, j) in &others[..k - 1] {
            assert!(graph.of(i).binary_search(&j).is_ok(), "{j} is near {i}");
        }
    }
    // Several scales: each field carries the lists of its own scale.
    let scales = [8, 20, 40].map(|k| Neighbourhood::Nearest { k });
    let fields = estimate_multi_scale(&cloud(&pts), &params(k, 2), &scales, &NoProgress).unwrap();
    for (field, hood) in fields.iter().zip(&scales) {
        let SampleAdjacency::Neighbours(lists) = &field.adjacency else {
            panic!("{}: no neighbour lists", field.method);
        };
        let Neighbourhood::Nearest { k } = *hood else {
            unreachable!()
        };
        assert_eq!(lists.len(), pts.len());
        assert!((0..pts.len()).all(|i| lists.of(i).len() == k && lists.of(i)[0] == i as u32));
    }
}

#[test]
fn curves_in_2d_give_signed_curvature() {
    let circle = Circle::new(Vec2::new(1.0, 2.0), 0.5).unwrap();
    let ellipse = Ellipse::new(Vec2::new(1.0, 0.4)).unwrap();
    let shapes: [(&dyn Shape2, Vec<Vec2>, f64); 3] = [
        (&circle, uniform_2d(&circle, 400), 4e-3),
        (&ellipse, uniform_2d(&ellipse, 2000), 2e-2),
        (&ellipse, irregular_2d(&ellipse, 2000, 2), 0.2),
    ];
    for (shape, pts, bound) in shapes {
        let c = PointCloud::from_points_2d(&pts).unwrap();
        let field = estimate(&c, &params(10, 2), &NoProgress).unwrap();
        assert_eq!(field.dimension, 2);
        let mut worst = 0.0f64;
        for (i, p) in pts.iter().enumerate() {
            let exact = shape.curvature_at(shape.closest_point(*p));
            let rel = (field.mean[i] - exact.curvature).abs() / exact.curvature.abs();
            worst = worst.max(rel);
            assert_eq!(field.principal_first[i], field.mean[i]);
            assert_eq!(field.gaussian[i], 0.0);
            let n = field.normals[i];
            assert!(n.x * exact.normal.x + n.y * exact.normal.y > 0.99);
        }
        assert!(
            worst < bound,
            "{}: worst relative κ error {worst}",
            shape.name()
        );
    }
}

#[test]
fn output_does_not_depend_on_thread_count() {
    let t = Torus::new(1.0, 0.4).unwrap();
    let pts = irregular(&t, 6000, 8);
    // The spanning-tree orientation (the default) runs beside the jet fits: both must give the
    // same field on one thread as on several, whatever the machine's core count.
    let p = PointCloudCurvatureParams {
        orientation: Orientation::MinimumSpanningTree { graph_k: 8 },
        ..params(20, 3)
    };
    let pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    };
    let one = pool(1).install(|| run(&pts, &p));
    let many = pool(3).install(|| run(&pts, &p));
    assert_eq!(one, many);
}

#[test]
fn bad_input_gives_clear_errors() {
    let s = sphere();
    let pts = uniform(&s, 500);
    // Fewer points than k.
    let err = estimate(&cloud(&pts[..10]), &params(20, 2), &NoProgress).unwrap_err();
    assert!(
        err.to_string()
            .contains("below the cloud's 10 points, got k = 20"),
        "{err}"
    );
    // k below what the jet needs, degree out of range.
    assert!(estimate(&cloud(&pts), &params(5, 2), &NoProgress).is_err());
    assert!(estimate(&cloud(&pts), &params(20, 1), &NoProgress).is_err());
    assert!(estimate(&cloud(&pts), &params(40, 5), &NoProgress).is_err());
    let radius = PointCloudCurvatureParams {
        neighbourhood: Neighbourhood::Radius { radius: -1.0 },
        ..Default::default()
    };
    assert!(matches!(
        estimate(&cloud(&pts), &radius, &NoProgress),
        Err(Error::InvalidParameter { .. })
    ));
    // NaN and empty.
    let mut bad = pts.clone();
    bad[7].y = f64::NAN;
    let err = PointCloud::from_points(&bad).unwrap_err();
    assert!(err.to_string().contains("point 7"), "{err}");
    assert!(matches!(PointCloud::from_points(&[]), Err(Error::Empty(_))));
}

#[test]
fn duplicate_points_are_harmless() {
    let e = Ellipsoid::new(Vec3::new(1.0, 0.7, 0.5)).unwrap();
    let pts = uniform(&e, 2000);
    let doubled: Vec<Vec3> = pts.iter().flat_map(|p| [*p, *p]).collect();
    let once = run(&pts, &params(20, 2));
    let twice = run(&doubled, &params(40, 2));
    // Every neighbourhood holds the same points twice: the same least-squares fit.
    for i in 0..pts.len() {
        assert!((once.mean[i] - twice.mean[2 * i]).abs() < 1e-9 * (1.0 + once.mean[i].abs()));
        assert_eq!(twice.mean[2 * i], twice.mean[2 * i + 1]);
    }
    // Nothing but copies: flagged, zero, no NaN, no panic.
    let same = vec![Vec3::new(1.0, 2.0, 3.0); 50];
    let field = run(&same, &params(20, 2));
    assert!(field.quality.iter().all(|q| !q.is_valid()));
    assert!(field.mean.iter().all(|&h| h == 0.0));
    // A radius neighbourhood that is too small: flagged per point, not an error.
    let sparse = PointCloudCurvatureParams {
        neighbourhood: Neighbourhood::Radius { radius: 1e-3 },
        orientation: Orientation::Unoriented,
        ..Default::default()
    };
    let field = estimate(&cloud(&pts), &sparse, &NoProgress).unwrap();
    assert!(
        field
            .quality
            .iter()
            .all(|q| q.contains(Quality::TOO_FEW_NEIGHBOURS))
    );
}

mod invariance {
    use super::*;
    use nalgebra::{Rotation3, Unit};
    use proptest::prelude::*;

    fn base() -> (Vec<Vec3>, CurvatureField) {
        let e = Ellipsoid::new(Vec3::new(1.0, 0.7, 0.5)).unwrap();
        let pts = irregular(&e, 1500, 4);
        let f = run(&pts, &params(20, 2));
        (pts, f)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

        #[test]
        fn rigid_motion_and_scaling(
            ax in -1.0f64..1.0, ay in -1.0f64..1.0, az in 0.1f64..1.0,
            angle in 0.0f64..std::f64::consts::TAU,
            tx in -50.0f64..50.0, ty in -50.0f64..50.0, tz in -50.0f64..50.0,
            scale in 0.01f64..100.0,
        ) {
            let (pts, f) = base();
            let rot = Rotation3::from_axis_angle(&Unit::new_normalize(Vec3::new(ax, ay, az)), angle);
            let t = Vec3::new(tx, ty, tz);
            let moved: Vec<Vec3> = pts.iter().map(|p| rot * p * scale + t).collect();
            let g = run(&moved, &params(20, 2));
            for i in 0..pts.len() {
                let tol = 1e-7 * (1.0 + f.mean[i].abs());
                prop_assert!((g.mean[i] * scale - f.mean[i]).abs() < tol, "H at {}", i);
                prop_assert!((g.gaussian[i] * scale * scale - f.gaussian[i]).abs() < 2.0 * tol * (1.0 + f.gaussian[i].abs()));
                prop_assert!((g.normals[i] - rot * f.normals[i]).norm() < 1e-6);
            }
        }
    }
}

#[test]
fn files_round_trip_and_the_bundled_bunny_runs() {
    use curvkit::io::point_formats::{read_point_cloud, write_point_cloud};
    let dir = std::env::temp_dir().join(format!("curvkit-pc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let s = sphere();
    let pts = uniform(&s, 800);
    let est = estimate_normals(&cloud(&pts), &NormalParams::default(), &NoProgress).unwrap();
    let extra = [curvkit::ScalarField {
        name: "SurfaceVariation".into(),
        values: est.surface_variation.clone(),
    }];
    for name in ["n.xyz", "n.csv", "n.ply"] {
        let path = dir.join(name);
        write_point_cloud(&path, &pts, Some(&est.normals), &extra, 3).unwrap();
        let back = read_point_cloud(&path).unwrap();
        assert_eq!(back.points(), pts, "{name}");
        let normals = back.normals().unwrap();
        for (a, b) in normals.iter().zip(&est.normals) {
            assert!((a - b).norm() < 1e-12, "{name}");
        }
        if name.ends_with("ply") {
            assert_eq!(
                back.field("SurfaceVariation").unwrap(),
                &est.surface_variation[..]
            );
        }
    }
    // Empty file, malformed line (with its number), missing file.
    let empty = dir.join("empty.xyz");
    std::fs::write(&empty, "").unwrap();
    assert!(matches!(read_point_cloud(&empty), Err(Error::Empty(_))));
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "x,y,z\n0,0,0\n1,2\n").unwrap();
    let err = read_point_cloud(&bad).unwrap_err().to_string();
    assert!(err.contains("line 3"), "{err}");
    assert!(matches!(
        read_point_cloud(dir.join("missing.xyz")),
        Err(Error::Io { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();

    let bunny =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data/bunny.xyz");
    let c = read_point_cloud(&bunny).unwrap();
    assert!(c.len() > 1000);
    let field = estimate(&c, &PointCloudCurvatureParams::default(), &NoProgress).unwrap();
    field.validate().unwrap();
    assert!(field.valid_count() as f64 > 0.95 * field.len() as f64);
    // A closed-ish convex-dominated shape with outward normals: mostly positive mean curvature.
    let positive = field.mean.iter().filter(|&&h| h > 0.0).count();
    assert!(
        positive as f64 > 0.6 * field.len() as f64,
        "{positive} of {}",
        field.len()
    );
}
