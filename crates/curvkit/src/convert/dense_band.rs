//! The narrow band of a dense level-set grid that conversions and reinitialization start from.

use rayon::prelude::*;

use crate::surface::level_set::{DenseGrid, SparseGrid};
use crate::{Error, Result};

/// The band of `dense` around its zero crossings: every point whose |φ| is below three times
/// the largest |φ| at the ends of a grid edge the surface crosses, and below the largest |φ| of
/// the grid.
///
/// A dense file may hold a signed distance clipped to a band, or an implicit function whose
/// values grow far from the surface (|x|² − R²), so no fixed width in world units fits both.
/// The largest value at a crossed edge is about |∇φ|·Δx, so three times it is a band of about
/// three voxels whatever the scale of φ: it holds every corner of every crossed cell (at most
/// √3 Δx from the crossing) for marching cubes, and the 2.5 Δx in which reinitialization takes
/// its sub-cell distances from the 19-point stencil (docs/reinitialization.md; with a band of
/// one or two voxels the eikonal error after reinitializing a sphere rose from 0.003 to 0.15 and
/// 0.24). A clipped file's plateau (|φ| equal to its largest value, where ∇φ = 0) is left out:
/// its values carry no distance.
///
/// Errors: [`Error::Empty`] when no grid edge changes sign.
pub fn dense_band<const D: usize>(dense: &DenseGrid<D>) -> Result<SparseGrid<D>> {
    let largest = largest_value_at_crossings(dense);
    if largest <= 0.0 {
        return Err(Error::Empty(
            "the level set has no zero crossing: no grid edge changes sign".into(),
        ));
    }
    let plateau = dense
        .values()
        .par_iter()
        .filter(|v| v.is_finite())
        .map(|v| v.abs())
        .reduce(|| 0.0, f64::max);
    SparseGrid::from_dense(dense, (3.0 * largest).min(plateau))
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
    fn a_clipped_distance_keeps_its_plateau_out_of_the_band() {
        let h = 0.25;
        let dense = DenseGrid3::from_fn([41, 41, 41], Vec3::repeat(-5.0), h, |p| {
            (p.norm() - 3.0).clamp(-2.0 * h, 2.0 * h)
        })
        .unwrap();
        let band = dense_band(&dense).unwrap();
        let [nx, ny, nz] = dense.dims();
        let mut active = 0;
        for k in 0..nz as i64 {
            for j in 0..ny as i64 {
                for i in 0..nx as i64 {
                    if let Some(v) = band.probe([i, j, k]) {
                        assert!(v.abs() < 2.0 * h, "plateau value {v} at {i} {j} {k}");
                        active += 1;
                    }
                }
            }
        }
        assert!(active > 1000);
    }

    #[test]
    fn a_grid_without_a_sign_change_is_empty() {
        let dense = DenseGrid3::from_fn([5, 5, 5], Vec3::zeros(), 1.0, |_| 1.0).unwrap();
        assert!(matches!(dense_band(&dense), Err(Error::Empty(_))));
    }
}
