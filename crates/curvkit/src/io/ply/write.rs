//! Encoding a [`PlyData`] as PLY.

use std::io::Write;

use super::{PlyData, PlyFormat};
use crate::{Error, Result};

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
    for comment in &data.comments {
        if comment.contains(['\n', '\r']) {
            return Err(Error::InvalidInput(format!(
                "PLY comment `{comment}` must be one line"
            )));
        }
        writeln!(out, "comment {comment}").map_err(io)?;
    }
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
