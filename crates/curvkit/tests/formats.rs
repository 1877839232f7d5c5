//! The format table: every entry's reader and writers are reached through its extensions, in
//! lower and upper case, and a path the table does not know fails naming what it does know.

use std::path::{Path, PathBuf};

use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::point_formats::{OrientedPoints, read_point_cloud};
use curvkit::io::stl::WeldTolerance;
use curvkit::io::vtk::{VtkWriteOptions, read_poly_data};
use curvkit::io::{
    FORMATS, Format, LevelSetGrid, LevelSetReadOptions, LevelSetWriteOptions, Representation,
    extensions, format_for, read_level_set, write_level_set,
};
use curvkit::surface::level_set::DenseGrid3;
use curvkit::{CurvatureField, Error, NoProgress, Quality, SampleAdjacency, Vec3};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("curvkit-formats-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A tetrahedron: four points, four outward triangles.
fn tetra() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let p = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
    ];
    (p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
}

/// The tetrahedron in each readable mesh or point format, as its files hold it. A format added
/// to the table without a sample here fails the test, so that its reader gets exercised.
fn sample(format: &Format) -> Vec<u8> {
    let (p, f) = tetra();
    match format.name {
        "PLY" => {
            let data = curvkit::io::ply::PlyData {
                positions: p,
                faces: f,
                ..Default::default()
            };
            curvkit::io::ply::encode_ply(&data, curvkit::io::ply::PlyFormat::Ascii).unwrap()
        }
        "OBJ" => {
            let mut s: String = p
                .iter()
                .map(|v| format!("v {} {} {}\n", v.x, v.y, v.z))
                .collect();
            for t in &f {
                s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
            }
            s.into_bytes()
        }
        "OFF" => curvkit::io::off::encode_off(&p, &f).unwrap().into_bytes(),
        "STL" => {
            let mut s = String::from("solid t\n");
            for t in &f {
                s.push_str("facet normal 0 0 0\nouter loop\n");
                for &i in t {
                    let v = p[i as usize];
                    s.push_str(&format!("vertex {} {} {}\n", v.x, v.y, v.z));
                }
                s.push_str("endloop\nendfacet\n");
            }
            s.push_str("endsolid t\n");
            s.into_bytes()
        }
        "XYZ" => b"0 0 0\n1 0 0\n0 1 0\n0 0 1\n".to_vec(),
        "CSV" => b"x,y,z\n0,0,0\n1,0,0\n0,1,0\n0,0,1\n".to_vec(),
        "PTS" => b"4\n0 0 0 1\n1 0 0 2\n0 1 0 3\n0 0 1 4\n".to_vec(),
        "VTK PolyData" | "VTK UnstructuredGrid" => vtk_xml_sample(format.name, &p, &f),
        "legacy VTK" => {
            let mut s = String::from("# vtk DataFile Version 4.2\nt\nASCII\nDATASET POLYDATA\n");
            s.push_str(&format!("POINTS 4 double\n{}\n", coordinates(&p)));
            s.push_str("POLYGONS 4 16\n");
            for t in &f {
                s.push_str(&format!("3 {} {} {}\n", t[0], t[1], t[2]));
            }
            s.into_bytes()
        }
        // The scan formats' samples are the fuzz seeds laspy and pye57 wrote
        // (tests/python/scan_inputs.py), of `sample_points` points.
        "LAS" => std::fs::read(fuzz_seed("las/l12.las")).unwrap(),
        "E57" => std::fs::read(fuzz_seed("e57/two.e57")).unwrap(),
        "PCD" => b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 4\n\
                   HEIGHT 1\nPOINTS 4\nDATA ascii\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
            .to_vec(),
        other => panic!("no sample file for the {other} format"),
    }
}

fn fuzz_seed(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(name)
}

/// The points of `sample(format)`: the tetrahedron's 4, or a scan seed's.
fn sample_points(format: &Format) -> usize {
    match format.name {
        "LAS" => 40,
        "E57" => 42,
        _ => 4,
    }
}

fn coordinates(p: &[Vec3]) -> String {
    p.iter()
        .map(|v| format!("{} {} {}", v.x, v.y, v.z))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The tetrahedron as ascii `.vtp` (polygons) or `.vtu` (triangle cells).
fn vtk_xml_sample(name: &str, p: &[Vec3], f: &[[u32; 3]]) -> Vec<u8> {
    let connectivity: Vec<String> = f.iter().flatten().map(u32::to_string).collect();
    let array = |name: &str, ty: &str, values: &str| {
        format!("<DataArray type=\"{ty}\" Name=\"{name}\" format=\"ascii\">{values}</DataArray>")
    };
    let cells = format!(
        "{}{}",
        array("connectivity", "Int64", &connectivity.join(" ")),
        array("offsets", "Int64", "3 6 9 12")
    );
    let (kind, piece, cells) = if name == "VTK PolyData" {
        (
            "PolyData",
            "NumberOfPolys",
            format!("<Polys>{cells}</Polys>"),
        )
    } else {
        let types = array("types", "UInt8", "5 5 5 5");
        (
            "UnstructuredGrid",
            "NumberOfCells",
            format!("<Cells>{cells}{types}</Cells>"),
        )
    };
    format!(
        "<VTKFile type=\"{kind}\" version=\"1.0\"><{kind}><Piece NumberOfPoints=\"4\" \
         {piece}=\"4\"><Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" \
         format=\"ascii\">{}</DataArray></Points>{cells}</Piece></{kind}></VTKFile>",
        coordinates(p)
    )
    .into_bytes()
}

/// A 4×4×4 grid of a plane φ = x − 1.5.
fn grid() -> DenseGrid3 {
    let values = (0..64).map(|i| (i % 4) as f64 - 1.5).collect();
    DenseGrid3::new([4, 4, 4], Vec3::zeros(), 0.5, values).unwrap()
}

fn field() -> CurvatureField {
    let (p, _) = tetra();
    let mut field = CurvatureField::with_capacity(3, p.len(), "test");
    field.normals = p.iter().map(|_| Vec3::z()).collect();
    field.mean = vec![1.0; p.len()];
    field.gaussian = vec![1.0; p.len()];
    field.principal_first = vec![1.0; p.len()];
    field.principal_second = vec![1.0; p.len()];
    field.quality = vec![Quality::default(); p.len()];
    field.positions = p;
    field
}

/// How many points a written file holds, read back through the table where the format is
/// readable and as VTK PolyData otherwise.
fn points_in(path: &Path, format: &Format) -> usize {
    match format.reader.and_then(|r| r.points()) {
        Some(read) => read(path, &NoProgress).unwrap().len(),
        None => read_poly_data(path).unwrap().points.len(),
    }
}

#[test]
fn every_entry_reads_and_writes_through_its_extensions_in_any_case() {
    let dir = temp_dir("entries");
    let (p, f) = tetra();
    let normals = vec![Vec3::z(); p.len()];
    let read_options = LevelSetReadOptions {
        npy_spacing: Some(0.5),
        ..LevelSetReadOptions::default()
    };
    for format in FORMATS {
        for ext in format.extensions {
            for name in [
                format!("t.{ext}"),
                format!("T.{}", ext.to_ascii_uppercase()),
            ] {
                let path = dir.join(&name);
                assert_eq!(format_for(&path).unwrap().name, format.name, "{name}");
                if let Some(read_band) = format.reader.and_then(|r| r.sparse_level_set()) {
                    // band files are read only (ViennaLS and OpenVDB write them): garbage is
                    // refused as not being one
                    std::fs::write(&path, b"not a level set").unwrap();
                    let e = read_band(&path).unwrap_err();
                    assert!(e.to_string().contains(": not a"), "{name}: {e}");
                    continue;
                }
                if let Some(write) = format.writers.level_set {
                    write(
                        &path,
                        &LevelSetGrid::D3(grid()),
                        &LevelSetWriteOptions::default(),
                    )
                    .unwrap();
                }
                match format.representation() {
                    Some(Representation::LevelSet) => {
                        let LevelSetGrid::D3(back) = read_level_set(&path, &read_options).unwrap()
                        else {
                            panic!("{name}: a 3D grid read back as 2D");
                        };
                        assert_eq!(back.values(), grid().values(), "{name}");
                    }
                    Some(representation) => {
                        std::fs::write(&path, sample(format)).unwrap();
                        if representation != Representation::PointCloud {
                            let mesh = read_mesh(&path, WeldTolerance::default()).unwrap();
                            assert_eq!((mesh.positions.len(), mesh.faces.len()), (4, 4), "{name}");
                        }
                        if representation != Representation::TriangleMesh {
                            let points = read_point_cloud(&path).unwrap().len();
                            assert_eq!(points, sample_points(format), "{name}");
                        }
                    }
                    None => {}
                }
                if let Some(write) = format.writers.field {
                    let mut with_faces = field();
                    with_faces.adjacency = SampleAdjacency::Triangles(f.clone().into());
                    write(&path, &with_faces, &VtkWriteOptions::default()).unwrap();
                    assert_eq!(points_in(&path, format), 4, "{name}");
                }
                if let Some(write) = format.writers.points {
                    let cloud = OrientedPoints {
                        points: &p,
                        normals: Some(&normals),
                        quality: None,
                        fields: &[],
                        dimension: 3,
                    };
                    write(&path, &cloud, &VtkWriteOptions::default()).unwrap();
                    assert_eq!(points_in(&path, format), 4, "{name}");
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn level_set_files_go_through_the_table_and_need_their_options() {
    let dir = temp_dir("level-sets");
    let npy = dir.join("g.npy");
    write_level_set(
        &npy,
        &LevelSetGrid::D3(grid()),
        &LevelSetWriteOptions::default(),
    )
    .unwrap();
    let needs_spacing = |spacing| {
        let options = LevelSetReadOptions {
            npy_spacing: spacing,
            ..LevelSetReadOptions::default()
        };
        matches!(
            read_level_set(&npy, &options),
            Err(Error::InvalidParameter {
                name: "npy_spacing",
                ..
            })
        )
    };
    assert!(needs_spacing(None) && needs_spacing(Some(0.0)) && needs_spacing(Some(f64::NAN)));
    // The spacing is checked before the file is opened.
    let options = LevelSetReadOptions::default();
    assert!(matches!(
        read_level_set(&dir.join("missing.npy"), &options),
        Err(Error::InvalidParameter { .. })
    ));
    // Origin and axes reach the NumPy reader.
    let options = LevelSetReadOptions {
        npy_origin: Vec3::new(1.0, 2.0, 3.0),
        npy_spacing: Some(0.25),
        ..LevelSetReadOptions::default()
    };
    let LevelSetGrid::D3(back) = read_level_set(&npy, &options).unwrap() else {
        panic!("3D grid read as 2D");
    };
    assert_eq!((back.origin(), back.spacing()), (options.npy_origin, 0.25));

    // A known format of another representation, and an unknown one.
    let e = read_level_set(&dir.join("m.obj"), &options).unwrap_err();
    assert!(matches!(e, Error::Unsupported(_)), "{e}");
    assert!(e.to_string().contains(".vti, .npy"), "{e}");
    let e = write_level_set(
        &dir.join("g.vtp"),
        &LevelSetGrid::D3(grid()),
        &LevelSetWriteOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains(".vti, .npy"), "{e}");
    let e = read_level_set(&dir.join("g.dae"), &options).unwrap_err();
    for ext in extensions(|_| true) {
        assert!(e.to_string().contains(&format!(".{ext}")), "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_mesh_read_of_a_non_mesh_file_lists_the_mesh_extensions() {
    let e = read_mesh(Path::new("cloud.xyz"), WeldTolerance::default()).unwrap_err();
    assert!(matches!(e, Error::Unsupported(_)), "{e}");
    assert!(e.to_string().contains(".ply, .obj, .stl, .off"), "{e}");
}
