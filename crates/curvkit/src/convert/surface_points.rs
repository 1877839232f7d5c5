//! Oriented point samples of a surface: level-set grid points projected onto φ = 0, and mesh
//! vertices with their normals (docs/conversions.md).

use nalgebra::SVector;
use rayon::prelude::*;

use crate::surface::level_set::{BLOCK, Block, Grid, STRIDE, SparseGrid, TILE, tile_len};
use crate::surface::mesh::TriMesh;
use crate::surface::point_cloud::PointCloud;
use crate::{Error, Result};

/// Name of the [`mesh_points`] field holding each point's vertex number in the mesh.
pub const SOURCE_VERTEX: &str = "SourceVertex";

/// The surface of a sparse level set as oriented points, 2D or 3D: every active grid point with
/// an active axis neighbour of the other sign (the two rows of points around the zero crossing)
/// moved onto φ = 0 by one Newton step of the closest-point map `x = p − φ ∇φ / |∇φ|²`
/// (Osher and Fedkiw 2003, ch. 2), ∇φ by central differences at the grid point, with the
/// outward normal `∇φ / |∇φ|`. On a signed distance the step is exact up to the gradient's
/// O(Δx²κ²) error, so points land within ~Δx³κ² of the surface. Points whose gradient is
/// zero or lacks a neighbour on both sides of an axis are left out.
///
/// Errors: no grid point next to a sign change ([`Error::Empty`]).
pub fn level_set_points<const D: usize>(grid: &SparseGrid<D>) -> Result<PointCloud> {
    let per_tile: Vec<(Vec<f64>, Vec<f64>)> = (0..grid.tile_count())
        .into_par_iter()
        .map_init(
            || Box::new([0.0; BLOCK * BLOCK * BLOCK]),
            |block, tile| {
                grid.gather(tile, block);
                tile_points(grid, tile, block)
            },
        )
        .collect();
    let (mut positions, mut normals) = (Vec::new(), Vec::new());
    for (p, n) in per_tile {
        positions.extend(p);
        normals.extend(n);
    }
    if positions.is_empty() {
        return Err(Error::Empty(
            "no active grid point has a neighbour across the zero level".into(),
        ));
    }
    PointCloud::from_flat(D as u8, positions)?.with_normals_flat(normals)
}

/// The projected points and normals of one tile, flat.
fn tile_points<const D: usize>(
    grid: &SparseGrid<D>,
    tile: usize,
    block: &Block,
) -> (Vec<f64>, Vec<f64>) {
    let (mut positions, mut normals) = (Vec::new(), Vec::new());
    let origin = grid.tile_origin(tile);
    let spacing = grid.spacing();
    for l in 0..tile_len(D) {
        let local = [l % TILE, (l / TILE) % TILE, l / (TILE * TILE)];
        let c = crate::surface::level_set::block_index::<D>(local);
        let phi = block[c];
        if phi.is_nan() {
            continue;
        }
        let Some(gradient) = surface_gradient::<D>(block, c, spacing) else {
            continue;
        };
        let index: [i64; D] = std::array::from_fn(|a| origin[a] + local[a] as i64);
        let point: SVector<f64, D> = grid.world(index);
        let norm2 = gradient.norm_squared();
        let projected = point - gradient * (phi / norm2);
        let normal = gradient / norm2.sqrt();
        positions.extend(projected.iter());
        normals.extend(normal.iter());
    }
    (positions, normals)
}

/// ∇φ at block entry `c` when an axis neighbour has the other sign (the point is next to the
/// surface), by central differences (one-sided where one neighbour is missing); `None` when
/// the point is not next to the surface, an axis has neither neighbour, or ∇φ is zero.
fn surface_gradient<const D: usize>(
    block: &Block,
    c: usize,
    spacing: f64,
) -> Option<SVector<f64, D>> {
    let phi = block[c];
    let mut crosses = false;
    let mut gradient = SVector::<f64, D>::zeros();
    for a in 0..D {
        let (minus, plus) = (block[c - STRIDE[a]], block[c + STRIDE[a]]);
        crosses |= (!minus.is_nan() && (minus < 0.0) != (phi < 0.0))
            || (!plus.is_nan() && (plus < 0.0) != (phi < 0.0));
        gradient[a] = match (minus.is_nan(), plus.is_nan()) {
            (false, false) => (plus - minus) / (2.0 * spacing),
            (true, false) => (plus - phi) / spacing,
            (false, true) => (phi - minus) / spacing,
            (true, true) => return None,
        };
    }
    let norm2 = gradient.norm_squared();
    (crosses && norm2 > 0.0 && norm2.is_finite()).then_some(gradient)
}

/// The vertices of a mesh as oriented points: each vertex with its angle-weighted normal
/// (Thürmer and Wüthrich 1998), the normal the mesh estimators use. Vertices without a
/// defined normal (isolated, or whose faces cancel or have zero area) are left out; field
/// [`SOURCE_VERTEX`] holds each point's vertex number.
///
/// Errors: no vertex has a normal ([`Error::Empty`]).
pub fn mesh_points(mesh: &TriMesh) -> Result<PointCloud> {
    let kept: Vec<(usize, crate::Vec3)> = (0..mesh.vertex_count())
        .into_par_iter()
        .filter_map(|v| crate::curvature::mesh::vertex_normal(mesh, v).map(|n| (v, n)))
        .collect();
    if kept.is_empty() {
        return Err(Error::Empty("no mesh vertex has a defined normal".into()));
    }
    let positions = mesh.positions();
    let points: Vec<crate::Vec3> = kept.iter().map(|&(v, _)| positions[v]).collect();
    let normals: Vec<crate::Vec3> = kept.iter().map(|&(_, n)| n).collect();
    let source = kept.iter().map(|&(v, _)| v as f64).collect();
    PointCloud::from_points(&points)?
        .with_normals(&normals)?
        .with_field(SOURCE_VERTEX, source)
}
