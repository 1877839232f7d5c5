//! Conversions between representations: level-set grids from analytic shapes and from triangle
//! meshes, reinitialization and redistancing of a level-set band, level set → triangle mesh
//! (marching cubes) and → polylines (marching squares), level set and mesh → oriented point
//! samples (docs/conversions.md).

mod cube_table;
mod dense_band;
mod marching_cubes;
mod marching_squares;
mod mesh_level_set;
mod redistance;
mod reinit;
mod shape_level_set;
mod surface_points;

pub use dense_band::dense_band;
pub use marching_cubes::{
    EdgeVertex, IsoSurface, MarchingCubesParams, VertexSource, VertexValues, marching_cubes,
    marching_cubes_with,
};
pub use marching_squares::{Polyline, Polylines, marching_squares};
pub use mesh_level_set::{
    MAX_CANDIDATE_POINTS, MAX_TILE_ENTRIES, MeshDistance, MeshLevelSet, MeshLevelSetParams,
    MeshLevelSetReport, SignMethod, SignPolicy, distances_to_mesh, mesh_to_level_set,
    signed_distances_to_mesh,
};
pub use redistance::redistance;
pub use reinit::{
    EikonalError, ReinitMethod, ReinitOrder, ReinitParams, ReinitReport, eikonal_error,
    reinitialize,
};
pub use shape_level_set::{
    ShapeGridParams, ShapeValues, dense_grid_from_curve, dense_grid_from_shape,
    sparse_grid_from_curve, sparse_grid_from_shape,
};
pub use surface_points::{SOURCE_VERTEX, level_set_points, mesh_points};
