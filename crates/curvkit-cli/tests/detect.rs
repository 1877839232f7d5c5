//! `curvkit detect` end to end: a trench as a level set, a mesh and a point cloud through the
//! command, the per-sample point data and the regions read back, the summary, and the errors
//! that must leave nothing written.

use std::path::Path;
use std::process::Output;

use curvkit::io::ply;
use curvkit::io::vtk;

mod common;
use common::{curvkit, ok, s, temp_dir};

/// Writes the trench (rotated 30°) in the representation `how` to `path`.
fn trench(path: &Path, how: &str) {
    ok(&curvkit(&[
        "shape",
        "trench",
        "--spacing",
        "0.1",
        "--rotate",
        "30",
        "--as",
        how,
        "-q",
        "-o",
        s(path),
    ]));
}

fn failed(output: &Output, code: i32) -> String {
    assert_eq!(
        output.status.code(),
        Some(code),
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    stderr
}

#[test]
fn a_trench_in_every_representation_gives_markers_types_and_regions() {
    let dir = temp_dir("representations");
    for (how, input) in [
        ("level-set", "t.vti"),
        ("mesh", "t.ply"),
        ("points", "t.xyz"),
    ] {
        let input = dir.join(input);
        trench(&input, how);
        let out = dir.join(format!("{how}.vtp"));
        let regions = dir.join(format!("{how}.json"));
        let boxes = dir.join(format!("{how}.vtu"));
        let stdout = ok(&curvkit(&[
            "detect",
            s(&input),
            "-o",
            s(&out),
            "--regions",
            s(&regions),
            "--boxes",
            s(&boxes),
        ]));
        for line in [
            "detector   curvature",
            "features ",
            "types ",
            "regions ",
            "boxes ",
        ] {
            assert!(stdout.contains(line), "{how}: no `{line}` in\n{stdout}");
        }
        let data = vtk::read_poly_data(&out).unwrap();
        let n = data.points.len();
        let markers = &data.array("FeatureMarkers").unwrap().values;
        let region = &data.array("RegionId").unwrap().values;
        let types = &data.array("SurfaceType").unwrap().values;
        for name in ["ShapeIndex", "Curvedness", "MeanCurvature", "Quality"] {
            assert_eq!(data.array(name).unwrap().values.len(), n, "{how}: {name}");
        }
        let flagged = markers.iter().filter(|&&m| m == 1.0).count();
        assert!(markers.iter().all(|&m| m == 0.0 || m == 1.0));
        assert!(flagged > 0 && flagged < n / 2, "{how}: {flagged} of {n}");
        // every flagged sample is in a region, regions number from 1, unflagged are in none
        for i in 0..n {
            assert_eq!(markers[i] == 1.0, region[i] >= 1.0, "{how}: sample {i}");
            assert!((0.0..=8.0).contains(&types[i]));
        }
        let json = std::fs::read_to_string(&regions).unwrap();
        assert!(json.contains("\"schema\": \"curvkit-regions/1\""), "{how}");
        assert!(std::fs::metadata(&boxes).unwrap().len() > 0);
        // no temporary file is left beside the outputs
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains("partial"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }
}

#[test]
fn ply_output_names_the_classes_in_its_header() {
    let dir = temp_dir("ply");
    let input = dir.join("t.vti");
    trench(&input, "level-set");
    let out = dir.join("t.ply");
    ok(&curvkit(&[
        "detect",
        s(&input),
        "-q",
        "-o",
        s(&out),
        "--regions",
        s(&dir.join("r.json")),
    ]));
    let bytes = std::fs::read(&out).unwrap();
    let header = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    assert!(
        header.contains("comment SurfaceType: 0=invalid 1=peak 2=ridge"),
        "{header}"
    );
    assert!(header.contains("comment FeatureMarkers: 0=not-feature 1=feature"));
    let data = ply::read_ply(&out).unwrap();
    assert!(data.property("FeatureMarkers").is_some());
    assert!(data.property("RegionId").is_some());
}

#[test]
fn the_normal_angle_detector_and_the_threshold_options() {
    let dir = temp_dir("options");
    let input = dir.join("t.vti");
    trench(&input, "level-set");
    let (out, regions) = (dir.join("o.vtp"), dir.join("o.json"));
    let run = |extra: &[&str]| {
        let mut args = vec!["detect", s(&input), "-o", s(&out), "--regions", s(&regions)];
        args.extend_from_slice(extra);
        curvkit(&args)
    };
    let stdout = ok(&run(&[
        "--detector",
        "normal-angle",
        "--angle",
        "20",
        "--box",
        "5",
    ]));
    assert!(stdout.contains("detector   normal-angle"), "{stdout}");
    let stdout = ok(&run(&["--threshold", "auto"]));
    assert!(stdout.contains("|H| >"), "{stdout}");
    let stdout = ok(&run(&[
        "--threshold",
        "1",
        "--no-gaussian-test",
        "--margin",
        "0.2",
    ]));
    assert!(
        stdout.contains("|H| > 1.000000\n") || stdout.contains("|H| > 1.000000 "),
        "{stdout}"
    );
    ok(&run(&[
        "--cells",
        "8",
        "--min-region",
        "5",
        "--sampling",
        "viennals",
    ]));
    // usage errors: exit 2, one line
    for bad in [
        &["--threshold", "0"][..],
        &["--threshold", "-1"],
        &["--threshold", "nan"],
        &["--cells", "0"],
        &["--detector", "normal-angle", "--angle", "0"],
        &["--detector", "normal-angle", "--angle", "180"],
        &["--detector", "normal-angle", "--box", "4"],
        &["--angle", "20"],
        &["--no-gaussian-test"],
        &["--threshold", "1", "--cells", "4"],
        &["--margin", "-1"],
        &["--box-efficiency", "1.5"],
        &["--blocking-factor", "3"],
        &["--ratio", "1"],
        &["--flat-tolerance", "0"],
        &["--flat-cells", "-2"],
    ] {
        let stderr = failed(&run(bad), 2);
        assert!(stderr.starts_with("curvkit: "), "{bad:?}: {stderr}");
    }
}

#[test]
fn bad_outputs_and_inputs_leave_nothing_written() {
    let dir = temp_dir("errors");
    let input = dir.join("t.vti");
    trench(&input, "level-set");
    let out = dir.join("o.vtp");
    let missing = dir.join("no-such-folder").join("r.json");
    let stderr = failed(
        &curvkit(&["detect", s(&input), "-o", s(&out), "--regions", s(&missing)]),
        1,
    );
    assert!(stderr.contains("does not exist"), "{stderr}");
    assert!(!out.exists(), "nothing half-written");
    // boxes must be .vtu
    let stderr = failed(
        &curvkit(&[
            "detect",
            s(&input),
            "-o",
            s(&out),
            "--regions",
            s(&dir.join("r.json")),
            "--boxes",
            s(&dir.join("b.vtp")),
        ]),
        2,
    );
    assert!(stderr.contains(".vtu"), "{stderr}");
    let same = dir.join("same.vtp");
    let stderr = failed(
        &curvkit(&["detect", s(&input), "-o", s(&same), "--regions", s(&same)]),
        2,
    );
    assert!(stderr.contains("two outputs"), "{stderr}");
    assert!(!same.exists());
    assert!(!out.exists() && !dir.join("r.json").exists());
    // a mesh whose only triangle has no area: every sample invalid, nothing to detect
    let degenerate = dir.join("degenerate.obj");
    std::fs::write(&degenerate, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    let output = curvkit(&[
        "detect",
        s(&degenerate),
        "-o",
        s(&out),
        "--regions",
        s(&dir.join("r.json")),
    ]);
    let stderr = failed(&output, 1);
    assert!(
        stderr.contains("degenerate.obj") && stderr.contains("invalid"),
        "{stderr}"
    );
    assert!(!out.exists() && !dir.join("r.json").exists());
}
