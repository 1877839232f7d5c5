//! Conversions between representations: level-set grids from analytic shapes, redistancing and
//! reinitialization of a level-set band.

mod redistance;
mod reinit;
mod shape_level_set;

pub use redistance::redistance;
pub use reinit::{
    EikonalError, ReinitMethod, ReinitOrder, ReinitParams, ReinitReport, eikonal_error,
    reinitialize,
};
pub use shape_level_set::{
    ShapeGridParams, ShapeValues, dense_grid_from_curve, dense_grid_from_shape,
    sparse_grid_from_curve, sparse_grid_from_shape,
};
