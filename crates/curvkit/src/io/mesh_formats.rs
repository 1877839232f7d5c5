//! Mesh formats by file extension: PLY, OBJ, STL, OFF, read into one [`MeshData`].
//!
//! The format modules ([`ply`](super::ply), [`obj`](super::obj), [`stl`](super::stl),
//! [`off`](super::off)) document what each reader keeps. Polygons are fan-triangulated by every
//! reader and counted in [`MeshData::triangulated_polygons`]; STL corners are welded.

use std::path::Path;

use crate::surface::mesh::TriMesh;
use crate::{Error, Result, ScalarField, Vec3};

use super::stl::WeldTolerance;

/// Vertices, triangles and what else a mesh file carried.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshData {
    pub positions: Vec<Vec3>,
    pub faces: Vec<[u32; 3]>,
    /// Vertex normals stored in the file (PLY only).
    pub normals: Option<Vec<Vec3>>,
    /// Extra scalar vertex properties (PLY only).
    pub vertex_properties: Vec<ScalarField>,
    /// Polygons with more than three corners that were fan-triangulated.
    pub triangulated_polygons: usize,
    /// STL: corners in the file before welding; 0 for other formats.
    pub stl_corners: usize,
}

impl MeshData {
    /// Builds the [`TriMesh`] (validating indices and coordinates). Fails with
    /// [`Error::Empty`] when the file has no faces.
    pub fn into_mesh(self) -> Result<TriMesh> {
        TriMesh::new(self.positions, self.faces)
    }
}

/// Mesh file formats curvkit reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    Ply,
    Obj,
    Stl,
    Off,
}

impl MeshFormat {
    /// The format for a path's extension (case-insensitive), if it is a mesh format.
    pub fn from_path(path: &Path) -> Option<MeshFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "ply" => MeshFormat::Ply,
            "obj" => MeshFormat::Obj,
            "stl" => MeshFormat::Stl,
            "off" => MeshFormat::Off,
            _ => return None,
        })
    }
}

/// Reads a mesh file, choosing the reader by extension (`.ply`, `.obj`, `.stl`, `.off`). STL
/// corners are welded with `weld` (see [`WeldTolerance`]; ignored for the other formats).
pub fn read_mesh(path: &Path, weld: WeldTolerance) -> Result<MeshData> {
    let format = MeshFormat::from_path(path).ok_or_else(|| {
        Error::Unsupported(format!(
            "{}: not a mesh file extension (expected .ply, .obj, .stl or .off)",
            path.display()
        ))
    })?;
    Ok(match format {
        MeshFormat::Ply => {
            let d = super::ply::read_ply(path)?;
            MeshData {
                positions: d.positions,
                faces: d.faces,
                normals: d.normals,
                vertex_properties: d.vertex_properties,
                triangulated_polygons: d.triangulated_polygons,
                stl_corners: 0,
            }
        }
        MeshFormat::Obj => {
            let d = super::obj::read_obj(path)?;
            MeshData {
                positions: d.positions,
                faces: d.faces,
                triangulated_polygons: d.triangulated_polygons,
                ..MeshData::default()
            }
        }
        MeshFormat::Off => {
            let d = super::off::read_off(path)?;
            MeshData {
                positions: d.positions,
                faces: d.faces,
                triangulated_polygons: d.triangulated_polygons,
                ..MeshData::default()
            }
        }
        MeshFormat::Stl => {
            let d = super::stl::read_stl(path, weld)?;
            MeshData {
                positions: d.positions,
                faces: d.faces,
                stl_corners: d.corners,
                ..MeshData::default()
            }
        }
    })
}
