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

use std::path::Path;

use crate::{CurvatureField, Error, Result, ScalarField, Vec3};

mod header;
mod read;
mod write;

pub use read::parse_ply;
pub use write::encode_ply;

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
    /// Header comments written after curvkit's own (the names of label values, e.g.
    /// `SurfaceType: 0=invalid 1=peak …`); not filled on reading.
    pub comments: Vec<String>,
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
        let mut comments = Vec::new();
        for label in &field.labels {
            props.push(ScalarField {
                name: label.name.clone(),
                values: label.values.iter().map(|&v| f64::from(v)).collect(),
            });
            if !label.classes.is_empty() {
                let classes: Vec<String> = label
                    .classes
                    .iter()
                    .map(|(value, class)| format!("{value}={class}"))
                    .collect();
                comments.push(format!("{}: {}", label.name, classes.join(" ")));
            }
        }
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
            comments,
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
    crate::io::atomic::write_atomically(path, &bytes)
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
            comments: Vec::new(),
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

    /// A binary little-endian PLY of 3003 vertices on a grid and `faces` (uchar counts, int
    /// indices), the list preceded by the face property `flags` when `extra_face_property`, and
    /// an edge element after the faces.
    fn binary_triangles(faces: &[Vec<i32>], extra_face_property: bool) -> Vec<u8> {
        let vertices = 3003;
        let mut bytes = format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex {vertices}\nproperty float x\n\
             property float y\nproperty float z\nelement face {}\n{}\
             property list uchar int vertex_indices\nelement edge 1\nproperty int a\n\
             property int b\nend_header\n",
            faces.len(),
            if extra_face_property {
                "property uchar flags\n"
            } else {
                ""
            }
        )
        .into_bytes();
        for i in 0..vertices {
            for c in [(i % 3) as f32, (i / 3) as f32, 0.0] {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        for face in faces {
            if extra_face_property {
                bytes.push(9);
            }
            bytes.push(face.len() as u8);
            for v in face {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0; 8]);
        bytes
    }

    #[test]
    fn triangle_only_faces_read_in_parallel_as_the_sequential_pass_reads_them() {
        let triangles: Vec<Vec<i32>> = (0..3000).map(|k| vec![k, k + 1 + k % 2, k + 3]).collect();
        // Only the vertex list: the parallel path. A face property besides it: the sequential.
        let parallel = parse_ply(&binary_triangles(&triangles, false)).unwrap();
        let sequential = parse_ply(&binary_triangles(&triangles, true)).unwrap();
        assert_eq!(parallel.faces.len(), 3000);
        assert_eq!(parallel, sequential);
        // A quad among triangles, and a bad index late in the file: the sequential pass reads
        // the element, splits the quad and names the first bad face.
        let mut mixed = triangles.clone();
        mixed[1500] = vec![0, 1, 4, 3];
        let d = parse_ply(&binary_triangles(&mixed, false)).unwrap();
        assert_eq!((d.faces.len(), d.triangulated_polygons), (3001, 1));
        assert_eq!(d.faces[1500..1502], [[0, 1, 4], [0, 4, 3]]);
        let mut bad = triangles.clone();
        bad[2000][1] = -1;
        bad[2500][2] = 1 << 30;
        let e = parse_ply(&binary_triangles(&bad, false))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("vertex index -1") && e.contains("face 2000"),
            "{e}"
        );
        // Cut inside the faces: truncated, from either path.
        let whole = binary_triangles(&triangles, false);
        let e = parse_ply(&whole[..whole.len() - 20])
            .unwrap_err()
            .to_string();
        assert!(e.contains("truncated"), "{e}");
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
