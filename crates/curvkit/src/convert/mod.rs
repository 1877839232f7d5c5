//! Conversions between representations: level-set grids from analytic shapes and from triangle
//! meshes, redistancing of a level-set band.

mod mesh_level_set;
mod redistance;
mod shape_level_set;

pub use mesh_level_set::{
    MAX_CANDIDATE_POINTS, MAX_TILE_ENTRIES, MeshDistance, MeshLevelSet, MeshLevelSetParams,
    MeshLevelSetReport, SignMethod, SignPolicy, distances_to_mesh, mesh_to_level_set,
    signed_distances_to_mesh,
};
pub use redistance::redistance;
pub use shape_level_set::{
    ShapeGridParams, ShapeValues, dense_grid_from_curve, dense_grid_from_shape,
    sparse_grid_from_curve, sparse_grid_from_shape,
};
