#![warn(missing_docs)]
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
//!
//! ## A worked example
//! The same sphere of radius 2 as a level set, a mesh and a point cloud; every estimator returns
//! a [`CurvatureField`] with H ≈ 1/2, and its [`SampleAdjacency`] says how the samples connect.
//!
//! ```
//! use curvkit::convert::{ShapeGridParams, sparse_grid_from_shape};
//! use curvkit::curvature::{level_set, mesh, point_cloud};
//! use curvkit::shapes::{self, Sphere, sample};
//! use curvkit::surface::point_cloud::PointCloud;
//! use curvkit::{NoProgress, Vec3};
//!
//! let sphere = Sphere::new(Vec3::zeros(), 2.0)?;
//! let grid = sparse_grid_from_shape(&sphere, 0.1, &ShapeGridParams::default())?;
//! let from_grid = level_set::estimate(&grid, &Default::default(), &NoProgress)?;
//! let triangles = shapes::mesh::icosphere(Vec3::zeros(), 2.0, 16)?;
//! let from_mesh = mesh::estimate(&triangles, &Default::default(), &NoProgress)?;
//! let cloud = PointCloud::from_points(&sample::uniform(&sphere, 4000))?;
//! let from_points = point_cloud::estimate(&cloud, &Default::default(), &NoProgress)?;
//!
//! for field in [&from_grid, &from_mesh, &from_points] {
//!     let valid: Vec<f64> = (0..field.len())
//!         .filter(|&i| field.quality[i].is_valid())
//!         .map(|i| field.mean[i])
//!         .collect();
//!     let mean_h = valid.iter().sum::<f64>() / valid.len() as f64;
//!     assert!((mean_h - 0.5).abs() < 0.01, "{}: {mean_h}", field.method);
//!     let graph = field.adjacency.graph(field.len()).expect("every estimator sets it");
//!     assert!(graph.edge_count() > field.len());
//! }
//! # Ok::<(), curvkit::Error>(())
//! ```

pub mod adjacency;
pub mod classify;
pub mod convert;
pub mod curvature;
pub mod detect;
pub mod error;
pub mod field;
#[doc(hidden)]
pub mod fuzzing;
pub mod io;
mod parts;
pub mod progress;
pub mod regions;
mod scale;
pub mod shapes;
pub mod spatial;
pub mod surface;
pub mod validate;

pub use adjacency::{GridFrame, GridSamples, SampleAdjacency, SampleGraph};
pub use error::{Error, Result};
pub use field::{
    CurvatureField, FieldLayout, Parts, PrincipalDirections, Quality, Rows, Sample, ScalarField,
};
pub use progress::{NoProgress, Progress};

/// A point or vector in 3D world coordinates.
pub type Vec3 = nalgebra::Vector3<f64>;
/// A point or vector in 2D world coordinates.
pub type Vec2 = nalgebra::Vector2<f64>;
