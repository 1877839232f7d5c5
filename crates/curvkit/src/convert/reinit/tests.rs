use super::*;
use crate::Vec2;
use crate::convert::{ShapeGridParams, ShapeValues, sparse_grid_from_curve};
use crate::shapes::{Circle, Shape2};
use nalgebra::SVector;

fn implicit_circle(h: f64) -> (Circle, SparseGrid<2>) {
    let c = Circle::new(Vec2::new(0.013, -0.021), 1.0).unwrap();
    let params = ShapeGridParams {
        values: ShapeValues::Implicit,
        ..Default::default()
    };
    let grid = sparse_grid_from_curve(&c, h, &params).unwrap();
    (c, grid)
}

#[test]
fn circle_becomes_a_distance() {
    let h = 0.02;
    let (c, grid) = implicit_circle(h);
    let (out, report) = reinitialize(&grid, &ReinitParams::default()).unwrap();
    eprintln!("{report:?}");
    assert!(report.before.max > 0.5);
    assert!(report.after.max < 0.05, "{report:?}");
    let mut worst: f64 = 0.0;
    for i in -60..=60i64 {
        for j in -60..=60i64 {
            if let Some(v) = out.probe([i, j]) {
                let p = Vec2::new(i as f64, j as f64) * h;
                assert!(v.abs() <= 3.0 * h + 1e-6);
                worst = worst.max((v - c.signed_distance(p)).abs());
            }
        }
    }
    eprintln!("worst value error {worst}");
    assert!(worst < 0.05 * h, "{worst}");
}

#[test]
fn empty_and_one_signed_grids_are_typed_errors() {
    let empty = SparseGrid::<2>::from_fn(SVector::zeros(), 0.1, 0.3, Vec::new(), |_| {
        BandValue::Outside
    })
    .unwrap();
    assert!(matches!(
        reinitialize(&empty, &ReinitParams::default()),
        Err(Error::Empty(_))
    ));
    let positive = SparseGrid::<3>::from_fn(SVector::zeros(), 0.1, 0.3, vec![[0, 0, 0]], |i| {
        BandValue::Active(1.0 + i[0] as f64)
    })
    .unwrap();
    assert!(matches!(
        reinitialize(&positive, &ReinitParams::default()),
        Err(Error::Empty(_))
    ));
    let (_, grid) = implicit_circle(0.1);
    for w in [0.5, f64::NAN, 65.0] {
        let params = ReinitParams {
            band_half_width: w,
            ..Default::default()
        };
        assert!(matches!(
            reinitialize(&grid, &params),
            Err(Error::InvalidParameter { .. })
        ));
    }
}
