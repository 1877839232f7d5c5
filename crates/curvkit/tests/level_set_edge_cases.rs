//! Level-set estimators on degenerate and bad input: vanishing gradients, no surface, tiny and
//! too-small grids, NaN values, bands too narrow for the stencil, curvatures beyond the grid's
//! resolution, and determinism across thread counts.

use curvkit::convert::{ShapeGridParams, sparse_grid_from_curve, sparse_grid_from_shape};
use curvkit::curvature::level_set::{
    LevelSetMethod, LevelSetParams, Sampling, estimate, surface_points,
};
use curvkit::shapes::{Circle, Sphere, Torus};
use curvkit::surface::level_set::{BandValue, DenseGrid2, DenseGrid3, SparseGrid2, SparseGrid3};
use curvkit::{Error, NoProgress, Quality, Vec2, Vec3};

const METHODS: [LevelSetMethod; 3] = [
    LevelSetMethod::General,
    LevelSetMethod::ShapeOperator,
    LevelSetMethod::VariationOfNormal,
];

fn params(method: LevelSetMethod) -> LevelSetParams {
    LevelSetParams {
        method,
        ..Default::default()
    }
}

#[test]
fn vanishing_gradient_at_a_kink_is_flagged_with_zero_values() {
    // φ = |x − c| − 0.3Δx: the grid points on x = c are surface points whose central gradient
    // is exactly zero (the kink of a thin slab)
    let h = 0.1;
    let g =
        DenseGrid3::from_fn([9, 7, 7], Vec3::zeros(), h, |p| (p.x - 0.4).abs() - 0.3 * h).unwrap();
    for method in METHODS {
        let f = estimate(&g, &params(method), &NoProgress).unwrap();
        assert_eq!(f.len(), 7 * 7);
        let samples = f.sample_positions.as_ref().unwrap();
        for i in 0..f.len() {
            let on_grid_edge = [samples[i].y, samples[i].z]
                .iter()
                .any(|&c| c.abs() < 1e-9 || (c - 0.6).abs() < 1e-9);
            let expect = if on_grid_edge {
                Quality::INCOMPLETE_STENCIL
            } else {
                Quality::SMALL_GRADIENT
            };
            assert!(f.quality[i].contains(expect), "{:?}", f.quality[i]);
            assert!(!f.quality[i].is_valid());
            assert_eq!(
                (
                    f.mean[i],
                    f.gaussian[i],
                    f.principal_first[i],
                    f.principal_second[i]
                ),
                (0.0, 0.0, 0.0, 0.0)
            );
            assert_eq!(f.normals[i], Vec3::zeros());
            assert_eq!(
                Some(f.positions[i]),
                f.sample_positions.as_ref().map(|s| s[i])
            );
        }
    }
}

#[test]
fn no_surface_is_an_empty_error() {
    // constant φ: no sign change anywhere
    let g = DenseGrid3::new([4, 4, 4], Vec3::zeros(), 1.0, vec![2.5; 64]).unwrap();
    assert!(matches!(
        estimate(&g, &LevelSetParams::default(), &NoProgress),
        Err(Error::Empty(_))
    ));
    // a sparse grid without tiles (empty band)
    let empty = SparseGrid3::from_fn(Vec3::zeros(), 1.0, 3.0, vec![[0, 0, 0]], |_| {
        BandValue::Outside
    })
    .unwrap();
    assert_eq!(empty.tile_count(), 0);
    let err = estimate(&empty, &LevelSetParams::default(), &NoProgress).unwrap_err();
    assert!(matches!(err, Error::Empty(_)));
    assert!(err.to_string().contains("no surface points"), "{err}");
    // a band entirely on one side of the surface
    let one_side = SparseGrid2::from_fn(Vec2::zeros(), 1.0, 3.0, vec![[0, 0]], |ij| {
        BandValue::Active(1.0 + ij[0] as f64)
    })
    .unwrap();
    assert!(matches!(
        estimate(&one_side, &LevelSetParams::default(), &NoProgress),
        Err(Error::Empty(_))
    ));
}

#[test]
fn tiny_grid_evaluates_the_one_complete_stencil_and_flags_the_rest() {
    // 3×3×3, plane z = 1.02: the middle layer (φ = −0.02) is the surface, only its centre has
    // every stencil point
    let g = DenseGrid3::from_fn([3, 3, 3], Vec3::zeros(), 1.0, |p| p.z - 1.02).unwrap();
    for method in METHODS {
        let f = estimate(&g, &params(method), &NoProgress).unwrap();
        assert_eq!(f.len(), 9);
        let samples = f.sample_positions.as_ref().unwrap();
        for (i, sample) in samples.iter().enumerate() {
            if *sample == Vec3::new(1.0, 1.0, 1.0) {
                assert!(f.quality[i].is_valid(), "{:?}", f.quality[i]);
                assert!(f.mean[i].abs() < 1e-12 && f.gaussian[i].abs() < 1e-12);
                assert!((f.positions[i] - Vec3::new(1.0, 1.0, 1.02)).norm() < 1e-12);
            } else {
                assert!(f.quality[i].contains(Quality::INCOMPLETE_STENCIL));
                assert_eq!(f.mean[i], 0.0);
            }
        }
    }
    let g2 = DenseGrid2::from_fn([3, 3], Vec2::zeros(), 1.0, |p| p.y - 0.97).unwrap();
    let f = estimate(&g2, &LevelSetParams::default(), &NoProgress).unwrap();
    assert_eq!(f.len(), 3);
    assert_eq!(f.valid_count(), 1);
}

#[test]
fn grids_too_small_or_with_nan_are_rejected_with_the_reason() {
    let err = DenseGrid3::new([2, 8, 8], Vec3::zeros(), 1.0, vec![0.0; 128]).unwrap_err();
    assert!(
        err.to_string()
            .contains("too small for the curvature stencil"),
        "{err}"
    );
    let err = DenseGrid2::new([8, 1], Vec2::zeros(), 1.0, vec![0.0; 8]).unwrap_err();
    assert!(err.to_string().contains("too small"), "{err}");
    let err = DenseGrid3::from_fn([5, 5, 5], Vec3::zeros(), 1.0, |p| {
        if p == Vec3::new(3.0, 1.0, 4.0) {
            f64::NAN
        } else {
            p.x - 2.5
        }
    })
    .unwrap_err();
    assert!(
        err.to_string().contains("(3, 1, 4)") && err.to_string().contains("NaN"),
        "{err}"
    );
    let err = DenseGrid3::new([4, 4, 4], Vec3::zeros(), 1.0, vec![0.0; 63]).unwrap_err();
    assert!(err.to_string().contains("64"), "{err}");
}

#[test]
fn a_band_too_narrow_for_the_stencil_flags_incomplete_stencils() {
    let s = Sphere::new(Vec3::zeros(), 1.0).unwrap();
    let narrow = ShapeGridParams {
        band_half_width: 0.6,
        ..Default::default()
    };
    let g = sparse_grid_from_shape(&s, 0.05, &narrow).unwrap();
    let f = estimate(&g, &LevelSetParams::default(), &NoProgress).unwrap();
    let incomplete = f
        .quality
        .iter()
        .filter(|q| q.contains(Quality::INCOMPLETE_STENCIL))
        .count();
    assert!(incomplete > f.len() / 2, "{incomplete} of {}", f.len());
    assert!(f.validate().is_ok());
    for i in 0..f.len() {
        if !f.quality[i].is_valid() {
            assert_eq!(f.mean[i], 0.0);
        }
    }
}

#[test]
fn curvature_beyond_the_resolution_is_flagged_and_optionally_clamped() {
    // a sphere of radius 0.7Δx around a grid point: κ ≈ 1.4/Δx
    let h = 0.1;
    let g = DenseGrid3::from_fn([9, 9, 9], Vec3::zeros(), h, |p| {
        (p - Vec3::repeat(0.4)).norm() - 0.7 * h
    })
    .unwrap();
    let f = estimate(&g, &LevelSetParams::default(), &NoProgress).unwrap();
    assert!(!f.is_empty());
    assert!(
        f.quality
            .iter()
            .all(|q| q.contains(Quality::BEYOND_RESOLUTION))
    );
    assert!(f.principal_first.iter().any(|&k| k > 1.0 / h));
    let clamped = estimate(
        &g,
        &LevelSetParams {
            clamp_to_resolution: true,
            ..Default::default()
        },
        &NoProgress,
    )
    .unwrap();
    assert!(
        clamped
            .quality
            .iter()
            .all(|q| q.contains(Quality::BEYOND_RESOLUTION))
    );
    for i in 0..clamped.len() {
        let (k1, k2) = (clamped.principal_first[i], clamped.principal_second[i]);
        assert!(k1.abs() <= 1.0 / h + 1e-9 && k2.abs() <= 1.0 / h + 1e-9);
        assert!((clamped.mean[i] - 0.5 * (k1 + k2)).abs() < 1e-9);
        assert!((clamped.gaussian[i] - k1 * k2).abs() < 1e-6);
    }
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let t = Torus::new(1.0, 0.35).unwrap();
    let g = sparse_grid_from_shape(&t, 0.04, &ShapeGridParams::default()).unwrap();
    let c = Circle::new(Vec2::new(0.013, -0.021), 0.9).unwrap();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let grid = sparse_grid_from_shape(&t, 0.04, &ShapeGridParams::default()).unwrap();
                let curve = sparse_grid_from_curve(&c, 0.01, &ShapeGridParams::default()).unwrap();
                let method = params(LevelSetMethod::VariationOfNormal);
                (
                    estimate(&grid, &method, &NoProgress).unwrap(),
                    surface_points(&grid, Sampling::Crossing),
                    estimate(&curve, &method, &NoProgress).unwrap(),
                    surface_points(&curve, Sampling::Crossing),
                )
            })
    };
    let (one, p1, one_2d, q1) = run(1);
    let (three, p3, three_2d, q3) = run(3);
    assert_eq!(one, three);
    assert_eq!(p1, p3);
    assert_eq!(p1, surface_points(&g, Sampling::Crossing));
    assert_eq!(one.len(), p1.len());
    assert_eq!(one_2d, three_2d);
    assert_eq!(q1, q3);
    assert_eq!(one_2d.len(), q1.len());
}
