//! The narrow band of a dense level-set grid that conversions and reinitialization start from.

use rayon::prelude::*;

use crate::surface::level_set::{DenseGrid, SparseGrid};
use crate::{Error, Result};

/// The band of `dense` around its zero crossings: the points at the ends of every grid edge
/// the surface crosses, and every point whose |φ| is at most twice the largest |φ| found there.
///
/// A dense file may hold a signed distance clipped to a band, or an implicit function whose
/// values grow far from the surface (|x|² − R²), so no fixed width in world units fits both;
/// twice the largest value at a crossed edge covers every corner of every crossed cell in
/// both cases (a corner of a crossed cell is at most √3 Δx from the crossing, where a distance
/// is below 2 Δx) and the layer of points that one-sided differences reach.
///
/// Errors: [`Error::Empty`] when no grid edge changes sign.
pub fn dense_band<const D: usize>(dense: &DenseGrid<D>) -> Result<SparseGrid<D>> {
    let largest = largest_value_at_crossings(dense);
    if largest <= 0.0 {
        return Err(Error::Empty(
            "the level set has no zero crossing: no grid edge changes sign".into(),
        ));
    }
    SparseGrid::from_dense(dense, 2.0 * largest)
}

/// The largest |φ| at the ends of a grid edge whose values differ in sign (0 when none does).
fn largest_value_at_crossings<const D: usize>(dense: &DenseGrid<D>) -> f64 {
    let dims = dense.dims();
    let values = dense.values();
    let stride: [usize; D] = std::array::from_fn(|a| dims[..a].iter().product());
    values
        .par_iter()
        .enumerate()
        .map(|(at, &v)| {
            let mut largest = 0.0f64;
            for (a, &s) in stride.iter().enumerate() {
                if (at / s) % dims[a] + 1 < dims[a] {
                    let w = values[at + s];
                    if (v < 0.0) != (w < 0.0) && v.is_finite() && w.is_finite() {
                        largest = largest.max(v.abs()).max(w.abs());
                    }
                }
            }
            largest
        })
        .reduce(|| 0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;
    use crate::surface::level_set::DenseGrid3;

    fn sphere(implicit: bool) -> DenseGrid3 {
        let h = 0.25;
        DenseGrid3::from_fn([41, 41, 41], Vec3::repeat(-5.0), h, |p| {
            if implicit {
                p.norm_squared() - 9.0
            } else {
                p.norm() - 3.0
            }
        })
        .unwrap()
    }

    #[test]
    fn the_band_holds_every_corner_of_every_crossed_cell_for_distances_and_implicit_functions() {
        for implicit in [false, true] {
            let dense = sphere(implicit);
            let band = dense_band(&dense).unwrap();
            let [nx, ny, nz] = dense.dims();
            let value = |i: usize, j: usize, k: usize| dense.value([i, j, k]).unwrap();
            for k in 0..nz - 1 {
                for j in 0..ny - 1 {
                    for i in 0..nx - 1 {
                        let corners = (0..8).map(|c| (i + (c & 1), j + (c >> 1 & 1), k + (c >> 2)));
                        let signs: Vec<bool> = corners
                            .clone()
                            .map(|(a, b, c)| value(a, b, c) < 0.0)
                            .collect();
                        if signs.iter().all(|&s| s == signs[0]) {
                            continue;
                        }
                        for (a, b, c) in corners {
                            let probe = band.probe([a as i64, b as i64, c as i64]);
                            assert!(
                                probe.is_some(),
                                "implicit {implicit}: corner {a} {b} {c} not in the band"
                            );
                        }
                    }
                }
            }
            // far from the surface nothing is kept: the band is narrow
            assert!(
                band.active_count() < dense.values().len() / 4,
                "implicit {implicit}"
            );
        }
    }

    #[test]
    fn a_grid_without_a_sign_change_is_empty() {
        let dense = DenseGrid3::from_fn([5, 5, 5], Vec3::zeros(), 1.0, |_| 1.0).unwrap();
        assert!(matches!(dense_band(&dense), Err(Error::Empty(_))));
    }
}
