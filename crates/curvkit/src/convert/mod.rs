//! Conversions between representations: level-set grids from analytic shapes, redistancing of
//! a level-set band, level set → triangle mesh (marching cubes) and → polylines (marching
//! squares), level set and mesh → oriented point samples (docs/conversions.md).

mod cube_table;
mod marching_cubes;
mod marching_squares;
mod redistance;
mod shape_level_set;
mod surface_points;

pub use marching_cubes::{
    EdgeVertex, IsoSurface, MarchingCubesParams, VertexSource, VertexValues, marching_cubes,
    marching_cubes_with,
};
pub use marching_squares::{Polyline, Polylines, marching_squares};
pub use redistance::redistance;
pub use shape_level_set::{
    ShapeGridParams, ShapeValues, dense_grid_from_curve, dense_grid_from_shape,
    sparse_grid_from_curve, sparse_grid_from_shape,
};
pub use surface_points::{SOURCE_VERTEX, level_set_points, mesh_points};
