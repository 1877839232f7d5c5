//! VTK surfaces and point sets (`.vtp`, `.vtu`, legacy `.vtk` POLYDATA and UNSTRUCTURED_GRID) as
//! curvkit's meshes and point clouds, and legacy STRUCTURED_POINTS as level-set grids: the
//! readers the format table ([`FORMATS`](super::formats::FORMATS)) lists for those extensions.
//!
//! A VTK file's point data is kept: the normals array (the one `<PointData Normals=…>` marks,
//! else a 3-component `Normals`) as normals, every other array as per-point fields, one per
//! component (`Name` for scalars, `Name_0`, `Name_1`, … for vectors), since curvkit's fields
//! are scalars. Like PLY, a file is read as a mesh unless the caller asks for its points
//! (`--points` on the command line); a file without polygons says so.

use std::path::Path;

use super::level_set_formats::{LevelSetGrid, LevelSetReadOptions, grid_from_image};
use super::mesh_formats::MeshData;
use super::stl::WeldTolerance;
use super::vtk::{self, DataArray, LegacyVtk, PolyData};
use crate::surface::point_cloud::PointCloud;
use crate::{Error, Progress, Result, ScalarField, Vec3};

pub(super) fn read_vtp_mesh(path: &Path, _: WeldTolerance) -> Result<MeshData> {
    mesh_from_poly(vtk::read_poly_data(path)?, "vtp")
}

pub(super) fn read_vtu_mesh(path: &Path, _: WeldTolerance) -> Result<MeshData> {
    mesh_from_poly(vtk::read_unstructured_grid(path)?, "vtu")
}

pub(super) fn read_vtp_points(path: &Path, _: &dyn Progress) -> Result<PointCloud> {
    cloud_from_poly(vtk::read_poly_data(path)?, "vtp")
}

pub(super) fn read_vtu_points(path: &Path, _: &dyn Progress) -> Result<PointCloud> {
    cloud_from_poly(vtk::read_unstructured_grid(path)?, "vtu")
}

pub(super) fn read_legacy_mesh(path: &Path, _: WeldTolerance) -> Result<MeshData> {
    mesh_from_poly(legacy_poly(vtk::read_legacy_vtk(path)?)?, "vtk")
}

pub(super) fn read_legacy_points(path: &Path, _: &dyn Progress) -> Result<PointCloud> {
    cloud_from_poly(legacy_poly(vtk::read_legacy_vtk(path)?)?, "vtk")
}

pub(super) fn read_legacy_grid(path: &Path, options: &LevelSetReadOptions) -> Result<LevelSetGrid> {
    legacy_grid(vtk::read_legacy_vtk(path)?, options)
}

/// The mesh of legacy `.vtk` bytes (POLYDATA, UNSTRUCTURED_GRID).
pub fn parse_legacy_mesh(bytes: &[u8]) -> Result<MeshData> {
    mesh_from_poly(legacy_poly(vtk::parse_legacy_vtk(bytes)?)?, "vtk")
}

/// The point cloud of legacy `.vtk` bytes (POLYDATA, UNSTRUCTURED_GRID).
pub fn parse_legacy_points(bytes: &[u8]) -> Result<PointCloud> {
    cloud_from_poly(legacy_poly(vtk::parse_legacy_vtk(bytes)?)?, "vtk")
}

/// The level-set grid of legacy `.vtk` bytes (STRUCTURED_POINTS), read as a `.vti` would be.
pub fn parse_legacy_grid(bytes: &[u8], options: &LevelSetReadOptions) -> Result<LevelSetGrid> {
    legacy_grid(vtk::parse_legacy_vtk(bytes)?, options)
}

/// Whether the legacy `.vtk` file at `path` holds a grid (`DATASET STRUCTURED_POINTS`) rather
/// than points and cells, from its first lines only: a legacy file's extension does not say
/// which, and a caller choosing between the level-set and the mesh readers needs to know before
/// reading. `false` for anything unreadable, which the chosen reader then reports.
pub fn legacy_holds_grid(path: &Path) -> bool {
    use std::io::Read;
    let mut head = Vec::new();
    let read = std::fs::File::open(path).and_then(|f| f.take(4096).read_to_end(&mut head));
    read.is_ok() && vtk::legacy_dataset(&head).is_some_and(|d| d == "STRUCTURED_POINTS")
}

fn legacy_poly(file: LegacyVtk) -> Result<PolyData> {
    match file {
        LegacyVtk::Poly(poly) => Ok(poly),
        LegacyVtk::Image(_) => Err(Error::InvalidInput(
            "the .vtk file holds STRUCTURED_POINTS, a level-set grid, not a mesh or points".into(),
        )),
    }
}

fn legacy_grid(file: LegacyVtk, options: &LevelSetReadOptions) -> Result<LevelSetGrid> {
    match file {
        LegacyVtk::Image(image) => grid_from_image(image, options),
        LegacyVtk::Poly(_) => Err(Error::InvalidInput(
            "the .vtk file holds points and cells, not a grid (STRUCTURED_POINTS)".into(),
        )),
    }
}

/// The mesh of `.vtp` bytes, as [`read_mesh`](super::mesh_formats::read_mesh) reads a file.
pub fn parse_vtp_mesh(bytes: &[u8]) -> Result<MeshData> {
    mesh_from_poly(vtk::parse_poly_data(bytes)?, "vtp")
}

/// The mesh of `.vtu` bytes, as [`read_mesh`](super::mesh_formats::read_mesh) reads a file.
pub fn parse_vtu_mesh(bytes: &[u8]) -> Result<MeshData> {
    mesh_from_poly(vtk::parse_unstructured_grid(bytes)?, "vtu")
}

/// The point cloud of `.vtp` bytes, as
/// [`read_point_cloud`](super::point_formats::read_point_cloud) reads a file.
pub fn parse_vtp_points(bytes: &[u8]) -> Result<PointCloud> {
    cloud_from_poly(vtk::parse_poly_data(bytes)?, "vtp")
}

/// The point cloud of `.vtu` bytes, as
/// [`read_point_cloud`](super::point_formats::read_point_cloud) reads a file.
pub fn parse_vtu_points(bytes: &[u8]) -> Result<PointCloud> {
    cloud_from_poly(vtk::parse_unstructured_grid(bytes)?, "vtu")
}

/// A mesh of the file's triangles; a file of points only is an [`Error::Empty`] that says how
/// to read it instead.
pub(super) fn mesh_from_poly(poly: PolyData, format: &str) -> Result<MeshData> {
    if poly.triangles.is_empty() {
        return Err(Error::Empty(format!(
            "the .{format} file has no polygons ({} points, {} vertex cells): read it as a point \
             cloud (--points)",
            poly.points.len(),
            poly.vertex_count
        )));
    }
    let normals = poly.normals().map(DataArray::vectors);
    let vertex_properties = fields(&poly)?;
    Ok(MeshData {
        positions: poly.points,
        faces: poly.triangles,
        normals,
        vertex_properties,
        triangulated_polygons: poly.triangulated_polygons,
        stl_corners: 0,
    })
}

/// Every point of the file, with its normals (unless one is `0 0 0`, "unknown", as for PLY) and
/// fields.
pub(super) fn cloud_from_poly(poly: PolyData, format: &str) -> Result<PointCloud> {
    if poly.points.is_empty() {
        return Err(Error::Empty(format!("the .{format} file has no points")));
    }
    let mut cloud = PointCloud::from_points(&poly.points)?;
    if let Some(n) = poly.normals().map(DataArray::vectors) {
        if !n.contains(&Vec3::zeros()) {
            cloud = cloud.with_normals(&n)?;
        }
    }
    for f in fields(&poly)? {
        cloud = cloud.with_field(f.name, f.values)?;
    }
    Ok(cloud)
}

/// The point data other than the normals, one field per component.
fn fields(poly: &PolyData) -> Result<Vec<ScalarField>> {
    let normals = poly.normals().map(|a| a.name.as_str());
    let mut out = Vec::new();
    for array in poly
        .point_data
        .iter()
        .filter(|a| Some(a.name.as_str()) != normals)
    {
        out.extend(components(array));
    }
    let mut seen = std::collections::HashSet::new();
    match out.iter().find(|f| !seen.insert(f.name.as_str())) {
        Some(twice) => Err(Error::InvalidInput(format!(
            "point data `{}` is in the file twice",
            twice.name
        ))),
        None => Ok(out),
    }
}

/// An array as scalar fields: itself when it has one component, else one per component.
pub(super) fn components(array: &DataArray) -> Vec<ScalarField> {
    let c = array.components;
    if c == 1 {
        return vec![ScalarField {
            name: array.name.clone(),
            values: array.values.clone(),
        }];
    }
    (0..c)
        .map(|k| ScalarField {
            name: format!("{}_{k}", array.name),
            values: array.values.iter().skip(k).step_by(c).copied().collect(),
        })
        .collect()
}
