//! Unit tests of the surface-point rule, the offset correction and the parameters, on small dense
//! grids. Accuracy against every analytic shape is in `tests/level_set_*.rs`.

use super::*;
use crate::surface::level_set::DenseGrid3;

fn sphere(n: usize, h: f64, r: f64, sign: f64) -> DenseGrid3 {
    let c = (n - 1) as f64 * h / 2.0 + 0.013;
    DenseGrid3::from_fn([n; 3], Vec3::zeros(), h, |p| {
        sign * ((p - Vec3::repeat(c)).norm() - r)
    })
    .unwrap()
}

#[test]
fn surface_points_of_an_offset_plane_are_one_layer_for_any_scaling() {
    let h = 0.1;
    // plane z = 0.53: the layer z = 0.5 (φ = −0.03) is nearer than z = 0.6 (φ = 0.07)
    for scale in [1.0, 7.0, 0.01] {
        let g =
            DenseGrid3::from_fn([6, 5, 12], Vec3::zeros(), h, |p| scale * (p.z - 0.53)).unwrap();
        let pts = surface_points_3d(&g);
        assert_eq!(pts.len(), 6 * 5);
        assert!(pts.iter().all(|p| p[2] == 5), "scale {scale}");
    }
}

#[test]
fn every_crossing_edge_has_its_nearer_end_as_a_surface_point() {
    let g = sphere(23, 0.1, 0.77, 1.0);
    let pts: std::collections::HashSet<[i64; 3]> = surface_points_3d(&g).into_iter().collect();
    let v = |p: [i64; 3]| {
        g.value(p[0] as usize, p[1] as usize, p[2] as usize)
            .unwrap()
    };
    let mut edges = 0;
    for k in 0..22i64 {
        for j in 0..22i64 {
            for i in 0..22i64 {
                let p = [i, j, k];
                for a in 0..3 {
                    let mut q = p;
                    q[a] += 1;
                    let (vp, vq) = (v(p), v(q));
                    if (vp < 0.0) != (vq < 0.0) {
                        edges += 1;
                        let near = if vp.abs() <= vq.abs() { p } else { q };
                        assert!(pts.contains(&near), "edge {p:?}-{q:?}");
                    }
                }
            }
        }
    }
    // and nothing else: each surface point owns a crossing edge
    for p in &pts {
        let vp = v(*p);
        let owns = (0..6).any(|n| {
            let mut q = *p;
            q[n / 2] += if n % 2 == 0 { 1 } else { -1 };
            (0..23).contains(&q[n / 2]) && (vp < 0.0) != (v(q) < 0.0) && vp.abs() <= v(q).abs()
        });
        assert!(owns, "{p:?}");
    }
    assert!(edges > pts.len());
}

/// Mean curvatures of the valid samples with φ < −`min_offset` and φ > `min_offset`.
fn mean_by_side(field: &CurvatureField, min_offset: f64) -> (Vec<f64>, Vec<f64>) {
    let phi = field.extra(LEVEL_SET_VALUE).unwrap();
    let (mut inside, mut outside) = (Vec::new(), Vec::new());
    for (i, &m) in field.mean.iter().enumerate() {
        if field.quality[i].is_valid() && phi[i].abs() > min_offset {
            if phi[i] < 0.0 {
                inside.push(m)
            } else {
                outside.push(m)
            }
        }
    }
    (inside, outside)
}

#[test]
fn offset_correction_has_the_right_sign_inside_and_outside_spheres_and_cavities() {
    let (h, r) = (0.05, 0.8);
    for sign in [1.0, -1.0] {
        let g = sphere(41, h, r, sign);
        let exact = sign / r;
        let raw = curvature_3d(
            &g,
            &LevelSetParams {
                correct_offset: false,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            raw.quality
                .iter()
                .all(|q| q.contains(Quality::NOT_CORRECTED_TO_SURFACE) || !q.is_valid())
        );
        // far enough off the surface that the offset bias (|φ|/R²) dominates the stencil error
        let (inside, outside) = mean_by_side(&raw, 0.25 * h);
        assert!(!inside.is_empty() && !outside.is_empty());
        // H of the parallel surface at distance d is H₀ − d(κ1² + κ2²)/2 + O(d²): larger
        // inside (d < 0) and smaller outside, for the sphere (a smaller sphere inside) and the
        // cavity (a larger cavity inside) alike
        for m in &inside {
            assert!(m > &exact, "sign {sign}: inside H {m}");
        }
        for m in &outside {
            assert!(m < &exact, "sign {sign}: outside H {m}");
        }
        let raw_err = raw
            .mean
            .iter()
            .map(|m| (m - exact).abs())
            .fold(0.0, f64::max);
        let fixed = curvature_3d(&g, &LevelSetParams::default()).unwrap();
        let err = fixed
            .mean
            .iter()
            .map(|m| (m - exact).abs())
            .fold(0.0, f64::max);
        let kerr = fixed
            .gaussian
            .iter()
            .map(|k| (k - 1.0 / (r * r)).abs())
            .fold(0.0, f64::max);
        assert!(
            fixed
                .quality
                .iter()
                .all(|q| q.is_valid() && !q.contains(Quality::NOT_CORRECTED_TO_SURFACE))
        );
        assert!(err * r < 2e-3, "sign {sign}: corrected error {err}");
        assert!(kerr * r * r < 4e-3, "sign {sign}: corrected K error {kerr}");
        assert!(raw_err > 10.0 * err, "raw {raw_err} corrected {err}");
    }
}

#[test]
fn invalid_parameters_are_rejected() {
    let g = sphere(12, 0.1, 0.3, 1.0);
    for bad in [
        LevelSetParams {
            min_gradient: -1.0,
            ..Default::default()
        },
        LevelSetParams {
            min_gradient: f64::NAN,
            ..Default::default()
        },
        LevelSetParams {
            distance_tolerance: 1.0,
            ..Default::default()
        },
    ] {
        assert!(matches!(
            curvature_3d(&g, &bad),
            Err(Error::InvalidParameter { .. })
        ));
    }
    let f = curvature_3d(
        &g,
        &LevelSetParams {
            level_set_value: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(f.extra.is_empty());
    assert_eq!(f.method, "level-set/general");
}

#[test]
fn evaluating_into_a_used_field_gives_the_fresh_result() {
    let big = sphere(30, 0.1, 1.1, 1.0);
    let small = sphere(20, 0.1, 0.6, -1.0);
    let params = LevelSetParams {
        method: LevelSetMethod::VariationOfNormal,
        ..Default::default()
    };
    let mut field = curvature_3d(&big, &LevelSetParams::default()).unwrap();
    field.directions = Some(crate::PrincipalDirections::default());
    curvature_3d_into(&small, &params, &NoProgress, &mut field).unwrap();
    assert_eq!(field, curvature_3d(&small, &params).unwrap());
    let no_value = LevelSetParams {
        level_set_value: false,
        ..Default::default()
    };
    curvature_3d_into(&big, &no_value, &NoProgress, &mut field).unwrap();
    curvature_3d_into(&big, &LevelSetParams::default(), &NoProgress, &mut field).unwrap();
    assert_eq!(
        field,
        curvature_3d(&big, &LevelSetParams::default()).unwrap()
    );
}
