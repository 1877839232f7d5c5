//! Unit tests of building, probing, gathering and converting sparse grids.

use super::*;
use crate::surface::level_set::{DenseGrid2, DenseGrid3, SparseGrid2, SparseGrid3};
use crate::{Error, Vec2, Vec3};

fn sphere_dense(n: usize, h: f64, r: f64) -> DenseGrid3 {
    let c = (n - 1) as f64 * h / 2.0;
    DenseGrid3::from_fn([n; 3], Vec3::zeros(), h, |p| {
        (p - Vec3::repeat(c)).norm() - r
    })
    .unwrap()
}

#[test]
fn sparse3_from_dense_keeps_the_band_and_round_trips() {
    let dense = sphere_dense(30, 0.1, 0.9);
    let w = 0.3;
    let sparse = SparseGrid3::from_dense(&dense, w).unwrap();
    let in_band = dense.values().iter().filter(|v| v.abs() < w).count();
    assert_eq!(sparse.active_count(), in_band);
    assert!(sparse.tile_count() < 4 * 4 * 4);
    // probe: active points match, others are None
    for (i, j, k) in [(15, 15, 6), (15, 15, 15), (3, 20, 7), (24, 15, 15)] {
        let v = dense.value([i, j, k]).unwrap();
        let p = sparse.probe([i as i64, j as i64, k as i64]);
        if v.abs() < w {
            assert!((p.unwrap() - v).abs() < 1e-6, "{i} {j} {k}");
        } else {
            assert_eq!(p, None);
        }
    }
    let back = sparse.to_dense().unwrap();
    assert_eq!(back.origin(), dense.origin());
    for k in 0..30 {
        for j in 0..30 {
            for i in 0..30 {
                let v = dense.value([i, j, k]).unwrap();
                let b = back.value([i, j, k]).unwrap();
                if v.abs() < w {
                    assert!((b - v).abs() < 1e-6);
                } else {
                    assert_eq!(b, w.copysign(v), "sign at {i} {j} {k}");
                }
            }
        }
    }
}

#[test]
fn active_points_walk_exactly_the_band_with_the_dense_values() {
    let dense = sphere_dense(30, 0.1, 0.9);
    let sparse = SparseGrid3::from_dense(&dense, 0.3).unwrap();
    let mut seen = std::collections::HashSet::new();
    for (index, v) in sparse.active_points() {
        assert!(seen.insert(index), "{index:?} twice");
        assert_eq!(sparse.probe(index), Some(v));
        let at = index.map(|i| i as usize);
        assert_eq!(v, f64::from(dense.value(at).unwrap() as f32));
    }
    assert_eq!(seen.len(), sparse.active_count());
}

#[test]
fn sparse_grids_reject_bad_parameters_and_nan() {
    let f = |_: [i64; 3]| BandValue::Active(0.0);
    assert!(SparseGrid3::from_fn(Vec3::zeros(), 0.0, 1.0, vec![[0; 3]], f).is_err());
    assert!(SparseGrid3::from_fn(Vec3::zeros(), 1.0, -1.0, vec![[0; 3]], f).is_err());
    let err = SparseGrid3::from_fn(Vec3::zeros(), 1.0, 1.0, vec![[1, 0, 0]], |ijk| {
        if ijk == [9, 2, 3] {
            BandValue::Active(f64::NAN)
        } else {
            BandValue::Outside
        }
    })
    .unwrap_err();
    assert!(err.to_string().contains("[9, 2, 3]"), "{err}");
    let empty =
        SparseGrid3::from_fn(Vec3::zeros(), 1.0, 1.0, vec![[0; 3]], |_| BandValue::Inside).unwrap();
    assert_eq!(empty.tile_count(), 0);
    assert!(matches!(empty.to_dense(), Err(Error::Empty(_))));
    let dense = DenseGrid2::new([3, 3], Vec2::zeros(), 1.0, vec![0.0; 9]).unwrap();
    assert!(SparseGrid2::from_dense(&dense, 0.0).is_err());
}

#[test]
fn sparse3_sign_fill_handles_open_surfaces() {
    // a plane z = 1.05 in a tall box: whole planes of tiles below and above the band
    let dense = DenseGrid3::from_fn([8, 8, 40], Vec3::zeros(), 0.1, |p| p.z - 1.05).unwrap();
    let sparse = SparseGrid3::from_dense(&dense, 0.2).unwrap();
    assert_eq!(sparse.tile_count(), 1);
    let back = sparse.to_dense().unwrap();
    assert!(back.values().iter().all(|v| v.abs() <= 0.2 + 1e-6));
    let (lo, hi) = sparse.index_bounds().unwrap();
    assert_eq!((lo, hi), ([0, 0, 8], [7, 7, 15]));
}

#[test]
fn from_points_rebuilds_a_band_with_its_sides() {
    let dense = sphere_dense(30, 0.1, 0.9);
    let banded = SparseGrid3::from_dense(&dense, 0.25).unwrap();
    let mut points: Vec<([i64; 3], f64)> = banded.active_points().collect();
    points.reverse();
    let listed = SparseGrid3::from_points(Vec3::zeros(), 0.1, 0.25, &points).unwrap();
    assert_eq!(listed.active_count(), banded.active_count());
    assert_eq!(listed.tile_coords(), banded.tile_coords());
    let (a, b) = (banded.to_dense().unwrap(), listed.to_dense().unwrap());
    assert_eq!(a.dims(), b.dims());
    for (x, y) in a.values().iter().zip(b.values()) {
        assert_eq!(x.signum(), y.signum());
        assert!((x - y).abs() < 1e-6 || x.abs() == 0.25);
    }
    let twice = [points[0], points[0]];
    let message = SparseGrid3::from_points(Vec3::zeros(), 0.1, 0.25, &twice)
        .unwrap_err()
        .to_string();
    assert!(message.contains("twice"), "{message}");
    assert!(SparseGrid3::from_points(Vec3::zeros(), 0.1, 0.25, &[]).is_err());
    let far = [([i64::MAX, 0, 0], 0.0)];
    assert!(SparseGrid3::from_points(Vec3::zeros(), 0.1, 0.25, &far).is_err());
}
