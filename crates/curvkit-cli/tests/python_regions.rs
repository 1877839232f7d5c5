//! Independent check of the refinement-region files with Python: `jsonschema` validates the JSON
//! against `docs/regions.schema.json` (draft 2020-12) and VTK's Python package reads the `.vtu`
//! of the boxes (`.ci/run` pip-installs both). The files are made through the library API (the
//! `detect` command that will write them is not here yet): a sphere and a circle as level sets,
//! an icosphere mesh, with a margin and without.
//!
//! Without the Python packages the test prints why and passes, unless `CI` is set: then it
//! fails. `CURVKIT_PYTHON` picks the interpreter (default `python3`).

use std::path::{Path, PathBuf};
use std::process::Command;

use curvkit::convert::{ShapeGridParams, sparse_grid_from_curve, sparse_grid_from_shape};
use curvkit::curvature::{level_set, mesh};
use curvkit::io::regions::write_regions_json;
use curvkit::io::vtk::{Encoding, VtkWriteOptions, write_boxes_vtu};
use curvkit::regions::{BoxParams, RegionParams, find_regions};
use curvkit::shapes::{self, Circle, Sphere};
use curvkit::{CurvatureField, NoProgress, Vec2, Vec3};

mod common;
use common::{python, python_modules_available};
fn write(
    dir: &Path,
    name: &str,
    field: &CurvatureField,
    flags: &[bool],
    params: &RegionParams,
    options: &VtkWriteOptions,
) -> (String, String) {
    let regions = find_regions(field, flags, params).unwrap();
    assert!(!regions.boxes.is_empty(), "{name}: no boxes");
    let json = dir.join(format!("{name}.json"));
    let vtu = dir.join(format!("{name}.vtu"));
    write_regions_json(&json, &regions).unwrap();
    write_boxes_vtu(&vtu, &regions, options).unwrap();
    let s = |p: PathBuf| p.to_str().unwrap().to_string();
    (s(json), s(vtu))
}

#[test]
fn jsonschema_and_python_vtk_read_the_region_files() {
    if !python_modules_available(
        "jsonschema, vtkmodules.vtkIOXML, numpy",
        "jsonschema vtk numpy",
    ) {
        return;
    }
    let dir = std::env::temp_dir().join(format!("curvkit-python-regions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let schema = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/regions.schema.json");
    let schema = schema.to_str().unwrap().to_string();
    let mut files = Vec::new();

    let sphere = Sphere::new(Vec3::zeros(), 2.0).unwrap();
    let grid = sparse_grid_from_shape(&sphere, 0.1, &ShapeGridParams::default()).unwrap();
    let field = level_set::estimate(&grid, &Default::default(), &NoProgress).unwrap();
    let flags: Vec<bool> = field
        .positions
        .iter()
        .map(|p| p.z > 1.5 || p.x.abs() < 0.12)
        .collect();
    let default = RegionParams::default();
    let options = VtkWriteOptions::default();
    files.push(write(&dir, "sphere", &field, &flags, &default, &options));
    let grown = RegionParams {
        margin: 0.25,
        boxes: BoxParams {
            max_box_size: 16,
            blocking_factor: 4,
            ..Default::default()
        },
        ..Default::default()
    };
    let ascii = VtkWriteOptions {
        encoding: Encoding::Ascii,
        float32: true,
        ..Default::default()
    };
    files.push(write(&dir, "sphere-margin", &field, &flags, &grown, &ascii));

    let circle = Circle::new(Vec2::new(0.3, -0.2), 1.5).unwrap();
    let grid = sparse_grid_from_curve(&circle, 0.05, &ShapeGridParams::default()).unwrap();
    let field = level_set::estimate(&grid, &Default::default(), &NoProgress).unwrap();
    let flags: Vec<bool> = field.positions.iter().map(|p| p.y > 0.5).collect();
    files.push(write(&dir, "circle", &field, &flags, &default, &options));

    let ico = shapes::mesh::icosphere(Vec3::zeros(), 1.0, 10).unwrap();
    let field = mesh::estimate(&ico, &Default::default(), &NoProgress).unwrap();
    let flags: Vec<bool> = field.positions.iter().map(|p| p.x > 0.6).collect();
    files.push(write(&dir, "icosphere", &field, &flags, &grown, &options));

    let mut args: Vec<String> = Vec::new();
    for (json, vtu) in &files {
        args.extend([
            "check-json".into(),
            json.clone(),
            schema.clone(),
            "+".into(),
        ]);
        args.extend(["check-vtu".into(), vtu.clone(), json.clone(), "+".into()]);
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/regions_check.py");
    let out = Command::new(python())
        .arg(&script)
        .args(&args)
        .output()
        .expect("run python");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "regions_check.py failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.matches("validates against the schema").count() == files.len(),
        "{stdout}"
    );
    assert!(
        stdout.matches("one per box").count() == files.len(),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
