//! # curvkit
//!
//! Curvature of discretized surfaces — point clouds, triangle meshes and level-set grids — and the
//! classification and refinement regions built on it.
//!
//! Three representations go in, one [`CurvatureField`] comes out, and everything downstream
//! (classification, feature flags, refinement regions, writers) works on that field alone.
//!
//! ## Conventions
//! - `H = (κ1 + κ2) / 2`, `K = κ1 κ2`, `κ1 ≥ κ2`; principal curvatures from H and K use
//!   `κ1,2 = H ± sqrt(max(H² − K, 0))` ([`curvature::principal_from_mean_gaussian`]).
//! - Normals point **outward**; on a sphere of radius R, `H = +1/R`, `K = 1/R²`.
//! - Level sets are negative inside the material and positive outside; `n = ∇φ/|∇φ|`.
//! - Curvatures are in inverse world units, areas in world units squared.
//! - A sample whose value cannot be trusted is never NaN: its [`Quality`] says why and its
//!   values are zero.

pub mod adjacency;
pub mod convert;
pub mod curvature;
pub mod error;
pub mod field;
pub mod io;
pub mod progress;
pub mod shapes;
pub mod spatial;
pub mod surface;

pub use adjacency::{SampleAdjacency, SampleGraph};
pub use error::{Error, Result};
pub use field::{
    CurvatureField, FieldLayout, Parts, PrincipalDirections, Quality, Rows, Sample, ScalarField,
};
pub use progress::{NoProgress, Progress};

/// A point or vector in 3D world coordinates.
pub type Vec3 = nalgebra::Vector3<f64>;
/// A point or vector in 2D world coordinates.
pub type Vec2 = nalgebra::Vector2<f64>;
