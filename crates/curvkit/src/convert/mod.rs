//! Conversions between representations: level-set grids from analytic shapes, redistancing of
//! a level-set band.

mod dense_band;
mod redistance;
mod shape_level_set;

pub use dense_band::dense_band;
pub use redistance::redistance;
pub use shape_level_set::{
    ShapeGridParams, ShapeValues, dense_grid_from_curve, dense_grid_from_shape,
    sparse_grid_from_curve, sparse_grid_from_shape,
};
