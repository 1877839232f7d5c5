//! File formats. Nothing outside this module knows about files.
//!
//! Which extension means which format, and what each format reads and writes, is the one table
//! [`FORMATS`]; look a path up with [`format_for`].

pub mod atomic;
pub mod e57;
pub mod formats;
pub mod las;
pub mod level_set_formats;
pub mod lvst;
pub mod mesh_formats;
pub mod npy;
pub mod obj;
pub mod off;
pub mod pcd;
pub mod ply;
pub mod point_formats;
pub mod regions;
pub mod stl;
mod text;
pub mod vdb;
pub mod vtk;
pub mod vtk_band;
pub mod vtk_inputs;

pub use formats::{
    FORMATS, Format, Reader, Representation, UnknownFormat, Writers, extension, extension_list,
    extensions, format_for,
};
pub use level_set_formats::{
    LevelSetGrid, LevelSetReadOptions, LevelSetWriteOptions, SparseLevelSet, SurfaceGrid,
    read_level_set, read_level_set_surface, read_level_set_surface_as, write_level_set,
};
pub use mesh_formats::write_mesh;
