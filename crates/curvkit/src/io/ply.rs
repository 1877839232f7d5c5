//! PLY (Stanford polygon file format) read and write: ASCII, binary little endian and binary big
//! endian.
//!
//! A small own reader rather than a crate: `ply-rs` is unmaintained, and its maintained fork
//! `ply-rs-bw` parses every element into a per-item property map, which is far too slow for the
//! target (a 1M-vertex binary file in well under 0.5 s). This reader loads the file into memory,
//! parses the header, then decodes fixed-stride vertex records in parallel and faces in one tight
//! sequential pass.
//!
//! What is read:
//! - element `vertex`: `x`, `y`, `z` (required), `nx`, `ny`, `nz` (optional, all three) and every
//!   other **scalar** property, kept as a [`ScalarField`] under its own name (converted to f64).
//!   List properties of vertices are skipped.
//! - element `face`: the list property `vertex_indices` (or `vertex_index`). Polygons with more
//!   than three corners are **fan-triangulated** (`v0 vi vi+1`), which is exact for the planar
//!   convex polygons scanners and CAD tools write; the number of such polygons is reported in
//!   [`PlyData::triangulated_polygons`]. A face with fewer than three corners, or an index outside
//!   the vertex range, is an error. Other face properties are skipped.
//! - any other element is skipped. A file without faces is fine (a point cloud).
//!
//! What is written: `x y z` (double), `nx ny nz` (double) when normals are given, every vertex
//! property as `double`, and faces as `list uchar int vertex_indices`.
//! [`PlyData::from_field`] turns a [`CurvatureField`] into vertex properties with the standard
//! point-data names (`MeanCurvature`, `GaussianCurvature`, `PrincipalCurvature1`,
//! `PrincipalCurvature2`, `Quality`, `PrincipalDirection1_x` … and the extra fields).

use std::io::Write;
use std::path::Path;

use rayon::prelude::*;

use crate::{CurvatureField, Error, Result, ScalarField, Vec3};

const FMT: &str = "PLY";

/// The contents of a PLY file that curvkit uses.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlyData {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex normals, when the file has `nx`, `ny`, `nz`.
    pub normals: Option<Vec<Vec3>>,
    /// Triangles (empty for a point cloud).
    pub faces: Vec<[u32; 3]>,
    /// Every other scalar vertex property, in file order, as f64.
    pub vertex_properties: Vec<ScalarField>,
    /// How many polygons with more than three corners were fan-triangulated on reading.
    pub triangulated_polygons: usize,
}

/// PLY body encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlyFormat {
    /// Human-readable text.
    Ascii,
    /// Binary, little endian (what scanners write, and the default).
    #[default]
    BinaryLittleEndian,
    /// Binary, big endian.
    BinaryBigEndian,
}

impl PlyData {
    /// The vertex property called `name`, if any.
    pub fn property(&self, name: &str) -> Option<&[f64]> {
        self.vertex_properties
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.values.as_slice())
    }

    /// A PLY carrying a curvature field as vertex properties (standard point-data names), with
    /// the field's triangles as faces when its samples are mesh vertices
    /// ([`SampleAdjacency::Triangles`](crate::SampleAdjacency::Triangles)).
    pub fn from_field(field: &CurvatureField) -> PlyData {
        let mut props = vec![
            ScalarField {
                name: "MeanCurvature".into(),
                values: field.mean.clone(),
            },
            ScalarField {
                name: "GaussianCurvature".into(),
                values: field.gaussian.clone(),
            },
            ScalarField {
                name: "PrincipalCurvature1".into(),
                values: field.principal_first.clone(),
            },
            ScalarField {
                name: "PrincipalCurvature2".into(),
                values: field.principal_second.clone(),
            },
            ScalarField {
                name: "Quality".into(),
                values: field.quality.iter().map(|q| f64::from(q.bits())).collect(),
            },
        ];
        if let Some(d) = &field.directions {
            for (name, dirs) in [
                ("PrincipalDirection1", &d.first),
                ("PrincipalDirection2", &d.second),
            ] {
                for (axis, k) in [("x", 0), ("y", 1), ("z", 2)] {
                    props.push(ScalarField {
                        name: format!("{name}_{axis}"),
                        values: dirs.iter().map(|v| v[k]).collect(),
                    });
                }
            }
        }
        props.extend(field.extra.iter().cloned());
        PlyData {
            positions: field.positions.clone(),
            normals: Some(field.normals.clone()),
            faces: field
                .adjacency
                .triangles()
                .map(<[_]>::to_vec)
                .unwrap_or_default(),
            vertex_properties: props,
            triangulated_polygons: 0,
        }
    }
}

/// Reads a PLY file. See the module docs for what is kept.
pub fn read_ply(path: &Path) -> Result<PlyData> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_ply(&bytes)
}

/// Writes `data` as PLY in the given encoding.
pub fn write_ply(path: &Path, data: &PlyData, format: PlyFormat) -> Result<()> {
    let bytes = encode_ply(data, format)?;
    std::fs::write(path, bytes).map_err(|e| Error::io(path, e))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// Decodes one value from the start of `b` (which holds at least `size()` bytes).
    #[inline]
    fn decode(self, b: &[u8], big: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                if big {
                    <$t>::from_be_bytes(a) as f64
                } else {
                    <$t>::from_le_bytes(a) as f64
                }
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => get!(i16, 2),
            Scalar::U16 => get!(u16, 2),
            Scalar::I32 => get!(i32, 4),
            Scalar::U32 => get!(u32, 4),
            Scalar::F32 => get!(f32, 4),
            Scalar::F64 => get!(f64, 8),
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Debug, Clone)]
enum PropertyKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Property {
    name: String,
    kind: PropertyKind,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

impl Element {
    /// Byte size of one item when every property is scalar.
    fn fixed_stride(&self) -> Option<usize> {
        self.properties
            .iter()
            .map(|p| match p.kind {
                PropertyKind::Scalar(s) => Some(s.size()),
                PropertyKind::List { .. } => None,
            })
            .sum()
    }
}

struct Header {
    format: PlyFormat,
    elements: Vec<Element>,
    body_start: usize,
}

fn parse_header(bytes: &[u8]) -> Result<Header> {
    if !bytes.starts_with(b"ply") {
        return Err(Error::format(
            FMT,
            "not a PLY file (does not start with `ply`)",
        ));
    }
    let end = find(bytes, b"end_header")
        .ok_or_else(|| Error::format(FMT, "header has no `end_header` line"))?;
    let mut body_start = end + b"end_header".len();
    // The header ends with `end_header` and a single line break (LF or CRLF).
    if bytes.get(body_start) == Some(&b'\r') {
        body_start += 1;
    }
    if bytes.get(body_start) == Some(&b'\n') {
        body_start += 1;
    }
    let text = std::str::from_utf8(&bytes[..end])
        .map_err(|_| Error::format(FMT, "header is not valid text"))?;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut seen_properties: std::collections::HashSet<(usize, String)> =
        std::collections::HashSet::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let at = || format!("header line {}", n + 1);
        let mut words = line.split_ascii_whitespace();
        match words.next() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                let f = match (words.next(), words.next()) {
                    (Some("ascii"), _) => PlyFormat::Ascii,
                    (Some("binary_little_endian"), _) => PlyFormat::BinaryLittleEndian,
                    (Some("binary_big_endian"), _) => PlyFormat::BinaryBigEndian,
                    (other, _) => {
                        return Err(Error::format_at(
                            FMT,
                            format!("unknown format `{}`", other.unwrap_or("")),
                            at(),
                        ));
                    }
                };
                format = Some(f);
            }
            Some("element") => {
                let name = words
                    .next()
                    .ok_or_else(|| Error::format_at(FMT, "element without a name", at()))?;
                let count = words
                    .next()
                    .and_then(|c| c.parse::<usize>().ok())
                    .ok_or_else(|| {
                        Error::format_at(FMT, format!("element `{name}` has no valid count"), at())
                    })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let element_index = elements.len();
                let element = elements
                    .last_mut()
                    .ok_or_else(|| Error::format_at(FMT, "property before any element", at()))?;
                let ty = words.next().unwrap_or("");
                let bad_type =
                    |t: &str| Error::format_at(FMT, format!("unknown property type `{t}`"), at());
                let kind = if ty == "list" {
                    let c = words.next().unwrap_or("");
                    let i = words.next().unwrap_or("");
                    let count = Scalar::parse(c).ok_or_else(|| bad_type(c))?;
                    let item = Scalar::parse(i).ok_or_else(|| bad_type(i))?;
                    if !count.is_integer() {
                        return Err(Error::format_at(
                            FMT,
                            "list count type must be an integer",
                            at(),
                        ));
                    }
                    PropertyKind::List { count, item }
                } else {
                    PropertyKind::Scalar(Scalar::parse(ty).ok_or_else(|| bad_type(ty))?)
                };
                let name = words
                    .next()
                    .ok_or_else(|| Error::format_at(FMT, "property without a name", at()))?;
                // A repeated name would make one column shadow the other silently.
                if !seen_properties.insert((element_index, name.to_string())) {
                    return Err(Error::format_at(
                        FMT,
                        format!(
                            "property `{name}` is declared twice in element `{}`",
                            element.name
                        ),
                        at(),
                    ));
                }
                element.properties.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            Some(other) => {
                return Err(Error::format_at(
                    FMT,
                    format!("unexpected header keyword `{other}`"),
                    at(),
                ));
            }
        }
    }
    let format = format.ok_or_else(|| Error::format(FMT, "header has no `format` line"))?;
    Ok(Header {
        format,
        elements,
        body_start,
    })
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    // The header is short; search only its plausible range so a binary body is not scanned.
    let limit = haystack.len().min(1 << 20);
    haystack[..limit]
        .windows(needle.len())
        .position(|w| w == needle)
}

/// Where the properties the reader keeps sit in a vertex record.
struct VertexLayout {
    xyz: [usize; 3],
    normals: Option<[usize; 3]>,
    extras: Vec<usize>,
}

fn vertex_layout(el: &Element) -> Result<VertexLayout> {
    let find = |name: &str| {
        el.properties
            .iter()
            .position(|p| p.name == name && matches!(p.kind, PropertyKind::Scalar(_)))
    };
    let (x, y, z) = match (find("x"), find("y"), find("z")) {
        (Some(x), Some(y), Some(z)) => (x, y, z),
        _ => {
            return Err(Error::format_at(
                FMT,
                "vertex element needs scalar properties x, y and z",
                "element vertex",
            ));
        }
    };
    let normals = match (find("nx"), find("ny"), find("nz")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let used: Vec<usize> = [x, y, z]
        .into_iter()
        .chain(normals.into_iter().flatten())
        .collect();
    let extras = (0..el.properties.len())
        .filter(|i| !used.contains(i) && matches!(el.properties[*i].kind, PropertyKind::Scalar(_)))
        .collect();
    Ok(VertexLayout {
        xyz: [x, y, z],
        normals,
        extras,
    })
}

/// Parses a whole PLY file held in memory.
pub fn parse_ply(bytes: &[u8]) -> Result<PlyData> {
    let header = parse_header(bytes)?;
    let vertex_el = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| Error::format(FMT, "file has no `vertex` element"))?;
    let layout = vertex_layout(&header.elements[vertex_el])?;
    match header.format {
        PlyFormat::Ascii => parse_ascii(bytes, &header, vertex_el, &layout),
        f => parse_binary(
            bytes,
            &header,
            vertex_el,
            &layout,
            f == PlyFormat::BinaryBigEndian,
        ),
    }
}

fn face_list_index(el: &Element) -> Result<Option<usize>> {
    let idx = el.properties.iter().position(|p| {
        (p.name == "vertex_indices" || p.name == "vertex_index")
            && matches!(p.kind, PropertyKind::List { .. })
    });
    match idx {
        Some(i) => {
            if let PropertyKind::List { item, .. } = el.properties[i].kind {
                if !item.is_integer() {
                    return Err(Error::format_at(
                        FMT,
                        "face vertex indices must be integers",
                        "element face",
                    ));
                }
            }
            Ok(Some(i))
        }
        None if el.count == 0 => Ok(None),
        None => Err(Error::format_at(
            FMT,
            "face element has no list property `vertex_indices`",
            "element face",
        )),
    }
}

/// Appends the polygon `corners` as a fan, checking indices.
fn push_polygon(
    corners: &[f64],
    face: usize,
    vertices: usize,
    faces: &mut Vec<[u32; 3]>,
    triangulated: &mut usize,
) -> Result<()> {
    if corners.len() < 3 {
        return Err(Error::format_at(
            FMT,
            format!("face has {} corners; at least 3 are needed", corners.len()),
            format!("face {face}"),
        ));
    }
    let mut idx = [0u32; 3];
    let check = |c: f64| -> Result<u32> {
        if !c.is_finite() || c.fract() != 0.0 {
            Err(Error::format_at(
                FMT,
                format!("vertex index {c} is not an integer"),
                format!("face {face}"),
            ))
        } else if c >= 0.0 && (c as usize) < vertices && c <= f64::from(u32::MAX) {
            Ok(c as u32)
        } else {
            Err(Error::format_at(
                FMT,
                format!("vertex index {c} is outside 0..{vertices}"),
                format!("face {face}"),
            ))
        }
    };
    idx[0] = check(corners[0])?;
    let mut prev = check(corners[1])?;
    for &c in &corners[2..] {
        let cur = check(c)?;
        idx[1] = prev;
        idx[2] = cur;
        faces.push(idx);
        prev = cur;
    }
    if corners.len() > 3 {
        *triangulated += 1;
    }
    Ok(())
}

fn parse_ascii(
    bytes: &[u8],
    header: &Header,
    vertex_el: usize,
    layout: &VertexLayout,
) -> Result<PlyData> {
    let body = std::str::from_utf8(&bytes[header.body_start..])
        .map_err(|_| Error::format(FMT, "ASCII body is not valid text"))?;
    let mut tokens = body.split_ascii_whitespace();
    let mut data = PlyData::default();
    let mut corners: Vec<f64> = Vec::new();
    let mut record: Vec<f64> = Vec::new();
    for (ei, el) in header.elements.iter().enumerate() {
        let is_vertex = ei == vertex_el;
        let is_face = el.name == "face";
        let face_list = if is_face { face_list_index(el)? } else { None };
        if is_vertex {
            // Each vertex takes at least 6 bytes of text; never trust a header count blindly.
            data.positions.reserve(el.count.min(body.len() / 6));
        }
        let mut normals = Vec::new();
        let mut extras: Vec<Vec<f64>> =
            vec![Vec::new(); if is_vertex { layout.extras.len() } else { 0 }];
        for item in 0..el.count {
            let at = || format!("element {} item {item}", el.name);
            let mut next = || -> Result<f64> {
                let t = tokens
                    .next()
                    .ok_or_else(|| Error::format_at(FMT, "file ends early", at()))?;
                t.parse::<f64>()
                    .map_err(|_| Error::format_at(FMT, format!("`{t}` is not a number"), at()))
            };
            record.clear();
            for (pi, p) in el.properties.iter().enumerate() {
                match p.kind {
                    PropertyKind::Scalar(_) => record.push(next()?),
                    PropertyKind::List { .. } => {
                        let n = next()?;
                        if !(n >= 0.0 && n.fract() == 0.0) {
                            return Err(Error::format_at(FMT, format!("bad list count {n}"), at()));
                        }
                        let keep = Some(pi) == face_list;
                        if keep {
                            corners.clear();
                        }
                        for _ in 0..n as usize {
                            let v = next()?;
                            if keep {
                                corners.push(v);
                            }
                        }
                        record.push(f64::NAN);
                    }
                }
            }
            if is_vertex {
                let [x, y, z] = layout.xyz;
                data.positions
                    .push(Vec3::new(record[x], record[y], record[z]));
                if let Some([a, b, c]) = layout.normals {
                    normals.push(Vec3::new(record[a], record[b], record[c]));
                }
                for (k, &pi) in layout.extras.iter().enumerate() {
                    extras[k].push(record[pi]);
                }
            } else if face_list.is_some() {
                let nv = header.elements[vertex_el].count;
                push_polygon(
                    &corners,
                    item,
                    nv,
                    &mut data.faces,
                    &mut data.triangulated_polygons,
                )?;
            }
        }
        if is_vertex {
            if layout.normals.is_some() {
                data.normals = Some(normals);
            }
            for (k, values) in extras.into_iter().enumerate() {
                data.vertex_properties.push(ScalarField {
                    name: el.properties[layout.extras[k]].name.clone(),
                    values,
                });
            }
        }
    }
    Ok(data)
}

fn parse_binary(
    bytes: &[u8],
    header: &Header,
    vertex_el: usize,
    layout: &VertexLayout,
    big: bool,
) -> Result<PlyData> {
    let mut data = PlyData::default();
    let mut pos = header.body_start;
    let truncated = |el: &Element, item: usize, at: usize| {
        Error::format_at(
            FMT,
            format!(
                "file ends inside element `{}` (item {item} of {}); it is truncated",
                el.name, el.count
            ),
            format!("byte {at}"),
        )
    };
    let mut corners: Vec<f64> = Vec::new();
    for (ei, el) in header.elements.iter().enumerate() {
        if ei == vertex_el {
            let stride = el.fixed_stride().ok_or_else(|| {
                Error::Unsupported("PLY vertex element with list properties".into())
            })?;
            let len = stride
                .checked_mul(el.count)
                .ok_or_else(|| truncated(el, 0, pos))?;
            if pos.checked_add(len).is_none_or(|end| end > bytes.len()) {
                let item = (bytes.len() - pos) / stride.max(1);
                return Err(truncated(el, item, bytes.len()));
            }
            let body = &bytes[pos..pos + len];
            pos += len;
            decode_vertices(el, layout, body, stride, big, &mut data);
            continue;
        }
        let face_list = if el.name == "face" {
            face_list_index(el)?
        } else {
            None
        };
        if let Some(stride) = el.fixed_stride() {
            // Fixed-size records of an element we do not use: skip them at once.
            let len = stride
                .checked_mul(el.count)
                .ok_or_else(|| truncated(el, 0, pos))?;
            if pos.checked_add(len).is_none_or(|end| end > bytes.len()) {
                return Err(truncated(
                    el,
                    (bytes.len() - pos) / stride.max(1),
                    bytes.len(),
                ));
            }
            pos += len;
            continue;
        }
        let nv = header.elements[vertex_el].count;
        if face_list.is_some() {
            // At least one count byte and three indices per face.
            data.faces.reserve(el.count.min((bytes.len() - pos) / 4));
        }
        for item in 0..el.count {
            for (pi, p) in el.properties.iter().enumerate() {
                match p.kind {
                    PropertyKind::Scalar(s) => {
                        pos += s.size();
                        if pos > bytes.len() {
                            return Err(truncated(el, item, bytes.len()));
                        }
                    }
                    PropertyKind::List { count, item: it } => {
                        let Some(b) = bytes.get(pos..pos + count.size()) else {
                            return Err(truncated(el, item, bytes.len()));
                        };
                        let n = count.decode(b, big);
                        if n < 0.0 {
                            return Err(Error::format_at(
                                FMT,
                                format!("negative list count {n}"),
                                format!("element {} item {item}", el.name),
                            ));
                        }
                        pos += count.size();
                        let n = n as usize;
                        let Some(items) = bytes.get(pos..pos + n * it.size()) else {
                            return Err(truncated(el, item, bytes.len()));
                        };
                        pos += n * it.size();
                        if Some(pi) == face_list {
                            if n == 3 {
                                // The common case, without the polygon buffer.
                                let s = it.size();
                                corners.clear();
                                corners.extend((0..3).map(|k| it.decode(&items[k * s..], big)));
                            } else {
                                corners.clear();
                                corners.extend(
                                    items.chunks_exact(it.size()).map(|c| it.decode(c, big)),
                                );
                            }
                            push_polygon(
                                &corners,
                                item,
                                nv,
                                &mut data.faces,
                                &mut data.triangulated_polygons,
                            )?;
                        }
                    }
                }
            }
        }
    }
    Ok(data)
}

fn decode_vertices(
    el: &Element,
    layout: &VertexLayout,
    body: &[u8],
    stride: usize,
    big: bool,
    data: &mut PlyData,
) {
    let mut offsets = Vec::with_capacity(el.properties.len());
    let mut types = Vec::with_capacity(el.properties.len());
    let mut off = 0;
    for p in &el.properties {
        if let PropertyKind::Scalar(s) = p.kind {
            offsets.push(off);
            types.push(s);
            off += s.size();
        }
    }
    let read3 = |rec: &[u8], idx: [usize; 3]| {
        Vec3::new(
            types[idx[0]].decode(&rec[offsets[idx[0]]..], big),
            types[idx[1]].decode(&rec[offsets[idx[1]]..], big),
            types[idx[2]].decode(&rec[offsets[idx[2]]..], big),
        )
    };
    if stride == 0 {
        data.positions = vec![Vec3::zeros(); el.count];
        return;
    }
    data.positions = body
        .par_chunks_exact(stride)
        .with_min_len(4096)
        .map(|rec| read3(rec, layout.xyz))
        .collect();
    if let Some(n) = layout.normals {
        data.normals = Some(
            body.par_chunks_exact(stride)
                .with_min_len(4096)
                .map(|rec| read3(rec, n))
                .collect(),
        );
    }
    for &pi in &layout.extras {
        let (t, o) = (types[pi], offsets[pi]);
        let values = body
            .par_chunks_exact(stride)
            .with_min_len(4096)
            .map(|rec| t.decode(&rec[o..], big))
            .collect();
        data.vertex_properties.push(ScalarField {
            name: el.properties[pi].name.clone(),
            values,
        });
    }
}

/// Encodes `data` as a PLY file in memory.
pub fn encode_ply(data: &PlyData, format: PlyFormat) -> Result<Vec<u8>> {
    let n = data.positions.len();
    if let Some(normals) = &data.normals {
        if normals.len() != n {
            return Err(Error::InvalidInput(format!(
                "{n} positions but {} normals",
                normals.len()
            )));
        }
    }
    for p in &data.vertex_properties {
        if p.values.len() != n {
            return Err(Error::InvalidInput(format!(
                "{n} positions but {} values of `{}`",
                p.values.len(),
                p.name
            )));
        }
        if p.name.is_empty() || p.name.chars().any(|c| c.is_whitespace()) {
            return Err(Error::InvalidInput(format!(
                "PLY property name `{}` must be non-empty without spaces",
                p.name
            )));
        }
    }
    if let Some((f, _)) = data
        .faces
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&v| v as usize >= n || v > i32::MAX as u32))
    {
        return Err(Error::InvalidInput(format!(
            "face {f} refers to a vertex outside 0..{n}"
        )));
    }
    let mut out = Vec::with_capacity(64 + n * 8 * (3 + data.vertex_properties.len()));
    let fmt = match format {
        PlyFormat::Ascii => "ascii",
        PlyFormat::BinaryLittleEndian => "binary_little_endian",
        PlyFormat::BinaryBigEndian => "binary_big_endian",
    };
    let io = |e: std::io::Error| Error::InvalidInput(format!("PLY encoding failed: {e}"));
    write!(out, "ply\nformat {fmt} 1.0\ncomment written by curvkit\n").map_err(io)?;
    writeln!(out, "element vertex {n}").map_err(io)?;
    let mut names: Vec<&str> = vec!["x", "y", "z"];
    if data.normals.is_some() {
        names.extend(["nx", "ny", "nz"]);
    }
    names.extend(data.vertex_properties.iter().map(|p| p.name.as_str()));
    for name in &names {
        writeln!(out, "property double {name}").map_err(io)?;
    }
    if !data.faces.is_empty() {
        writeln!(out, "element face {}", data.faces.len()).map_err(io)?;
        writeln!(out, "property list uchar int vertex_indices").map_err(io)?;
    }
    writeln!(out, "end_header").map_err(io)?;
    let record = |i: usize, buf: &mut Vec<f64>| {
        buf.clear();
        buf.extend(data.positions[i].iter());
        if let Some(nr) = &data.normals {
            buf.extend(nr[i].iter());
        }
        buf.extend(data.vertex_properties.iter().map(|p| p.values[i]));
    };
    let mut buf = Vec::with_capacity(names.len());
    match format {
        PlyFormat::Ascii => {
            for i in 0..n {
                record(i, &mut buf);
                let line: Vec<String> = buf.iter().map(|v| v.to_string()).collect();
                writeln!(out, "{}", line.join(" ")).map_err(io)?;
            }
            for t in &data.faces {
                writeln!(out, "3 {} {} {}", t[0], t[1], t[2]).map_err(io)?;
            }
        }
        PlyFormat::BinaryLittleEndian | PlyFormat::BinaryBigEndian => {
            let big = format == PlyFormat::BinaryBigEndian;
            for i in 0..n {
                record(i, &mut buf);
                for v in &buf {
                    out.extend_from_slice(&if big {
                        v.to_be_bytes()
                    } else {
                        v.to_le_bytes()
                    });
                }
            }
            for t in &data.faces {
                out.push(3);
                for &v in t {
                    let v = v as i32;
                    out.extend_from_slice(&if big {
                        v.to_be_bytes()
                    } else {
                        v.to_le_bytes()
                    });
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> PlyData {
        PlyData {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.5, 0.0),
                Vec3::new(0.1, 0.2, 1.0 / 3.0),
            ],
            normals: Some(vec![Vec3::z(); 4]),
            faces: vec![[0, 1, 2], [0, 2, 3]],
            vertex_properties: vec![ScalarField {
                name: "confidence".into(),
                values: vec![0.5, 1.0, -2.0, 1e-300],
            }],
            triangulated_polygons: 0,
        }
    }

    #[test]
    fn round_trips_in_all_three_encodings() {
        let d = sample();
        for f in [
            PlyFormat::Ascii,
            PlyFormat::BinaryLittleEndian,
            PlyFormat::BinaryBigEndian,
        ] {
            let bytes = encode_ply(&d, f).unwrap();
            let back = parse_ply(&bytes).unwrap();
            assert_eq!(back, d, "{f:?}");
        }
    }

    #[test]
    fn reads_typical_scanner_layout_with_polygons_and_extra_elements() {
        let mut bytes = b"ply\r\nformat binary_little_endian 1.0\r\ncomment scanner\r\n\
element vertex 5\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n\
property uchar red\r\nelement face 2\r\nproperty uchar flags\r\n\
property list uchar uint vertex_indices\r\nelement edge 1\r\nproperty int a\r\nproperty int b\r\n\
end_header\r\n"
            .to_vec();
        for i in 0..5 {
            for c in [i as f32, 2.0 * i as f32, 0.5] {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
            bytes.push(10 * i as u8);
        }
        bytes.push(7);
        bytes.push(4);
        for v in [0u32, 1, 2, 3] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.push(0);
        bytes.push(3);
        for v in [1u32, 2, 4] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend_from_slice(&[0; 8]);
        let d = parse_ply(&bytes).unwrap();
        assert_eq!(d.positions.len(), 5);
        assert_eq!(d.positions[3], Vec3::new(3.0, 6.0, 0.5));
        assert_eq!(d.faces, vec![[0, 1, 2], [0, 2, 3], [1, 2, 4]]);
        assert_eq!(d.triangulated_polygons, 1);
        assert_eq!(d.property("red").unwrap(), &[0.0, 10.0, 20.0, 30.0, 40.0]);
        assert!(d.normals.is_none());
    }

    #[test]
    fn point_cloud_without_faces_is_fine() {
        let text = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\n\
property double y\nproperty double z\nproperty float nx\nproperty float ny\nproperty float nz\n\
end_header\n1 2 3 0 0 1\n4 5 6 1 0 0\n";
        let d = parse_ply(text).unwrap();
        assert_eq!(d.positions.len(), 2);
        assert!(d.faces.is_empty());
        assert_eq!(d.normals.unwrap()[1], Vec3::x());
    }

    #[test]
    fn fractional_index_and_repeated_property_are_named() {
        let frac = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n\
property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n\
end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2.5\n";
        let e = parse_ply(frac).unwrap_err().to_string();
        assert!(e.contains("not an integer") && e.contains("face 0"), "{e}");
        let twice = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
property float y\nproperty float x\nproperty float z\nend_header\n0 0 0 0\n";
        let e = parse_ply(twice).unwrap_err().to_string();
        assert!(e.contains("declared twice") && e.contains("`x`"), "{e}");
    }

    #[test]
    fn bad_files_are_clear_errors() {
        let good = encode_ply(&sample(), PlyFormat::BinaryLittleEndian).unwrap();
        for cut in [good.len() - 1, good.len() - 20, good.len() / 2, 150] {
            let e = parse_ply(&good[..cut]).unwrap_err().to_string();
            assert!(
                e.contains("truncated") || e.contains("end_header"),
                "{cut}: {e}"
            );
        }
        let bad_index = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n\
property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n\
end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n";
        let e = parse_ply(bad_index).unwrap_err().to_string();
        assert!(e.contains("vertex index 5") && e.contains("face 0"), "{e}");
        let two = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n\
property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n\
end_header\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n";
        assert!(
            parse_ply(two)
                .unwrap_err()
                .to_string()
                .contains("2 corners")
        );
        let no_xyz = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n";
        assert!(parse_ply(no_xyz).is_err());
        assert!(parse_ply(b"solid x").is_err());
        assert!(parse_ply(b"ply\nformat binary_middle_endian 1.0\nend_header\n").is_err());
        let nan = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
property float y\nproperty float z\nend_header\nnan 0 0\n";
        // NaN parses (the reader keeps what the file says); TriMesh::new rejects it.
        assert!(parse_ply(nan).unwrap().positions[0].x.is_nan());
    }

    #[test]
    fn no_cut_or_corruption_panics() {
        for format in [PlyFormat::Ascii, PlyFormat::BinaryBigEndian] {
            let good = encode_ply(&sample(), format).unwrap();
            for cut in 0..good.len() {
                let _ = parse_ply(&good[..cut]);
            }
            for i in 0..good.len() {
                for byte in [0u8, 0xFF, b'9', b' '] {
                    let mut bad = good.clone();
                    bad[i] = byte;
                    let _ = parse_ply(&bad);
                }
            }
        }
        let huge = b"ply\nformat ascii 1.0\nelement vertex 999999999999\nproperty float x\n\
property float y\nproperty float z\nend_header\n0 0 0\n";
        assert!(parse_ply(huge).is_err());
        let huge_binary =
            b"ply\nformat binary_little_endian 1.0\nelement vertex 9999999999999999999\n\
property double x\nproperty double y\nproperty double z\nend_header\n";
        assert!(parse_ply(huge_binary).is_err());
        let huge_skip =
            b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n\
property float y\nproperty float z\nelement junk 2305843009213693951\nproperty double a\n\
end_header\n\0\0\0\0\0\0\0\0\0\0\0\0";
        assert!(parse_ply(huge_skip).is_err());
    }
}
