//! Dense level-set grids: every grid point stored, `f64`, x fastest (VTK's point order).

use nalgebra::SVector;
use rayon::prelude::*;

use super::{BLOCK, Block, Grid, Regions, TILE, block_len, check_origin, check_spacing};
use crate::{Error, Result};

/// Smallest number of points per axis: the central-difference stencils need a point on each
/// side of the centre.
pub const MIN_POINTS_PER_AXIS: usize = 3;

/// A dense `D`-dimensional level-set grid: `dims[0]·…·dims[D−1]` values in world units,
/// negative inside.
///
/// Point `(i, j, k)` is stored at `i + nx·(j + ny·k)` (x fastest, VTK's point order) and sits at
/// `origin + (i, j, k)·spacing`.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseGrid<const D: usize> {
    dims: [usize; D],
    origin: SVector<f64, D>,
    spacing: f64,
    values: Vec<f64>,
}

/// A dense 3D level-set grid.
pub type DenseGrid3 = DenseGrid<3>;
/// A dense 2D level-set grid.
pub type DenseGrid2 = DenseGrid<2>;

/// The grid index of storage index `at` in a grid of dimensions `dims`, as `(i, j, k)`.
fn unravel<const D: usize>(dims: &[usize; D], at: usize) -> [usize; D] {
    let mut rest = at;
    std::array::from_fn(|a| {
        let i = rest % dims[a];
        rest /= dims[a];
        i
    })
}

fn format_index(index: &[usize]) -> String {
    let parts: Vec<String> = index.iter().map(|i| i.to_string()).collect();
    format!("({})", parts.join(", "))
}

pub(super) fn check_dims(dims: &[usize]) -> Result<usize> {
    if let Some(axis) = dims.iter().position(|&n| n < MIN_POINTS_PER_AXIS) {
        return Err(Error::InvalidInput(format!(
            "grid of dimensions {dims:?} is too small for the curvature stencil: axis {axis} has \
             {} points, at least {MIN_POINTS_PER_AXIS} are needed",
            dims[axis]
        )));
    }
    dims.iter()
        .try_fold(1usize, |acc, &n| acc.checked_mul(n))
        .ok_or_else(|| Error::InvalidInput(format!("grid dimensions {dims:?} overflow")))
}

impl<const D: usize> DenseGrid<D> {
    /// A grid from its values in x-fastest order.
    ///
    /// Errors: fewer than 3 points on an axis (the stencils need a neighbour on each side),
    /// `values.len()` not the product of `dims`, spacing not finite and positive, a non-finite
    /// origin, or a NaN/infinite value (the message names its grid index).
    pub fn new(
        dims: [usize; D],
        origin: SVector<f64, D>,
        spacing: f64,
        values: Vec<f64>,
    ) -> Result<Self> {
        let len = check_dims(&dims)?;
        check_spacing(spacing)?;
        check_origin(&origin)?;
        if values.len() != len {
            let sizes: Vec<String> = dims.iter().map(|n| n.to_string()).collect();
            return Err(Error::InvalidInput(format!(
                "grid of dimensions {} needs {len} values, got {}",
                sizes.join("×"),
                values.len()
            )));
        }
        if let Some(at) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "level-set value at grid index {} is {} (values must be finite)",
                format_index(&unravel(&dims, at)),
                values[at]
            )));
        }
        Ok(DenseGrid {
            dims,
            origin,
            spacing,
            values,
        })
    }

    /// A grid whose value at each point is `f(world position)`, evaluated in parallel.
    /// Same errors as [`DenseGrid::new`].
    pub fn from_fn(
        dims: [usize; D],
        origin: SVector<f64, D>,
        spacing: f64,
        f: impl Fn(SVector<f64, D>) -> f64 + Sync,
    ) -> Result<Self> {
        let len = check_dims(&dims)?;
        check_spacing(spacing)?;
        let values = (0..len)
            .into_par_iter()
            .map(|at| f(position_of(&origin, spacing, unravel(&dims, at))))
            .collect();
        Self::new(dims, origin, spacing, values)
    }

    /// Points per axis `[nx, ny, (nz)]`.
    pub fn dims(&self) -> [usize; D] {
        self.dims
    }

    /// World position of point 0.
    pub fn origin(&self) -> SVector<f64, D> {
        self.origin
    }

    /// Grid spacing Δx in world units.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// All values, x fastest.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The values, x fastest, taking the grid apart.
    pub fn into_values(self) -> Vec<f64> {
        self.values
    }

    /// Storage index of point `index`, `None` outside the grid.
    pub fn index(&self, index: [usize; D]) -> Option<usize> {
        let inside = (0..D).all(|a| index[a] < self.dims[a]);
        inside.then(|| (0..D).rev().fold(0, |at, a| at * self.dims[a] + index[a]))
    }

    /// Value at point `index`, `None` outside the grid.
    pub fn value(&self, index: [usize; D]) -> Option<f64> {
        self.index(index).map(|at| self.values[at])
    }

    /// World position of point `index` (also for indices outside the grid).
    pub fn position(&self, index: [usize; D]) -> SVector<f64, D> {
        position_of(&self.origin, self.spacing, index)
    }

    /// World-space box `(min, max)` spanned by the grid points.
    pub fn bounds(&self) -> (SVector<f64, D>, SVector<f64, D>) {
        (self.origin, self.position(self.dims.map(|n| n - 1)))
    }

    fn tiles_per_axis(&self) -> [usize; D] {
        self.dims.map(|n| n.div_ceil(TILE))
    }
}

fn position_of<const D: usize>(
    origin: &SVector<f64, D>,
    spacing: f64,
    index: [usize; D],
) -> SVector<f64, D> {
    origin + SVector::<f64, D>::from_fn(|a, _| index[a] as f64) * spacing
}

impl<const D: usize> Grid<D> for DenseGrid<D> {
    fn origin(&self) -> SVector<f64, D> {
        self.origin
    }

    fn spacing(&self) -> f64 {
        self.spacing
    }

    fn tile_count(&self) -> usize {
        self.tiles_per_axis().iter().product()
    }

    fn tile_origin(&self, tile: usize) -> [i64; D] {
        unravel(&self.tiles_per_axis(), tile).map(|t| (t * TILE) as i64)
    }

    /// Copies every region: rows of a dense grid are contiguous, a full gather is as cheap as
    /// a partial one.
    fn gather_regions(&self, tile: usize, _regions: &Regions, block: &mut Block) {
        block[..block_len(D)].fill(f64::NAN);
        if tile >= self.tile_count() {
            return;
        }
        let o = self.tile_origin(tile);
        let n = |a: usize| if a < D { self.dims[a] as i64 } else { 1 };
        // block plane z = 0 is grid plane k = −1 of the tile in 3D, the only plane in 2D
        let first = |a: usize| if a < D { o[a] - 1 } else { 0 };
        let (nx, ny, nz) = (n(0), n(1), n(2));
        let (ox, oy, oz) = (first(0), first(1), first(2));
        // x range of the block row that lies inside the grid
        let x0 = (-ox).max(0);
        let x1 = (nx - ox).min(BLOCK as i64);
        if x0 >= x1 {
            return;
        }
        let planes = if D == 3 { BLOCK } else { 1 };
        for z in 0..planes as i64 {
            let k = oz + z;
            if !(0..nz).contains(&k) {
                continue;
            }
            for y in 0..BLOCK as i64 {
                let j = oy + y;
                if !(0..ny).contains(&j) {
                    continue;
                }
                let src = ((ox + x0) + nx * (j + ny * k)) as usize;
                let dst = (x0 + BLOCK as i64 * (y + BLOCK as i64 * z)) as usize;
                let len = (x1 - x0) as usize;
                block[dst..dst + len].copy_from_slice(&self.values[src..src + len]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Vec2, Vec3};

    fn ramp3(dims: [usize; 3]) -> DenseGrid3 {
        let n = dims.iter().product();
        DenseGrid3::new(
            dims,
            Vec3::new(1.0, 2.0, 3.0),
            0.5,
            (0..n).map(|v| v as f64).collect(),
        )
        .unwrap()
    }

    #[test]
    fn dense3_is_x_fastest_and_maps_index_to_world() {
        let g = ramp3([4, 3, 5]);
        assert_eq!(g.value([1, 0, 0]), Some(1.0));
        assert_eq!(g.value([0, 1, 0]), Some(4.0));
        assert_eq!(g.value([0, 0, 1]), Some(12.0));
        assert_eq!(g.value([4, 0, 0]), None);
        assert_eq!(g.position([2, 1, 4]), Vec3::new(2.0, 2.5, 5.0));
        assert_eq!(g.bounds().1, Vec3::new(2.5, 3.0, 5.0));
        assert_eq!(Grid::world(&g, [2, 1, 4]), Vec3::new(2.0, 2.5, 5.0));
    }

    #[test]
    fn dense3_rejects_bad_input_with_clear_messages() {
        let o = Vec3::zeros();
        let err = DenseGrid3::new([3, 3, 3], o, 1.0, vec![0.0; 26]).unwrap_err();
        assert!(err.to_string().contains("needs 27 values, got 26"), "{err}");
        let err = DenseGrid3::new([3, 2, 3], o, 1.0, vec![0.0; 18]).unwrap_err();
        assert!(err.to_string().contains("too small"), "{err}");
        assert!(DenseGrid3::new([3, 3, 3], o, 0.0, vec![0.0; 27]).is_err());
        assert!(DenseGrid3::new([3, 3, 3], o, f64::NAN, vec![0.0; 27]).is_err());
        let mut v = vec![0.0; 27];
        v[1 + 3 * (2 + 3)] = f64::NAN; // (1, 2, 1)
        let err = DenseGrid3::new([3, 3, 3], o, 1.0, v).unwrap_err();
        assert!(err.to_string().contains("(1, 2, 1)"), "{err}");
        assert!(err.to_string().contains("NaN"), "{err}");
    }

    #[test]
    fn dense2_rejects_bad_input() {
        let o = Vec2::zeros();
        assert!(DenseGrid2::new([3, 3], o, 1.0, vec![0.0; 8]).is_err());
        assert!(DenseGrid2::new([2, 3], o, 1.0, vec![0.0; 6]).is_err());
        assert!(DenseGrid2::new([3, 3], o, -1.0, vec![0.0; 9]).is_err());
        let mut v = vec![0.0; 9];
        v[5] = f64::INFINITY;
        let err = DenseGrid2::new([3, 3], o, 1.0, v).unwrap_err();
        assert!(err.to_string().contains("(2, 1)"), "{err}");
    }

    #[test]
    fn dense3_gather_fills_tile_halo_and_nan_outside() {
        let g = ramp3([10, 9, 3]);
        assert_eq!(g.tile_count(), 2 * 2);
        let mut b = [0.0; BLOCK * BLOCK * BLOCK];
        // second tile along x: points i = 8..10, halo i = 7
        g.gather(1, &mut b);
        assert_eq!(g.tile_origin(1), [8, 0, 0]);
        let at = |x: usize, y: usize, z: usize| b[x + BLOCK * (y + BLOCK * z)];
        assert_eq!(at(0, 1, 1), g.value([7, 0, 0]).unwrap());
        assert_eq!(at(2, 3, 2), g.value([9, 2, 1]).unwrap());
        assert!(at(3, 1, 1).is_nan()); // i = 10 is outside
        assert!(at(1, 0, 1).is_nan()); // j = -1
        assert!(at(1, 1, 4).is_nan()); // k = 3
        g.gather(99, &mut b);
        assert!(b.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn dense2_gather_and_from_fn() {
        let g =
            DenseGrid2::from_fn([9, 4], Vec2::new(-1.0, 0.0), 0.25, |p| p.x + 10.0 * p.y).unwrap();
        assert_eq!(g.tile_count(), 2);
        let mut b = [0.0; BLOCK * BLOCK * BLOCK];
        g.gather(0, &mut b);
        assert_eq!(b[1 + BLOCK], -1.0);
        assert_eq!(b[2 + 2 * BLOCK], -0.75 + 2.5);
        assert!(b[0].is_nan());
        g.gather(1, &mut b);
        assert_eq!(b[BLOCK], g.value([7, 0]).unwrap());
        assert_eq!(b[1 + BLOCK], g.value([8, 0]).unwrap());
        assert!(b[2 + BLOCK].is_nan());
    }
}
