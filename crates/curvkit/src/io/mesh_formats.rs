//! Mesh formats: PLY, OBJ, STL, OFF, read into one [`MeshData`]; [`read_mesh`] dispatches on
//! the file extension.
//!
//! The format modules ([`ply`](super::ply), [`obj`](super::obj), [`stl`](super::stl),
//! [`off`](super::off)) document what each reader keeps. Polygons are fan-triangulated by every
//! reader and counted in [`MeshData::triangulated_polygons`]; STL corners are welded.

use std::path::Path;

use crate::surface::mesh::TriMesh;
use crate::{Result, ScalarField, Vec3};

use super::formats::{format_for, not_a};
use super::stl::WeldTolerance;

/// Vertices, triangles and what else a mesh file carried.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshData {
    /// Vertex positions, world units.
    pub positions: Vec<Vec3>,
    /// Triangles over vertex indices, counter-clockwise seen from outside as the file has them.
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
    /// [`Error::Empty`](crate::Error::Empty) when the file has no faces.
    pub fn into_mesh(self) -> Result<TriMesh> {
        TriMesh::new(self.positions, self.faces)
    }
}

/// Reads a mesh file, choosing the reader by extension through
/// [`FORMATS`](super::formats::FORMATS) (`.ply`, `.obj`, `.stl`, `.off`). STL corners are welded
/// with `weld` (see [`WeldTolerance`]; ignored for the other formats).
pub fn read_mesh(path: &Path, weld: WeldTolerance) -> Result<MeshData> {
    match format_for(path)?.reader.and_then(|r| r.mesh()) {
        Some(read) => read(path, weld),
        None => Err(not_a(path, "mesh", |f| {
            f.reader.and_then(|r| r.mesh()).is_some()
        })),
    }
}

pub(super) fn read_ply_mesh(path: &Path, _: WeldTolerance) -> Result<MeshData> {
    let d = super::ply::read_ply(path)?;
    Ok(MeshData {
        positions: d.positions,
        faces: d.faces,
        normals: d.normals,
        vertex_properties: d.vertex_properties,
        triangulated_polygons: d.triangulated_polygons,
        stl_corners: 0,
    })
}

pub(super) fn read_obj_mesh(path: &Path, _: WeldTolerance) -> Result<MeshData> {
    let d = super::obj::read_obj(path)?;
    Ok(MeshData {
        positions: d.positions,
        faces: d.faces,
        triangulated_polygons: d.triangulated_polygons,
        ..MeshData::default()
    })
}

pub(super) fn read_off_mesh(path: &Path, _: WeldTolerance) -> Result<MeshData> {
    let d = super::off::read_off(path)?;
    Ok(MeshData {
        positions: d.positions,
        faces: d.faces,
        triangulated_polygons: d.triangulated_polygons,
        ..MeshData::default()
    })
}

pub(super) fn read_stl_mesh(path: &Path, weld: WeldTolerance) -> Result<MeshData> {
    let d = super::stl::read_stl(path, weld)?;
    Ok(MeshData {
        positions: d.positions,
        faces: d.faces,
        stl_corners: d.corners,
        ..MeshData::default()
    })
}
