//! Bad input to the `curvkit` binary: every case ends with exit code 1 (bad input) or 2 (bad
//! usage) and exactly one stderr line naming the file and the problem — never a panic, a hang,
//! a huge allocation or NaN in a written file. Degenerate but readable input runs and flags its
//! samples instead.

use std::path::{Path, PathBuf};
use std::process::Output;

use curvkit::io::vtk;

mod common;
use common::{curvkit, s, temp_dir};

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Exit `code`, one stderr line starting `curvkit: ` that contains every needle, no panic.
fn fails(output: &Output, code: i32, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(code), "stderr: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "not one line: {stderr:?}");
    assert!(stderr.starts_with("curvkit: "), "{stderr:?}");
    for needle in needles {
        assert!(stderr.contains(needle), "{stderr:?} lacks {needle:?}");
    }
}

/// Success, and every array of the written .vtp finite.
fn ok_and_finite(output: &Output, vtp: &Path) {
    assert!(
        output.status.success(),
        "exit {:?}: {}",
        output.status.code(),
        String::from_utf8_lossy(&output.stderr)
    );
    let poly = vtk::read_poly_data(vtp).unwrap();
    for array in &poly.point_data {
        assert!(
            array.values.iter().all(|v| v.is_finite()),
            "{} holds a non-finite value",
            array.name
        );
    }
    assert!(poly.points.iter().all(|p| p.iter().all(|c| c.is_finite())));
}

/// A version-1.0 `.npy` file of little-endian f64 with `shape` in its header and `values`
/// after it (which need not match the shape: that is the point of some tests).
fn npy(shape: &str, values: &[f64]) -> Vec<u8> {
    let mut header =
        format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({shape}), }}").into_bytes();
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(b' ');
    }
    header.push(b'\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend((header.len() as u16).to_le_bytes());
    bytes.extend(header);
    for v in values {
        bytes.extend(v.to_le_bytes());
    }
    bytes
}

/// φ = |x| − 1 on an n³ grid of spacing 0.4 centred at the origin, C order (axis 0 = x).
fn sphere_values(n: usize) -> Vec<f64> {
    let c = (n as f64 - 1.0) / 2.0;
    let mut v = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let p = [i, j, k].map(|a| (a as f64 - c) * 0.4);
                v.push((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0);
            }
        }
    }
    v
}

fn ascii_ply(vertices: &[[f64; 3]], faces: &[[i64; 3]], declared_vertices: Option<u64>) -> String {
    let mut text = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        declared_vertices.unwrap_or(vertices.len() as u64),
        faces.len()
    );
    for v in vertices {
        text += &format!("{} {} {}\n", v[0], v[1], v[2]);
    }
    for f in faces {
        text += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
    }
    text
}

#[test]
fn npy_inputs_that_cannot_be_a_level_set() {
    let dir = temp_dir("npy");
    let out = dir.join("out.vtp");
    let good = npy("9, 9, 9", &sphere_values(9));
    let run = |file: &Path| {
        curvkit(&[
            "curvature",
            s(file),
            "--npy-spacing",
            "0.4",
            "--npy-origin",
            "0,0,0",
            "-o",
            s(&out),
        ])
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.npy", Vec::new(), "not a .npy file"),
        ("cut.npy", good[..good.len() / 2].to_vec(), "truncated"),
        ("header.npy", good[..20].to_vec(), "truncated"),
        // Declares 8·10¹⁵ bytes: refused from the file size, never allocated.
        (
            "huge.npy",
            npy("100000, 100000, 100000", &[0.0; 8]),
            "truncated",
        ),
        (
            "overflow.npy",
            npy("4294967296, 4294967296, 2", &[0.0; 8]),
            "too large",
        ),
        ("one.npy", npy("1, 1, 1", &[-1.0]), "too small"),
        ("flat.npy", npy("5", &[0.0; 5]), "3 axes"),
        (
            "constant.npy",
            npy("5, 5, 5", &[1.0; 125]),
            "no surface points",
        ),
        (
            "no-crossing.npy",
            npy(
                "9, 9, 9",
                &sphere_values(9)
                    .iter()
                    .map(|v| v + 10.0)
                    .collect::<Vec<_>>(),
            ),
            "no surface points",
        ),
        (
            "nan.npy",
            npy("9, 9, 9", &{
                let mut v = sphere_values(9);
                v[4 * 81 + 4 * 9 + 5] = f64::NAN;
                v
            }),
            "NaN",
        ),
        (
            "not-text.npy",
            {
                let mut b = good.clone();
                b[12] = 0xff;
                b[13] = 0xfe;
                b
            },
            "npy",
        ),
    ];
    for (name, bytes, needle) in cases {
        let file = write(&dir, name, bytes);
        fails(&run(&file), 1, &[name, needle]);
    }
    ok_and_finite(&run(&write(&dir, "good.npy", good)), &out);
}

#[test]
fn npy_spacing_out_of_range_is_bad_usage() {
    let dir = temp_dir("npy-spacing");
    let file = write(&dir, "phi.npy", npy("9, 9, 9", &sphere_values(9)));
    let out = dir.join("out.vtp");
    for spacing in ["0", "-0.5", "nan", "inf"] {
        let o = curvkit(&[
            "curvature",
            s(&file),
            "--npy-spacing",
            spacing,
            "--npy-origin",
            "0,0,0",
            "-o",
            s(&out),
        ]);
        fails(&o, 2, &["--npy-spacing", "positive"]);
    }
}

#[test]
fn vti_inputs_that_cannot_be_read() {
    let dir = temp_dir("vti");
    let out = dir.join("out.vtp");
    let shape = dir.join("sphere.vti");
    let o = curvkit(&[
        "shape",
        "sphere",
        "--radius",
        "1",
        "--spacing",
        "0.25",
        "--encoding",
        "ascii",
        "-q",
        "-o",
        s(&shape),
    ]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&shape).unwrap();
    let extent = "0 15 0 15 0 15";
    assert!(text.contains(extent));
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.vti", Vec::new(), "no XML element"),
        (
            "cut.vti",
            text.as_bytes()[..text.len() / 2].to_vec(),
            "truncated",
        ),
        (
            "huge-extent.vti",
            text.replace(extent, "0 999999 0 999999 0 999999")
                .into_bytes(),
            "holds 4096 values",
        ),
        (
            "zero-spacing.vti",
            text.replace("Spacing=\"0.25 0.25 0.25\"", "Spacing=\"0 0 0\"")
                .into_bytes(),
            "spacing",
        ),
        (
            "nan.vti",
            text.replacen(" 0.75 ", " nan ", 1).into_bytes(),
            "NaN",
        ),
        (
            "one-point.vti",
            text.replace(extent, "0 0 0 0 0 0").into_bytes(),
            "need 1",
        ),
        (
            "not-utf8.vti",
            text.replace("Name=\"phi\"", "Name=\"\u{1}phi\"")
                .into_bytes()
                .into_iter()
                .map(|b| if b == 1 { 0xff } else { b })
                .collect(),
            "UTF-8",
        ),
        (
            "random.vti",
            (0..2000u32).map(|i| (i * 7919 % 251) as u8).collect(),
            "vti",
        ),
    ];
    for (name, bytes, needle) in cases {
        let file = write(&dir, name, bytes);
        let o = curvkit(&["curvature", s(&file), "-o", s(&out)]);
        fails(&o, 1, &[name, needle]);
    }
    // A directory where a file should be, and a file that is not there.
    let folder = dir.join("folder.vti");
    std::fs::create_dir_all(&folder).unwrap();
    fails(
        &curvkit(&["curvature", s(&folder), "-o", s(&out)]),
        1,
        &["folder.vti"],
    );
    let missing = dir.join("missing.vti");
    fails(
        &curvkit(&["curvature", s(&missing), "-o", s(&out)]),
        1,
        &["missing.vti"],
    );
    // An output nobody can write.
    let nowhere = dir.join("no-such-dir").join("out.vtp");
    fails(
        &curvkit(&["curvature", s(&shape), "-o", s(&nowhere)]),
        1,
        &["out.vtp"],
    );
}

#[test]
fn shape_options_out_of_range_are_one_line_usage_errors() {
    let dir = temp_dir("shape");
    let out = dir.join("out.vti");
    let sphere = |extra: &[&str]| {
        let mut args = vec!["shape", "sphere", "-o", s(&out)];
        args.extend_from_slice(extra);
        if !extra.contains(&"--spacing") {
            args.extend(["--spacing", "0.25"]);
        }
        curvkit(&args)
    };
    fails(&sphere(&["--radius", "-1"]), 2, &["radius"]);
    fails(
        &sphere(&["--radius", "1", "--spacing", "-1"]),
        2,
        &["spacing"],
    );
    // A band of 1 voxel leaves the stencils reading clipped values: wrong curvature, silently.
    fails(&sphere(&["--radius", "1", "--band", "1"]), 2, &["--band"]);
    fails(&sphere(&["--radius", "1", "--band", "-1"]), 2, &["--band"]);
    fails(&sphere(&["--radius", "1", "--band", "0"]), 2, &["--band"]);
    fails(&sphere(&[]), 2, &["--radius"]);
    // Dense grids past 2 GiB are refused before anything is allocated (this one is 33 GiB).
    fails(
        &sphere(&["--radius", "200", "--spacing", "0.25"]),
        2,
        &["--spacing 0.25", "GiB", "coarser"],
    );
    fails(
        &sphere(&["--radius", "1", "--spacing", "1e-6"]),
        2,
        &["coarser"],
    );
    // |p| of a point near a sphere of radius 1e300 overflows: refused as a parameter.
    fails(
        &sphere(&["--radius", "1e300", "--spacing", "1e299"]),
        2,
        &["radius", "1e±100"],
    );
}

#[test]
fn plane_with_a_normal_of_extreme_magnitude_is_a_real_plane() {
    let dir = temp_dir("plane");
    let out = dir.join("plane.vti");
    let o = curvkit(&[
        "shape",
        "plane",
        "--normal",
        "1e308,1e308,0",
        "--half-extent",
        "1",
        "--spacing",
        "0.25",
        "-q",
        "-o",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let image = vtk::read_image_data(&out).unwrap();
    let phi = &image.point_data[0].values;
    let (lo, hi) = phi
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    assert!(lo < -0.5 && hi > 0.5, "φ spans only [{lo}, {hi}]");
}

#[test]
fn mesh_inputs() {
    let dir = temp_dir("mesh");
    let out = dir.join("out.vtp");
    let octahedron = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let faces = [
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    let run = |file: &Path| curvkit(&["curvature", s(file), "-o", s(&out)]);
    // 10¹² declared vertices: the reader must find the end of the file, not allocate them.
    let huge = write(
        &dir,
        "huge.ply",
        ascii_ply(&octahedron, &faces, Some(1_000_000_000_000)),
    );
    fails(&run(&huge), 1, &["huge.ply"]);
    let mut bad_faces = faces;
    bad_faces[7] = [0, 3, 99];
    let oor = write(&dir, "index.ply", ascii_ply(&octahedron, &bad_faces, None));
    fails(&run(&oor), 1, &["index.ply", "99"]);
    let mut nan = octahedron;
    nan[0][0] = f64::NAN;
    let nan = write(&dir, "nan.ply", ascii_ply(&nan, &faces, None));
    fails(&run(&nan), 1, &["nan.ply", "NaN"]);
    let empty = write(&dir, "empty.ply", "");
    fails(&run(&empty), 1, &["empty.ply"]);
    let no_faces = write(&dir, "none.ply", ascii_ply(&octahedron, &[], None));
    fails(&run(&no_faces), 1, &["none.ply", "no faces"]);
    // Readable but degenerate: runs, flags, writes no NaN.
    let one = write(
        &dir,
        "one.ply",
        ascii_ply(&octahedron[..3], &[[0, 1, 2]], None),
    );
    ok_and_finite(&run(&one), &out);
    let line = [
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 1.0],
        [2.0, 2.0, 2.0],
        [3.0, 3.0, 3.0],
    ];
    let flat = write(
        &dir,
        "degenerate.ply",
        ascii_ply(&line, &[[0, 1, 2], [1, 2, 3], [0, 2, 3]], None),
    );
    ok_and_finite(&run(&flat), &out);
}

#[test]
fn point_cloud_inputs_and_options() {
    let dir = temp_dir("points");
    let out = dir.join("out.vtp");
    let mut sphere = String::new();
    for i in 0..200 {
        // A Fibonacci sphere: deterministic and even.
        let z = 1.0 - (2.0 * i as f64 + 1.0) / 200.0;
        let r = (1.0 - z * z).sqrt();
        let a = i as f64 * 2.399_963_229_728_653;
        sphere += &format!("{} {} {}\n", r * a.cos(), r * a.sin(), z);
    }
    let good = write(&dir, "sphere.xyz", &sphere);
    let one = write(&dir, "one.xyz", "1 2 3\n");
    fails(
        &curvkit(&["curvature", s(&one), "-o", s(&out)]),
        1,
        &["one.xyz", "too few points for the default -k 20"],
    );
    let nan = write(&dir, "nan.xyz", sphere.replacen("\n", "\nnan 0 0\n", 1));
    fails(
        &curvkit(&["curvature", s(&nan), "-o", s(&out)]),
        1,
        &["nan.xyz", "line 2"],
    );
    let duplicates = write(&dir, "same.xyz", "1 2 3\n".repeat(40));
    ok_and_finite(
        &curvkit(&["curvature", s(&duplicates), "-o", s(&out)]),
        &out,
    );
    for (option, value, needle) in [
        ("--radius", "-1", "radius"),
        ("--radius", "0", "radius"),
        ("-k", "0", "k"),
        ("-k", "-3", "-3"),
        ("--degree", "7", "degree"),
    ] {
        let o = curvkit(&["curvature", s(&good), option, value, "-o", s(&out)]);
        fails(&o, 2, &[needle]);
    }
}

#[test]
fn clap_usage_errors_are_one_line() {
    fails(&curvkit(&["curvature"]), 2, &["--output", "<INPUT>"]);
    fails(
        &curvkit(&["curvature", "a.vti", "-o", "b.vtp", "--bogus"]),
        2,
        &["--bogus"],
    );
    fails(
        &curvkit(&["curvature", "a.vti", "-o", "b.vtp", "--method", "magic"]),
        2,
        &["magic", "general"],
    );
}

#[test]
fn normals_output_with_flagged_points_reads_back_into_curvature() {
    let dir = temp_dir("normals-back");
    let mut text = String::new();
    let n = 300;
    for i in 0..n {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
        let r = (1.0 - z * z).sqrt();
        let t = i as f64 * 2.399963;
        text.push_str(&format!("{} {} {}\n", r * t.cos(), r * t.sin(), z));
    }
    // Two far outliers with no neighbours in the radius: their normals are flagged, written 0.
    text.push_str("50 50 50\n-50 60 70\n");
    let input = write(&dir, "cloud.xyz", text);
    for ext in ["xyz", "ply"] {
        let normals = dir.join(format!("normals.{ext}"));
        let out = curvkit(&[
            "normals",
            s(&input),
            "--radius",
            "0.5",
            "-o",
            s(&normals),
            "-q",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let vtp = dir.join(format!("curv-{ext}.vtp"));
        let mut args = vec!["curvature", s(&normals), "-o", s(&vtp), "-q"];
        if ext == "ply" {
            args.push("--points");
        }
        ok_and_finite(&curvkit(&args), &vtp);
    }
}
