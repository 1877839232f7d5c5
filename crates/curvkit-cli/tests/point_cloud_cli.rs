//! `curvkit curvature` and `curvkit normals` on point clouds, end to end.

use std::path::PathBuf;

use curvkit::io::point_formats::{read_point_cloud, write_point_cloud};
use curvkit::io::vtk::{self, names};
use curvkit::shapes::Sphere;
use curvkit::shapes::sample::uniform;
use curvkit::{Quality, Vec3};

mod common;
use common::{curvkit, example, ok, s, temp_dir};

fn bunny() -> PathBuf {
    example("bunny.xyz")
}

#[test]
fn sphere_cloud_gives_h_one_over_r_in_every_neighbourhood_mode() {
    let dir = temp_dir("sphere");
    let sphere = Sphere::new(Vec3::new(1.0, 2.0, 3.0), 2.0).unwrap();
    let pts = uniform(&sphere, 4000);
    let input = dir.join("sphere.xyz");
    write_point_cloud(&input, &pts, None, &[], 3).unwrap();
    for extra in [
        &["-k", "20"][..],
        &["--radius", "0.3"],
        &["-k", "30", "--radius", "0.3", "--degree", "3"],
        &["--viewpoint", "1,2,3", "--orient", "viewpoint"],
    ] {
        let out = dir.join("sphere.vtp");
        let mut args = vec!["curvature", s(&input), "-o", s(&out)];
        args.extend_from_slice(extra);
        let text = ok(&curvkit(&args));
        assert!(text.contains("method     point-cloud/jet-d"), "{text}");
        let poly = vtk::read_poly_data(&out).unwrap();
        assert_eq!(poly.points.len(), pts.len());
        let h = &poly.array(names::MEAN).unwrap().values;
        let q = &poly.array(names::QUALITY).unwrap().values;
        let valid: Vec<f64> = h
            .iter()
            .zip(q)
            .filter(|&(_, &q)| (q as u32) & Quality::INVALID.bits() == 0)
            .map(|(&h, _)| h)
            .collect();
        assert_eq!(valid.len(), pts.len(), "{extra:?}");
        let sign = if extra.contains(&"viewpoint") {
            -1.0
        } else {
            1.0
        };
        for v in valid {
            assert!((sign * v - 0.5).abs() < 0.05, "{extra:?}: H = {v}");
        }
        for name in [
            names::DIRECTION_1,
            names::NORMALS,
            "JetResidual",
            "JetCondition",
            "NeighbourhoodRadius",
            "SurfaceVariation",
        ] {
            assert!(poly.array(name).is_some(), "{name} missing");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bundled_bunny_runs_and_normals_are_written_in_every_format() {
    let dir = temp_dir("bunny");
    let out = dir.join("bunny.vtp");
    let text = ok(&curvkit(&[
        "curvature",
        s(&bunny()),
        "-k",
        "20",
        "--degree",
        "2",
        "-o",
        s(&out),
    ]));
    assert!(text.contains("samples    1839"), "{text}");
    for ext in ["xyz", "csv", "ply", "vtp"] {
        let out = dir.join(format!("normals.{ext}"));
        ok(&curvkit(&["normals", s(&bunny()), "-o", s(&out), "-q"]));
        if ext != "vtp" {
            let back = read_point_cloud(&out).unwrap();
            assert_eq!(back.len(), 1839);
            assert!(back.normals().is_some());
        } else {
            let poly = vtk::read_poly_data(&out).unwrap();
            assert_eq!(poly.points.len(), 1839);
            for name in [names::NORMALS, names::QUALITY, "SurfaceVariation"] {
                assert!(poly.array(name).is_some(), "{name} missing");
            }
            // normals only: no curvature arrays that would read as a flat surface
            for name in [
                names::MEAN,
                names::GAUSSIAN,
                names::PRINCIPAL_1,
                names::PRINCIPAL_2,
            ] {
                assert!(poly.array(name).is_none(), "{name} written");
            }
        }
    }
    // The written normals drive the orientation of a second run (auto = input normals).
    let with_normals = dir.join("normals.xyz");
    let text = ok(&curvkit(&["curvature", s(&with_normals), "-o", s(&out)]));
    assert!(text.contains("with normals"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_point_cloud_input_and_usage() {
    let dir = temp_dir("bad");
    let out = dir.join("out.vtp");
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "x,y,z\n0,0,0\n1,2,x\n").unwrap();
    let o = curvkit(&["curvature", s(&bad), "-o", s(&out)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("bad.csv") && stderr.contains("line 3"),
        "{stderr}"
    );
    let few = dir.join("few.xyz");
    std::fs::write(&few, "0 0 0\n1 0 0\n0 1 0\n").unwrap();
    // The default k the cloud cannot serve is a problem of the input (exit 1, naming it); a k
    // the user gave is bad usage (exit 2).
    let o = curvkit(&["curvature", s(&few), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("few.xyz") && stderr.contains("below the cloud's 3 points, got k = 20")
    );
    let o = curvkit(&["curvature", s(&few), "-k", "5", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    for args in [
        &["curvature", s(&bunny()), "-k", "3", "-o", s(&out)][..],
        &["curvature", s(&bunny()), "--degree", "5", "-o", s(&out)],
        &["curvature", s(&bunny()), "--radius", "-1", "-o", s(&out)],
        &[
            "curvature",
            s(&bunny()),
            "--orient",
            "viewpoint",
            "-o",
            s(&out),
        ],
        &["normals", s(&bunny()), "--jet-degree", "7", "-o", s(&out)],
    ] {
        assert_eq!(curvkit(args).status.code(), Some(2), "{args:?}");
    }
    let o = curvkit(&["curvature", s(&bunny()), "--orient", "input", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An E57 file of two posed scans written by pye57 (the library's `scan_inputs.py`), or `None`
/// (the reason printed) without pye57.
fn two_scan_e57(dir: &std::path::Path) -> Option<PathBuf> {
    if !common::python_modules_available("pye57", "pye57") {
        return None;
    }
    let path = dir.join("two.e57");
    let script =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../curvkit/tests/python/scan_inputs.py");
    ok(&std::process::Command::new(common::python())
        .arg(script)
        .args(["e57", s(&path), "3000"])
        .output()
        .unwrap());
    Some(path)
}

#[test]
fn e57_normals_per_scan_face_their_scanners() {
    let dir = temp_dir("e57");
    let Some(input) = two_scan_e57(&dir) else {
        return;
    };
    let out = dir.join("normals.vtp");
    ok(&curvkit(&[
        "normals",
        s(&input),
        "--per-scan",
        "-o",
        s(&out),
    ]));
    assert!(!out.exists(), "--per-scan writes the scans only");
    let views = read_point_cloud(PathBuf::from(format!("{}.views.xyz", s(&input)))).unwrap();
    let mut first = 0;
    for scan in 0..2 {
        let file = dir.join(format!("normals-scan{scan}.vtp"));
        let poly = vtk::read_poly_data(&file).unwrap();
        let normals = &poly.normals().expect("normals").values;
        for (i, (p, n)) in poly.points.iter().zip(normals.chunks_exact(3)).enumerate() {
            let scanner = views.position(first + i);
            let n = Vec3::new(n[0], n[1], n[2]);
            assert!(n.dot(&(scanner - p)) >= 0.0, "scan {scan} point {i}");
        }
        first += poly.points.len();
    }
    assert_eq!(first, views.len());
    // The merged cloud orients toward each point's scanner by default: H = +1/R, R = 10.
    let merged = dir.join("merged.vtp");
    ok(&curvkit(&["curvature", s(&input), "-o", s(&merged)]));
    // More than 90% of a file's valid H within 0.02 of 1/R.
    let assert_mostly_outward = |file: &std::path::Path, what: &str| {
        let h = common::valid_mean_curvature(file);
        let outward = h.iter().filter(|h| (**h - 0.1).abs() < 0.02).count();
        assert!(
            outward * 10 > h.len() * 9,
            "{what}: {outward} of {} near 1/R",
            h.len()
        );
    };
    assert_mostly_outward(&merged, "merged");
    // Curvature per scan: one file each, from the scan's own points, oriented toward its
    // scanner, the scans' points together those of the merged cloud.
    let curvature = dir.join("curvature.vtp");
    ok(&curvkit(&[
        "curvature",
        s(&input),
        "--per-scan",
        "-o",
        s(&curvature),
    ]));
    assert!(!curvature.exists(), "--per-scan writes the scans only");
    let mut points = 0;
    for scan in 0..2 {
        let file = dir.join(format!("curvature-scan{scan}.vtp"));
        assert_mostly_outward(&file, &format!("scan {scan}"));
        points += vtk::read_poly_data(&file).unwrap().points.len();
    }
    assert_eq!(points, views.len());
    let text = PathBuf::from(format!("{}.xyz", s(&input)));
    let o = curvkit(&["normals", s(&text), "--per-scan", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    let o = curvkit(&["curvature", s(&text), "--per-scan", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    let summary = dir.join("runs.csv");
    let o = curvkit(&[
        "curvature",
        s(&input),
        "--per-scan",
        "-o",
        s(&curvature),
        "--summary",
        s(&summary),
    ]);
    assert_eq!(o.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}
