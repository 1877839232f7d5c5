//! Level-set grids sampled from analytic shapes ([`Shape3`], [`Shape2`]).
//!
//! Grids are anchored at the world origin (index `i` sits at `i·Δx`), so grids of one shape at
//! one spacing line up whichever way they were built. The sparse builders go straight to the
//! band: a tile is a candidate when its centre is within `w + 3.5·√3·Δx` of the surface (the
//! signed distance is 1-Lipschitz, so no tile farther away can hold a point with |d| < w), and
//! only candidates are evaluated — work and memory grow with the surface area, not the volume.

use rayon::prelude::*;

use crate::shapes::{Shape2, Shape3};
use nalgebra::SVector;

use crate::surface::level_set::{
    BandValue, DenseGrid, DenseGrid2, DenseGrid3, SparseGrid, SparseGrid2, SparseGrid3, TILE,
};
use crate::{Error, Result};

/// Largest number of grid points (dense) or tile slots in the shape's box (sparse) a builder
/// accepts, so that a typo in the spacing gives an error instead of exhausting memory.
const MAX_CELLS: u64 = 1 << 32;

/// Which function of the shape the grid holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShapeValues {
    /// The exact signed distance ([`Shape3::signed_distance`]): |∇φ| = 1.
    #[default]
    SignedDistance,
    /// The shape's implicit function ([`Shape3::implicit`]), not a distance (e.g. |x|² − R² for
    /// a sphere) — the input on which the Shape Operator is wrong. The narrow band is still
    /// chosen by distance.
    Implicit,
}

/// How to sample a shape into a level-set grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeGridParams {
    /// Narrow-band half-width in grid spacings: points with signed distance |d| < w·Δx are in
    /// the band; sparse grids read ±w·Δx outside it. Dense grids extend w + 1 spacings beyond
    /// the shape's bounds. Default 3, like OpenVDB; the curvature stencils need at least 2.
    pub band_half_width: f64,
    /// Function stored in the grid. Default [`ShapeValues::SignedDistance`].
    pub values: ShapeValues,
}

impl Default for ShapeGridParams {
    fn default() -> Self {
        ShapeGridParams {
            band_half_width: 3.0,
            values: ShapeValues::SignedDistance,
        }
    }
}

impl ShapeGridParams {
    /// Band half-width in world units, after checking the parameters.
    fn half_width(&self, spacing: f64) -> Result<f64> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(Error::parameter(
                "spacing",
                format!("grid spacing must be finite and positive, got {spacing}"),
            ));
        }
        if !(self.band_half_width.is_finite() && self.band_half_width > 0.0) {
            return Err(Error::parameter(
                "band_half_width",
                format!(
                    "must be finite and positive (in grid spacings), got {}",
                    self.band_half_width
                ),
            ));
        }
        Ok(self.band_half_width * spacing)
    }
}

/// Index range `[lo, hi]` covering `[min − pad, max + pad]` on one axis.
fn index_range(min: f64, max: f64, pad: f64, spacing: f64) -> Result<(i64, i64)> {
    let lo = ((min - pad) / spacing).floor();
    let hi = ((max + pad) / spacing).ceil();
    if !(lo.is_finite() && hi.is_finite())
        || lo < i32::MIN as f64 * 4.0
        || hi > i32::MAX as f64 * 4.0
    {
        return Err(Error::parameter(
            "spacing",
            format!("shape bounds [{min}, {max}] at spacing {spacing} give indices out of range"),
        ));
    }
    Ok((lo as i64, hi as i64))
}

/// The inclusive tile index box covering `[min − pad, max + pad]` on each of the `D` axes,
/// refused when it holds more than [`MAX_CELLS`] tiles (`what` names it in the error).
fn tile_box<const D: usize>(
    min: &[f64],
    max: &[f64],
    pad: f64,
    spacing: f64,
    what: &str,
) -> Result<([i32; D], [i32; D])> {
    let mut tlo = [0i32; D];
    let mut thi = [0i32; D];
    let mut slots = 1u64;
    for a in 0..D {
        let (lo, hi) = index_range(min[a], max[a], pad, spacing)?;
        tlo[a] = lo.div_euclid(TILE as i64) as i32;
        thi[a] = hi.div_euclid(TILE as i64) as i32;
        slots = slots.saturating_mul((thi[a] as i64 - tlo[a] as i64 + 1) as u64);
    }
    if slots > MAX_CELLS {
        return Err(too_many(what, slots));
    }
    Ok((tlo, thi))
}

fn too_many(what: &str, count: u64) -> Error {
    Error::parameter(
        "spacing",
        format!(
            "{what} would have {count} cells, more than the limit {MAX_CELLS}; use a coarser spacing"
        ),
    )
}

/// What the builders need of a shape in `D` dimensions: one implementation over [`Shape3`]
/// and [`Shape2`].
trait Sampled<const D: usize>: Sync {
    fn distance(&self, p: SVector<f64, D>) -> f64;
    fn implicit_value(&self, p: SVector<f64, D>) -> f64;
    fn box_bounds(&self) -> (SVector<f64, D>, SVector<f64, D>);
}

/// [`Sampled`] for the shape trait `$shape` of dimension `$d`.
macro_rules! sampled {
    ($shape:ident, $d:literal) => {
        impl Sampled<$d> for &dyn $shape {
            fn distance(&self, p: SVector<f64, $d>) -> f64 {
                self.signed_distance(p)
            }
            fn implicit_value(&self, p: SVector<f64, $d>) -> f64 {
                self.implicit(p)
            }
            fn box_bounds(&self) -> (SVector<f64, $d>, SVector<f64, $d>) {
                self.bounds()
            }
        }
    };
}

sampled!(Shape3, 3);
sampled!(Shape2, 2);

/// The value `values` asks for at `p`.
fn value_at<const D: usize>(
    shape: &impl Sampled<D>,
    values: ShapeValues,
    p: SVector<f64, D>,
) -> f64 {
    match values {
        ShapeValues::SignedDistance => shape.distance(p),
        ShapeValues::Implicit => shape.implicit_value(p),
    }
}

/// The sparse narrow-band grid of `shape`; see [`sparse_grid_from_shape`].
fn sparse_grid<const D: usize>(
    shape: &impl Sampled<D>,
    spacing: f64,
    params: &ShapeGridParams,
    what: &str,
) -> Result<SparseGrid<D>> {
    let w = params.half_width(spacing)?;
    let (min, max) = shape.box_bounds();
    let pad = w + spacing;
    let (tlo, thi) = tile_box::<D>(min.as_slice(), max.as_slice(), pad, spacing, what)?;
    let reach = w + 3.5 * (D as f64).sqrt() * spacing;
    let tile_size = TILE as f64 * spacing;
    let centre = |t: i32| (t as f64 + 3.5 / TILE as f64) * tile_size;
    let extent: [u64; D] = std::array::from_fn(|a| (thi[a] as i64 - tlo[a] as i64 + 1) as u64);
    let candidates: Vec<[i32; D]> = (0..extent.iter().product::<u64>())
        .into_par_iter()
        .filter_map(|n| {
            let mut rest = n;
            let tile: [i32; D] = std::array::from_fn(|a| {
                let t = tlo[a] + (rest % extent[a]) as i32;
                rest /= extent[a];
                t
            });
            let c = SVector::<f64, D>::from_fn(|a, _| centre(tile[a]));
            (shape.distance(c).abs() < reach).then_some(tile)
        })
        .collect();
    let values = params.values;
    SparseGrid::from_fn(SVector::zeros(), spacing, w, candidates, |index| {
        let p = SVector::<f64, D>::from_fn(|a, _| index[a] as f64) * spacing;
        let d = shape.distance(p);
        if d.abs() < w {
            BandValue::Active(match values {
                ShapeValues::SignedDistance => d,
                ShapeValues::Implicit => shape.implicit_value(p),
            })
        } else if d < 0.0 {
            BandValue::Inside
        } else {
            BandValue::Outside
        }
    })
}

/// The dense grid of `shape`; see [`dense_grid_from_shape`].
fn dense_grid<const D: usize>(
    shape: &impl Sampled<D>,
    spacing: f64,
    params: &ShapeGridParams,
) -> Result<DenseGrid<D>> {
    let w = params.half_width(spacing)?;
    let (min, max) = shape.box_bounds();
    let mut lo = [0i64; D];
    let mut dims = [0usize; D];
    let mut count = 1u64;
    for a in 0..D {
        let (l, h) = index_range(min[a], max[a], w + spacing, spacing)?;
        lo[a] = l;
        dims[a] = (h - l + 1) as usize;
        count = count.saturating_mul(dims[a] as u64);
    }
    if count > MAX_CELLS {
        return Err(too_many("the dense grid", count));
    }
    let origin = SVector::<f64, D>::from_fn(|a, _| lo[a] as f64) * spacing;
    let values = params.values;
    DenseGrid::from_fn(dims, origin, spacing, |p| value_at(shape, values, p))
}

/// A sparse narrow-band grid of `shape` at `spacing`, built directly in the band.
///
/// Errors: invalid spacing or band width; a box of more than 2³² tiles.
pub fn sparse_grid_from_shape(
    shape: &dyn Shape3,
    spacing: f64,
    params: &ShapeGridParams,
) -> Result<SparseGrid3> {
    sparse_grid(&shape, spacing, params, "the shape's tile box")
}

/// A sparse narrow-band grid of the 2D curve `shape`; see [`sparse_grid_from_shape`].
pub fn sparse_grid_from_curve(
    shape: &dyn Shape2,
    spacing: f64,
    params: &ShapeGridParams,
) -> Result<SparseGrid2> {
    sparse_grid(&shape, spacing, params, "the curve's tile box")
}

/// A dense grid of `shape` over its bounds plus `band_half_width + 1` spacings, every point
/// holding the signed distance or implicit function (no band clamp).
///
/// Errors: invalid spacing or band width; more than 2³² points.
pub fn dense_grid_from_shape(
    shape: &dyn Shape3,
    spacing: f64,
    params: &ShapeGridParams,
) -> Result<DenseGrid3> {
    dense_grid(&shape, spacing, params)
}

/// A dense grid of the 2D curve `shape`; see [`dense_grid_from_shape`].
pub fn dense_grid_from_curve(
    shape: &dyn Shape2,
    spacing: f64,
    params: &ShapeGridParams,
) -> Result<DenseGrid2> {
    dense_grid(&shape, spacing, params)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::{Circle, Sphere};
    use crate::{Vec2, Vec3};

    #[test]
    fn sparse_sphere_band_matches_dense_band() {
        let s = Sphere::new(Vec3::new(0.3, -0.2, 0.1), 1.5).unwrap();
        // a band edge off the lattice, so that rounding of positions cannot decide membership
        let p = ShapeGridParams {
            band_half_width: 2.7,
            ..Default::default()
        };
        let sparse = sparse_grid_from_shape(&s, 0.1, &p).unwrap();
        let dense = dense_grid_from_shape(&s, 0.1, &p).unwrap();
        let w = 0.27;
        let in_band = dense.values().iter().filter(|v| v.abs() < w).count();
        assert_eq!(sparse.active_count(), in_band);
        let o = (dense.origin() / 0.1).map(|c| c.round() as i64);
        let [nx, ny, nz] = dense.dims();
        for k in (0..nz).step_by(3) {
            for j in 0..ny {
                for i in 0..nx {
                    let v = dense.value([i, j, k]).unwrap();
                    let ijk = [o[0] + i as i64, o[1] + j as i64, o[2] + k as i64];
                    match sparse.probe(ijk) {
                        Some(s) => assert!((s - v).abs() < 1e-6),
                        None => assert!(v.abs() >= w),
                    }
                }
            }
        }
    }

    #[test]
    fn implicit_values_and_bad_parameters() {
        let s = Sphere::new(Vec3::zeros(), 1.0).unwrap();
        let p = ShapeGridParams {
            values: ShapeValues::Implicit,
            ..Default::default()
        };
        let g = sparse_grid_from_shape(&s, 0.1, &p).unwrap();
        assert_eq!(
            g.probe([12, 0, 0]).unwrap(),
            (1.2f64 * 1.2 - 1.0) as f32 as f64
        );
        assert!(sparse_grid_from_shape(&s, 0.0, &p).is_err());
        assert!(sparse_grid_from_shape(&s, 1e-6, &p).is_err());
        let bad = ShapeGridParams {
            band_half_width: -1.0,
            ..Default::default()
        };
        assert!(dense_grid_from_shape(&s, 0.1, &bad).is_err());
        let c = Circle::new(Vec2::new(0.01, 0.02), 1.013).unwrap();
        let g2 = sparse_grid_from_curve(&c, 0.05, &ShapeGridParams::default()).unwrap();
        let d2 = dense_grid_from_curve(&c, 0.05, &ShapeGridParams::default()).unwrap();
        let in_band = d2.values().iter().filter(|v| v.abs() < 3.0 * 0.05).count();
        assert_eq!(g2.active_count(), in_band);
    }
}
