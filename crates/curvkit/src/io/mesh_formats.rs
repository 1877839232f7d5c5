//! Mesh formats: PLY, OBJ, STL, OFF, read into one [`MeshData`]; [`read_mesh`] dispatches on
//! the file extension.
//!
//! The format modules ([`ply`](super::ply), [`obj`](super::obj), [`stl`](super::stl),
//! [`off`](super::off)) document what each reader keeps. Polygons are fan-triangulated by every
//! reader and counted in [`MeshData::triangulated_polygons`]; STL corners are welded.
//! [`write_mesh`] writes a [`TriMesh`] as PLY or OFF.

use std::path::Path;

use crate::surface::mesh::TriMesh;
use crate::{Error, Result, ScalarField, Vec3};

use super::formats::{format_for, not_a};
use super::stl::WeldTolerance;
use super::vtk::read_bytes;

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
    /// [`Error::Empty`] when the file has no faces.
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

/// Writes `mesh` (vertices and triangles only), choosing the writer by extension through
/// [`FORMATS`](super::formats::FORMATS): `.ply` (binary little endian) or `.off` (ASCII).
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    match format_for(path)?.writers.mesh {
        Some(write) => write(path, mesh),
        None => Err(not_a(path, "mesh writer", |f| f.writers.mesh.is_some())),
    }
}

pub(super) fn write_ply_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    let data = super::ply::PlyData {
        positions: mesh.positions().to_vec(),
        faces: mesh.triangles().to_vec(),
        ..Default::default()
    };
    super::ply::write_ply(path, &data, super::ply::PlyFormat::BinaryLittleEndian)
}

pub(super) fn write_off_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    super::off::write_off(path, mesh.positions(), mesh.triangles())
}

/// Refuses a face that refers to a vertex beyond `vertices`: what every mesh writer checks
/// before it writes anything.
pub(super) fn check_face_indices(vertices: usize, faces: &[[u32; 3]]) -> Result<()> {
    match faces
        .iter()
        .position(|t| t.iter().any(|&v| v as usize >= vertices))
    {
        Some(f) => Err(Error::InvalidInput(format!(
            "face {f} refers to a vertex outside 0..{vertices}"
        ))),
        None => Ok(()),
    }
}

pub(super) fn write_obj_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    super::obj::write_obj(path, mesh.positions(), mesh.triangles())
}

pub(super) fn write_stl_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    super::stl::write_stl(path, mesh.positions(), mesh.triangles())
}

pub(super) fn read_ply_mesh(path: &Path, _: WeldTolerance) -> Result<MeshData> {
    parse_ply_mesh(&read_bytes(path)?)
}

pub(super) fn read_obj_mesh(path: &Path, _: WeldTolerance) -> Result<MeshData> {
    parse_obj_mesh(&read_bytes(path)?)
}

pub(super) fn read_off_mesh(path: &Path, _: WeldTolerance) -> Result<MeshData> {
    parse_off_mesh(&read_bytes(path)?)
}

pub(super) fn read_stl_mesh(path: &Path, weld: WeldTolerance) -> Result<MeshData> {
    parse_stl_mesh(&read_bytes(path)?, weld)
}

/// The mesh of PLY bytes, as [`read_mesh`] reads a `.ply` file.
pub fn parse_ply_mesh(bytes: &[u8]) -> Result<MeshData> {
    let d = super::ply::parse_ply(bytes)?;
    Ok(MeshData {
        positions: d.positions,
        faces: d.faces,
        normals: d.normals,
        vertex_properties: d.vertex_properties,
        triangulated_polygons: d.triangulated_polygons,
        stl_corners: 0,
    })
}

/// The mesh of OBJ bytes, as [`read_mesh`] reads an `.obj` file.
pub fn parse_obj_mesh(bytes: &[u8]) -> Result<MeshData> {
    let d = super::obj::parse_obj_bytes(bytes)?;
    Ok(MeshData {
        positions: d.positions,
        faces: d.faces,
        triangulated_polygons: d.triangulated_polygons,
        ..MeshData::default()
    })
}

/// The mesh of OFF bytes, as [`read_mesh`] reads an `.off` file.
pub fn parse_off_mesh(bytes: &[u8]) -> Result<MeshData> {
    let d = super::off::parse_off_bytes(bytes)?;
    Ok(MeshData {
        positions: d.positions,
        faces: d.faces,
        triangulated_polygons: d.triangulated_polygons,
        ..MeshData::default()
    })
}

/// The mesh of STL bytes, corners welded with `weld`, as [`read_mesh`] reads an `.stl` file.
pub fn parse_stl_mesh(bytes: &[u8], weld: WeldTolerance) -> Result<MeshData> {
    let d = super::stl::parse_stl(bytes, weld)?;
    Ok(MeshData {
        positions: d.positions,
        faces: d.faces,
        stl_corners: d.corners,
        ..MeshData::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::FeatureShape;

    #[test]
    fn written_meshes_read_back_and_other_formats_are_refused() {
        let dir = std::env::temp_dir().join(format!("curvkit-write-mesh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mesh = FeatureShape::trench(0.6, 0.4, 1.0)
            .unwrap()
            .mesh(0.2)
            .unwrap();
        for name in ["t.ply", "t.OFF"] {
            let path = dir.join(name);
            write_mesh(&path, &mesh).unwrap();
            let back = read_mesh(&path, WeldTolerance::default()).unwrap();
            assert_eq!(back.positions, mesh.positions(), "{name}");
            assert_eq!(back.faces, mesh.triangles(), "{name}");
        }
        for name in ["t.vti", "t.xyz", "t.dae"] {
            let e = write_mesh(&dir.join(name), &mesh).unwrap_err();
            assert!(matches!(e, crate::Error::Unsupported(_)), "{name}: {e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
