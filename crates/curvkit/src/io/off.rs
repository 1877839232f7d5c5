//! OFF (Object File Format) read and write, ASCII.
//!
//! Read: the `OFF` keyword (also `COFF`, `NOFF`, `CNOFF`: extra per-vertex columns such as
//! colours or normals are ignored), optionally followed by the counts on the same line, `#`
//! comments, then `nv` vertex lines and `nf` face lines `n i0 … i(n−1) [colour]`. Polygons are
//! fan-triangulated (`i0 ik ik+1`); the number of such polygons is returned. Binary OFF is not
//! supported. Write: `OFF`, the counts, full-precision coordinates and triangles.

use std::fmt::Write as _;
use std::path::Path;

use super::text::quote;
use crate::{Error, Result, Vec3};

const FMT: &str = "OFF";

/// Vertices, triangles and the number of fan-triangulated polygons of an OFF file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OffData {
    /// Vertex positions, world units.
    pub positions: Vec<Vec3>,
    /// Triangles over vertex indices, counter-clockwise seen from outside as the file has them.
    pub faces: Vec<[u32; 3]>,
    /// Polygons with more than three corners that were fan-triangulated.
    pub triangulated_polygons: usize,
}

/// Reads an OFF file.
pub fn read_off(path: &Path) -> Result<OffData> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_off_bytes(&bytes)
}

/// Parses OFF bytes. `OFF BINARY` is refused as unsupported before its binary body is looked
/// at; other lines are decoded one by one, a non-UTF-8 byte in a `#` comment replaced, one in a
/// data line an error naming the line.
pub fn parse_off_bytes(bytes: &[u8]) -> Result<OffData> {
    let first = bytes
        .split(|&b| b == b'\n')
        .map(|l| l.split(|&b| b == b'#').next().unwrap_or(&[]))
        .find(|l| l.iter().any(|b| !b.is_ascii_whitespace()))
        .unwrap_or(&[]);
    let mut words = first
        .split(|b| b.is_ascii_whitespace())
        .filter(|w| !w.is_empty());
    if words.next().is_some_and(|k| k.ends_with(b"OFF")) && words.next() == Some(b"BINARY") {
        return Err(Error::Unsupported(
            "binary OFF; convert it to ASCII OFF".into(),
        ));
    }
    let text = super::text::decode_lines(bytes, FMT, |_| true)?;
    parse_off(&text)
}

/// Parses OFF text.
pub fn parse_off(text: &str) -> Result<OffData> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(n, l)| (n + 1, l.split('#').next().unwrap_or("").trim()))
        .filter(|(_, l)| !l.is_empty());
    let (n0, first) = lines
        .next()
        .ok_or_else(|| Error::format(FMT, "file is empty"))?;
    let mut words = first.split_ascii_whitespace();
    let keyword = words.next().unwrap_or("");
    let base = keyword
        .trim_start_matches("ST")
        .trim_start_matches('C')
        .trim_start_matches('N');
    if base != "OFF" {
        return Err(Error::format_at(
            FMT,
            format!(
                "not an OFF file: the first line must start with `OFF`, found {}",
                quote(first)
            ),
            format!("line {n0}"),
        ));
    }
    if words.clone().next() == Some("BINARY") {
        return Err(Error::Unsupported("binary OFF".into()));
    }
    let mut rest: Vec<&str> = words.collect();
    let mut counts_line = n0;
    if rest.is_empty() {
        let (n, l) = lines
            .next()
            .ok_or_else(|| Error::format(FMT, "file ends before the vertex and face counts"))?;
        rest = l.split_ascii_whitespace().collect();
        counts_line = n;
    }
    let count = |i: usize| -> Result<usize> {
        rest.get(i)
            .and_then(|w| w.parse::<usize>().ok())
            .ok_or_else(|| {
                Error::format_at(FMT, "bad vertex/face counts", format!("line {counts_line}"))
            })
    };
    let (nv, nf) = (count(0)?, count(1)?);
    let mut data = OffData {
        positions: Vec::with_capacity(nv.min(text.len() / 6)),
        faces: Vec::with_capacity(nf.min(text.len() / 8)),
        triangulated_polygons: 0,
    };
    for i in 0..nv {
        let (n, l) = lines
            .next()
            .ok_or_else(|| Error::format(FMT, format!("file ends after {i} of {nv} vertices")))?;
        let mut w = l.split_ascii_whitespace().map(str::parse::<f64>);
        let mut c = [0.0; 3];
        for slot in &mut c {
            *slot = match w.next() {
                Some(Ok(v)) => v,
                _ => {
                    return Err(Error::format_at(
                        FMT,
                        "vertex line needs three numbers",
                        format!("line {n}"),
                    ));
                }
            };
        }
        data.positions.push(Vec3::new(c[0], c[1], c[2]));
    }
    let mut corners: Vec<u32> = Vec::new();
    for f in 0..nf {
        let (n, l) = lines
            .next()
            .ok_or_else(|| Error::format(FMT, format!("file ends after {f} of {nf} faces")))?;
        let at = || format!("line {n}");
        let mut w = l.split_ascii_whitespace();
        let k = w
            .next()
            .and_then(|s| s.parse::<usize>().ok())
            .ok_or_else(|| {
                Error::format_at(FMT, "face line must start with its corner count", at())
            })?;
        if k < 3 {
            return Err(Error::format_at(
                FMT,
                format!("face {f} has {k} corners; at least 3 are needed"),
                at(),
            ));
        }
        corners.clear();
        for _ in 0..k {
            let token = w.next().ok_or_else(|| {
                Error::format_at(
                    FMT,
                    format!("face {f} declares {k} corners but lists fewer"),
                    at(),
                )
            })?;
            let v = match token.parse::<i64>() {
                Ok(v) if v < 0 => {
                    return Err(Error::format_at(
                        FMT,
                        format!("face {f} has negative vertex index {v}"),
                        at(),
                    ));
                }
                Ok(v) => usize::try_from(v).unwrap_or(usize::MAX),
                Err(_) if token.bytes().all(|b| b.is_ascii_digit()) => usize::MAX,
                Err(_) => {
                    return Err(Error::format_at(
                        FMT,
                        format!("face {f} has vertex index {}, not an integer", quote(token)),
                        at(),
                    ));
                }
            };
            if v >= nv {
                return Err(Error::format_at(
                    FMT,
                    format!(
                        "face {f} refers to vertex {}, outside 0..{nv}",
                        shown(token, v)
                    ),
                    at(),
                ));
            }
            corners.push(v as u32);
        }
        for j in 1..k - 1 {
            data.faces.push([corners[0], corners[j], corners[j + 1]]);
        }
        if k > 3 {
            data.triangulated_polygons += 1;
        }
    }
    Ok(data)
}

/// A vertex index as an error shows it: the number, or an excerpt of a numeral too long for one.
fn shown(token: &str, index: usize) -> String {
    if index == usize::MAX {
        quote(token)
    } else {
        index.to_string()
    }
}

/// Writes positions and triangles as ASCII OFF (shortest round-trip decimal coordinates).
pub fn write_off(path: &Path, positions: &[Vec3], faces: &[[u32; 3]]) -> Result<()> {
    crate::io::atomic::write_atomically(path, encode_off(positions, faces)?.as_bytes())
}

/// OFF text for positions and triangles.
pub fn encode_off(positions: &[Vec3], faces: &[[u32; 3]]) -> Result<String> {
    super::mesh_formats::check_face_indices(positions.len(), faces)?;
    let mut s = String::with_capacity(32 * (positions.len() + faces.len()) + 32);
    let _ = writeln!(s, "OFF\n{} {} 0", positions.len(), faces.len());
    for p in positions {
        let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
    }
    for t in faces {
        let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_polygons() {
        let p = vec![
            Vec3::new(0.1, 0.2, 0.3),
            Vec3::x(),
            Vec3::y(),
            Vec3::new(1.0, 1.0, -1e-17),
        ];
        let f = vec![[0, 1, 2], [1, 3, 2]];
        let back = parse_off(&encode_off(&p, &f).unwrap()).unwrap();
        assert_eq!(back.positions, p);
        assert_eq!(back.faces, f);
        let quad = "# a quad\nCOFF 4 1 0\n0 0 0 255 0 0\n1 0 0 255 0 0\n1 1 0 0 0 0\n0 1 0 0 0 0\n4 0 1 2 3 9 9 9\n";
        let d = parse_off(quad).unwrap();
        assert_eq!(d.faces, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(d.triangulated_polygons, 1);
    }

    #[test]
    fn bad_files_are_clear_errors() {
        assert!(parse_off("").is_err());
        assert!(parse_off("PLY\n").is_err());
        let e = parse_off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").unwrap_err();
        assert!(e.to_string().contains("vertex 3"), "{e}");
        assert!(
            parse_off("OFF\n3 1 0\n0 0 0\n1 0 0\n")
                .unwrap_err()
                .to_string()
                .contains("2 of 3")
        );
        assert!(parse_off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n").is_err());
        assert!(parse_off("OFF\n1 0 0\n0 x 0\n").is_err());
    }

    #[test]
    fn negative_and_out_of_range_indices_say_so_with_the_line() {
        let tri = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
        let e = parse_off(&format!("{tri}3 0 2 -4\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("negative") && e.contains("line 6"), "{e}");
        let e = parse_off(&format!("{tri}3 0 2 99999999999999999999\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("refers to vertex") && e.contains("line 6"),
            "{e}"
        );
        let e = parse_off(&format!("{tri}3 0 2\n")).unwrap_err().to_string();
        assert!(e.contains("fewer") && e.contains("line 6"), "{e}");
    }

    #[test]
    fn latin1_comments_binary_off_and_bad_data_bytes() {
        let d = parse_off_bytes(b"OFF # caf\xe9\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(d.faces.len(), 1);
        let e = parse_off_bytes(b"OFF BINARY\n\x00\x00\x00\x03\xff\xfe").unwrap_err();
        assert!(matches!(e, Error::Unsupported(_)), "{e}");
        let e = parse_off_bytes(b"OFF\n3 1 0\n0 0 0\n1 \xe9 0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 4"), "{e}");
    }
}
