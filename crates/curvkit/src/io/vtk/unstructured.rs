//! VTK XML UnstructuredGrid (`.vtu`): refinement boxes written (one hexahedron, a quad in 2D,
//! per box, in world coordinates, with the box's numbers as cell data); surfaces and point sets
//! read (VTK's XML file format:
//! <https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html#xml-file-formats>).

use std::path::Path;

use super::VtkWriteOptions;
use super::cells::{self, Surface};
use super::data::Values;
use super::file::{VtkFile, Writer, read_bytes};
use super::poly::{PolyData, arrays, connectivity, count, points_and_data, single_piece};
use crate::regions::Regions;
use crate::{Error, Result};

const FORMAT: &str = "vtu";

/// VTK's cell type of a hexahedron.
const VTK_HEXAHEDRON: u8 = 12;
/// VTK's cell type of a quadrilateral.
const VTK_QUAD: u8 = 9;

/// Cell-data names of [`write_boxes_vtu`], in the order it writes them.
#[allow(missing_docs, reason = "each constant is the cell-data name it spells")]
pub mod box_names {
    pub const BOX_ID: &str = "BoxId";
    pub const LEVEL: &str = "Level";
    pub const EFFICIENCY: &str = "Efficiency";
    pub const TAGGED_CELLS: &str = "TaggedCells";
    pub const CLUSTER_EFFICIENCY: &str = "ClusterEfficiency";
    pub const REGION_COUNT: &str = "RegionCount";
}

/// The `.vtu` bytes of the refinement boxes of `regions`.
pub fn boxes_vtu(regions: &Regions, options: &VtkWriteOptions) -> Result<Vec<u8>> {
    let boxes = &regions.boxes;
    let flat = regions.index_space.dimension == 2;
    let corners = if flat { 4 } else { 8 };
    let mut points = Vec::with_capacity(boxes.len() * corners * 3);
    for b in boxes {
        let (lo, hi) = (b.world_lower, b.world_upper);
        let z_layers: &[f64] = if flat { &[lo[2]] } else { &[lo[2], hi[2]] };
        // VTK's corner order: counter-clockwise around the bottom face, then the top face
        for &z in z_layers {
            for (x, y) in [
                (lo[0], lo[1]),
                (hi[0], lo[1]),
                (hi[0], hi[1]),
                (lo[0], hi[1]),
            ] {
                points.extend_from_slice(&[x, y, z]);
            }
        }
    }
    let n = boxes.len();
    let comment = format!(
        "written by curvkit: {n} refinement boxes on level 1 (ratio {}); cell data {} (the \
         levels the box's regions ask for), {} (tagged base cells / box volume in base cells), \
         {}, {}, {}",
        regions.index_space.ratio,
        box_names::LEVEL,
        box_names::EFFICIENCY,
        box_names::TAGGED_CELLS,
        box_names::CLUSTER_EFFICIENCY,
        box_names::REGION_COUNT
    );
    let mut w = Writer::new("UnstructuredGrid", options, &comment);
    w.xml.push_str(&format!(
        "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{n}\">\n      \
         <CellData Scalars=\"{}\">\n",
        n * corners,
        box_names::LEVEL
    ));
    let u32s = |f: &dyn Fn(usize) -> u32| Values::U32((0..n).map(f).collect());
    w.array(
        "DataArray",
        8,
        box_names::BOX_ID,
        1,
        &u32s(&|i| boxes[i].id),
        "",
    )?;
    w.array(
        "DataArray",
        8,
        box_names::LEVEL,
        1,
        &u32s(&|i| boxes[i].level),
        "",
    )?;
    let efficiency: Vec<f64> = boxes.iter().map(|b| b.efficiency).collect();
    let values = w.floats(box_names::EFFICIENCY, &efficiency)?;
    w.array("DataArray", 8, box_names::EFFICIENCY, 1, &values, "")?;
    let tagged = Values::I64(boxes.iter().map(|b| b.tagged_cells as i64).collect());
    w.array("DataArray", 8, box_names::TAGGED_CELLS, 1, &tagged, "")?;
    let cluster: Vec<f64> = boxes.iter().map(|b| b.cluster_efficiency).collect();
    let values = w.floats(box_names::CLUSTER_EFFICIENCY, &cluster)?;
    w.array(
        "DataArray",
        8,
        box_names::CLUSTER_EFFICIENCY,
        1,
        &values,
        "",
    )?;
    let counts = u32s(&|i| boxes[i].regions.len() as u32);
    w.array("DataArray", 8, box_names::REGION_COUNT, 1, &counts, "")?;
    w.xml.push_str("      </CellData>\n      <Points>\n");
    let values = w.floats("Points", &points)?;
    w.array("DataArray", 8, "Points", 3, &values, "")?;
    w.xml.push_str("      </Points>\n      <Cells>\n");
    let connectivity = Values::steps(0, 1, n * corners);
    w.array("DataArray", 8, "connectivity", 1, &connectivity, "")?;
    let corners = corners as u64;
    let offsets = Values::steps(corners, corners, n);
    w.array("DataArray", 8, "offsets", 1, &offsets, "")?;
    let kind = if flat { VTK_QUAD } else { VTK_HEXAHEDRON };
    w.array("DataArray", 8, "types", 1, &Values::U8(vec![kind; n]), "")?;
    w.xml
        .push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n");
    Ok(w.into_bytes())
}

/// Writes the refinement boxes of `regions` as a `.vtu` file ParaView opens as is: one
/// hexahedron (VTK_HEXAHEDRON = 12; a quad, VTK_QUAD = 9, in 2D) per box spanning its world
/// corners, with cell data `BoxId`, `Level` (the refinement levels its regions ask for),
/// `Efficiency` (base level), `TaggedCells` (base level), `ClusterEfficiency` and `RegionCount`
/// ([`box_names`]). The file is written to a temporary sibling and renamed into place.
pub fn write_boxes_vtu(path: &Path, regions: &Regions, options: &VtkWriteOptions) -> Result<()> {
    let bytes = boxes_vtu(regions, options)?;
    crate::io::atomic::write_atomically(path, &bytes)
}

/// Reads a `.vtu` file's points, point and cell data and surface cells, as
/// [`parse_unstructured_grid`] does.
pub fn read_unstructured_grid(path: &Path) -> Result<PolyData> {
    parse_unstructured_grid(&read_bytes(path)?)
}

/// Parses the bytes of a `.vtu` file into the [`PolyData`] a `.vtp` would hold: vertex cells
/// counted, triangles, polygons, quads, pixels and strips triangulated. Any other cell (lines,
/// tetrahedra, hexahedra, quadratic cells) is refused naming its type, since a volume mesh's
/// curvature is not that of its boundary and picking out the surface cells would silently drop
/// the rest.
pub fn parse_unstructured_grid(bytes: &[u8]) -> Result<PolyData> {
    let file = VtkFile::parse(bytes, FORMAT, "UnstructuredGrid")?;
    let dataset = file.dataset("UnstructuredGrid")?;
    let piece = single_piece(dataset)?;
    let n = count(piece, "NumberOfPoints", FORMAT)?;
    let cell_count = count(piece, "NumberOfCells", FORMAT)?;
    let (points, point_data, active_normals) = points_and_data(&file, dataset, piece, n)?;
    let mut surface = Surface::new(n, FORMAT);
    if let Some(group) = piece.child("Cells") {
        let find = |name: &str| {
            group
                .children
                .iter()
                .find(|c| c.attribute("Name") == Some(name))
                .ok_or_else(|| Error::format(FORMAT, format!("<Cells> has no `{name}` array")))
        };
        let offsets = file.array(find("offsets")?, cell_count)?.values;
        let types = file.array(find("types")?, cell_count)?.values;
        let connectivity = connectivity(&file, find("connectivity")?, &offsets, "Cells")?;
        cells::for_each_cell(&connectivity, &offsets, FORMAT, |cell, corners| {
            let kind = types[cell];
            if !(0.0..=255.0).contains(&kind) || kind.fract() != 0.0 {
                return Err(Error::format(
                    FORMAT,
                    format!("cell type {kind} is not VTK's"),
                ));
            }
            surface.add(kind as u8, corners)
        })?;
    } else if cell_count > 0 {
        return Err(Error::format(
            FORMAT,
            format!("NumberOfCells=\"{cell_count}\" but the piece has no <Cells>"),
        ));
    }
    let cell_data = match piece.child("CellData") {
        Some(cd) => arrays(&file, cd, cell_count)?,
        None => Vec::new(),
    };
    Ok(PolyData::from_cells(
        points,
        point_data,
        active_normals,
        cell_data,
        surface,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vtu(cells: &str, types: &str, offsets: &str, count: usize) -> String {
        format!(
            "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"4\" \
             NumberOfCells=\"{count}\"><Points><DataArray type=\"Float32\" \
             NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0 0 0 1</DataArray>\
             </Points><Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\
             {cells}</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\
             {offsets}</DataArray><DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\
             {types}</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>"
        )
    }

    #[test]
    fn surface_cells_read_and_others_are_refused() {
        let quad_and_vertex = vtu("0 1 2 3 3", "9 1", "4 5", 2);
        let grid = parse_unstructured_grid(quad_and_vertex.as_bytes()).unwrap();
        assert_eq!(grid.triangles, [[0, 1, 2], [0, 2, 3]]);
        assert_eq!(grid.vertex_count, 1);
        let tetra = vtu("0 1 2 3", "10", "4", 1);
        let message = parse_unstructured_grid(tetra.as_bytes())
            .unwrap_err()
            .to_string();
        assert!(message.contains("tetrahedron"), "{message}");
        let lying = vtu("0 1 2", "5", "3", 1_000_000_000);
        let message = parse_unstructured_grid(lying.as_bytes())
            .unwrap_err()
            .to_string();
        assert!(message.contains("holds 1 values"), "{message}");
        let past = vtu("0 1 2", "5", "9", 1);
        assert!(parse_unstructured_grid(past.as_bytes()).is_err());
    }
}
