//! VTK XML PolyData (`.vtp`): curvature fields as points (or a triangle mesh) with point data
//! written; points, point and cell data, and surface cells read (VTK's XML file format:
//! <https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html#xml-file-formats>).

use std::path::Path;

use super::cells::{self, Surface};
use super::data::Values;
use super::file::{VtkFile, Writer, read_bytes};
use rayon::prelude::*;

use super::{DataArray, PointArrays, VtkWriteOptions};
use crate::io::text::excerpt;
use crate::{CurvatureField, Error, Quality, Result, Vec3};

const FORMAT: &str = "vtp";

/// Point-data names the writer uses, in the order it writes them (README.md's output names).
#[allow(
    missing_docs,
    reason = "each constant is the point-data name it spells"
)]
pub mod names {
    pub const MEAN: &str = "MeanCurvature";
    pub const GAUSSIAN: &str = "GaussianCurvature";
    pub const PRINCIPAL_1: &str = "PrincipalCurvature1";
    pub const PRINCIPAL_2: &str = "PrincipalCurvature2";
    pub const DIRECTION_1: &str = "PrincipalDirection1";
    pub const DIRECTION_2: &str = "PrincipalDirection2";
    pub const NORMALS: &str = "Normals";
    pub const QUALITY: &str = "Quality";
    pub const SAMPLE_POSITION: &str = "SamplePosition";
    /// Prefix of the field-data arrays that give each Quality bit's value (`Quality:boundary` = 1).
    pub const QUALITY_BIT_PREFIX: &str = "Quality:";
    /// Field-data array holding the estimator name, as the bytes of the string.
    pub const METHOD: &str = "CurvatureMethod";
    /// Field-data array (Float64, one 3-component tuple) holding the offset subtracted from
    /// the points and sample positions (`VtkWriteOptions::position_offset`); absent when zero.
    pub const POSITION_OFFSET: &str = "PositionOffset";
}

/// Writes `field` as a `.vtp` file: one point per sample at `field.positions`, every array of the
/// field as point data (names in [`names`]; every `extra` field under its own name), the Quality
/// bit values as field data and in a comment, and either one vertex cell per point (so ParaView
/// shows the points) or, when the samples are mesh vertices, the field's triangles
/// ([`SampleAdjacency::Triangles`](crate::SampleAdjacency::Triangles)).
pub fn write_poly_data(
    path: &Path,
    field: &CurvatureField,
    options: &VtkWriteOptions,
) -> Result<()> {
    let triangles = field.adjacency.triangles();
    write_points(path, field, triangles, options, Arrays::WithCurvature)
}

/// Writes `field` like [`write_poly_data`] but without the curvature arrays (MeanCurvature,
/// GaussianCurvature, principal curvatures and directions): for fields that hold only normals,
/// such as `curvkit normals`, whose curvature columns carry no values and would read as a flat
/// surface in ParaView.
pub fn write_normals_poly_data(
    path: &Path,
    field: &CurvatureField,
    options: &VtkWriteOptions,
) -> Result<()> {
    write_points(path, field, None, options, Arrays::NormalsOnly)
}

/// Which point-data arrays [`write_points`] writes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Arrays {
    WithCurvature,
    NormalsOnly,
}

fn write_points(
    path: &Path,
    field: &CurvatureField,
    triangles: Option<&[[u32; 3]]>,
    options: &VtkWriteOptions,
    arrays: Arrays,
) -> Result<()> {
    field.validate()?;
    let n = field.len();
    if let Some(tris) = triangles {
        let largest = tris.par_iter().flatten().copied().max().unwrap_or(0);
        if largest as usize >= n {
            return Err(Error::InvalidInput(format!(
                "triangle index {largest} is out of range for {n} points"
            )));
        }
    }
    let wanted = |a: PointArrays| options.arrays.contains(a);
    let bits: Vec<String> = Quality::NAMES
        .iter()
        .map(|(bit, name)| format!("{}={name}", bit.bits()))
        .collect();
    let (contents, invalid) = match arrays {
        Arrays::WithCurvature => ("", "zero curvature values"),
        Arrays::NormalsOnly => (", normals only", "a zero normal"),
    };
    let comment = format!(
        "written by curvkit ({}){contents}; Quality bit flags: {}; samples with an invalid bit \
         ({}) have {invalid}",
        field.method,
        bits.join(", "),
        Quality::INVALID.bits()
    );
    let mut w = Writer::new("PolyData", options, &comment);
    w.xml.push_str("  <PolyData>\n    <FieldData>\n");
    for (bit, name) in Quality::NAMES {
        let value = Values::U32(vec![bit.bits()]);
        let array_name = format!("{}{name}", names::QUALITY_BIT_PREFIX);
        w.array("Array", 6, &array_name, 1, &value, " NumberOfTuples=\"1\"")?;
    }
    for label in &field.labels {
        for &(value, class) in &label.classes {
            let array_name = format!("{}:{class}", label.name);
            let value = Values::U32(vec![value]);
            w.array("Array", 6, &array_name, 1, &value, " NumberOfTuples=\"1\"")?;
        }
    }
    let method: Vec<u32> = field.method.bytes().map(u32::from).collect();
    let tuples = format!(" NumberOfTuples=\"{}\"", method.len());
    w.array("Array", 6, names::METHOD, 1, &Values::U32(method), &tuples)?;
    let offset = options.position_offset;
    if offset != Vec3::zeros() {
        let value = [offset.x, offset.y, offset.z];
        let one = " NumberOfTuples=\"1\"";
        w.array(
            "Array",
            6,
            names::POSITION_OFFSET,
            3,
            &Values::F64(&value),
            one,
        )?;
    }
    let shifted = |points: &[Vec3]| -> Option<Vec<Vec3>> {
        (offset != Vec3::zeros()).then(|| points.par_iter().map(|p| p - offset).collect())
    };
    let (verts, polys) = match triangles {
        Some(t) => (0, t.len()),
        None => (n, 0),
    };
    w.xml.push_str(&format!(
        "    </FieldData>\n    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{verts}\" \
         NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{polys}\">\n"
    ));
    let curvature = arrays == Arrays::WithCurvature;
    let mut active = String::new();
    if curvature && wanted(PointArrays::MEAN) {
        active.push_str(&format!(" Scalars=\"{}\"", names::MEAN));
    }
    if wanted(PointArrays::NORMALS) {
        active.push_str(&format!(" Normals=\"{}\"", names::NORMALS));
    }
    w.xml.push_str(&format!("      <PointData{active}>\n"));
    if curvature {
        write_curvature_arrays(&mut w, field, options.arrays)?;
    }
    if wanted(PointArrays::NORMALS) {
        let values = w.vectors(names::NORMALS, &field.normals)?;
        w.array("DataArray", 8, names::NORMALS, 3, &values, "")?;
    }
    if wanted(PointArrays::QUALITY) {
        let quality = Values::Quality(&field.quality);
        w.array("DataArray", 8, names::QUALITY, 1, &quality, "")?;
    }
    if let Some(samples) = field
        .sample_positions
        .as_ref()
        .filter(|_| wanted(PointArrays::SAMPLE_POSITION))
    {
        let moved = shifted(samples);
        let values = w.vectors(names::SAMPLE_POSITION, moved.as_deref().unwrap_or(samples))?;
        w.array("DataArray", 8, names::SAMPLE_POSITION, 3, &values, "")?;
    }
    for extra in field.extra.iter().filter(|_| wanted(PointArrays::EXTRA)) {
        let values = w.floats(&extra.name, &extra.values)?;
        w.array("DataArray", 8, &extra.name, 1, &values, "")?;
    }
    for label in field.labels.iter().filter(|_| wanted(PointArrays::LABELS)) {
        let values = Values::Labels(&label.values);
        w.array("DataArray", 8, &label.name, 1, &values, "")?;
    }
    w.xml.push_str("      </PointData>\n      <Points>\n");
    let moved = shifted(&field.positions);
    let values = w.vectors("Points", moved.as_deref().unwrap_or(&field.positions))?;
    w.array("DataArray", 8, "Points", 3, &values, "")?;
    w.xml.push_str("      </Points>\n");
    let (tag, connectivity, offsets) = match triangles {
        None => ("Verts", Values::steps(0, 1, n), Values::steps(1, 1, n)),
        Some(t) => (
            "Polys",
            Values::triangles(t, n),
            Values::steps(3, 3, t.len()),
        ),
    };
    w.xml.push_str(&format!("      <{tag}>\n"));
    w.array("DataArray", 8, "connectivity", 1, &connectivity, "")?;
    w.array("DataArray", 8, "offsets", 1, &offsets, "")?;
    w.xml
        .push_str(&format!("      </{tag}>\n    </Piece>\n  </PolyData>\n"));
    w.finish(path)
}

/// H, K, κ1, κ2 and, when the field has them, the principal directions: those of `wanted`.
fn write_curvature_arrays(
    w: &mut Writer,
    field: &CurvatureField,
    wanted: PointArrays,
) -> Result<()> {
    let scalars = [
        (names::MEAN, &field.mean, PointArrays::MEAN),
        (names::GAUSSIAN, &field.gaussian, PointArrays::GAUSSIAN),
        (
            names::PRINCIPAL_1,
            &field.principal_first,
            PointArrays::PRINCIPAL,
        ),
        (
            names::PRINCIPAL_2,
            &field.principal_second,
            PointArrays::PRINCIPAL,
        ),
    ];
    for (name, values, _) in scalars.iter().filter(|s| wanted.contains(s.2)) {
        let values = w.floats(name, values)?;
        w.array("DataArray", 8, name, 1, &values, "")?;
    }
    let directions = field.directions.as_ref();
    if let Some(d) = directions.filter(|_| wanted.contains(PointArrays::DIRECTIONS)) {
        for (name, vectors) in [
            (names::DIRECTION_1, &d.first),
            (names::DIRECTION_2, &d.second),
        ] {
            let values = w.vectors(name, vectors)?;
            w.array("DataArray", 8, name, 3, &values, "")?;
        }
    }
    Ok(())
}

/// The contents of a `.vtp` or `.vtu` file: points, their data, and the surface cells.
///
/// Polygons, quads and pixels are fan-triangulated and triangle strips unrolled into
/// `triangles`; vertex cells are counted only, since every point is a sample of a point cloud
/// anyway. Lines and volume cells are refused (see the formats page, `docs/formats.md`).
#[derive(Debug, Clone, PartialEq)]
pub struct PolyData {
    /// Point positions.
    pub points: Vec<Vec3>,
    /// Point-data arrays by name, as stored.
    pub point_data: Vec<DataArray>,
    /// The point-data array marked as normals (`<PointData Normals="…">`), if any.
    pub active_normals: Option<String>,
    /// Cell-data arrays, one tuple per cell in file order (vertex cells included).
    pub cell_data: Vec<DataArray>,
    /// Number of vertex (and poly-vertex) cells.
    pub vertex_count: usize,
    /// `[cell, point]` for each point of a vertex or poly-vertex cell, cells numbered in
    /// cell-data order.
    pub vertex_points: Vec<[u32; 2]>,
    /// Triangles over point indices.
    pub triangles: Vec<[u32; 3]>,
    /// Polygons of more than three corners that were fan-triangulated.
    pub triangulated_polygons: usize,
}

impl PolyData {
    /// A file's points and data with what its cells made: the one assembly the `.vtp`, `.vtu`
    /// and legacy readers share.
    pub(crate) fn from_cells(
        points: Vec<Vec3>,
        point_data: Vec<DataArray>,
        active_normals: Option<String>,
        cell_data: Vec<DataArray>,
        surface: Surface,
    ) -> Self {
        PolyData {
            points,
            point_data,
            active_normals,
            cell_data,
            vertex_count: surface.vertex_cells,
            vertex_points: surface.vertex_points,
            triangles: surface.triangles,
            triangulated_polygons: surface.triangulated_polygons,
        }
    }

    /// The point data array called `name`.
    pub fn array(&self, name: &str) -> Option<&DataArray> {
        self.point_data.iter().find(|a| a.name == name)
    }

    /// The per-point normals: the array marked active, else a 3-component array called
    /// `Normals` (VTK's `vtkPolyDataNormals` and ViennaLS name theirs so).
    pub fn normals(&self) -> Option<&DataArray> {
        let name = self.active_normals.as_deref().unwrap_or(names::NORMALS);
        self.array(name).filter(|a| a.components == 3)
    }
}

/// Reads a `.vtp` file (single piece; points, point and cell data, vertex, polygon and strip
/// cells).
pub fn read_poly_data(path: &Path) -> Result<PolyData> {
    parse_poly_data(&read_bytes(path)?)
}

/// A count attribute of `<Piece>`, 0 when absent.
pub(super) fn count(
    piece: &super::xml::Element,
    name: &str,
    format: &'static str,
) -> Result<usize> {
    match piece.attribute(name) {
        None => Ok(0),
        Some(v) => v.trim().parse().map_err(|_| {
            Error::format(format, format!("{name}=\"{}\" is not a count", excerpt(v)))
        }),
    }
}

/// The one `<Piece>` of a dataset element: curvkit reads single-piece files, which is what
/// VTK's serial writers produce.
pub(super) fn single_piece(dataset: &super::xml::Element) -> Result<&super::xml::Element> {
    let pieces: Vec<_> = dataset
        .children
        .iter()
        .filter(|c| c.name == "Piece")
        .collect();
    match pieces.as_slice() {
        [piece] => Ok(piece),
        _ => Err(Error::Unsupported(format!(
            "{} pieces; curvkit reads single-piece files",
            pieces.len()
        ))),
    }
}

/// The points of a `<Piece>` of `dataset` and its point data, with the name of the active
/// normals; the dataset's [`names::POSITION_OFFSET`], where curvkit wrote one, added back to
/// the points and to the sample positions.
pub(super) fn points_and_data(
    file: &VtkFile<'_>,
    dataset: &super::xml::Element,
    piece: &super::xml::Element,
    n: usize,
) -> Result<(Vec<Vec3>, Vec<DataArray>, Option<String>)> {
    let (mut points, mut point_data, normals) = stored_points_and_data(file, piece, n)?;
    if let Some(offset) = position_offset(file, dataset)? {
        points.par_iter_mut().for_each(|p| *p += offset);
        if let Some(samples) = point_data
            .iter_mut()
            .find(|a| a.name == names::SAMPLE_POSITION && a.components == 3)
        {
            samples.values.par_chunks_exact_mut(3).for_each(|c| {
                c[0] += offset.x;
                c[1] += offset.y;
                c[2] += offset.z;
            });
        }
    }
    Ok((points, point_data, normals))
}

/// The [`names::POSITION_OFFSET`] of `dataset`'s field data, if it has one.
fn position_offset(file: &VtkFile<'_>, dataset: &super::xml::Element) -> Result<Option<Vec3>> {
    let Some(array) = dataset.child("FieldData").and_then(|fd| {
        fd.children
            .iter()
            .find(|c| c.name == "Array" && c.attribute("Name") == Some(names::POSITION_OFFSET))
    }) else {
        return Ok(None);
    };
    let offset = file.array(array, 1)?;
    match offset.values.as_slice() {
        [x, y, z] if offset.components == 3 && [x, y, z].iter().all(|v| v.is_finite()) => {
            Ok(Some(Vec3::new(*x, *y, *z)))
        }
        _ => Err(Error::format(
            file.format,
            format!("{} is not one finite 3-vector", names::POSITION_OFFSET),
        )),
    }
}

fn stored_points_and_data(
    file: &VtkFile<'_>,
    piece: &super::xml::Element,
    n: usize,
) -> Result<(Vec<Vec3>, Vec<DataArray>, Option<String>)> {
    let format = file.format;
    let points_array = piece
        .child("Points")
        .and_then(|p| p.child("DataArray"))
        .ok_or_else(|| Error::format(format, "<Piece> has no <Points><DataArray>"))?;
    let points = file.array(points_array, n)?;
    if points.components != 3 {
        return Err(Error::format(format, "Points must have 3 components"));
    }
    let points = points.vectors();
    let (point_data, normals) = match piece.child("PointData") {
        Some(pd) => (
            arrays(file, pd, n)?,
            pd.attribute("Normals").map(str::to_string),
        ),
        None => (Vec::new(), None),
    };
    Ok((points, point_data, normals))
}

/// Every `<DataArray>` of a `<PointData>` or `<CellData>` element, `tuples` tuples each.
pub(super) fn arrays(
    file: &VtkFile<'_>,
    group: &super::xml::Element,
    tuples: usize,
) -> Result<Vec<DataArray>> {
    group
        .children
        .iter()
        .filter(|c| c.name == "DataArray")
        .map(|element| file.array(element, tuples))
        .collect()
}

/// Parses the bytes of a `.vtp` file.
pub fn parse_poly_data(bytes: &[u8]) -> Result<PolyData> {
    let file = VtkFile::parse(bytes, FORMAT, "PolyData")?;
    let dataset = file.dataset("PolyData")?;
    let piece = single_piece(dataset)?;
    let n = count(piece, "NumberOfPoints", FORMAT)?;
    if count(piece, "NumberOfLines", FORMAT)? > 0 {
        return Err(Error::Unsupported(
            "vtp line cells: a curve is not a surface curvkit measures".into(),
        ));
    }
    let (points, point_data, active_normals) = points_and_data(&file, dataset, piece, n)?;
    let mut surface = Surface::new(n, FORMAT);
    let mut cells = 0;
    // VTK orders cell data verts, lines, polys, strips
    for (tag, count_name, kind) in [
        ("Verts", "NumberOfVerts", cells::POLY_VERTEX),
        ("Polys", "NumberOfPolys", cells::POLYGON),
        ("Strips", "NumberOfStrips", cells::TRIANGLE_STRIP),
    ] {
        cells += read_cells(&file, piece, tag, count(piece, count_name, FORMAT)?, |c| {
            surface.add(kind, c)
        })?;
    }
    let cell_data = match piece.child("CellData") {
        Some(cd) => arrays(&file, cd, cells)?,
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

/// Reads the `connectivity` and `offsets` of cell group `tag` (`Polys`, …) holding `cells`
/// cells and passes each cell's corners to `each`; returns the number of cells read. Nothing is
/// sized by `cells` before the offsets are decoded, so a file declaring 10¹² polygons and
/// holding none costs nothing.
fn read_cells(
    file: &VtkFile<'_>,
    piece: &super::xml::Element,
    tag: &str,
    cells: usize,
    each: impl FnMut(&[f64]) -> Result<()>,
) -> Result<usize> {
    let Some(group) = piece.child(tag) else {
        return Ok(0);
    };
    let find = |name: &str| {
        group
            .children
            .iter()
            .find(|c| c.attribute("Name") == Some(name))
            .ok_or_else(|| Error::format(FORMAT, format!("<{tag}> has no `{name}` array")))
    };
    let offsets = file.array(find("offsets")?, cells)?.values;
    let connectivity = connectivity(file, find("connectivity")?, &offsets, tag)?;
    let mut each = each;
    cells::for_each_cell(&connectivity, &offsets, file.format, |_, c| each(c))?;
    Ok(cells)
}

/// The connectivity array, as long as the last offset says.
pub(super) fn connectivity(
    file: &VtkFile<'_>,
    element: &super::xml::Element,
    offsets: &[f64],
    tag: &str,
) -> Result<Vec<f64>> {
    let total = offsets.last().copied().unwrap_or(0.0);
    if !(0.0..=1e15).contains(&total) || total.fract() != 0.0 {
        return Err(Error::format(
            file.format,
            format!("<{tag}> offsets are invalid"),
        ));
    }
    Ok(file.array(element, total as usize)?.values)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three points, ascii, with `piece` attributes and `polys` (a <Polys> element or nothing).
    fn vtp(piece: &str, polys: &str) -> String {
        format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\">\n<PolyData>\n\
             <Piece NumberOfPoints=\"3\" {piece}>\n<Points><DataArray type=\"Float64\" \
             NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0</DataArray></Points>\n\
             {polys}</Piece>\n</PolyData>\n</VTKFile>\n"
        )
    }

    fn polys(connectivity: &str, offsets: &str) -> String {
        format!(
            "<Polys><DataArray type=\"Float64\" Name=\"connectivity\" format=\"ascii\">\
             {connectivity}</DataArray><DataArray type=\"Float64\" Name=\"offsets\" \
             format=\"ascii\">{offsets}</DataArray></Polys>\n"
        )
    }

    #[test]
    fn declared_polygon_count_is_not_allocated_up_front() {
        let text = vtp("NumberOfPolys=\"1000000000000\"", "");
        let poly = parse_poly_data(text.as_bytes()).unwrap();
        assert!(poly.triangles.is_empty());
        let one = vtp("NumberOfPolys=\"1\"", &polys("0 1 2", "3"));
        assert_eq!(
            parse_poly_data(one.as_bytes()).unwrap().triangles,
            [[0, 1, 2]]
        );
    }

    #[test]
    fn fractional_triangle_indices_are_refused() {
        let text = vtp("NumberOfPolys=\"1\"", &polys("0 1.5 2", "3"));
        let message = parse_poly_data(text.as_bytes()).unwrap_err().to_string();
        assert!(message.contains("not a point index"), "{message}");
    }
}
