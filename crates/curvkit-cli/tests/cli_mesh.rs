//! `curvkit curvature` on triangle meshes: the bundled bunny through both estimators, a sphere
//! written by the library and read back, .ply output, usage errors and bad files.

use std::path::PathBuf;

use curvkit::Vec3;
use curvkit::io::ply::{PlyData, PlyFormat, read_ply, write_ply};
use curvkit::io::vtk::{self, names};
use curvkit::shapes::mesh::icosphere;

mod common;
use common::{curvkit, example, ok, s, temp_dir};

fn bunny() -> PathBuf {
    example("bunny.ply")
}

#[test]
fn sphere_mesh_gives_h_one_over_r_with_faces_in_the_vtp() {
    let dir = temp_dir("sphere");
    let r = 4.0;
    let m = icosphere(Vec3::zeros(), r, 12).unwrap();
    let input = dir.join("sphere.ply");
    let data = PlyData {
        positions: m.positions().to_vec(),
        faces: m.triangles().to_vec(),
        ..PlyData::default()
    };
    write_ply(&input, &data, PlyFormat::BinaryLittleEndian).unwrap();
    for method in ["auto", "operators", "fit", "tensor"] {
        let out = dir.join(format!("{method}.vtp"));
        let stdout = ok(&curvkit(&[
            "curvature",
            s(&input),
            "-o",
            s(&out),
            "--method",
            method,
        ]));
        assert!(
            stdout.contains("PLY mesh: 1442 vertices, 2880 triangles"),
            "{stdout}"
        );
        assert!(stdout.contains(&format!("mesh/{method}")), "{stdout}");
        let poly = vtk::read_poly_data(&out).unwrap();
        assert_eq!(poly.triangles, m.triangles());
        let h = &poly.array(names::MEAN).unwrap().values;
        for v in h {
            assert!((v - 1.0 / r).abs() < 2e-2 / r, "{method}: H = {v}");
        }
        assert_eq!(
            poly.array(names::DIRECTION_1).is_some(),
            method == "tensor" || method == "fit"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bunny_runs_and_writes_ply_with_integrated_measures() {
    let dir = temp_dir("bunny");
    let out = dir.join("bunny-curvature.ply");
    let stdout = ok(&curvkit(&[
        "curvature",
        s(&bunny()),
        "-o",
        s(&out),
        "--integrated",
    ]));
    assert!(stdout.contains("1839 vertices, 3674 triangles"), "{stdout}");
    let back = read_ply(&out).unwrap();
    assert_eq!(back.faces.len(), 3674);
    let deficit: f64 = back
        .property("IntegratedGaussianCurvature")
        .unwrap()
        .iter()
        .sum();
    assert!(
        (deficit - 4.0 * std::f64::consts::PI).abs() < 1e-9,
        "{deficit}"
    );
    assert!(back.property("VertexArea").is_some());
    assert!(back.property("MeanCurvature").is_some());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn wrong_method_is_usage_and_bad_mesh_is_one_line() {
    let dir = temp_dir("bad");
    let out = dir.join("x.vtp");
    let o = curvkit(&[
        "curvature",
        s(&bunny()),
        "-o",
        s(&out),
        "--method",
        "variation-of-normal",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = curvkit(&[
        "curvature",
        s(&bunny()),
        "-o",
        s(&out),
        "--rings",
        "9",
        "--method",
        "tensor",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("rings"));
    let o = curvkit(&["curvature", s(&bunny()), "-o", s(&out), "--min-angle", "0"]);
    assert_eq!(o.status.code(), Some(2));

    let bad = dir.join("bad.off");
    std::fs::write(&bad, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n").unwrap();
    let o = curvkit(&["curvature", s(&bad), "-o", s(&out)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("bad.off") && stderr.contains("vertex 7"),
        "{stderr}"
    );

    let bytes = std::fs::read(bunny()).unwrap();
    let cut = dir.join("cut.ply");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = curvkit(&["curvature", s(&cut), "-o", s(&out)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr.contains("cut.ply") && stderr.contains("truncated"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn flipped_faces_are_reoriented_unless_kept_and_fit_options_are_checked() {
    let dir = temp_dir("orientation");
    let r = 2.0;
    let m = icosphere(Vec3::zeros(), r, 8).unwrap();
    // Every third face reversed.
    let faces: Vec<[u32; 3]> = m
        .triangles()
        .iter()
        .enumerate()
        .map(|(f, t)| if f % 3 == 0 { [t[0], t[2], t[1]] } else { *t })
        .collect();
    let flipped = faces.len().div_ceil(3);
    let input = dir.join("flipped.ply");
    let data = PlyData {
        positions: m.positions().to_vec(),
        faces,
        ..PlyData::default()
    };
    write_ply(&input, &data, PlyFormat::BinaryLittleEndian).unwrap();
    let out = dir.join("out.vtp");
    let stdout = ok(&curvkit(&["curvature", s(&input), "-o", s(&out)]));
    assert!(
        stdout.contains(&format!("{flipped} faces reoriented")),
        "{stdout}"
    );
    let poly = vtk::read_poly_data(&out).unwrap();
    assert!(
        poly.array(names::MEAN)
            .unwrap()
            .values
            .iter()
            .all(|&h| h > 0.0)
    );
    let stdout = ok(&curvkit(&[
        "curvature",
        s(&input),
        "-o",
        s(&out),
        "--keep-orientation",
        "--method",
        "fit",
        "--degree",
        "3",
        "--rings",
        "3",
    ]));
    assert!(!stdout.contains("reoriented"), "{stdout}");
    for (args, needle) in [
        (vec!["--method", "fit", "--min-angle", "1"], "--min-angle"),
        (
            vec!["--rings", "2", "--radius", "0.5"],
            "--rings or --radius",
        ),
        (vec!["--method", "tensor", "--degree", "3"], "--degree"),
        (vec!["--method", "tensor", "--rings", "6"], "--rings 1 to 4"),
    ] {
        let mut all = vec!["curvature", s(&input), "-o", s(&out)];
        all.extend(args);
        let output = curvkit(&all);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{all:?}: {stderr}");
        assert!(stderr.contains(needle), "{all:?}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
