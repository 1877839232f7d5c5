//! Legacy VTK files (`.vtk`): the `# vtk DataFile Version` text header, then `ASCII` numbers or
//! `BINARY` big-endian values, as VTK's `vtkDataWriter` family writes them (versions up to 5.1;
//! "Simple Legacy Formats" in
//! <https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html>).
//!
//! `STRUCTURED_POINTS` becomes an [`ImageData`] (a level-set grid), `POLYDATA` and
//! `UNSTRUCTURED_GRID` a [`PolyData`] with the same cell handling as the XML readers. Both cell
//! layouts are read: version 5's `OFFSETS`/`CONNECTIVITY` arrays and the older
//! `n i₁ … iₙ` lists. Point and cell attributes (`SCALARS`, `VECTORS`, `NORMALS`,
//! `TEXTURE_COORDINATES`, `TENSORS`, `FIELD` arrays) are kept; `METADATA` blocks and lookup
//! tables are skipped. Other datasets (`STRUCTURED_GRID`, `RECTILINEAR_GRID`) are refused: their
//! points are not a uniform grid curvkit's level sets need, nor a surface.

use std::cell::Cell;
use std::path::Path;

use super::cells::{self, Surface};
use super::data::{ByteOrder, ScalarType, convert};
use super::file::read_bytes;
use super::image::ImageData;
use super::poly::PolyData;
use super::{DataArray, MAX_VTK_VALUES};
use crate::io::text::{excerpt, quote};
use crate::{Error, Result, Vec3};

const FORMAT: &str = "vtk";

/// What a legacy file holds.
#[derive(Debug, Clone, PartialEq)]
pub enum LegacyVtk {
    /// `DATASET STRUCTURED_POINTS`: a uniform grid with its point data.
    Image(ImageData),
    /// `DATASET POLYDATA` or `UNSTRUCTURED_GRID`: points and surface cells.
    Poly(PolyData),
}

/// Reads a legacy `.vtk` file.
pub fn read_legacy_vtk(path: &Path) -> Result<LegacyVtk> {
    parse_legacy_vtk(&read_bytes(path)?)
}

/// Parses the bytes of a legacy `.vtk` file.
pub fn parse_legacy_vtk(bytes: &[u8]) -> Result<LegacyVtk> {
    let mut c = Cursor {
        bytes,
        at: 0,
        binary: false,
        budget: Cell::new(MAX_VTK_VALUES),
    };
    let first = c.line().unwrap_or("");
    if !first.starts_with("# vtk DataFile Version") {
        return Err(Error::format(
            FORMAT,
            format!(
                "not a legacy VTK file: the first line is {}, not `# vtk DataFile Version …`",
                quote(first)
            ),
        ));
    }
    c.line(); // the title, free text
    c.binary = match c.keyword_line()?.first().copied() {
        Some("ASCII") => false,
        Some("BINARY") => true,
        other => {
            return Err(Error::format(
                FORMAT,
                format!(
                    "third line is {}, not ASCII or BINARY",
                    quote(other.unwrap_or(""))
                ),
            ));
        }
    };
    let dataset = match c.keyword_line()?.as_slice() {
        ["DATASET", kind] => kind.to_ascii_uppercase(),
        other => {
            return Err(Error::format(
                FORMAT,
                format!("expected `DATASET …`, found {}", quote(&other.join(" "))),
            ));
        }
    };
    let mut state = State::default();
    match dataset.as_str() {
        "STRUCTURED_POINTS" => state.image = true,
        "POLYDATA" | "UNSTRUCTURED_GRID" => {}
        other => {
            return Err(Error::Unsupported(format!(
                "legacy VTK dataset {}; curvkit reads STRUCTURED_POINTS (a level set), POLYDATA \
                 and UNSTRUCTURED_GRID (surfaces and points)",
                quote(other)
            )));
        }
    }
    while let Some(words) = c.next_keyword_line()? {
        state.section(&mut c, &words)?;
    }
    state.finish()
}

/// The `DATASET` of a legacy file's first lines, `None` if they are not a legacy header.
pub fn legacy_dataset(head: &[u8]) -> Option<String> {
    let mut c = Cursor {
        bytes: head,
        at: 0,
        binary: false,
        budget: Cell::new(0),
    };
    c.line()?
        .starts_with("# vtk DataFile Version")
        .then_some(())?;
    c.line();
    c.line();
    let words = c.next_keyword_line().ok()??;
    match words.as_slice() {
        ["DATASET", kind] => Some(kind.to_ascii_uppercase()),
        _ => None,
    }
}

/// Reads through the file: keyword lines as text, values as text or big-endian binary.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
    binary: bool,
    budget: Cell<usize>,
}

impl<'a> Cursor<'a> {
    /// The next line without its end, `None` at the end of the file. Non-UTF-8 bytes make the
    /// line empty text, which no keyword matches.
    fn line(&mut self) -> Option<&'a str> {
        if self.at >= self.bytes.len() {
            return None;
        }
        let rest = &self.bytes[self.at..];
        let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        self.at += (end + 1).min(rest.len());
        let line = &rest[..end];
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        Some(std::str::from_utf8(line).unwrap_or(""))
    }

    /// The words of the next line that has any, `None` at the end of the file.
    fn next_keyword_line(&mut self) -> Result<Option<Vec<&'a str>>> {
        while let Some(line) = self.line() {
            let words: Vec<&str> = line.split_ascii_whitespace().take(8).collect();
            if !words.is_empty() {
                return Ok(Some(words));
            }
        }
        Ok(None)
    }

    fn keyword_line(&mut self) -> Result<Vec<&'a str>> {
        self.next_keyword_line()?
            .ok_or_else(|| Error::format(FORMAT, "truncated: the header ends early"))
    }

    /// The words of the next non-blank line if it starts with `keyword` (the line is then
    /// consumed), else `None` and nothing is consumed.
    fn take_keyword(&mut self, keyword: &str) -> Option<Vec<&'a str>> {
        let at = self.at;
        match self.next_keyword_line() {
            Ok(Some(words)) if words[0] == keyword => Some(words),
            _ => {
                self.at = at;
                None
            }
        }
    }

    /// `count` values of type `ty`, checked against what the rest of the file can hold (an ascii
    /// value takes at least two bytes with its separator) and the file's value budget before
    /// anything is allocated.
    fn values(&mut self, ty: ScalarType, count: usize, what: &str) -> Result<Vec<f64>> {
        let left = self.bytes.len() - self.at;
        let room = if self.binary {
            left / ty.size()
        } else {
            left.div_ceil(2)
        };
        if count > room {
            return Err(Error::format(
                FORMAT,
                format!("truncated: {what} declares {count} values, the file holds at most {room}"),
            ));
        }
        let budget = self.budget.get();
        if count > budget {
            return Err(Error::Unsupported(format!(
                "{what} declares {count} values, more than the {budget} left of the \
                 {MAX_VTK_VALUES} curvkit reads from one VTK file"
            )));
        }
        self.budget.set(budget - count);
        if self.binary {
            let end = self.at + count * ty.size();
            let values = convert(&self.bytes[self.at..end], ty, ByteOrder::Big);
            self.at = end;
            Ok(values)
        } else {
            self.ascii_values(count, what)
        }
    }

    fn ascii_values(&mut self, count: usize, what: &str) -> Result<Vec<f64>> {
        let mut values = Vec::with_capacity(count);
        while values.len() < count {
            let rest = &self.bytes[self.at..];
            let start = rest
                .iter()
                .position(|b| !b.is_ascii_whitespace())
                .unwrap_or(rest.len());
            let len = rest[start..]
                .iter()
                .position(|b| b.is_ascii_whitespace())
                .unwrap_or(rest.len() - start);
            self.at += start + len;
            let token = std::str::from_utf8(&rest[start..start + len]).unwrap_or("");
            if token.is_empty() {
                return Err(Error::format(
                    FORMAT,
                    format!(
                        "truncated: {what} ends after {} of {count} values",
                        values.len()
                    ),
                ));
            }
            let value = token.parse::<f64>().map_err(|_| {
                Error::format(
                    FORMAT,
                    format!(
                        "{what}: value {} is {}, not a number",
                        values.len(),
                        quote(token)
                    ),
                )
            })?;
            values.push(value);
        }
        Ok(values)
    }
}

/// Which attribute section the file is in.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
enum Target {
    #[default]
    Dataset,
    Points(usize),
    Cells(usize),
}

/// What has been read so far.
#[derive(Default)]
struct State {
    image: bool,
    dims: Option<[usize; 3]>,
    origin: [f64; 3],
    spacing: Option<[f64; 3]>,
    points: Option<Vec<Vec3>>,
    surface: Option<Surface>,
    cells: usize,
    /// `UNSTRUCTURED_GRID` cells waiting for their `CELL_TYPES`.
    pending: Option<(Vec<f64>, Vec<f64>)>,
    target: Target,
    /// The `POINT_DATA` count, checked against the points at the end.
    point_tuples: Option<usize>,
    point_data: Vec<DataArray>,
    cell_data: Vec<DataArray>,
    active_scalars: Option<String>,
    active_normals: Option<String>,
}

impl State {
    fn section(&mut self, c: &mut Cursor<'_>, words: &[&str]) -> Result<()> {
        match (words[0].to_ascii_uppercase().as_str(), &words[1..]) {
            ("DIMENSIONS", [x, y, z]) if self.image => {
                self.dims = Some([x, y, z].map(|t| t.parse::<usize>().unwrap_or(0)));
            }
            ("SPACING" | "ASPECT_RATIO", [x, y, z]) if self.image => {
                self.spacing = Some(numbers(&[x, y, z], words[0])?);
            }
            ("ORIGIN", [x, y, z]) if self.image => self.origin = numbers(&[x, y, z], words[0])?,
            ("POINTS", [n, ty]) if !self.image => self.points(c, count(n)?, ty)?,
            ("VERTICES" | "POLYGONS" | "TRIANGLE_STRIPS", [n, size]) => {
                let (connectivity, offsets) = self.cell_lists(c, count(n)?, count(size)?)?;
                let kind = match words[0] {
                    "VERTICES" => cells::POLY_VERTEX,
                    "POLYGONS" => cells::POLYGON,
                    _ => cells::TRIANGLE_STRIP,
                };
                self.add_cells(&connectivity, &offsets, |_| Ok(kind))?;
            }
            ("LINES", _) => {
                return Err(Error::Unsupported(
                    "legacy VTK line cells: a curve is not a surface curvkit measures".into(),
                ));
            }
            ("CELLS", [n, size]) => {
                self.pending = Some(self.cell_lists(c, count(n)?, count(size)?)?)
            }
            ("CELL_TYPES", [n]) => self.cell_types(c, count(n)?)?,
            ("POINT_DATA", [n]) => {
                self.target = Target::Points(count(n)?);
                self.point_tuples = Some(count(n)?);
            }
            ("CELL_DATA", [n]) => self.target = Target::Cells(count(n)?),
            ("METADATA", _) => skip_metadata(c),
            ("FIELD", [_, arrays]) => self.field(c, count(arrays)?)?,
            (kind, rest) => self.attribute(c, kind, rest)?,
        }
        Ok(())
    }

    fn points(&mut self, c: &mut Cursor<'_>, n: usize, ty: &str) -> Result<()> {
        let values = c.values(scalar_type(ty)?, n.saturating_mul(3), "POINTS")?;
        let points = values
            .chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        self.points = Some(points);
        self.surface = Some(Surface::new(n, FORMAT));
        Ok(())
    }

    /// A cell list in either layout, as XML-style connectivity and end offsets.
    fn cell_lists(
        &mut self,
        c: &mut Cursor<'_>,
        n: usize,
        size: usize,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        if let Some(words) = c.take_keyword("OFFSETS") {
            // version 5: n is the number of offsets, one more than the cells, starting at 0
            let offsets = c.values(index_type(&words)?, n, "OFFSETS")?;
            let Some(words) = c.take_keyword("CONNECTIVITY") else {
                return Err(Error::format(FORMAT, "OFFSETS without CONNECTIVITY"));
            };
            let connectivity = c.values(index_type(&words)?, size, "CONNECTIVITY")?;
            if offsets.first().is_some_and(|&o| o != 0.0) {
                return Err(Error::format(FORMAT, "OFFSETS do not start at 0"));
            }
            return Ok((connectivity, offsets.get(1..).unwrap_or(&[]).to_vec()));
        }
        let list = c.values(ScalarType::Int32, size, "cell list")?;
        let (mut connectivity, mut offsets) = (Vec::new(), Vec::new());
        let mut at = 0usize;
        for cell in 0..n {
            let corners = list.get(at).copied().unwrap_or(-1.0);
            let end = at as f64 + 1.0 + corners;
            if !(corners >= 0.0 && corners.fract() == 0.0 && end <= list.len() as f64) {
                return Err(Error::format(
                    FORMAT,
                    format!("cell {cell} runs past its list of {size} numbers"),
                ));
            }
            connectivity.extend_from_slice(&list[at + 1..end as usize]);
            offsets.push(connectivity.len() as f64);
            at = end as usize;
        }
        Ok((connectivity, offsets))
    }

    fn add_cells(
        &mut self,
        connectivity: &[f64],
        offsets: &[f64],
        kind: impl Fn(usize) -> Result<u8>,
    ) -> Result<()> {
        let surface = self
            .surface
            .as_mut()
            .ok_or_else(|| Error::format(FORMAT, "cells before POINTS"))?;
        cells::for_each_cell(connectivity, offsets, FORMAT, |cell, corners| {
            surface.add(kind(cell)?, corners)
        })?;
        self.cells += offsets.len();
        Ok(())
    }

    fn cell_types(&mut self, c: &mut Cursor<'_>, n: usize) -> Result<()> {
        let (connectivity, offsets) = self
            .pending
            .take()
            .ok_or_else(|| Error::format(FORMAT, "CELL_TYPES without CELLS"))?;
        if n != offsets.len() {
            return Err(Error::format(
                FORMAT,
                format!("CELL_TYPES {n} for {} cells", offsets.len()),
            ));
        }
        let types = c.values(ScalarType::Int32, n, "CELL_TYPES")?;
        self.add_cells(&connectivity, &offsets, |cell| {
            let t = types[cell];
            if (0.0..=255.0).contains(&t) && t.fract() == 0.0 {
                Ok(t as u8)
            } else {
                Err(Error::format(FORMAT, format!("cell type {t} is not VTK's")))
            }
        })
    }

    /// A `SCALARS`, `VECTORS`, … attribute of the current `POINT_DATA` or `CELL_DATA`.
    fn attribute(&mut self, c: &mut Cursor<'_>, kind: &str, rest: &[&str]) -> Result<()> {
        let (name, ty, components) = match (kind, rest) {
            ("SCALARS", [name, ty]) => (name, ty, 1),
            ("SCALARS", [name, ty, n]) => (name, ty, count(n)?),
            ("VECTORS" | "NORMALS", [name, ty]) => (name, ty, 3),
            ("TEXTURE_COORDINATES", [name, n, ty]) => (name, ty, count(n)?),
            ("TENSORS", [name, ty]) => (name, ty, 9),
            ("TENSORS6", [name, ty]) => (name, ty, 6),
            ("LOOKUP_TABLE", [_, n]) => {
                let ty = if c.binary { "unsigned_char" } else { "float" };
                return c
                    .values(
                        scalar_type(ty)?,
                        count(n)?.saturating_mul(4),
                        "LOOKUP_TABLE",
                    )
                    .map(drop);
            }
            _ => {
                return Err(Error::format(
                    FORMAT,
                    format!(
                        "unexpected line {}",
                        quote(&[&[kind], rest].concat().join(" "))
                    ),
                ));
            }
        };
        let tuples = self.tuples(kind)?;
        if kind == "SCALARS" {
            // names the scalars' lookup table; VTK's writers always add the line
            c.take_keyword("LOOKUP_TABLE");
        }
        let name = unescape(name);
        let values = c.values(scalar_type(ty)?, tuples.saturating_mul(components), &name)?;
        if matches!(self.target, Target::Points(_)) {
            // the first SCALARS and NORMALS are the dataset's active attributes, as in VTK
            let active = match kind {
                "SCALARS" => Some(&mut self.active_scalars),
                "NORMALS" => Some(&mut self.active_normals),
                _ => None,
            };
            if let Some(slot) = active.filter(|a| a.is_none()) {
                *slot = Some(name.clone());
            }
        }
        self.push(DataArray {
            name,
            components,
            values,
        });
        Ok(())
    }

    /// `FIELD name n` then n arrays `name components tuples type`: point or cell data inside an
    /// attribute section, dataset field data (one tuple per array, skipped) before it.
    fn field(&mut self, c: &mut Cursor<'_>, arrays: usize) -> Result<()> {
        for _ in 0..arrays {
            let words = c.keyword_line()?;
            let [name, components, tuples, ty] = words.as_slice() else {
                return Err(Error::format(
                    FORMAT,
                    format!("FIELD array line {}", quote(&words.join(" "))),
                ));
            };
            let (components, tuples) = (count(components)?, count(tuples)?);
            let name = unescape(name);
            let values = c.values(scalar_type(ty)?, components.saturating_mul(tuples), &name)?;
            skip_metadata_if_any(c);
            if self.target != Target::Dataset {
                if tuples != self.tuples("FIELD")? {
                    return Err(Error::format(
                        FORMAT,
                        format!("FIELD array {} has {tuples} tuples", quote(&name)),
                    ));
                }
                self.push(DataArray {
                    name,
                    components,
                    values,
                });
            }
        }
        Ok(())
    }

    fn tuples(&self, kind: &str) -> Result<usize> {
        match self.target {
            Target::Points(n) | Target::Cells(n) => Ok(n),
            Target::Dataset => Err(Error::format(
                FORMAT,
                format!("{kind} before POINT_DATA or CELL_DATA"),
            )),
        }
    }

    fn push(&mut self, array: DataArray) {
        match self.target {
            Target::Cells(_) => self.cell_data.push(array),
            _ => self.point_data.push(array),
        }
    }

    fn finish(self) -> Result<LegacyVtk> {
        if let Some(n) = self.point_tuples {
            let expected = match (self.image, &self.points, self.dims) {
                (false, Some(p), _) => p.len(),
                (true, _, Some(d)) => d.iter().product(),
                _ => n,
            };
            if n != expected {
                return Err(Error::format(
                    FORMAT,
                    format!("POINT_DATA {n} for {expected} points"),
                ));
            }
        }
        if self.image {
            self.finish_image()
        } else {
            self.finish_poly()
        }
    }

    fn finish_image(self) -> Result<LegacyVtk> {
        let dims = self
            .dims
            .filter(|d| d.iter().all(|&n| (1..=1 << 40).contains(&n)))
            .ok_or_else(|| Error::format(FORMAT, "STRUCTURED_POINTS without valid DIMENSIONS"))?;
        let spacing = self
            .spacing
            .ok_or_else(|| Error::format(FORMAT, "STRUCTURED_POINTS without SPACING"))?;
        let last = |a: usize| dims[a] as i64 - 1;
        Ok(LegacyVtk::Image(ImageData {
            extent: [0, last(0), 0, last(1), 0, last(2)],
            origin: Vec3::from(self.origin),
            spacing,
            point_data: self.point_data,
            active_scalars: self.active_scalars,
        }))
    }

    fn finish_poly(self) -> Result<LegacyVtk> {
        if self.pending.is_some() {
            return Err(Error::format(FORMAT, "CELLS without CELL_TYPES"));
        }
        let points = self
            .points
            .ok_or_else(|| Error::format(FORMAT, "the file has no POINTS"))?;
        let surface = self.surface.unwrap_or_default();
        Ok(LegacyVtk::Poly(PolyData::from_cells(
            points,
            self.point_data,
            self.active_normals,
            self.cell_data,
            surface,
        )))
    }
}

/// VTK 9 writes `METADATA` after some arrays: `INFORMATION n` and its keys, up to a blank line.
fn skip_metadata(c: &mut Cursor<'_>) {
    while let Some(line) = c.line() {
        if line.trim().is_empty() {
            break;
        }
    }
}

fn skip_metadata_if_any(c: &mut Cursor<'_>) {
    if c.take_keyword("METADATA").is_some() {
        skip_metadata(c);
    }
}

/// The type of a version-5 `OFFSETS`/`CONNECTIVITY` line (`vtktypeint64` as VTK writes it).
fn index_type(words: &[&str]) -> Result<ScalarType> {
    match words {
        [_, ty] => scalar_type(ty),
        _ => Err(Error::format(
            FORMAT,
            format!("{} names no type", quote(&words.join(" "))),
        )),
    }
}

fn count(word: &str) -> Result<usize> {
    word.parse()
        .map_err(|_| Error::format(FORMAT, format!("{} is not a count", quote(word))))
}

fn numbers(words: &[&&str; 3], keyword: &str) -> Result<[f64; 3]> {
    let mut out = [0.0; 3];
    for (slot, word) in out.iter_mut().zip(words) {
        *slot = word
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                Error::format(
                    FORMAT,
                    format!("{keyword} {} is not a number", excerpt(word)),
                )
            })?;
    }
    Ok(out)
}

/// The legacy type names of `vtkDataWriter` (`bit` is refused: VTK packs it eight to a byte).
fn scalar_type(name: &str) -> Result<ScalarType> {
    use ScalarType::*;
    Ok(match name.to_ascii_lowercase().as_str() {
        "char" | "signed_char" => Int8,
        "unsigned_char" => UInt8,
        "short" => Int16,
        "unsigned_short" => UInt16,
        "int" => Int32,
        "unsigned_int" => UInt32,
        "long" | "vtktypeint64" | "vtkidtype" => Int64,
        "unsigned_long" | "vtktypeuint64" => UInt64,
        "float" => Float32,
        "double" => Float64,
        other => {
            return Err(Error::Unsupported(format!(
                "legacy VTK data type {}",
                quote(other)
            )));
        }
    })
}

/// Array names with `%XX` escapes (how VTK ≥ 8 writes spaces and other special characters)
/// decoded.
fn unescape(name: &str) -> String {
    let bytes = name.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(b)) => {
                out.push(b);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "# vtk DataFile Version 5.1\ntitle\nASCII\nDATASET POLYDATA\n";

    fn poly(body: &str) -> Result<LegacyVtk> {
        parse_legacy_vtk(format!("{HEADER}{body}").as_bytes())
    }

    fn message(result: Result<LegacyVtk>) -> String {
        result.map(|_| ()).unwrap_err().to_string()
    }

    const TRIANGLE: &str = "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 2 3\nOFFSETS vtktypeint64\n\
                            0 3\nCONNECTIVITY vtktypeint64\n0 1 2\n";

    #[test]
    fn both_cell_layouts_read() {
        let Ok(LegacyVtk::Poly(p)) = poly(TRIANGLE) else {
            panic!("not read");
        };
        assert_eq!(p.triangles, [[0, 1, 2]]);
        let old = "POINTS 4 float\n0 0 0 1 0 0 1 1 0 0 1 0\nPOLYGONS 1 5\n4 0 1 2 3\n";
        let Ok(LegacyVtk::Poly(p)) = poly(old) else {
            panic!("not read");
        };
        assert_eq!((p.triangles.len(), p.triangulated_polygons), (2, 1));
    }

    #[test]
    fn hostile_files_are_one_line_errors() {
        let wrong = parse_legacy_vtk(b"<?xml version=\"1.0\"?>\n<VTKFile>");
        assert!(message(wrong).contains("not a legacy VTK file"));
        assert!(message(poly("POINTS 1000000000 float\n0 0 0\n")).contains("truncated"));
        assert!(message(poly("POINTS 2 float\n0 0 0 1 0\n")).contains("truncated"));
        let out_of_range = TRIANGLE.replace("0 1 2\n", "0 1 7\n");
        assert!(message(poly(&out_of_range)).contains("not a point index"));
        let falling = TRIANGLE.replace("\n0 3\n", "\n0 4\n");
        assert!(message(poly(&falling)).contains("offset"));
        assert!(message(poly("POINTS 1 bit\n0\n")).contains("bit"));
        let lines = "POINTS 2 float\n0 0 0 1 0 0\nLINES 1 3\n2 0 1\n";
        assert!(message(poly(lines)).contains("line"));
        let grid = HEADER.replace("POLYDATA", "STRUCTURED_GRID");
        assert!(message(parse_legacy_vtk(grid.as_bytes())).contains("STRUCTURED_GRID"));
        let tetra = "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\n\
                     CELL_TYPES 1\n10\n";
        assert!(message(poly(tetra)).contains("tetrahedron"));
        let types = "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nCELLS 1 4\n3 0 1 2\nCELL_TYPES 2\n5 5\n";
        assert!(message(poly(types)).contains("CELL_TYPES"));
        let data =
            format!("{TRIANGLE}POINT_DATA 4\nSCALARS s float\nLOOKUP_TABLE default\n1 2 3 4\n");
        assert!(message(poly(&data)).contains("POINT_DATA 4 for 3 points"));
    }

    #[test]
    fn every_truncation_of_a_binary_file_is_an_error_or_a_shorter_file() {
        let mut bytes = b"# vtk DataFile Version 5.1\nt\nBINARY\nDATASET STRUCTURED_POINTS\n\
                          DIMENSIONS 2 2 1\nSPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 4\n\
                          SCALARS phi double\nLOOKUP_TABLE default\n"
            .to_vec();
        for v in [-1.0f64, 0.5, 0.5, 2.0] {
            bytes.extend_from_slice(&v.to_be_bytes());
        }
        let Ok(LegacyVtk::Image(image)) = parse_legacy_vtk(&bytes) else {
            panic!("not read");
        };
        assert_eq!(image.point_data[0].values, [-1.0, 0.5, 0.5, 2.0]);
        for end in 0..bytes.len() {
            // a cut inside the header may leave a valid file without data, never a panic
            let _ = parse_legacy_vtk(&bytes[..end]);
        }
        let cut = message(parse_legacy_vtk(&bytes[..bytes.len() - 3]));
        assert!(cut.contains("truncated"), "{cut}");
    }
}
