//! File formats. Nothing outside this module knows about files.

pub mod mesh_formats;
pub mod npy;
pub mod point_formats;
pub mod vtk;
