//! Decoding a PLY body: fixed-stride vertex records in parallel; faces in parallel when the face
//! element holds only its vertex lists and every face is a triangle, in one sequential pass
//! otherwise.

use rayon::prelude::*;

use super::header::{Element, Header, PropertyKind, Scalar, parse_header};
use super::{FMT, PlyData, PlyFormat};
use crate::io::text::quote;
use crate::{Error, Result, ScalarField, Vec3};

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

/// `c` as the index of one of `vertices` vertices: `None` when it is not an integer (NaN and
/// the infinities included) or is outside `0..vertices`.
fn vertex_index(c: f64, vertices: usize) -> Option<u32> {
    let valid = c.fract() == 0.0 && c >= 0.0 && c < vertices as f64 && c <= f64::from(u32::MAX);
    valid.then_some(c as u32)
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
        vertex_index(c, vertices).ok_or_else(|| {
            let fault = if c.fract() != 0.0 {
                format!("vertex index {c} is not an integer")
            } else {
                format!("vertex index {c} is outside 0..{vertices}")
            };
            Error::format_at(FMT, fault, format!("face {face}"))
        })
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
            let at = || format!("element {} item {item}", quote(&el.name));
            let mut next = || -> Result<f64> {
                let t = tokens
                    .next()
                    .ok_or_else(|| Error::format_at(FMT, "file ends early", at()))?;
                t.parse::<f64>().map_err(|_| {
                    Error::format_at(FMT, format!("{} is not a number", quote(t)), at())
                })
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
                "file ends inside element {} (item {item} of {}); it is truncated",
                quote(&el.name),
                el.count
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
        if let ([only], Some(0)) = (el.properties.as_slice(), face_list)
            && let PropertyKind::List { count, item } = only.kind
            && let Some((triangles, length)) =
                triangles_at_fixed_stride(&bytes[pos..], count, item, el.count, nv, big)
        {
            pos += length;
            if data.faces.is_empty() {
                data.faces = triangles;
            } else {
                data.faces.extend(triangles);
            }
            continue;
        }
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
                                format!("element {} item {item}", quote(&el.name)),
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

/// The `faces` records at the start of `body` of a face element whose only property is its
/// vertex list (`count`-typed length, `item`-typed indices), and their length in bytes, when
/// every record is a triangle:
/// each then takes the same bytes, and checking the lengths at those strides proves it (record
/// k starts where k triangles end). Decoded and checked in parallel; `None` when a record is
/// not a triangle, an index is not one of the `vertices` or the body is short, and the
/// sequential pass then reads the element (and names the first bad face). Why: that pass was
/// a tenth of a second of one core for a 2M-face mesh while the other waited.
fn triangles_at_fixed_stride(
    body: &[u8],
    count: Scalar,
    item: Scalar,
    faces: usize,
    vertices: usize,
    big: bool,
) -> Option<(Vec<[u32; 3]>, usize)> {
    let (head, size) = (count.size(), item.size());
    let stride = head + 3 * size;
    let records = body.get(..faces.checked_mul(stride)?)?;
    let index = |bytes: &[u8]| vertex_index(item.decode(bytes, big), vertices);
    let triangles = records
        .par_chunks_exact(stride)
        .map(|record| {
            if count.decode(record, big) != 3.0 {
                return None;
            }
            let corner = |k: usize| index(&record[head + k * size..]);
            Some([corner(0)?, corner(1)?, corner(2)?])
        })
        .collect::<Option<_>>()?;
    Some((triangles, records.len()))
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
