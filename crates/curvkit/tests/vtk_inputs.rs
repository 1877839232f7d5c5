//! curvkit reads the `.vtp`, `.vtu` and legacy `.vtk` files VTK's own Python writers produce
//! (`tests/python/vtk_inputs.py`: ascii, inline binary, appended raw and base64, zlib or not,
//! legacy ascii and big-endian binary, versions 4.2 and 5.1) and finds in each what it finds in
//! the same data written as PLY, XYZ text or `.vti`: the same points, triangles and curvature.
//! Also curvkit's own `.vtp` outputs read back as a mesh and as points.

use std::path::{Path, PathBuf};

use curvkit::curvature::mesh::{MeshMethod, MeshParams, estimate};
use curvkit::io::mesh_formats::{MeshData, read_mesh};
use curvkit::io::point_formats::{read_point_cloud, write_point_cloud};
use curvkit::io::stl::WeldTolerance;
use curvkit::io::vtk::{VtkWriteOptions, write_poly_data};
use curvkit::io::{LevelSetGrid, LevelSetReadOptions, read_level_set};
use curvkit::surface::point_cloud::PointCloud;
use curvkit::{CurvatureField, NoProgress, Vec3};

mod python_common;
use python_common::{python_modules_available, run_script, temp_dir};

fn mesh(path: &Path) -> MeshData {
    read_mesh(path, WeldTolerance::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn curvature(data: MeshData) -> CurvatureField {
    let params = MeshParams {
        method: MeshMethod::Operators,
        ..MeshParams::default()
    };
    estimate(&data.into_mesh().unwrap(), &params, &NoProgress).unwrap()
}

fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn max_distance(a: &[Vec3], b: &[Vec3]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
}

/// Legacy ascii holds 6 significant digits of a float: a position moves by 10⁻⁶ of its
/// magnitude and the operators' H and K, which divide by squared edge lengths, by up to 1.5·10⁻⁴
/// (measured); XML ascii is exact to 10⁻⁴; everything binary is exact.
fn tolerance(name: &str) -> f64 {
    match (name.contains("ascii"), name.ends_with(".vtk")) {
        (true, true) => 1e-3,
        (true, false) => 1e-4,
        _ => 0.0,
    }
}

/// A mesh file against the PLY VTK wrote of the same polydata: same vertices, triangles and
/// curvature (the operators' H, K).
fn same_mesh(dir: &Path, name: &str, reference: &str) {
    let (file, reference) = (mesh(&dir.join(name)), mesh(&dir.join(reference)));
    assert_eq!(file.faces, reference.faces, "{name}");
    let tol = tolerance(name);
    let moved = max_distance(&file.positions, &reference.positions);
    assert!(moved <= tol * 1e-1, "{name}: positions differ by {moved}");
    let (a, b) = (curvature(file), curvature(reference));
    let dh = max_difference(&a.mean, &b.mean);
    let dk = max_difference(&a.gaussian, &b.gaussian);
    assert!(
        dh <= tol && dk <= tol,
        "{name}: H differs by {dh}, K by {dk}"
    );
}

fn cloud(path: &Path) -> PointCloud {
    read_point_cloud(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn same_cloud(dir: &Path, name: &str) {
    let (file, reference) = (cloud(&dir.join(name)), cloud(&dir.join("cloud.xyz")));
    let tol = tolerance(name);
    assert!(
        max_distance(&file.points(), &reference.points()) <= tol,
        "{name}"
    );
    let (n, m) = (file.normals().unwrap(), reference.normals().unwrap());
    assert!(max_distance(&n, &m) <= tol, "{name}: normals");
    let intensity = |c: &PointCloud| {
        c.fields()
            .iter()
            .find(|f| f.name == "intensity")
            .map(|f| f.values.clone())
            .unwrap_or_else(|| panic!("{name}: no intensity"))
    };
    assert!(max_difference(&intensity(&file), &intensity(&reference)) <= tol);
}

fn grid(path: &Path) -> curvkit::surface::level_set::DenseGrid3 {
    match read_level_set(path, &LevelSetReadOptions::default()) {
        Ok(LevelSetGrid::D3(g)) => g,
        other => panic!("{}: {other:?}", path.display()),
    }
}

#[test]
fn curvkit_reads_what_vtk_writes() {
    if !python_modules_available("vtkmodules.vtkIOXML, numpy", "vtk numpy") {
        return;
    }
    let dir = temp_dir("vtk-inputs");
    run_script("vtk_inputs.py", &[dir.to_str().unwrap()]);
    for mode in [
        "ascii",
        "binary",
        "appended-raw",
        "appended-raw-u64-zlib",
        "appended-base64",
        "binary-zlib",
    ] {
        same_mesh(&dir, &format!("sphere-{mode}.vtp"), "sphere.ply");
        same_mesh(&dir, &format!("sphere-{mode}.vtu"), "sphere.ply");
    }
    for kind in ["ascii", "binary"] {
        for name in [
            format!("sphere-{kind}.vtk"),
            format!("sphere-{kind}-v42.vtk"),
            format!("sphere-ug-{kind}.vtk"),
        ] {
            same_mesh(&dir, &name, "sphere.ply");
        }
        same_cloud(&dir, &format!("cloud-{kind}.vtk"));
        let (legacy, vti) = (
            grid(&dir.join(format!("grid-{kind}.vtk"))),
            grid(&dir.join("grid.vti")),
        );
        assert_eq!(legacy.dims(), vti.dims());
        assert!((legacy.origin() - vti.origin()).norm() < 1e-12);
        let tol = if kind == "ascii" { 1e-9 } else { 0.0 };
        assert!(
            max_difference(legacy.values(), vti.values()) <= tol,
            "{kind}"
        );
    }
    for name in ["quads.vtp", "quads.vtk"] {
        let data = mesh(&dir.join(name));
        assert_eq!(data.triangulated_polygons, 24 * 24, "{name}");
        same_mesh(&dir, name, "quads.ply");
    }
    for name in ["cloud.vtp", "cloud.vtu"] {
        same_cloud(&dir, name);
        let message = read_mesh(&dir.join(name), WeldTolerance::default())
            .unwrap_err()
            .to_string();
        assert!(message.contains("--points"), "{name}: {message}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn scratch(name: &str) -> PathBuf {
    temp_dir("vtk-round-trip").join(name)
}

#[test]
fn curvkit_reads_its_own_vtp_back() {
    let sphere = curvkit::shapes::mesh::icosphere(Vec3::zeros(), 2.0, 3).unwrap();
    let field = curvature(MeshData {
        positions: sphere.positions().to_vec(),
        faces: sphere.triangles().to_vec(),
        ..MeshData::default()
    });
    let path = scratch("field.vtp");
    write_poly_data(&path, &field, &VtkWriteOptions::default()).unwrap();
    let back = mesh(&path);
    assert_eq!(back.faces, sphere.triangles());
    assert_eq!(back.positions, sphere.positions());
    assert_eq!(back.normals.as_deref(), Some(field.normals.as_slice()));
    let mean = back
        .vertex_properties
        .iter()
        .find(|f| f.name == "MeanCurvature")
        .unwrap();
    assert_eq!(mean.values, field.mean);
    let again = curvature(back);
    assert_eq!(again.mean, field.mean);

    let points = scratch("points.vtp");
    write_point_cloud(&points, sphere.positions(), Some(&field.normals), &[], 3).unwrap();
    let cloud = cloud(&points);
    assert_eq!(cloud.points(), sphere.positions());
    let normals = cloud.normals().unwrap();
    assert!(max_distance(&normals, &field.normals) < 1e-12);
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}
