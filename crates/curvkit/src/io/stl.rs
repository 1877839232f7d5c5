//! STL read, binary and ASCII, with vertex welding.
//!
//! STL stores each triangle with its own three corners and no connectivity, so the reader welds
//! corners closer than a tolerance ([`weld_vertices`], a hash grid) to recover a mesh. A small
//! own reader rather than `stl_io`: the format is a fixed 50-byte record (binary) or a handful of
//! keywords (ASCII), and the welding must be ours anyway.
//!
//! Binary is recognised by its size (`84 + 50·n` bytes for the count `n` at byte 80), which also
//! catches binary files whose 80-byte header begins with `solid`; otherwise a file starting with
//! `solid` is read as ASCII (only the `vertex x y z` lines matter; every three make a triangle).
//! Facet normals are ignored: curvkit derives normals from the (welded) geometry.

use std::path::Path;

use crate::surface::mesh::weld_vertices;
use crate::{Error, Result, Vec3};

const FMT: &str = "STL";

/// Welded vertices and triangles of an STL file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StlData {
    /// Vertex positions, world units.
    pub positions: Vec<Vec3>,
    /// Triangles over vertex indices, counter-clockwise seen from outside as the file has them.
    pub faces: Vec<[u32; 3]>,
    /// Corners in the file (three per triangle) before welding.
    pub corners: usize,
}

/// How to weld STL corners into vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WeldTolerance {
    /// Only bit-identical coordinates merge.
    Exact,
    /// Corners closer than this distance (world units) merge.
    Absolute(f64),
    /// Corners closer than this fraction of the bounding-box diagonal merge.
    Relative(f64),
}

impl Default for WeldTolerance {
    /// `Relative(1e-7)`: STL coordinates are f32 (7 significant digits), so an exporter that
    /// recomputes a shared corner per facet differs in the last digit or two; 1e-7 of the
    /// diagonal merges those and nothing a real design distinguishes.
    fn default() -> Self {
        WeldTolerance::Relative(1e-7)
    }
}

/// Reads an STL file and welds its corners.
pub fn read_stl(path: &Path, weld: WeldTolerance) -> Result<StlData> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_stl(&bytes, weld)
}

/// Parses STL bytes and welds the corners.
pub fn parse_stl(bytes: &[u8], weld: WeldTolerance) -> Result<StlData> {
    let corners = raw_corners(bytes)?;
    if corners.is_empty() {
        return Err(Error::Empty("STL file has no triangles".into()));
    }
    if corners.len() > u32::MAX as usize {
        return Err(Error::Unsupported(format!(
            "STL with {} triangles; at most {} are supported",
            corners.len() / 3,
            u32::MAX / 3
        )));
    }
    check_finite_corners(&corners)?;
    let tolerance = match weld {
        WeldTolerance::Exact => 0.0,
        WeldTolerance::Absolute(t) => t,
        WeldTolerance::Relative(r) => {
            let mut lo = corners[0];
            let mut hi = corners[0];
            for p in &corners {
                lo = lo.inf(p);
                hi = hi.sup(p);
            }
            r * (hi - lo).norm()
        }
    };
    let triangles: Vec<[u32; 3]> = (0..corners.len() / 3)
        .map(|t| {
            let b = 3 * t as u32;
            [b, b + 1, b + 2]
        })
        .collect();
    let (positions, faces) = weld_vertices(&corners, &triangles, tolerance)?;
    Ok(StlData {
        positions,
        faces,
        corners: corners.len(),
    })
}

/// A non-finite corner (an f32 overflow in the exporter, a damaged record) is the file's fault;
/// checked before the tolerance is derived from the bounding box, which it would make infinite.
fn check_finite_corners(corners: &[Vec3]) -> Result<()> {
    match corners
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        None => Ok(()),
        Some(i) => {
            let p = corners[i];
            Err(Error::format_at(
                FMT,
                format!(
                    "corner {} of facet {} has a non-finite coordinate ({}, {}, {})",
                    i % 3 + 1,
                    i / 3 + 1,
                    p.x,
                    p.y,
                    p.z
                ),
                format!("facet {}", i / 3 + 1),
            ))
        }
    }
}

fn raw_corners(bytes: &[u8]) -> Result<Vec<Vec3>> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if Some(bytes.len()) == n.checked_mul(50).and_then(|s| s.checked_add(84)) {
            let mut out = Vec::with_capacity(3 * n);
            for rec in bytes[84..].chunks_exact(50) {
                for c in 0..3 {
                    let o = 12 + 12 * c;
                    let f = |k: usize| {
                        let s = o + 4 * k;
                        f32::from_le_bytes([rec[s], rec[s + 1], rec[s + 2], rec[s + 3]]) as f64
                    };
                    out.push(Vec3::new(f(0), f(1), f(2)));
                }
            }
            return Ok(out);
        }
    }
    let size_mismatch = || {
        if bytes.len() >= 84 {
            let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]);
            Error::format(
                FMT,
                format!(
                    "binary STL declares {n} triangles ({} bytes) but the file has {} bytes; \
                     it is truncated or not STL",
                    84 + 50 * n as u64,
                    bytes.len()
                ),
            )
        } else {
            Error::format(FMT, "file is neither binary STL nor ASCII `solid`")
        }
    };
    let head = &bytes[..bytes.len().min(512)];
    let text_start = head
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(0);
    if !head[text_start..].starts_with(b"solid") {
        return Err(size_mismatch());
    }
    // Binary files may start with `solid` too; one that is not text is a damaged binary file.
    let text = std::str::from_utf8(bytes).map_err(|_| size_mismatch())?;
    let mut out = Vec::new();
    // A file cut short (a failed download, a full disk) still parses up to the cut; only the
    // closing keywords show that it ended where its writer meant it to.
    let mut open_facet: Option<usize> = None;
    let mut ended = false;
    for (n, line) in text.lines().enumerate() {
        let mut w = line.split_ascii_whitespace();
        let key = w.next();
        match key {
            Some("facet") => {
                if let Some(f) = open_facet {
                    return Err(Error::format_at(
                        FMT,
                        format!("facet opened at line {f} has no `endfacet`"),
                        format!("line {}", n + 1),
                    ));
                }
                open_facet = Some(n + 1);
            }
            Some("endfacet") => open_facet = None,
            Some("endsolid") => ended = true,
            _ => {}
        }
        if key == Some("vertex") {
            let mut c = [0.0; 3];
            for slot in &mut c {
                *slot = w
                    .next()
                    .and_then(|s| s.parse::<f64>().ok())
                    .ok_or_else(|| {
                        Error::format_at(
                            FMT,
                            "vertex needs three numbers",
                            format!("line {}", n + 1),
                        )
                    })?;
            }
            out.push(Vec3::new(c[0], c[1], c[2]));
        }
    }
    if let Some(f) = open_facet {
        return Err(Error::format_at(
            FMT,
            "ASCII STL is truncated: facet has no `endfacet`",
            format!("line {f}"),
        ));
    }
    if !ended {
        return Err(Error::format(
            FMT,
            "ASCII STL is truncated: no `endsolid` at the end",
        ));
    }
    if out.len() % 3 != 0 {
        return Err(Error::format(
            FMT,
            format!("{} vertices is not a whole number of triangles", out.len()),
        ));
    }
    Ok(out)
}

/// Binary STL of a triangle mesh: an 80-byte header, the triangle count, then per triangle its
/// unit normal (from the corners, counter-clockwise; zero for a degenerate triangle) and three
/// corners as f32, each record closed by a zero attribute word.
///
/// Errors: a coordinate beyond the range of f32 (STL stores nothing wider), more than 2³²−1
/// triangles, a face referring to a missing vertex.
pub fn encode_binary_stl(positions: &[Vec3], faces: &[[u32; 3]]) -> Result<Vec<u8>> {
    super::mesh_formats::check_face_indices(positions.len(), faces)?;
    let count = u32::try_from(faces.len()).map_err(|_| {
        Error::InvalidInput(format!(
            "{} triangles do not fit the 32-bit count of a binary STL file",
            faces.len()
        ))
    })?;
    if let Some(v) = positions.iter().position(|p| {
        p.iter()
            .any(|c| c.is_nan() || c.abs() > f64::from(f32::MAX))
    }) {
        return Err(Error::InvalidInput(format!(
            "vertex {v} at {:?} is beyond the f32 range STL stores",
            positions[v].as_slice()
        )));
    }
    let mut bytes = Vec::with_capacity(84 + 50 * faces.len());
    let mut header = [b' '; 80];
    header[..24].copy_from_slice(b"binary STL from curvkit ");
    bytes.extend_from_slice(&header);
    bytes.extend_from_slice(&count.to_le_bytes());
    for t in faces {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        let normal = (b - a)
            .cross(&(c - a))
            .try_normalize(0.0)
            .unwrap_or_default();
        for v in std::iter::once(normal).chain([a, b, c]) {
            for x in v.iter() {
                bytes.extend_from_slice(&(*x as f32).to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0, 0]);
    }
    Ok(bytes)
}

/// Writes a triangle mesh as binary STL ([`encode_binary_stl`]).
pub fn write_stl(path: &Path, positions: &[Vec3], faces: &[[u32; 3]]) -> Result<()> {
    crate::io::atomic::write_atomically(path, &encode_binary_stl(positions, faces)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binary(tris: &[[Vec3; 3]]) -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b[..5].copy_from_slice(b"solid");
        b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
        for t in tris {
            b.extend_from_slice(&[0u8; 12]);
            for p in t {
                for c in p.iter() {
                    b.extend_from_slice(&(*c as f32).to_le_bytes());
                }
            }
            b.extend_from_slice(&[0, 0]);
        }
        b
    }

    fn tetra() -> Vec<[Vec3; 3]> {
        let p = [
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(-1.0, -1.0, 1.0),
        ];
        [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]
            .iter()
            .map(|t| t.map(|i| p[i]))
            .collect()
    }

    #[test]
    fn binary_and_ascii_weld_into_a_closed_mesh() {
        let b = parse_stl(&binary(&tetra()), WeldTolerance::default()).unwrap();
        assert_eq!((b.positions.len(), b.faces.len(), b.corners), (4, 4, 12));
        let mut text = String::from("solid t\n");
        for t in tetra() {
            text.push_str("facet normal 0 0 0\nouter loop\n");
            for p in t {
                text.push_str(&format!("vertex {} {} {}\n", p.x, p.y, p.z));
            }
            text.push_str("endloop\nendfacet\n");
        }
        text.push_str("endsolid t\n");
        let a = parse_stl(text.as_bytes(), WeldTolerance::Exact).unwrap();
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.faces, b.faces);
        let mesh = crate::surface::mesh::TriMesh::new(a.positions, a.faces).unwrap();
        assert!(mesh.report().is_closed_manifold());
    }

    #[test]
    fn truncated_and_foreign_files_are_clear_errors() {
        let b = binary(&tetra());
        let e = parse_stl(&b[..b.len() - 10], WeldTolerance::Exact).unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        assert!(parse_stl(b"hello", WeldTolerance::Exact).is_err());
        assert!(parse_stl(b"solid x\nvertex 0 0 0\nendsolid\n", WeldTolerance::Exact).is_err());
        assert!(parse_stl(b"solid x\nendsolid\n", WeldTolerance::Exact).is_err());
    }

    #[test]
    fn ascii_cut_mid_facet_or_without_endsolid_is_truncated() {
        let mut text = String::from("solid t\n");
        for t in tetra() {
            text.push_str("facet normal 0 0 0\nouter loop\n");
            for p in t {
                text.push_str(&format!("vertex {} {} {}\n", p.x, p.y, p.z));
            }
            text.push_str("endloop\nendfacet\n");
        }
        let cut = format!("{text}fac");
        let e = parse_stl(cut.as_bytes(), WeldTolerance::Exact).unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        let mid = &text[..text.len() - 30];
        let e = parse_stl(mid.as_bytes(), WeldTolerance::Exact).unwrap_err();
        assert!(
            e.to_string().contains("truncated") && e.to_string().contains("line"),
            "{e}"
        );
        text.push_str("endsolid t\n");
        assert!(parse_stl(text.as_bytes(), WeldTolerance::Exact).is_ok());
    }

    #[test]
    fn binary_writing_round_trips_to_f32_and_refuses_what_stl_cannot_hold() {
        let positions = vec![
            Vec3::new(0.1, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        let faces = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
        let bytes = encode_binary_stl(&positions, &faces).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * faces.len());
        assert!(!bytes.starts_with(b"solid"));
        let back = parse_stl(&bytes, WeldTolerance::Exact).unwrap();
        assert_eq!(back.faces.len(), faces.len());
        assert_eq!(back.positions.len(), positions.len());
        for (read, written) in back.faces.iter().zip(&faces) {
            for (r, w) in read.iter().zip(written) {
                let (a, b) = (back.positions[*r as usize], positions[*w as usize]);
                assert!((a - b).norm() <= 1e-7, "{a} vs {b}");
            }
        }
        // the first record's normal is the unit normal of 0, 2, 1: −z
        let normal: Vec<f32> = (0..3)
            .map(|i| f32::from_le_bytes(bytes[84 + 4 * i..88 + 4 * i].try_into().unwrap()))
            .collect();
        assert_eq!(normal, [0.0, 0.0, -1.0]);
        let far = [Vec3::new(1e39, 0.0, 0.0), Vec3::x(), Vec3::y()];
        let e = encode_binary_stl(&far, &[[0, 1, 2]]).unwrap_err();
        assert!(e.to_string().contains("f32"), "{e}");
        let e = encode_binary_stl(&positions, &[[0, 1, 4]]).unwrap_err();
        assert!(e.to_string().contains("face 0"), "{e}");
    }
}
