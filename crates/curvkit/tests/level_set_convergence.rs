//! Convergence of the General Formula on a signed-distance sphere, and the Shape Operator on a
//! distance function versus a non-distance level set.

mod level_set_common;

use curvkit::convert::{
    ShapeGridParams, ShapeValues, dense_grid_from_shape, sparse_grid_from_shape,
};
use curvkit::curvature::level_set::{LevelSetMethod, LevelSetParams, estimate};
use curvkit::shapes::Sphere;
use curvkit::{NoProgress, Quality, Vec3};
use level_set_common::compare3;

/// Observed orders log2(e(h)/e(h/2)) of a sequence of errors at halving spacings.
fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn general_formula_converges_at_second_order_on_a_distance_sphere() {
    let r = 1.0;
    let s = Sphere::new(Vec3::new(0.0123, -0.0311, 0.0217), r).unwrap();
    let spacings = [0.1, 0.05, 0.025];
    let (mut h_err, mut k_err, mut raw_err) = (Vec::new(), Vec::new(), Vec::new());
    for &h in &spacings {
        // dense f64 values, so that storage rounding cannot blur the truncation error
        let grid = dense_grid_from_shape(&s, h, &ShapeGridParams::default()).unwrap();
        let f = estimate(&grid, &LevelSetParams::default(), &NoProgress).unwrap();
        let e = compare3(&f, &s, |_| true);
        assert_eq!(e.invalid, 0);
        h_err.push(e.max_h);
        k_err.push(e.max_k);
        let raw = estimate(
            &grid,
            &LevelSetParams {
                correct_offset: false,
                ..Default::default()
            },
            &NoProgress,
        )
        .unwrap();
        raw_err.push(compare3(&raw, &s, |_| true).max_h);
    }
    let (oh, ok, oraw) = (orders(&h_err), orders(&k_err), orders(&raw_err));
    eprintln!("max |H err| {h_err:?} orders {oh:?}");
    eprintln!("max |K err| {k_err:?} orders {ok:?}");
    eprintln!("uncorrected max |H err| {raw_err:?} orders {oraw:?}");
    for o in oh.iter().chain(&ok) {
        assert!((1.7..=2.3).contains(o), "order {o}");
    }
    // without the offset correction the O(Δx/R) bias of the level set through the grid point
    // dominates: first order, and far larger
    for o in &oraw {
        assert!((0.7..=1.3).contains(o), "uncorrected order {o}");
    }
    assert!(raw_err[2] > 20.0 * h_err[2]);
}

#[test]
fn sparse_f32_band_matches_dense_f64_grid() {
    let s = Sphere::new(Vec3::new(0.0123, -0.0311, 0.0217), 1.0).unwrap();
    let h = 0.05;
    let p = ShapeGridParams::default();
    let dense = estimate(
        &dense_grid_from_shape(&s, h, &p).unwrap(),
        &LevelSetParams::default(),
        &NoProgress,
    )
    .unwrap();
    let sparse = estimate(
        &sparse_grid_from_shape(&s, h, &p).unwrap(),
        &LevelSetParams::default(),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(dense.len(), sparse.len());
    let key = |v: &Vec3| (v / h).map(|c| c.round() as i64);
    let mut d: Vec<_> = (0..dense.len())
        .map(|i| {
            (
                key(&dense.sample_positions.as_ref().unwrap()[i]),
                dense.mean[i],
            )
        })
        .collect();
    let mut sp: Vec<_> = (0..sparse.len())
        .map(|i| {
            (
                key(&sparse.sample_positions.as_ref().unwrap()[i]),
                sparse.mean[i],
            )
        })
        .collect();
    let order = |a: &(nalgebra::Vector3<i64>, f64)| [a.0.z, a.0.y, a.0.x];
    d.sort_by_key(order);
    sp.sort_by_key(order);
    for (a, b) in d.iter().zip(&sp) {
        assert_eq!(a.0, b.0);
        assert!((a.1 - b.1).abs() < 1e-4, "{} vs {}", a.1, b.1);
    }
}

#[test]
fn shape_operator_is_accurate_on_a_distance_function_and_wrong_on_a_non_distance_one() {
    let r = 1.0;
    let s = Sphere::new(Vec3::new(0.0123, -0.0311, 0.0217), r).unwrap();
    let h = 0.05;
    let shape_op = LevelSetParams {
        method: LevelSetMethod::ShapeOperator,
        ..Default::default()
    };
    let sdf = sparse_grid_from_shape(&s, h, &ShapeGridParams::default()).unwrap();
    let implicit = sparse_grid_from_shape(
        &s,
        h,
        &ShapeGridParams {
            values: ShapeValues::Implicit,
            ..Default::default()
        },
    )
    .unwrap();
    // φ = d: accurate
    let e = compare3(&estimate(&sdf, &shape_op, &NoProgress).unwrap(), &s, |_| {
        true
    });
    eprintln!("shape operator on the distance: {e:?}");
    assert!(e.max_h * r < 2e-3, "{e:?}");
    // φ = |x − c|² − R²: tr(Hess)/2 = 3 everywhere, the real H is 1/R = 1
    let f = estimate(&implicit, &shape_op, &NoProgress).unwrap();
    let e = compare3(&f, &s, |_| true);
    eprintln!("shape operator on |x|² − R²: {e:?}");
    assert!(e.mean_h * r > 1.0, "{e:?}");
    // every sample knows φ is no distance here and was not corrected to the zero set
    assert!(
        f.quality
            .iter()
            .all(|q| q.contains(Quality::NOT_CORRECTED_TO_SURFACE) || f.mean.is_empty())
    );
    // the General Formula stays right on the same grid, up to the uncorrected O(Δx/R) offset
    let g = estimate(&implicit, &LevelSetParams::default(), &NoProgress).unwrap();
    let e = compare3(&g, &s, |_| true);
    eprintln!("general formula on |x|² − R²: {e:?}");
    assert!(e.max_h * r < 0.6 * h / r, "{e:?}");
    // its positions are still projected onto the zero set
    assert!(e.max_position < 0.05 * h, "{e:?}");
}
