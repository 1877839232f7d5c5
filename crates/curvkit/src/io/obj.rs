//! Wavefront OBJ read (geometry only).
//!
//! A small own reader (the `tobj` crate is fine, but curvkit needs only `v` and `f` and wants
//! line-numbered errors): `v x y z [w]` vertices, `f` faces whose corners are `i`, `i/t`, `i//n`
//! or `i/t/n` with 1-based or negative (relative) indices. Polygons are fan-triangulated
//! (`c0 ck ck+1`) and counted. Texture coordinates, `vn` normals (per corner in OBJ, not per
//! vertex), groups, materials, lines and points are ignored.

use std::path::Path;

use super::text::quote;
use crate::{Error, Result, Vec3};

const FMT: &str = "OBJ";

/// Vertices, triangles and the number of fan-triangulated polygons of an OBJ file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObjData {
    /// Vertex positions, world units.
    pub positions: Vec<Vec3>,
    /// Triangles over vertex indices, counter-clockwise seen from outside as the file has them.
    pub faces: Vec<[u32; 3]>,
    /// Polygons with more than three corners that were fan-triangulated.
    pub triangulated_polygons: usize,
}

/// Reads an OBJ file.
pub fn read_obj(path: &Path) -> Result<ObjData> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_obj_bytes(&bytes)
}

/// Parses OBJ bytes. Lines are decoded one by one: a non-UTF-8 byte in a comment or in a line
/// curvkit ignores (a Latin-1 group or material name) is replaced, one in a `v` or `f` line is
/// an error naming the line.
pub fn parse_obj_bytes(bytes: &[u8]) -> Result<ObjData> {
    let text = super::text::decode_lines(bytes, FMT, |l| {
        matches!(l.split_ascii_whitespace().next(), Some("v" | "f"))
    })?;
    parse_obj(&text)
}

/// Whether `keyword` starts an OBJ statement (geometry, grouping, display attributes,
/// free-form curves and surfaces, or a comment), as the format specification lists them.
fn is_obj_keyword(keyword: &str) -> bool {
    keyword.starts_with('#')
        || matches!(
            keyword,
            "v" | "vt"
                | "vn"
                | "vp"
                | "f"
                | "fo"
                | "l"
                | "p"
                | "g"
                | "o"
                | "s"
                | "mg"
                | "usemtl"
                | "mtllib"
                | "maplib"
                | "usemap"
                | "cstype"
                | "deg"
                | "bmat"
                | "step"
                | "curv"
                | "curv2"
                | "surf"
                | "parm"
                | "trim"
                | "hole"
                | "scrv"
                | "sp"
                | "end"
                | "con"
                | "bevel"
                | "c_interp"
                | "d_interp"
                | "lod"
                | "shadow_obj"
                | "trace_obj"
                | "ctech"
                | "stech"
                | "call"
                | "csh"
        )
}

/// Parses OBJ text.
pub fn parse_obj(text: &str) -> Result<ObjData> {
    let mut data = ObjData::default();
    let mut corners: Vec<u32> = Vec::new();
    // Faces may refer to vertices defined later; check indices at the end, remembering a line.
    let mut max_ref: Option<(usize, usize)> = None;
    // The first line that is no OBJ statement, reported when the file holds no geometry.
    let mut unrecognised: Option<(usize, &str)> = None;
    for (n, line) in text.lines().enumerate() {
        let line_no = n + 1;
        let at = || format!("line {line_no}");
        let mut w = line.split_ascii_whitespace();
        match w.next() {
            Some("v") => {
                let mut c = [0.0; 3];
                for slot in &mut c {
                    *slot = w
                        .next()
                        .and_then(|s| s.parse::<f64>().ok())
                        .ok_or_else(|| Error::format_at(FMT, "vertex needs three numbers", at()))?;
                }
                data.positions.push(Vec3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                corners.clear();
                for token in w {
                    let first = token.split('/').next().unwrap_or("");
                    let i: i64 = first.parse().map_err(|_| {
                        Error::format_at(FMT, format!("bad face corner {}", quote(token)), at())
                    })?;
                    let idx = if i > 0 {
                        i - 1
                    } else if i < 0 {
                        data.positions.len() as i64 + i
                    } else {
                        -1
                    };
                    if idx < 0 || idx > u32::MAX as i64 {
                        return Err(Error::format_at(
                            FMT,
                            format!("face corner index {i} is out of range"),
                            at(),
                        ));
                    }
                    let idx = idx as usize;
                    if max_ref.is_none_or(|(m, _)| idx > m) {
                        max_ref = Some((idx, line_no));
                    }
                    corners.push(idx as u32);
                }
                if corners.len() < 3 {
                    return Err(Error::format_at(
                        FMT,
                        format!("face has {} corners; at least 3 are needed", corners.len()),
                        at(),
                    ));
                }
                for j in 1..corners.len() - 1 {
                    data.faces.push([corners[0], corners[j], corners[j + 1]]);
                }
                if corners.len() > 3 {
                    data.triangulated_polygons += 1;
                }
            }
            Some(keyword) if unrecognised.is_none() && !is_obj_keyword(keyword) => {
                unrecognised = Some((line_no, line));
            }
            _ => {}
        }
    }
    if data.positions.is_empty() && data.faces.is_empty() {
        if let Some((line_no, line)) = unrecognised {
            return Err(Error::format_at(
                FMT,
                format!(
                    "not an OBJ file: no `v` or `f` records, and {} is no OBJ statement",
                    quote(line.trim())
                ),
                format!("line {line_no}"),
            ));
        }
    }
    if let Some((m, line)) = max_ref {
        if m >= data.positions.len() {
            return Err(Error::format_at(
                FMT,
                format!(
                    "face refers to vertex {} but the file has {}",
                    m + 1,
                    data.positions.len()
                ),
                format!("line {line}"),
            ));
        }
    }
    Ok(data)
}

/// OBJ text of a triangle mesh: `v x y z` lines (shortest round-trip decimals, so the positions
/// read back bit-identical) and 1-based `f a b c` lines.
pub fn encode_obj(positions: &[Vec3], faces: &[[u32; 3]]) -> Result<String> {
    use std::fmt::Write;
    super::mesh_formats::check_face_indices(positions.len(), faces)?;
    let mut s = String::with_capacity(32 * (positions.len() + faces.len()) + 32);
    s.push_str("# written by curvkit\n");
    for p in positions {
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    for t in faces {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    Ok(s)
}

/// Writes a triangle mesh as OBJ ([`encode_obj`]).
pub fn write_obj(path: &Path, positions: &[Vec3], faces: &[[u32; 3]]) -> Result<()> {
    crate::io::atomic::write_atomically(path, encode_obj(positions, faces)?.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_vertices_faces_and_polygons() {
        let text = "# cube side\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\n\
g side\nusemtl x\nf 1/1/1 2/2/1 3//1 4\nf -4 -2 -1\n";
        let d = parse_obj(text).unwrap();
        assert_eq!(d.positions.len(), 4);
        assert_eq!(d.faces, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
        assert_eq!(d.triangulated_polygons, 1);
    }

    #[test]
    fn bad_files_are_clear_errors() {
        let e = parse_obj("v 0 0 0\nv 1 0 0\nf 1 2 3\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("vertex 3") && e.contains("line 3"), "{e}");
        assert!(parse_obj("v 0 0\n").is_err());
        assert!(parse_obj("v 0 0 0\nf 1 0 1\n").is_err());
        assert!(parse_obj("v 0 0 0\nv 1 0 0\nf 1 2\n").is_err());
        assert!(parse_obj("v 0 0 0\nf a b c\n").is_err());
    }

    #[test]
    fn latin1_comments_are_read_and_bad_bytes_in_data_name_the_line() {
        let d =
            parse_obj_bytes(b"# caf\xe9\ng gr\xfcn\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_eq!(d.faces.len(), 1);
        let e = parse_obj_bytes(b"v 0 0 0\nv 1 \xe9 0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && !e.contains("stream"), "{e}");
    }

    #[test]
    fn written_obj_reads_back_bit_identical() {
        let positions = vec![
            Vec3::new(0.1, 1.0 / 3.0, -2e-300),
            Vec3::new(1e300, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let faces = vec![[0, 1, 2]];
        let text = encode_obj(&positions, &faces).unwrap();
        let back = parse_obj(&text).unwrap();
        assert_eq!(back.positions, positions);
        assert_eq!(back.faces, faces);
        assert!(encode_obj(&positions, &[[0, 1, 3]]).is_err());
    }
}
