//! Dense level-set grids: every grid point stored, `f64`, x fastest (VTK's point order).

use rayon::prelude::*;

use super::{BLOCK, Block2, Block3, LevelSetGrid2, LevelSetGrid3, TILE, check_spacing};
use crate::{Error, Result, Vec2, Vec3};

/// Smallest number of points per axis: the central-difference stencils need a point on each
/// side of the centre.
pub const MIN_POINTS_PER_AXIS: usize = 3;

/// First non-finite value, reported with its grid index so the user can find it.
fn check_values(values: &[f64], index_of: impl Fn(usize) -> String) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(at) => Err(Error::InvalidInput(format!(
            "level-set value at grid index {} is {} (values must be finite)",
            index_of(at),
            values[at]
        ))),
    }
}

fn check_dims(dims: &[usize]) -> Result<usize> {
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

/// A dense 3D level-set grid: `dims[0]·dims[1]·dims[2]` values in world units, negative inside.
///
/// Point `(i, j, k)` is stored at `i + nx·(j + ny·k)` (x fastest, VTK's point order) and sits at
/// `origin + (i, j, k)·spacing`.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseGrid3 {
    dims: [usize; 3],
    origin: Vec3,
    spacing: f64,
    values: Vec<f64>,
}

impl DenseGrid3 {
    /// A grid from its values in x-fastest order.
    ///
    /// Errors: fewer than 3 points on an axis (the stencils need a neighbour on each side),
    /// `values.len() != nx·ny·nz`, spacing not finite and positive, a non-finite origin, or a
    /// NaN/infinite value (the message names its grid index).
    pub fn new(dims: [usize; 3], origin: Vec3, spacing: f64, values: Vec<f64>) -> Result<Self> {
        let len = check_dims(&dims)?;
        check_spacing(spacing)?;
        if !origin.iter().all(|c| c.is_finite()) {
            return Err(Error::parameter("origin", "grid origin must be finite"));
        }
        if values.len() != len {
            return Err(Error::InvalidInput(format!(
                "grid of dimensions {}×{}×{} needs {len} values, got {}",
                dims[0],
                dims[1],
                dims[2],
                values.len()
            )));
        }
        check_values(&values, |at| {
            let (i, j, k) = (
                at % dims[0],
                (at / dims[0]) % dims[1],
                at / (dims[0] * dims[1]),
            );
            format!("({i}, {j}, {k})")
        })?;
        Ok(DenseGrid3 {
            dims,
            origin,
            spacing,
            values,
        })
    }

    /// A grid whose value at each point is `f(world position)`, evaluated in parallel.
    /// Same errors as [`DenseGrid3::new`].
    pub fn from_fn(
        dims: [usize; 3],
        origin: Vec3,
        spacing: f64,
        f: impl Fn(Vec3) -> f64 + Sync,
    ) -> Result<Self> {
        let len = check_dims(&dims)?;
        check_spacing(spacing)?;
        let values = (0..len)
            .into_par_iter()
            .map(|at| {
                let (i, j, k) = (
                    at % dims[0],
                    (at / dims[0]) % dims[1],
                    at / (dims[0] * dims[1]),
                );
                f(origin + Vec3::new(i as f64, j as f64, k as f64) * spacing)
            })
            .collect();
        Self::new(dims, origin, spacing, values)
    }

    /// Points per axis `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// World position of point (0, 0, 0).
    pub fn origin(&self) -> Vec3 {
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

    /// Storage index of point `(i, j, k)`, `None` outside the grid.
    pub fn index(&self, i: usize, j: usize, k: usize) -> Option<usize> {
        let [nx, ny, nz] = self.dims;
        (i < nx && j < ny && k < nz).then(|| i + nx * (j + ny * k))
    }

    /// Value at point `(i, j, k)`, `None` outside the grid.
    pub fn value(&self, i: usize, j: usize, k: usize) -> Option<f64> {
        self.index(i, j, k).map(|at| self.values[at])
    }

    /// World position of point `(i, j, k)` (also for indices outside the grid).
    pub fn position(&self, i: usize, j: usize, k: usize) -> Vec3 {
        self.origin + Vec3::new(i as f64, j as f64, k as f64) * self.spacing
    }

    /// World-space box `(min, max)` spanned by the grid points.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let [nx, ny, nz] = self.dims;
        (self.origin, self.position(nx - 1, ny - 1, nz - 1))
    }

    fn tiles_per_axis(&self) -> [usize; 3] {
        self.dims.map(|n| n.div_ceil(TILE))
    }

    fn tile_coords(&self, tile: usize) -> [usize; 3] {
        let [tx, ty, _] = self.tiles_per_axis();
        [tile % tx, (tile / tx) % ty, tile / (tx * ty)]
    }
}

impl LevelSetGrid3 for DenseGrid3 {
    fn origin(&self) -> Vec3 {
        self.origin
    }

    fn spacing(&self) -> f64 {
        self.spacing
    }

    fn tile_count(&self) -> usize {
        self.tiles_per_axis().iter().product()
    }

    fn tile_origin(&self, tile: usize) -> [i64; 3] {
        self.tile_coords(tile).map(|t| (t * TILE) as i64)
    }

    fn gather(&self, tile: usize, block: &mut Block3) {
        block.fill(f64::NAN);
        if tile >= self.tile_count() {
            return;
        }
        let [nx, ny, nz] = self.dims.map(|n| n as i64);
        let [ox, oy, oz] = self.tile_origin(tile).map(|o| o - 1);
        // x range of the block row that lies inside the grid
        let x0 = (-ox).max(0);
        let x1 = (nx - ox).min(BLOCK as i64);
        if x0 >= x1 {
            return;
        }
        for z in 0..BLOCK as i64 {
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
                let n = (x1 - x0) as usize;
                block[dst..dst + n].copy_from_slice(&self.values[src..src + n]);
            }
        }
    }
}

/// A dense 2D level-set grid: `dims[0]·dims[1]` values in world units, negative inside.
///
/// Point `(i, j)` is stored at `i + nx·j` (x fastest) and sits at `origin + (i, j)·spacing`.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseGrid2 {
    dims: [usize; 2],
    origin: Vec2,
    spacing: f64,
    values: Vec<f64>,
}

impl DenseGrid2 {
    /// A grid from its values in x-fastest order. Errors as for [`DenseGrid3::new`].
    pub fn new(dims: [usize; 2], origin: Vec2, spacing: f64, values: Vec<f64>) -> Result<Self> {
        let len = check_dims(&dims)?;
        check_spacing(spacing)?;
        if !origin.iter().all(|c| c.is_finite()) {
            return Err(Error::parameter("origin", "grid origin must be finite"));
        }
        if values.len() != len {
            return Err(Error::InvalidInput(format!(
                "grid of dimensions {}×{} needs {len} values, got {}",
                dims[0],
                dims[1],
                values.len()
            )));
        }
        check_values(&values, |at| {
            format!("({}, {})", at % dims[0], at / dims[0])
        })?;
        Ok(DenseGrid2 {
            dims,
            origin,
            spacing,
            values,
        })
    }

    /// A grid whose value at each point is `f(world position)`, evaluated in parallel.
    pub fn from_fn(
        dims: [usize; 2],
        origin: Vec2,
        spacing: f64,
        f: impl Fn(Vec2) -> f64 + Sync,
    ) -> Result<Self> {
        let len = check_dims(&dims)?;
        check_spacing(spacing)?;
        let values = (0..len)
            .into_par_iter()
            .map(|at| {
                let (i, j) = (at % dims[0], at / dims[0]);
                f(origin + Vec2::new(i as f64, j as f64) * spacing)
            })
            .collect();
        Self::new(dims, origin, spacing, values)
    }

    /// Points per axis `[nx, ny]`.
    pub fn dims(&self) -> [usize; 2] {
        self.dims
    }

    /// World position of point (0, 0).
    pub fn origin(&self) -> Vec2 {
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

    /// Storage index of point `(i, j)`, `None` outside the grid.
    pub fn index(&self, i: usize, j: usize) -> Option<usize> {
        let [nx, ny] = self.dims;
        (i < nx && j < ny).then(|| i + nx * j)
    }

    /// Value at point `(i, j)`, `None` outside the grid.
    pub fn value(&self, i: usize, j: usize) -> Option<f64> {
        self.index(i, j).map(|at| self.values[at])
    }

    /// World position of point `(i, j)`.
    pub fn position(&self, i: usize, j: usize) -> Vec2 {
        self.origin + Vec2::new(i as f64, j as f64) * self.spacing
    }

    /// World-space box `(min, max)` spanned by the grid points.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let [nx, ny] = self.dims;
        (self.origin, self.position(nx - 1, ny - 1))
    }

    fn tiles_per_axis(&self) -> [usize; 2] {
        self.dims.map(|n| n.div_ceil(TILE))
    }
}

impl LevelSetGrid2 for DenseGrid2 {
    fn origin(&self) -> Vec2 {
        self.origin
    }

    fn spacing(&self) -> f64 {
        self.spacing
    }

    fn tile_count(&self) -> usize {
        self.tiles_per_axis().iter().product()
    }

    fn tile_origin(&self, tile: usize) -> [i64; 2] {
        let [tx, _] = self.tiles_per_axis();
        [((tile % tx) * TILE) as i64, ((tile / tx) * TILE) as i64]
    }

    fn gather(&self, tile: usize, block: &mut Block2) {
        block.fill(f64::NAN);
        if tile >= self.tile_count() {
            return;
        }
        let [nx, ny] = self.dims.map(|n| n as i64);
        let [ox, oy] = self.tile_origin(tile).map(|o| o - 1);
        let x0 = (-ox).max(0);
        let x1 = (nx - ox).min(BLOCK as i64);
        if x0 >= x1 {
            return;
        }
        for y in 0..BLOCK as i64 {
            let j = oy + y;
            if !(0..ny).contains(&j) {
                continue;
            }
            let src = ((ox + x0) + nx * j) as usize;
            let dst = (x0 + BLOCK as i64 * y) as usize;
            let n = (x1 - x0) as usize;
            block[dst..dst + n].copy_from_slice(&self.values[src..src + n]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(g.value(1, 0, 0), Some(1.0));
        assert_eq!(g.value(0, 1, 0), Some(4.0));
        assert_eq!(g.value(0, 0, 1), Some(12.0));
        assert_eq!(g.value(4, 0, 0), None);
        assert_eq!(g.position(2, 1, 4), Vec3::new(2.0, 2.5, 5.0));
        assert_eq!(g.bounds().1, Vec3::new(2.5, 3.0, 5.0));
        assert_eq!(
            LevelSetGrid3::world(&g, [2, 1, 4]),
            Vec3::new(2.0, 2.5, 5.0)
        );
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
        assert_eq!(at(0, 1, 1), g.value(7, 0, 0).unwrap());
        assert_eq!(at(2, 3, 2), g.value(9, 2, 1).unwrap());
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
        let mut b = [0.0; BLOCK * BLOCK];
        g.gather(0, &mut b);
        assert_eq!(b[1 + BLOCK], -1.0);
        assert_eq!(b[2 + 2 * BLOCK], -0.75 + 2.5);
        assert!(b[0].is_nan());
        g.gather(1, &mut b);
        assert_eq!(b[BLOCK], g.value(7, 0).unwrap());
        assert_eq!(b[1 + BLOCK], g.value(8, 0).unwrap());
        assert!(b[2 + BLOCK].is_nan());
    }
}
