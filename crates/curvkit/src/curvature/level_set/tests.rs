//! Unit tests of the surface-point rule, the offset correction and the parameters, on small dense
//! grids. Accuracy against every analytic shape is in `tests/level_set_*.rs`.

use super::surface::{self, stencil_regions};
use super::*;
use crate::surface::level_set::{DenseGrid2, DenseGrid3, Regions, SparseGrid2, SparseGrid3, TILE};
use crate::{NoProgress, Vec2, Vec3};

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
        let pts = surface_points(&g, Sampling::Crossing);
        assert_eq!(pts.len(), 6 * 5);
        assert!(pts.iter().all(|p| p[2] == 5), "scale {scale}");
    }
}

#[test]
fn every_crossing_edge_has_its_nearer_end_as_a_surface_point() {
    let g = sphere(23, 0.1, 0.77, 1.0);
    let pts: std::collections::HashSet<[i64; 3]> =
        surface_points(&g, Sampling::Crossing).into_iter().collect();
    let v = |p: [i64; 3]| {
        g.value([p[0] as usize, p[1] as usize, p[2] as usize])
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
        let raw = estimate(
            &g,
            &LevelSetParams {
                correct_offset: false,
                ..Default::default()
            },
            &NoProgress,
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
        let fixed = estimate(&g, &LevelSetParams::default(), &NoProgress).unwrap();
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
            estimate(&g, &bad, &NoProgress),
            Err(Error::InvalidParameter { .. })
        ));
    }
    let f = estimate(
        &g,
        &LevelSetParams {
            level_set_value: false,
            ..Default::default()
        },
        &NoProgress,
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
    let mut field = estimate(&big, &LevelSetParams::default(), &NoProgress).unwrap();
    field.directions = Some(crate::PrincipalDirections::default());
    estimate_into(&small, &params, &NoProgress, &mut field).unwrap();
    assert_eq!(field, estimate(&small, &params, &NoProgress).unwrap());
    let no_value = LevelSetParams {
        level_set_value: false,
        ..Default::default()
    };
    estimate_into(&big, &no_value, &NoProgress, &mut field).unwrap();
    estimate_into(&big, &LevelSetParams::default(), &NoProgress, &mut field).unwrap();
    assert_eq!(
        field,
        estimate(&big, &LevelSetParams::default(), &NoProgress).unwrap()
    );
}

#[test]
fn sparse3_gather_matches_dense_gather_inside_the_band() {
    let dense = sphere(20, 0.1, 0.6, 1.0);
    let w = 0.25;
    let sparse = SparseGrid3::from_dense(&dense, w).unwrap();
    let mut bs = [0.0; BLOCK * BLOCK * BLOCK];
    let mut bd = [0.0; BLOCK * BLOCK * BLOCK];
    let mut compared = 0;
    let corners = [0, 2, 6, 8, 18, 20, 24, 26];
    let without_corners = Regions {
        halo: corners.iter().fold((1 << 27) - 1, |h, c| h & !(1u32 << c)),
        planes: 0..TILE,
    };
    for t in 0..Grid::tile_count(&sparse) {
        let o = Grid::tile_origin(&sparse, t);
        let td = (o[0] / 8 + 3 * (o[1] / 8 + 3 * (o[2] / 8))) as usize;
        assert_eq!(dense.tile_origin(td), o);
        sparse.gather(t, &mut bs);
        dense.gather(td, &mut bd);
        assert_eq!(
            surface::tile_mask(&sparse, t, &mut bs, Sampling::Crossing),
            surface::tile_mask(&dense, td, &mut bd, Sampling::Crossing)
        );
        // the regions the plane stencils read: everything but the 8 corners of the halo
        bs.fill(f64::NAN);
        sparse.gather_regions(t, &without_corners, &mut bs);
        dense.gather(td, &mut bd);
        for (at, (s, d)) in bs.iter().zip(&bd).enumerate() {
            let edge = |c: usize| c == 0 || c == BLOCK - 1;
            let (x, y, z) = (at % BLOCK, (at / BLOCK) % BLOCK, at / (BLOCK * BLOCK));
            if edge(x) && edge(y) && edge(z) {
                // corners: the plane stencil never reads them, the sparse gather skips them
                assert!(s.is_nan());
            } else if d.abs() < w {
                assert!((s - d).abs() < 1e-6);
                compared += 1;
            } else {
                assert!(s.is_nan());
            }
        }
    }
    assert!(compared > 1000);
}

#[test]
fn sparse3_gather_for_gives_every_value_the_masked_stencils_read() {
    let dense = sphere(40, 0.1, 1.2, 1.0);
    let sparse = SparseGrid3::from_dense(&dense, 0.35).unwrap();
    let mut full = [0.0; BLOCK * BLOCK * BLOCK];
    let mut part = [0.0; BLOCK * BLOCK * BLOCK];
    // single points on every face, edge and corner of the tile, and the surface points
    let edge = [0, 3, TILE - 1];
    let mut checked = 0;
    for t in 0..Grid::tile_count(&sparse) {
        let mut masks = vec![surface::tile_mask(
            &sparse,
            t,
            &mut full,
            Sampling::Crossing,
        )];
        for &x in &edge {
            for &y in &edge {
                for &z in &edge {
                    let mut m = [0; TILE];
                    m[z] = 1 << (x + TILE * y);
                    masks.push(m);
                }
            }
        }
        sparse.gather(t, &mut full);
        for mask in &masks {
            part.fill(12345.0);
            sparse.gather_regions(t, &stencil_regions::<3>(mask), &mut part);
            for (z, &word) in mask.iter().enumerate() {
                for bit in (0..64).filter(|b| word >> b & 1 == 1) {
                    let (x, y) = (bit % TILE + 1, bit / TILE + 1);
                    let c = (x + BLOCK * (y + BLOCK * (z + 1))) as isize;
                    let (sx, sy, sz) = (1, BLOCK as isize, (BLOCK * BLOCK) as isize);
                    for a in [-1, 0, 1] {
                        for b in [-1, 0, 1] {
                            for d in [sx * a + sy * b, sx * a + sz * b, sy * a + sz * b] {
                                let i = (c + d) as usize;
                                assert_eq!(part[i].to_bits(), full[i].to_bits());
                                checked += 1;
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(checked > 10_000);
}

#[test]
fn sparse2_round_trip_and_gather() {
    let dense =
        DenseGrid2::from_fn([40, 33], Vec2::new(-2.0, -1.5), 0.1, |p| p.norm() - 1.2).unwrap();
    let w = 0.35;
    let sparse = SparseGrid2::from_dense(&dense, w).unwrap();
    let in_band = dense.values().iter().filter(|v| v.abs() < w).count();
    assert_eq!(sparse.active_count(), in_band);
    let back = sparse.to_dense().unwrap();
    let (lo, _) = sparse.index_bounds().unwrap();
    let off = (back.origin() - dense.origin()) / 0.1;
    assert!((off - Vec2::new(lo[0] as f64, lo[1] as f64)).norm() < 1e-9);
    for j in 0..33 {
        for i in 0..40 {
            let v = dense.value([i, j]).unwrap();
            let (bi, bj) = (i as i64 - lo[0], j as i64 - lo[1]);
            let Some(b) = back.value([bi as usize, bj as usize]) else {
                assert!(v.abs() >= w);
                continue;
            };
            if v.abs() < w {
                assert!((b - v).abs() < 1e-6);
                assert_eq!(sparse.probe([i as i64, j as i64]), Some(b));
            } else {
                assert_eq!(b, w.copysign(v), "sign at {i} {j}");
            }
        }
    }
    let mut bs = [0.0; BLOCK * BLOCK * BLOCK];
    let mut bd = [0.0; BLOCK * BLOCK * BLOCK];
    for t in 0..Grid::tile_count(&sparse) {
        let o = Grid::tile_origin(&sparse, t);
        let td = (o[0] / 8 + 5 * (o[1] / 8)) as usize;
        sparse.gather(t, &mut bs);
        dense.gather(td, &mut bd);
        assert_eq!(
            surface::tile_mask(&sparse, t, &mut bs, Sampling::Crossing),
            surface::tile_mask(&dense, td, &mut bd, Sampling::Crossing)
        );
        sparse.gather(t, &mut bs);
        dense.gather(td, &mut bd);
        for (s, d) in bs[..BLOCK * BLOCK].iter().zip(&bd[..BLOCK * BLOCK]) {
            if d.abs() < w {
                assert!((s - d).abs() < 1e-6);
            } else {
                assert!(s.is_nan());
            }
        }
    }
}

/// A box-subtracted trench whose walls and floor lie on grid planes, φ = max(z − top,
/// −box distance) in grid units times `h` (the CSG difference a process simulator writes): the
/// rim points have φ = 0 and no negative star neighbour.
fn grid_aligned_trench(h: f64) -> DenseGrid3 {
    let n = [24, 6, 20];
    let (top, half_width, floor) = (14.0 * h, 4.0 * h, 6.0 * h);
    let centre = 11.0 * h;
    DenseGrid3::from_fn(n, Vec3::zeros(), h, |p| {
        let plane = p.z - top;
        let outside_box = [
            (p.x - centre).abs() - half_width,
            floor - p.z,
            f64::NEG_INFINITY,
        ]
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max);
        plane.max(-outside_box)
    })
    .unwrap()
}

#[test]
fn grid_points_on_the_surface_are_samples_under_either_rule() {
    let h = 0.25;
    let dense = grid_aligned_trench(h);
    let sparse = SparseGrid3::from_dense(&dense, 3.0 * h).unwrap();
    let rim_point = [7i64, 2, 14]; // x = 11 − 4, on the left rim: φ = 0
    assert_eq!(dense.value([7, 2, 14]), Some(0.0));
    for sampling in [Sampling::Crossing, Sampling::Band] {
        let from_dense = surface_points(&dense, sampling);
        let from_sparse = surface_points(&sparse, sampling);
        assert!(from_dense.contains(&rim_point), "{sampling:?}");
        let mut a = from_dense.clone();
        let mut b = from_sparse.clone();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b, "sign masks and gathered blocks agree ({sampling:?})");
        // every grid point with φ = 0 is a sample, and under the band rule nothing else is
        for p in &from_dense {
            let v = dense.value(p.map(|c| c as usize)).unwrap();
            if sampling == Sampling::Band {
                assert!(v.abs() <= 0.5 * h, "{p:?}: {v}");
            }
        }
        for k in 0..20 {
            for j in 0..6 {
                for i in 0..24 {
                    if dense.value([i, j, k]) == Some(0.0) {
                        assert!(from_dense.contains(&[i as i64, j as i64, k as i64]));
                    }
                }
            }
        }
    }
}

#[test]
fn the_band_rule_keeps_every_point_within_half_a_cell() {
    let h = 0.1;
    // plane z = 0.53: |φ| ≤ 0.05 holds only for the layer z = 0.5 (φ = −0.03)
    let g = DenseGrid3::from_fn([6, 5, 12], Vec3::zeros(), h, |p| p.z - 0.53).unwrap();
    let pts = surface_points(&g, Sampling::Band);
    assert_eq!(pts.len(), 30);
    assert!(pts.iter().all(|p| p[2] == 5));
    let params = LevelSetParams {
        sampling: Sampling::Band,
        ..Default::default()
    };
    let field = estimate(&g, &params, &NoProgress).unwrap();
    assert_eq!(field.len(), 30);
}

#[test]
fn values_zero_up_to_rounding_are_on_the_surface() {
    // the trench with its zeros turned into −10⁻¹⁷, as an exact distance evaluated at a corner
    // comes out: the corner point has no negative star neighbour's nearer end to be
    let h = 0.25;
    let exact = grid_aligned_trench(h);
    let rounded = DenseGrid3::from_fn([24, 6, 20], Vec3::zeros(), h, |p| {
        let ijk = (p / h).map(|c| c.round() as usize);
        let v = exact.value([ijk.x, ijk.y, ijk.z]).unwrap();
        if v == 0.0 { -1e-17 } else { v }
    })
    .unwrap();
    let sparse = SparseGrid3::from_dense(&rounded, 3.0 * h).unwrap();
    let mut want = surface_points(&exact, Sampling::Crossing);
    want.sort_unstable();
    for got in [
        surface_points(&rounded, Sampling::Crossing),
        surface_points(&sparse, Sampling::Crossing),
    ] {
        let mut got = got;
        got.sort_unstable();
        assert_eq!(got, want);
    }
}
