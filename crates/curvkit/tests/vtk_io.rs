//! VTK XML reader and writer: files written by VTK's own Python writers (tests/data/vtk, made by
//! make_fixtures.py there), round trips in every encoding, and malformed input.

use std::path::{Path, PathBuf};

use curvkit::io::vtk::{
    self, Compressor, DataArray, Encoding, HeaderType, ImageData, VtkWriteOptions, names,
};
use curvkit::{CurvatureField, PrincipalDirections, Quality, SampleAdjacency, ScalarField, Vec3};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/vtk")
        .join(name)
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("curvkit-vtk-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The values make_fixtures.py writes, in x-fastest order over extent (-2..2, 1..4, 0..2).
fn fixture_phi() -> Vec<f64> {
    let mut phi = Vec::new();
    for k in 0..3 {
        for j in 1..5 {
            for i in -2..3 {
                phi.push(f64::from(i + 10 * j + 100 * k));
            }
        }
    }
    phi
}

fn check_fixture(image: &ImageData, file: &str) {
    assert_eq!(image.extent, [-2, 2, 1, 4, 0, 2], "{file}");
    assert_eq!(image.dims(), [5, 4, 3], "{file}");
    assert_eq!(image.origin, Vec3::new(0.5, -1.0, 2.0), "{file}");
    assert_eq!(image.first_point(), Vec3::new(0.0, -0.75, 2.0), "{file}");
    assert_eq!(image.uniform_spacing().unwrap(), 0.25, "{file}");
    assert_eq!(image.active_scalars.as_deref(), Some("phi"), "{file}");
    let phi = fixture_phi();
    assert_eq!(image.scalars(None).unwrap().values, phi, "{file}");
    let f32: Vec<f64> = phi.iter().map(|v| v / 4.0).collect();
    assert_eq!(image.scalars(Some("f32")).unwrap().values, f32, "{file}");
    let i32: Vec<f64> = phi.iter().map(|v| -v).collect();
    assert_eq!(image.scalars(Some("i32")).unwrap().values, i32, "{file}");
    let vec = image.point_data.iter().find(|a| a.name == "vec").unwrap();
    assert_eq!(vec.components, 3);
    assert_eq!(
        &vec.values[..6],
        &[-2.0, 1.0, 0.0, -1.0, 1.0, 0.0],
        "{file}"
    );
    assert!(
        image
            .scalars(Some("vec"))
            .unwrap_err()
            .to_string()
            .contains("3 components")
    );
}

#[test]
fn reads_every_encoding_python_vtk_writes() {
    for file in [
        "default.vti",
        "appended_raw_zlib_uint64.vti",
        "appended_raw_uint32.vti",
        "inline_base64_uint64.vti",
        "inline_base64_zlib_uint32.vti",
        "ascii.vti",
        "appended_raw_zlib_bigendian.vti",
    ] {
        let image = vtk::read_image_data(&fixture(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        check_fixture(&image, file);
    }
}

#[test]
fn non_uniform_spacing_and_rotated_images_are_refused_clearly() {
    let image = vtk::read_image_data(&fixture("nonuniform_spacing.vti")).unwrap();
    let message = image.uniform_spacing().unwrap_err().to_string();
    assert!(
        message.contains("0.25 0.25 0.5 is not uniform"),
        "{message}"
    );
    let message = vtk::read_image_data(&fixture("rotated.vti"))
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("Direction=\"0 -1 0 1 0 0 0 0 1\" is not the identity"),
        "{message}"
    );
}

fn sample_image() -> ImageData {
    let dims = [7usize, 5, 4];
    let n = dims.iter().product::<usize>();
    let phi: Vec<f64> = (0..n)
        .map(|i| (i as f64 * 0.731).sin() * 3.0 - 0.1)
        .collect();
    let vec: Vec<f64> = (0..3 * n).map(|i| i as f64 / 7.0).collect();
    ImageData {
        extent: [3, 9, -2, 2, 10, 13],
        origin: Vec3::new(-1.5, 0.25, 1e-3),
        spacing: [0.125; 3],
        point_data: vec![
            DataArray {
                name: "phi".into(),
                components: 1,
                values: phi,
            },
            DataArray {
                name: "g <&\"'> x".into(),
                components: 3,
                values: vec,
            },
        ],
        active_scalars: Some("phi".into()),
    }
}

#[test]
fn image_data_round_trips_in_every_encoding() {
    let dir = temp_dir("image");
    let image = sample_image();
    for encoding in [Encoding::Ascii, Encoding::Base64, Encoding::Appended] {
        for header_type in [HeaderType::UInt32, HeaderType::UInt64] {
            for compression in [Compressor::None, Compressor::Zlib, Compressor::Lz4] {
                for float32 in [false, true] {
                    let options = VtkWriteOptions {
                        encoding,
                        compression,
                        header_type,
                        float32,
                        ..VtkWriteOptions::default()
                    };
                    let path = dir.join("round.vti");
                    vtk::write_image_data(&path, &image, &options).unwrap();
                    let back = vtk::read_image_data(&path).unwrap();
                    if float32 {
                        assert_eq!(back.extent, image.extent);
                        for (a, b) in back.point_data.iter().zip(&image.point_data) {
                            assert_eq!(a.name, b.name);
                            for (x, y) in a.values.iter().zip(&b.values) {
                                assert!((x - y).abs() <= 1e-6 * y.abs().max(1.0), "{options:?}");
                            }
                        }
                    } else {
                        assert_eq!(back, image, "{options:?}");
                    }
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn default_output_is_appended_raw_zlib_with_uint64_headers() {
    let dir = temp_dir("default");
    let path = dir.join("d.vti");
    vtk::write_image_data(&path, &sample_image(), &VtkWriteOptions::default()).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    assert!(text.contains("header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\""));
    assert!(text.contains("<AppendedData encoding=\"raw\">"));
    assert!(text.contains("format=\"appended\" offset=\"0\""));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn bytes_of(name: &str) -> Vec<u8> {
    std::fs::read(fixture(name)).unwrap()
}

fn replace_all(bytes: &[u8], from: &str, to: &str) -> Vec<u8> {
    String::from_utf8_lossy(bytes)
        .replace(from, to)
        .into_bytes()
}

fn replace(bytes: &[u8], from: &str, to: &str) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes);
    assert!(text.contains(from), "fixture lacks {from}");
    text.replacen(from, to, 1).into_bytes()
}

#[test]
fn malformed_image_data_gives_a_reason_never_a_panic() {
    let raw = bytes_of("appended_raw_zlib_uint64.vti");
    let ascii = bytes_of("ascii.vti");
    // Offset of the `_` that opens the appended data.
    let start = raw.windows(2).position(|w| w == b" _").unwrap();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty file", Vec::new(), "no XML element"),
        ("truncated in the XML", raw[..300].to_vec(), "truncated"),
        (
            "truncated in the data",
            raw[..start + 100].to_vec(),
            "truncated",
        ),
        (
            "malformed XML",
            replace(&ascii, "</PointData>", "</PointDat>"),
            "closed by",
        ),
        (
            "wrong dimensions",
            replace_all(&ascii, "-2 2 1 4 0 2", "-2 3 1 4 0 2"),
            "holds 60 values but its dimensions need 72",
        ),
        (
            "wrong dimensions, binary",
            replace_all(&raw, "-2 2 1 4 0 2", "-2 2 1 4 0 3"),
            "need 80",
        ),
        (
            "piece differs",
            replace(
                &ascii,
                "<Piece Extent=\"-2 2 1 4 0 2\"",
                "<Piece Extent=\"-2 2 1 4 0 1\"",
            ),
            "not the whole extent",
        ),
        (
            "empty extent",
            replace(
                &ascii,
                "WholeExtent=\"-2 2 1 4 0 2\"",
                "WholeExtent=\"-2 2 1 4 0 -1\"",
            ),
            "holds no points",
        ),
        (
            "unknown type",
            replace(
                &ascii,
                "type=\"Float64\" Name=\"phi\"",
                "type=\"Float16\" Name=\"phi\"",
            ),
            "unknown type `Float16`",
        ),
        (
            "bad number",
            replace(
                &ascii,
                "RangeMax=\"242\">\n        8 ",
                "RangeMax=\"242\">\n        eight ",
            ),
            "`eight` is not a Float64",
        ),
        (
            "unknown format",
            replace(&ascii, "format=\"ascii\"", "format=\"hex\""),
            "unknown format `hex`",
        ),
        (
            "lzma",
            replace(&raw, "vtkZLibDataCompressor", "vtkLZMADataCompressor"),
            "vtkLZMADataCompressor",
        ),
        (
            "wrong type",
            replace(&ascii, "type=\"ImageData\"", "type=\"PolyData\""),
            "file holds PolyData, expected ImageData",
        ),
        ("not vtk", b"<html><body/></html>".to_vec(), "not <VTKFile>"),
        (
            "bad origin",
            replace(&ascii, "Origin=\"0.5 -1 2\"", "Origin=\"0.5 -1\""),
            "does not hold 3 numbers",
        ),
        (
            "offset past end",
            replace(&raw, "offset=\"0\"", "offset=\"999999\""),
            "past the end",
        ),
        (
            "binary garbage",
            b"\x00\x01\x02\xff\xfe".to_vec(),
            "not an XML file",
        ),
    ];
    for (what, bytes, expected) in cases {
        let message = match vtk::parse_image_data(&bytes) {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            message.contains(expected),
            "{what}: {message:?} lacks {expected:?}"
        );
        assert!(
            !message.contains('\n'),
            "{what}: multi-line message {message:?}"
        );
    }
    // Every prefix that cuts into the data fails cleanly (only the closing tags may be lost).
    let data_end = raw.len() - b"\n  </AppendedData>\n</VTKFile>\n".len();
    for cut in (0..data_end).step_by(7) {
        assert!(
            vtk::parse_image_data(&raw[..cut]).is_err(),
            "prefix {cut} accepted"
        );
    }
}

#[test]
fn nan_in_the_level_set_is_named() {
    let ascii = bytes_of("ascii.vti");
    let bytes = replace(&ascii, " 9 10", " nan 10");
    let image = vtk::parse_image_data(&bytes).unwrap();
    let message = image.scalars(None).unwrap_err().to_string();
    assert!(
        message.contains("`phi` holds NaN at point (-1, 1, 0)"),
        "{message}"
    );
}

#[test]
fn missing_files_name_the_path() {
    let message = vtk::read_image_data(Path::new("/nonexistent/x.vti"))
        .unwrap_err()
        .to_string();
    assert!(message.starts_with("/nonexistent/x.vti: "), "{message}");
}

fn sample_field(n: usize) -> CurvatureField {
    let mut field = CurvatureField::with_capacity(3, n, "test/method");
    for i in 0..n {
        let t = i as f64 * 0.1;
        field.positions.push(Vec3::new(t.cos(), t.sin(), t));
        field.normals.push(Vec3::new(t.cos(), t.sin(), 0.0));
        field.mean.push(1.0 + t);
        field.gaussian.push(t * t);
        field.principal_first.push(1.0 + 2.0 * t);
        field.principal_second.push(1.0);
        field.quality.push(if i % 3 == 0 {
            Quality::BOUNDARY
        } else {
            Quality::GOOD
        });
    }
    field.sample_positions = Some(field.positions.iter().map(|p| p * 1.01).collect());
    field.directions = Some(PrincipalDirections {
        first: vec![Vec3::x(); n],
        second: vec![Vec3::y(); n],
    });
    field.extra.push(ScalarField {
        name: "VertexArea".into(),
        values: (0..n).map(|i| i as f64).collect(),
    });
    field
}

fn vec3s(array: &DataArray) -> Vec<Vec3> {
    assert_eq!(array.components, 3, "{}", array.name);
    array
        .values
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect()
}

#[test]
fn poly_data_carries_every_field_in_every_encoding() {
    let dir = temp_dir("poly");
    let field = sample_field(50);
    let triangles = [[0u32, 1, 2], [2, 3, 4]];
    for encoding in [Encoding::Ascii, Encoding::Base64, Encoding::Appended] {
        for compression in [Compressor::None, Compressor::Zlib, Compressor::Lz4] {
            for tris in [None, Some(&triangles[..])] {
                let options = VtkWriteOptions {
                    encoding,
                    compression,
                    ..VtkWriteOptions::default()
                };
                let path = dir.join("f.vtp");
                let mut field = field.clone();
                if let Some(t) = tris {
                    field.adjacency = SampleAdjacency::Triangles(t.to_vec().into());
                }
                vtk::write_poly_data(&path, &field, &options).unwrap();
                let back = vtk::read_poly_data(&path).unwrap();
                assert_eq!(back.points, field.positions);
                let scalar = |name| &back.array(name).unwrap_or_else(|| panic!("{name}")).values;
                assert_eq!(scalar(names::MEAN), &field.mean);
                assert_eq!(scalar(names::GAUSSIAN), &field.gaussian);
                assert_eq!(scalar(names::PRINCIPAL_1), &field.principal_first);
                assert_eq!(scalar(names::PRINCIPAL_2), &field.principal_second);
                let q: Vec<f64> = field.quality.iter().map(|q| f64::from(q.bits())).collect();
                assert_eq!(scalar(names::QUALITY), &q);
                assert_eq!(scalar("VertexArea"), &field.extra[0].values);
                assert_eq!(vec3s(back.array(names::NORMALS).unwrap()), field.normals);
                let d = field.directions.as_ref().unwrap();
                assert_eq!(vec3s(back.array(names::DIRECTION_1).unwrap()), d.first);
                assert_eq!(vec3s(back.array(names::DIRECTION_2).unwrap()), d.second);
                assert_eq!(
                    vec3s(back.array(names::SAMPLE_POSITION).unwrap()),
                    *field.sample_positions.as_ref().unwrap()
                );
                match tris {
                    None => assert_eq!((back.vertex_count, back.triangles.len()), (50, 0)),
                    Some(t) => assert_eq!((back.vertex_count, back.triangles.as_slice()), (0, t)),
                }
                let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
                assert!(text.contains("Name=\"Quality:boundary\""));
                assert!(text.contains("1=boundary, 2=degenerate"));
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Georeferenced samples (a UTM easting and northing, 1 mm apart) written as Float32: without
/// an offset they collapse onto Float32's 3 cm and 25 cm steps there; relative to a stated
/// offset they keep the millimetres, and reading adds the offset back (points and sample
/// positions), in every encoding, including VTK's own reader's view of the stored numbers.
#[test]
fn float32_positions_relative_to_an_offset_keep_georeferenced_precision() {
    let dir = temp_dir("poly-offset");
    let origin = Vec3::new(500_000.0, 4_000_000.0, 300.0);
    let mut field = sample_field(40);
    for (i, p) in field.positions.iter_mut().enumerate() {
        *p = origin + Vec3::new(1e-3 * i as f64, 2e-3 * i as f64, 0.5e-3 * i as f64);
    }
    field.sample_positions = Some(
        field
            .positions
            .iter()
            .map(|p| p + Vec3::z() * 1e-3)
            .collect(),
    );
    let worst = |back: &vtk::PolyData| {
        let samples = vec3s(back.array(names::SAMPLE_POSITION).unwrap());
        let expected = field.sample_positions.as_ref().unwrap();
        back.points
            .iter()
            .zip(&field.positions)
            .chain(samples.iter().zip(expected))
            .map(|(a, b)| (a - b).norm())
            .fold(0.0f64, f64::max)
    };
    let path = dir.join("f.vtp");
    let plain = VtkWriteOptions {
        float32: true,
        ..VtkWriteOptions::default()
    };
    vtk::write_poly_data(&path, &field, &plain).unwrap();
    assert!(worst(&vtk::read_poly_data(&path).unwrap()) > 0.01);
    for encoding in [Encoding::Ascii, Encoding::Base64, Encoding::Appended] {
        let options = VtkWriteOptions {
            encoding,
            position_offset: Vec3::new(500_000.0, 4_000_000.0, 0.0),
            ..plain
        };
        vtk::write_poly_data(&path, &field, &options).unwrap();
        let back = vtk::read_poly_data(&path).unwrap();
        let error = worst(&back);
        assert!(error < 1e-4, "{encoding:?}: {error}");
        let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
        assert!(text.contains("Name=\"PositionOffset\""), "{encoding:?}");
    }
    // a corrupt offset is an error, not shifted garbage
    let ascii = VtkWriteOptions {
        encoding: Encoding::Ascii,
        position_offset: Vec3::new(1.0, 2.0, 3.0),
        ..VtkWriteOptions::default()
    };
    vtk::write_poly_data(&path, &field, &ascii).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let broken = text.replacen(" 1 2 3\n      </Array>", " 1 nan 3\n      </Array>", 1);
    assert!(broken != text, "the offset's ascii values were not found");
    std::fs::write(&path, broken).unwrap();
    let message = vtk::read_poly_data(&path).unwrap_err().to_string();
    assert!(message.contains("PositionOffset"), "{message}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn poly_data_without_optional_fields_has_only_the_standard_arrays() {
    let dir = temp_dir("poly-min");
    let mut field = sample_field(4);
    field.directions = None;
    field.sample_positions = None;
    field.extra.clear();
    let path = dir.join("m.vtp");
    vtk::write_poly_data(&path, &field, &VtkWriteOptions::default()).unwrap();
    let back = vtk::read_poly_data(&path).unwrap();
    let got: Vec<&str> = back.point_data.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(
        got,
        [
            names::MEAN,
            names::GAUSSIAN,
            names::PRINCIPAL_1,
            names::PRINCIPAL_2,
            names::NORMALS,
            names::QUALITY
        ]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn poly_data_writer_rejects_bad_fields_and_triangles() {
    let dir = temp_dir("poly-bad");
    let path = dir.join("b.vtp");
    let mut field = sample_field(3);
    field.adjacency = SampleAdjacency::Triangles(vec![[0, 1, 3]].into());
    let message = vtk::write_poly_data(&path, &field, &VtkWriteOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("triangle index 3 is out of range for 3 points"),
        "{message}"
    );
    let mut ragged = sample_field(3);
    ragged.mean.pop();
    assert!(vtk::write_poly_data(&path, &ragged, &VtkWriteOptions::default()).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn malformed_poly_data_gives_a_reason() {
    let dir = temp_dir("poly-malformed");
    let path = dir.join("t.vtp");
    let mut field = sample_field(4);
    field.adjacency = SampleAdjacency::Triangles(vec![[0, 1, 2], [1, 2, 3]].into());
    let ascii = VtkWriteOptions {
        encoding: Encoding::Ascii,
        ..VtkWriteOptions::default()
    };
    vtk::write_poly_data(&path, &field, &ascii).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let polys = text.find("<Polys>").unwrap();
    let offsets = polys + text[polys..].find("Name=\"offsets\"").unwrap();
    let values = offsets + text[offsets..].find(">\n").unwrap() + 2;
    let end = values + text[values..].find('\n').unwrap();
    let with_offsets = |o: &str| format!("{}          {o}{}", &text[..values], &text[end..]);
    for (offsets, expected) in [
        ("2 6", "2 corners"),
        ("3 7", "need 7"),
        ("3", "holds 1 values"),
    ] {
        let message = vtk::parse_poly_data(with_offsets(offsets).as_bytes())
            .unwrap_err()
            .to_string();
        assert!(
            message.contains(expected),
            "{offsets}: {message:?} lacks {expected:?}"
        );
    }
    assert!(vtk::parse_poly_data(with_offsets("3 6").as_bytes()).is_ok());
    let wrong = text.replacen("type=\"PolyData\"", "type=\"ImageData\"", 1);
    assert!(
        vtk::parse_poly_data(wrong.as_bytes())
            .unwrap_err()
            .to_string()
            .contains("expected PolyData")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reads_poly_data_python_vtk_writes() {
    let poly = vtk::read_poly_data(&fixture("triangles.vtp")).unwrap();
    assert_eq!(poly.points.len(), 4);
    assert_eq!(poly.points[3], Vec3::new(1.0, 1.0, 0.5));
    assert_eq!(poly.triangles, [[0, 1, 2], [1, 3, 2]]);
    assert_eq!(
        poly.array("MeanCurvature").unwrap().values,
        [0.0, 0.5, 1.0, 1.5]
    );
}

#[test]
fn dense_grids_round_trip_through_vti() {
    use curvkit::surface::level_set::{DenseGrid2, DenseGrid3};
    let dir = temp_dir("grid");
    let grid3 = DenseGrid3::from_fn([6, 5, 4], Vec3::new(-1.0, 2.0, 0.5), 0.5, |p| {
        p.norm() - 2.0
    })
    .unwrap();
    let path = dir.join("g3.vti");
    vtk::write_image_data(
        &path,
        &ImageData::from_dense_grid3(&grid3, "phi"),
        &VtkWriteOptions::default(),
    )
    .unwrap();
    let image = vtk::read_image_data(&path).unwrap();
    assert_eq!(image.to_dense_grid3(None).unwrap(), grid3);
    assert!(
        image
            .to_dense_grid2(None)
            .unwrap_err()
            .to_string()
            .contains("not 2D")
    );

    let grid2 =
        DenseGrid2::from_fn([7, 3], curvkit::Vec2::new(0.25, -3.0), 0.125, |p| p.x - 1.0).unwrap();
    let path = dir.join("g2.vti");
    vtk::write_image_data(
        &path,
        &ImageData::from_dense_grid2(&grid2, "phi"),
        &VtkWriteOptions::default(),
    )
    .unwrap();
    let image = vtk::read_image_data(&path).unwrap();
    assert_eq!(image.dims(), [7, 3, 1]);
    assert_eq!(image.to_dense_grid2(Some("phi")).unwrap(), grid2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn python_vti_becomes_a_grid_at_the_extent_start() {
    let image = vtk::read_image_data(&fixture("default.vti")).unwrap();
    let grid = image.to_dense_grid3(None).unwrap();
    assert_eq!(grid.dims(), [5, 4, 3]);
    assert_eq!(grid.origin(), Vec3::new(0.0, -0.75, 2.0));
    assert_eq!(grid.values(), fixture_phi().as_slice());
    let message = vtk::read_image_data(&fixture("nonuniform_spacing.vti"))
        .unwrap()
        .to_dense_grid3(None)
        .unwrap_err()
        .to_string();
    assert!(message.contains("not uniform"), "{message}");
}

#[test]
fn npy_arrays_become_grids() {
    use curvkit::io::npy::{self, AxisOrder};
    let dir = temp_dir("npy-grid");
    let path = dir.join("a.npy");
    // phi[i, j, k] = 100 i + 10 j + k, written in C order.
    let (nx, ny, nz) = (4usize, 3usize, 5usize);
    let c_order: Vec<f64> = (0..nx)
        .flat_map(|i| {
            (0..ny).flat_map(move |j| (0..nz).map(move |k| (100 * i + 10 * j + k) as f64))
        })
        .collect();
    npy::write_npy(&path, &[nx, ny, nz], &c_order).unwrap();
    let array = npy::read_npy(&path).unwrap();
    let grid = array
        .to_dense_grid3(Vec3::new(1.0, 2.0, 3.0), 0.5, AxisOrder::Xyz)
        .unwrap();
    assert_eq!(grid.dims(), [4, 3, 5]);
    assert_eq!(grid.value([3, 2, 4]), Some(324.0));
    assert_eq!(grid.position([1, 0, 0]), Vec3::new(1.5, 2.0, 3.0));
    assert!(
        array
            .to_dense_grid2(curvkit::Vec2::zeros(), 0.5, AxisOrder::Xyz)
            .is_err()
    );
    let message = array
        .to_dense_grid3(Vec3::zeros(), -1.0, AxisOrder::Xyz)
        .unwrap_err()
        .to_string();
    assert!(message.contains("spacing"), "{message}");
    std::fs::remove_dir_all(&dir).unwrap();
}

mod corrupted {
    use super::*;
    use proptest::prelude::*;

    fn sources() -> Vec<Vec<u8>> {
        [
            "appended_raw_zlib_uint64.vti",
            "default.vti",
            "ascii.vti",
            "inline_base64_zlib_uint32.vti",
            "triangles.vtp",
        ]
        .iter()
        .map(|name| bytes_of(name))
        .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

        /// Flipped, inserted and cut bytes anywhere give an error or a value, never a panic.
        #[test]
        fn corrupted_files_never_panic(
            which in 0usize..5,
            edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0u8..3), 1..8),
            cut in prop::option::weighted(0.25, any::<prop::sample::Index>()),
        ) {
            let mut bytes = sources().swap_remove(which);
            for (at, byte, kind) in edits {
                let i = at.index(bytes.len());
                match kind {
                    0 => bytes[i] = byte,
                    1 => bytes.insert(i, byte),
                    _ => { bytes.remove(i); }
                }
            }
            if let Some(cut) = cut {
                bytes.truncate(cut.index(bytes.len()));
            }
            let _ = vtk::parse_image_data(&bytes);
            let _ = vtk::parse_poly_data(&bytes);
            let _ = curvkit::io::npy::parse_npy(&bytes);
        }
    }
}
