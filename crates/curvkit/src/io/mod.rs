//! File formats. Nothing outside this module knows about files.

pub mod mesh_formats;
pub mod npy;
pub mod obj;
pub mod off;
pub mod ply;
pub mod point_formats;
pub mod stl;
mod text;
pub mod vtk;
