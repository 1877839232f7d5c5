//! Reinitialization (`convert::reinitialize`) against analytic shapes: non-distance inputs become
//! distances without moving the zero level set, thin features survive repeated passes, and the
//! curvature estimators that need a distance become accurate (docs/reinitialization.md).

mod level_set_common;

use curvkit::convert::{
    ReinitMethod, ReinitOrder, ReinitParams, ShapeGridParams, ShapeValues, reinitialize,
    sparse_grid_from_curve, sparse_grid_from_shape,
};
use curvkit::curvature::level_set::{LevelSetMethod, LevelSetParams, estimate};
use curvkit::shapes::{Circle, Shape2, Shape3, Sphere};
use curvkit::surface::level_set::{BandValue, SparseGrid, TILE};
use curvkit::{NoProgress, Vec2, Vec3};
use level_set_common::{compare2, compare3};
use nalgebra::SVector;

/// The centre of the test sphere, off the grid's symmetry; its radius is 1.
fn centre() -> Vec3 {
    Vec3::new(0.0123, -0.0311, 0.0217)
}

fn sphere() -> Sphere {
    Sphere::new(centre(), 1.0).unwrap()
}

/// A 3D grid whose band holds the points with exact distance |d| < `w`·h, valued `value(p)`.
fn band_grid(
    h: f64,
    w: f64,
    distance: impl Fn(Vec3) -> f64 + Sync,
    value: impl Fn(Vec3) -> f64 + Sync,
) -> SparseGrid<3> {
    let n = (1.4 / (h * TILE as f64)).ceil() as i32;
    let mut tiles = Vec::new();
    for i in -n..n {
        for j in -n..n {
            for k in -n..n {
                tiles.push([i, j, k]);
            }
        }
    }
    SparseGrid::from_fn(SVector::zeros(), h, w * h, tiles, |ijk| {
        let p = Vec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) * h;
        let d = distance(p);
        if d.abs() < w * h {
            BandValue::Active(value(p))
        } else if d < 0.0 {
            BandValue::Inside
        } else {
            BandValue::Outside
        }
    })
    .unwrap()
}

/// Every active point of a 3D grid: index and value.
fn active_points(grid: &SparseGrid<3>) -> Vec<([i64; 3], f64)> {
    grid.active_points().collect()
}

fn position(ijk: [i64; 3], h: f64) -> Vec3 {
    Vec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) * h
}

/// Largest |φ − d| over the points next to a sign change, in spacings: how far the zero level
/// set moved.
fn interface_shift(grid: &SparseGrid<3>, shape: &dyn Shape3) -> f64 {
    let h = grid.spacing();
    let mut worst: f64 = 0.0;
    for (ijk, v) in active_points(grid) {
        let crosses = (0..6).any(|n| {
            let mut q = ijk;
            q[n / 2] += if n % 2 == 0 { -1 } else { 1 };
            grid.probe(q).is_some_and(|w| (w < 0.0) != (v < 0.0))
        });
        if crosses {
            worst = worst.max((v - shape.signed_distance(position(ijk, h))).abs() / h);
        }
    }
    worst
}

fn shape_operator() -> LevelSetParams {
    LevelSetParams {
        method: LevelSetMethod::ShapeOperator,
        ..Default::default()
    }
}

#[test]
fn implicit_and_scaled_spheres_become_distances() {
    let s = sphere();
    let h = 0.04;
    let implicit = band_grid(h, 3.0, |p| s.signed_distance(p), |p| s.implicit(p));
    let scaled = band_grid(
        h,
        3.0,
        |p| s.signed_distance(p),
        |p| 3.0 * s.signed_distance(p),
    );
    for (name, grid) in [("implicit", implicit), ("3·sdf", scaled)] {
        for order in [ReinitOrder::First, ReinitOrder::Second] {
            let params = ReinitParams {
                method: ReinitMethod::FastMarching(order),
                ..Default::default()
            };
            let (out, report) = reinitialize(&grid, &params).unwrap();
            let shift = interface_shift(&out, &s);
            eprintln!("{name} {order:?}: {report:?}, zero set moved {shift:.4} Δx");
            assert!(report.before.max > 0.5, "{report:?}");
            assert!(report.after.max <= 0.05, "{report:?}");
            assert!(shift <= 0.05, "{shift}");
            // the band is exactly |d| ≤ 3Δx, and every value is a finite distance
            let points = active_points(&out);
            assert_eq!(points.len(), report.band_points_after);
            for (ijk, v) in points {
                assert!(v.is_finite() && v.abs() <= 3.0 * h * (1.0 + 1e-6), "{v}");
                assert!((v - s.signed_distance(position(ijk, h))).abs() < 0.1 * h);
            }
        }
    }
}

#[test]
fn the_band_grows_and_shrinks_to_the_requested_width() {
    let s = sphere();
    let h = 0.05;
    let grid = sparse_grid_from_shape(&s, h, &ShapeGridParams::default()).unwrap();
    for w in [1.5, 6.0, 10.0] {
        let params = ReinitParams {
            band_half_width: w,
            ..Default::default()
        };
        let (out, report) = reinitialize(&grid, &params).unwrap();
        let points = active_points(&out);
        let widest = points.iter().fold(0.0f64, |m, p| m.max(p.1.abs()));
        eprintln!("w = {w}: {report:?}, widest {widest}");
        assert!(widest <= w * h * (1.0 + 1e-6) && widest > (w - 0.5) * h);
        // the exact distance decides membership, up to the march's error at the band's edge,
        // both ways: no point beyond the band, none within it missing (also where the band grew
        // into tiles the input did not store)
        for (ijk, _) in &points {
            assert!(s.signed_distance(position(*ijk, h)).abs() < (w + 0.05) * h);
        }
        let reach = ((1.0 + w * h) / h).ceil() as i64 + 2;
        for i in -reach..=reach {
            for j in -reach..=reach {
                for k in -reach..=reach {
                    let d = s.signed_distance(position([i, j, k], h));
                    if d.abs() < (w - 0.05) * h {
                        assert!(
                            out.probe([i, j, k]).is_some(),
                            "w = {w}: {d} at {i} {j} {k}"
                        );
                    }
                }
            }
        }
        assert!(report.after.max < 0.02, "{report:?}");
        if w > 3.0 {
            assert!(report.band_points_after > report.band_points_before);
        } else {
            assert!(report.band_points_after < report.band_points_before);
        }
        // points outside the new band keep their side, also where the band grew into tiles
        // the input did not store
        assert_eq!(out.probe([0, 0, 0]), None);
        let dense = out.to_dense().unwrap();
        let dims = dense.dims();
        let mut checked = 0;
        for (n, v) in dense.values().iter().enumerate() {
            let index = [
                n % dims[0],
                (n / dims[0]) % dims[1],
                n / (dims[0] * dims[1]),
            ];
            let p = dense.origin() + Vec3::from(index.map(|i| i as f64)) * h;
            let d = s.signed_distance(p);
            if d.abs() > h {
                assert_eq!(
                    v.signum(),
                    d.signum(),
                    "w = {w}: side at {p:?} (distance {d})"
                );
                checked += 1;
            }
        }
        assert!(checked > 1000);
        let inside = estimate(&out, &LevelSetParams::default(), &NoProgress).unwrap();
        assert!(inside.len() > 1000);
    }
}

/// Smoothed-Heaviside volume Σ h³·clamp(½ − φ/h, 0, 1) over the band (the inside of a thin
/// shell lies in the band entirely).
fn band_volume(grid: &SparseGrid<3>) -> f64 {
    let h = grid.spacing();
    active_points(grid)
        .iter()
        .map(|(_, v)| (0.5 - v / h).clamp(0.0, 1.0) * h * h * h)
        .sum()
}

#[test]
fn a_thin_shell_survives_ten_reinitializations() {
    // a closed curved plate 2.5 cells thick, |r − R| − t/2, first distorted so that it is no
    // distance
    let s = sphere();
    let h = 0.04;
    let half = 1.25 * h;
    let shell = |p: Vec3| s.signed_distance(p).abs() - half;
    let exact = band_grid(h, 3.0, shell, shell);
    let distorted = band_grid(h, 3.0, shell, |p| shell(p) * (1.0 + 0.4 * p.x));
    let reference = band_volume(&exact);
    let mut grid = distorted;
    for pass in 1..=10 {
        grid = reinitialize(&grid, &ReinitParams::default()).unwrap().0;
        let change = band_volume(&grid) / reference - 1.0;
        eprintln!("pass {pass}: volume change {change:.5}");
        assert!(change.abs() < 0.02, "pass {pass}: {change}");
    }
}

#[test]
fn shape_operator_converges_after_reinitialization() {
    let s = sphere();
    let implicit = ShapeGridParams {
        values: ShapeValues::Implicit,
        ..Default::default()
    };
    let mut errors = Vec::new();
    for h in [0.08, 0.04, 0.02] {
        let raw = sparse_grid_from_shape(&s, h, &implicit).unwrap();
        let before = compare3(
            &estimate(&raw, &shape_operator(), &NoProgress).unwrap(),
            &s,
            |_| true,
        );
        let (fixed, _) = reinitialize(&raw, &ReinitParams::default()).unwrap();
        let after = compare3(
            &estimate(&fixed, &shape_operator(), &NoProgress).unwrap(),
            &s,
            |_| true,
        );
        eprintln!(
            "h = {h}: before max {:.3e} mean {:.3e}; after max {:.3e} mean {:.3e} ({} valid, {} invalid)",
            before.max_h, before.mean_h, after.max_h, after.mean_h, after.samples, after.invalid
        );
        assert_eq!(after.invalid, 0);
        assert!(
            after.max_h * 10.0 <= before.max_h,
            "{after:?} vs {before:?}"
        );
        errors.push(after);
    }
    for pair in errors.windows(2) {
        let order = (pair[0].mean_h / pair[1].mean_h).log2();
        let max_order = (pair[0].max_h / pair[1].max_h).log2();
        eprintln!("order: mean {order:.2}, max {max_order:.2}");
        assert!(order > 0.8, "{order}");
    }
}

/// φ at `p` as ViennaLS's MakeGeometry writes a sphere: the signed distance to the sphere along
/// the grid line (axis direction) through `p` that reaches it first. |∇φ| = 1/max|nₐ| near the
/// surface, between 1 and √3.
fn grid_line_distance(s: &Sphere, p: Vec3) -> f64 {
    let q = p - centre();
    let r2 = 1.0;
    let along = (0..3)
        .filter_map(|a| {
            let disc = r2 - (q.norm_squared() - q[a] * q[a]);
            (disc >= 0.0).then(|| (q[a].abs() - disc.sqrt()).abs())
        })
        .fold(f64::INFINITY, f64::min);
    let d = s.signed_distance(p);
    if along.is_finite() {
        d.signum() * along
    } else {
        d
    }
}

/// Fraction of samples more than 1 % off 1/R, and the largest relative error.
fn relative_errors(grid: &SparseGrid<3>, params: &LevelSetParams) -> (f64, f64) {
    let f = estimate(grid, params, &NoProgress).unwrap();
    let exact = 1.0;
    let mut off = 0;
    let mut worst: f64 = 0.0;
    for i in 0..f.len() {
        assert!(f.quality[i].is_valid());
        let e = (f.mean[i] / exact - 1.0).abs();
        off += usize::from(e > 0.01);
        worst = worst.max(e);
    }
    (off as f64 / f.len() as f64, worst)
}

/// Grid-line distances through reinitialization: the interface distances come from a fit to the
/// edge crossings that such values give exactly (docs/reinitialization.md, "Grid-line
/// distances"). No sample is more than 1 % off, as with the exact distance, and the worst error
/// is well below the raw input's; it is still about ten times the exact distance's.
#[test]
fn a_grid_line_distance_sphere_reaches_the_exact_distance_accuracy() {
    let s = sphere();
    let h = 0.04;
    let viennals = band_grid(
        h,
        3.0,
        |p| s.signed_distance(p),
        |p| grid_line_distance(&s, p),
    );
    let exact = sparse_grid_from_shape(&s, h, &ShapeGridParams::default()).unwrap();
    let (fixed, report) = reinitialize(&viennals, &ReinitParams::default()).unwrap();
    eprintln!("{report:?}");
    let general = LevelSetParams::default();
    let (off_raw, worst_raw) = relative_errors(&viennals, &general);
    let (off_fixed, worst_fixed) = relative_errors(&fixed, &general);
    let (off_exact, worst_exact) = relative_errors(&exact, &general);
    eprintln!(
        "General: grid-line {off_raw:.4} off, worst {worst_raw:.4}; reinitialized {off_fixed:.4}, \
         {worst_fixed:.4}; exact {off_exact:.4}, {worst_exact:.4}"
    );
    assert!(worst_fixed < 0.005 && worst_exact < 0.01);
    assert!(off_fixed <= off_exact);
    assert!(worst_raw > 50.0 * worst_fixed);
    assert!(report.after.max < 0.1, "{report:?}");
}

#[test]
fn an_implicit_circle_becomes_a_distance_in_2d() {
    let c = Circle::new(Vec2::new(0.013, -0.021), 1.0).unwrap();
    let implicit = ShapeGridParams {
        values: ShapeValues::Implicit,
        ..Default::default()
    };
    let mut errors = Vec::new();
    for h in [0.04, 0.02, 0.01] {
        let raw = sparse_grid_from_curve(&c, h, &implicit).unwrap();
        let before = compare2(&estimate(&raw, &shape_operator(), &NoProgress).unwrap(), &c);
        let (fixed, report) = reinitialize(&raw, &ReinitParams::default()).unwrap();
        assert!(report.after.max <= 0.05, "{report:?}");
        let after = compare2(
            &estimate(&fixed, &shape_operator(), &NoProgress).unwrap(),
            &c,
        );
        eprintln!(
            "2D h = {h}: before {:.3e}, after max {:.3e} mean {:.3e}",
            before.max_h, after.max_h, after.mean_h
        );
        assert!(after.max_h * 10.0 <= before.max_h);
        // values are distances next to the curve
        for i in -3..=3 {
            let p = Vec2::new(1.0 + i as f64 * h, 0.0);
            let ijk = [(p.x / h).round() as i64, 0];
            if let Some(v) = fixed.probe(ijk) {
                let q = Vec2::new(ijk[0] as f64 * h, 0.0);
                assert!((v - c.signed_distance(q)).abs() < 0.05 * h);
            }
        }
        errors.push(after.mean_h);
    }
    let order = (errors[0] / errors[2]).log2() / 2.0;
    eprintln!("2D Shape Operator order {order:.2}");
    assert!(order > 0.8);
}

#[test]
fn local_redistancing_is_the_fast_option() {
    let s = sphere();
    let h = 0.05;
    let implicit = ShapeGridParams {
        values: ShapeValues::Implicit,
        band_half_width: 4.0,
    };
    let raw = sparse_grid_from_shape(&s, h, &implicit).unwrap();
    let params = ReinitParams {
        method: ReinitMethod::Local,
        ..Default::default()
    };
    let (out, report) = reinitialize(&raw, &params).unwrap();
    assert!(report.band_points_after < report.band_points_before);
    assert!(report.after.max < 0.05, "{report:?}");
    for (ijk, v) in active_points(&out) {
        assert!(v.abs() <= 3.0 * h);
        assert!((v - s.signed_distance(position(ijk, h))).abs() < 1e-3 * h);
    }
}

/// The offset correction on a grid-line-distance sphere: per sample, the General Formula's
/// relative error with and without it, and whether it was applied.
fn correction_effect(h: f64) -> Vec<(f64, f64, bool)> {
    let s = sphere();
    let grid = band_grid(
        h,
        3.0,
        |p| s.signed_distance(p),
        |p| grid_line_distance(&s, p),
    );
    let with = estimate(&grid, &LevelSetParams::default(), &NoProgress).unwrap();
    let without = LevelSetParams {
        correct_offset: false,
        ..Default::default()
    };
    let without = estimate(&grid, &without, &NoProgress).unwrap();
    assert_eq!(with.len(), without.len());
    (0..with.len())
        .map(|i| {
            let applied = !with.quality[i].contains(curvkit::Quality::NOT_CORRECTED_TO_SURFACE);
            (
                (with.mean[i] - 1.0).abs(),
                (without.mean[i] - 1.0).abs(),
                applied,
            )
        })
        .collect()
}

#[test]
fn the_offset_correction_never_worsens_grid_line_distances() {
    for h in [0.04, 0.03] {
        let samples = correction_effect(h);
        let applied = samples.iter().filter(|s| s.2 && s.0 != s.1).count();
        let worse = samples.iter().filter(|s| s.2 && s.0 > s.1 + 1e-4).count();
        let off_with = samples.iter().filter(|s| s.0 > 0.01).count();
        let off_without = samples.iter().filter(|s| s.1 > 0.01).count();
        eprintln!(
            "h = {h}: {} samples, corrected {applied}, worse {worse}; >1 % off: {off_with} with, \
             {off_without} without",
            samples.len()
        );
        assert_eq!(worse, 0);
        assert!(off_with <= off_without);
    }
}
