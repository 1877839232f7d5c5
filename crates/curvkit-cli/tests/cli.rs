//! The `curvkit` binary end to end: shapes written, curvature estimated and read back, exit
//! codes and one-line errors on bad input.

use std::path::Path;
use std::process::Output;

use curvkit::io::vtk;

mod common;
use common::{curvkit, ok, s, temp_dir, valid_mean_curvature};

/// Exit code 1 and exactly one stderr line that starts with `prefix` and contains `needle`.
fn fails(output: &Output, prefix: &str, needle: &str) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "stderr: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "not one line: {stderr:?}");
    assert!(
        stderr.starts_with(prefix),
        "{stderr:?} does not start with {prefix:?}"
    );
    assert!(stderr.contains(needle), "{stderr:?} lacks {needle:?}");
}

#[test]
fn sphere_end_to_end_in_vti_and_npy_gives_h_one_over_r() {
    let dir = temp_dir("sphere");
    let vti = dir.join("sphere.vti");
    let npy = dir.join("sphere.npy");
    for out in [&vti, &npy] {
        let stdout = ok(&curvkit(&[
            "shape",
            "sphere",
            "--radius",
            "5",
            "--center",
            "-1,0.5,0",
            "--spacing",
            "0.25",
            "-o",
            s(out),
        ]));
        assert!(stdout.contains("sphere, signed distance"), "{stdout}");
    }
    let image = vtk::read_image_data(&vti).unwrap();
    let grid = image.to_dense_grid3(None).unwrap();
    assert_eq!(image.active_scalars.as_deref(), Some("phi"));
    let [nx, ny, nz] = grid.dims();
    for (i, j, k) in [(nx / 2, ny / 2, nz / 2), (3, ny / 2, nz / 2)] {
        let p = grid.position([i, j, k]);
        let exact = ((p - curvkit::Vec3::new(-1.0, 0.5, 0.0)).norm() - 5.0).clamp(-0.75, 0.75);
        assert!(
            (grid.value([i, j, k]).unwrap() - exact).abs() < 1e-6,
            "({i}, {j}, {k})"
        );
    }
    let out_vti = dir.join("from-vti.vtp");
    let summary = ok(&curvkit(&["curvature", s(&vti), "-o", s(&out_vti)]));
    for line in [
        "samples",
        "H          min",
        "K          min",
        "flagged",
        "time",
        "method     level-set/general",
    ] {
        assert!(summary.contains(line), "summary lacks {line:?}:\n{summary}");
    }
    let h = valid_mean_curvature(&out_vti);
    assert!(h.len() > 1000);
    let worst = h.iter().map(|h| (h - 0.2).abs()).fold(0.0, f64::max);
    assert!(worst < 0.2 * 0.01, "worst |H − 1/R| = {worst}");

    let origin = format!(
        "{},{},{}",
        grid.origin().x,
        grid.origin().y,
        grid.origin().z
    );
    let out_npy = dir.join("from-npy.vtp");
    ok(&curvkit(&[
        "curvature",
        s(&npy),
        "--npy-origin",
        &origin,
        "--npy-spacing",
        "0.25",
        "-o",
        s(&out_npy),
    ]));
    let from_npy = vtk::read_poly_data(&out_npy).unwrap();
    let from_vti = vtk::read_poly_data(&out_vti).unwrap();
    assert_eq!(from_npy.points, from_vti.points);
    assert_eq!(from_npy.point_data, from_vti.point_data);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_shape_writes_a_grid_with_a_surface() {
    let dir = temp_dir("shapes");
    let shapes: [&[&str]; 8] = [
        &["sphere", "--radius", "2"],
        &["plane", "--normal", "0,1,1", "--half-extent", "2"],
        &["cylinder", "--radius", "1.5", "--half-length", "2"],
        &["torus", "--major", "2", "--minor", "0.75"],
        &["ellipsoid", "--semi-axes", "2,1.5,1"],
        &["saddle", "--c", "-0.5", "--half-extent", "2"],
        &["circle", "--radius", "2", "--center", "-1,1"],
        &["ellipse", "--semi-axes", "2,1"],
    ];
    for shape in shapes {
        let out = dir.join(format!("{}.vti", shape[0]));
        let mut args = vec!["shape"];
        args.extend_from_slice(shape);
        args.extend_from_slice(&["--spacing", "0.25", "-o", s(&out)]);
        ok(&curvkit(&args));
        let image = vtk::read_image_data(&out).unwrap();
        let phi = &image.scalars(None).unwrap().values;
        let (lo, hi) = phi
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
        assert!(
            lo < 0.0 && hi > 0.0,
            "{}: no sign change in [{lo}, {hi}]",
            shape[0]
        );
        assert!(
            lo >= -0.75 - 1e-6 && hi <= 0.75 + 1e-6,
            "{}: not clipped to the band: [{lo}, {hi}]",
            shape[0]
        );
        let two_d = matches!(shape[0], "circle" | "ellipse");
        assert_eq!(image.dims()[2] == 1, two_d, "{}", shape[0]);
        let vtp = dir.join(format!("{}.vtp", shape[0]));
        ok(&curvkit(&["curvature", s(&out), "-o", s(&vtp), "--quiet"]));
    }
    // The implicit function of a sphere is |x|² − R², not clipped.
    let out = dir.join("implicit.vti");
    ok(&curvkit(&[
        "shape",
        "sphere",
        "--radius",
        "2",
        "--spacing",
        "0.25",
        "--implicit",
        "-o",
        s(&out),
    ]));
    let image = vtk::read_image_data(&out).unwrap();
    let grid = image.to_dense_grid3(None).unwrap();
    let p = grid.position([0, 0, 0]);
    assert!((grid.value([0, 0, 0]).unwrap() - (p.norm_squared() - 4.0)).abs() < 1e-12);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn circle_curvature_is_one_over_r_in_2d() {
    let dir = temp_dir("circle");
    let vti = dir.join("c.vti");
    let vtp = dir.join("c.vtp");
    ok(&curvkit(&[
        "shape",
        "circle",
        "--radius",
        "4",
        "--spacing",
        "0.125",
        "-o",
        s(&vti),
    ]));
    let summary = ok(&curvkit(&["curvature", s(&vti), "-o", s(&vtp)]));
    assert!(summary.contains("κ          min"), "{summary}");
    let h = valid_mean_curvature(&vtp);
    let worst = h.iter().map(|h| (h - 0.25).abs()).fold(0.0, f64::max);
    assert!(worst < 0.25 * 0.02, "worst |κ − 1/R| = {worst}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bundled_example_runs_with_every_method_and_encoding() {
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data/torus.vti");
    let dir = temp_dir("example");
    for (method, encoding) in [
        ("general", "appended"),
        ("shape-operator", "base64"),
        ("variation-of-normal", "ascii"),
    ] {
        let out = dir.join(format!("{method}.vtp"));
        ok(&curvkit(&[
            "curvature",
            s(&example),
            "--method",
            method,
            "--encoding",
            encoding,
            "-o",
            s(&out),
            "-q",
        ]));
        let h = valid_mean_curvature(&out);
        // Torus R = 6, r = 2: H from 0.125 (inner equator) to 0.3125 (outer).
        let (lo, hi) = h
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, u), &v| (l.min(v), u.max(v)));
        assert!(
            (lo - 0.125).abs() < 0.005 && (hi - 0.3125).abs() < 0.005,
            "{method}: H in [{lo}, {hi}]"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn npy_bytes(values: &[f64], shape: &str) -> Vec<u8> {
    let header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}\n");
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

#[test]
fn bad_input_exits_1_with_one_line_naming_the_file() {
    let dir = temp_dir("bad");
    let good = dir.join("good.vti");
    ok(&curvkit(&[
        "shape",
        "sphere",
        "--radius",
        "2",
        "--spacing",
        "0.25",
        "-o",
        s(&good),
    ]));
    let bytes = std::fs::read(&good).unwrap();
    let out = dir.join("out.vtp");
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "truncated.vti",
            bytes[..bytes.len() / 2].to_vec(),
            "vti: truncated",
        ),
        (
            "malformed.vti",
            b"<VTKFile type=\"ImageData\"><ImageData></VTKFile>".to_vec(),
            "vti: malformed XML",
        ),
        ("empty.vti", Vec::new(), "vti: no XML element"),
        ("nan.npy", npy_bytes(&[f64::NAN; 27], "(3, 3, 3)"), "NaN"),
        (
            "flat.npy",
            npy_bytes(&[1.0; 27], "(3, 3, 3)"),
            "empty input",
        ),
        (
            "short.npy",
            npy_bytes(&[1.0; 8], "(2, 2, 2)"),
            "too small for the curvature stencil",
        ),
    ];
    for (name, content, needle) in cases {
        let path = dir.join(name);
        std::fs::write(&path, content).unwrap();
        let npy = ["--npy-spacing", "1", "--npy-origin", "0,0,0"];
        let options: &[&str] = if name.ends_with(".npy") { &npy } else { &[] };
        let output = curvkit(&[&["curvature", s(&path), "-o", s(&out)], options].concat());
        fails(&output, &format!("curvkit: {}: ", path.display()), needle);
    }
    fails(
        &curvkit(&["curvature", "/nonexistent/in.vti", "-o", s(&out)]),
        "curvkit: /nonexistent/in.vti: ",
        "No such file",
    );
    fails(
        &curvkit(&["curvature", "in.dae", "-o", s(&out)]),
        "curvkit: in.dae: ",
        "unknown input format `.dae`",
    );
    let wrong_extension = curvkit(&["curvature", s(&good), "-o", "out.csv"]);
    let stderr = String::from_utf8_lossy(&wrong_extension.stderr);
    assert_eq!(wrong_extension.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.starts_with("curvkit: out.csv: cannot write `.csv`") && stderr.lines().count() == 1,
        "{stderr}"
    );
    fails(
        &curvkit(&[
            "curvature",
            s(&good),
            "-o",
            s(&dir.join("no/such/dir/out.vtp")),
        ]),
        "curvkit: ",
        "the folder",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Options of another representation are refused, not ignored; the same option on its own
/// representation's input passes this check (and fails later only on the missing file).
#[test]
fn options_of_another_representation_are_refused() {
    for (args, option, input) in [
        (
            &["curvature", "a.vti", "-o", "b.vtp", "-k", "30"][..],
            "--neighbours",
            "a level-set grid",
        ),
        (
            &["curvature", "a.npy", "-o", "b.vtp", "--rings", "2"],
            "--rings",
            "a level-set grid",
        ),
        (
            &["curvature", "a.xyz", "-o", "b.vtp", "--min-angle", "2"],
            "--min-angle",
            "a point cloud",
        ),
        (
            &["curvature", "a.ply", "-o", "b.vtp", "-k", "30"],
            "--neighbours",
            "a triangle mesh",
        ),
        (
            &["curvature", "a.stl", "-o", "b.vtp", "--clamp-to-resolution"],
            "--clamp-to-resolution",
            "a triangle mesh",
        ),
        (
            &[
                "curvature",
                "a.ply",
                "--points",
                "-o",
                "b.vtp",
                "--integrated",
            ],
            "--integrated",
            "a point cloud",
        ),
    ] {
        let output = curvkit(args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(option) && stderr.contains(input),
            "{args:?}: {stderr}"
        );
    }
    for args in [
        &["curvature", "missing.xyz", "-o", "b.vtp", "-k", "30"][..],
        &["curvature", "missing.ply", "-o", "b.vtp", "--rings", "2"],
        &[
            "curvature",
            "missing.vti",
            "-o",
            "b.vtp",
            "--clamp-to-resolution",
        ],
    ] {
        let output = curvkit(args);
        assert_eq!(
            output.status.code(),
            Some(1),
            "{args:?}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
}

#[test]
fn bad_usage_exits_2_and_help_teaches() {
    for args in [
        &["curvature"][..],
        &["curvature", "a.vti"],
        &["curvature", "a.vti", "-o", "b.vtp", "--method", "magic"],
        &["shape", "sphere", "--spacing", "0.25", "-o", "x.vti"],
        &[
            "shape",
            "sphere",
            "--radius",
            "-1",
            "--spacing",
            "0.25",
            "-o",
            "x.vti",
        ],
        &[
            "shape",
            "sphere",
            "--radius",
            "1",
            "--spacing",
            "0",
            "-o",
            "x.vti",
        ],
        &["shape", "cube"],
        &["frobnicate"],
    ] {
        let output = curvkit(args);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let dir = temp_dir("usage");
    let npy = dir.join("a.npy");
    std::fs::write(&npy, npy_bytes(&[1.0; 27], "(3, 3, 3)")).unwrap();
    let output = curvkit(&["curvature", s(&npy), "-o", "b.vtp"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--npy-spacing"));
    std::fs::remove_dir_all(&dir).unwrap();

    let help = ok(&curvkit(&["--help"]));
    assert!(
        help.contains("Examples:") && help.contains("H = +1/R"),
        "{help}"
    );
    let help = ok(&curvkit(&["curvature", "--help"]));
    for needle in [
        "--method",
        "shape-operator",
        "--npy-origin",
        "--npy-spacing",
        "MeanCurvature",
        "world units",
    ] {
        assert!(help.contains(needle), "curvature --help lacks {needle}");
    }
    let help = ok(&curvkit(&["shape", "torus", "--help"]));
    assert!(help.contains("--major") && help.contains("--band") && help.contains("--implicit"));
}

#[test]
fn circle_from_npy_and_array_choice() {
    let dir = temp_dir("npy2d");
    let npy = dir.join("c.npy");
    let vti = dir.join("c.vti");
    ok(&curvkit(&[
        "shape",
        "circle",
        "--radius",
        "3",
        "--spacing",
        "0.125",
        "--band",
        "6",
        "-o",
        s(&npy),
    ]));
    ok(&curvkit(&[
        "shape",
        "circle",
        "--radius",
        "3",
        "--spacing",
        "0.125",
        "--band",
        "6",
        "-o",
        s(&vti),
    ]));
    let image = vtk::read_image_data(&vti).unwrap();
    let o = image.first_point();
    let origin = format!("{},{},0", o.x, o.y);
    let from_npy = dir.join("npy.vtp");
    let from_vti = dir.join("vti.vtp");
    ok(&curvkit(&[
        "curvature",
        s(&npy),
        "--npy-origin",
        &origin,
        "--npy-spacing",
        "0.125",
        "-o",
        s(&from_npy),
        "-q",
    ]));
    ok(&curvkit(&["curvature", s(&vti), "-o", s(&from_vti), "-q"]));
    assert_eq!(
        vtk::read_poly_data(&from_npy).unwrap(),
        vtk::read_poly_data(&from_vti).unwrap()
    );

    // Two arrays, none active: the user must name one.
    let mut two = image.clone();
    two.active_scalars = None;
    let mut shifted = two.point_data[0].clone();
    shifted.name = "shifted".into();
    shifted.values.iter_mut().for_each(|v| *v -= 0.25);
    two.point_data.push(shifted);
    let path = dir.join("two.vti");
    vtk::write_image_data(&path, &two, &vtk::VtkWriteOptions::default()).unwrap();
    let out = dir.join("two.vtp");
    fails(
        &curvkit(&["curvature", s(&path), "-o", s(&out)]),
        &format!("curvkit: {}: ", path.display()),
        "name one",
    );
    fails(
        &curvkit(&["curvature", s(&path), "--array", "nope", "-o", s(&out)]),
        "curvkit: ",
        "no point data array `nope`",
    );
    ok(&curvkit(&[
        "curvature",
        s(&path),
        "--array",
        "shifted",
        "-o",
        s(&out),
        "-q",
    ]));
    // φ − 0.25 is a circle of radius 3.25 (inside the ±6-voxel band, so its stencils see a
    // distance function).
    let h = valid_mean_curvature(&out);
    let worst = h.iter().map(|h| (h * 3.25 - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst < 0.02, "κ·R − 1 up to {worst}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn formats_follow_the_library_table_in_help_messages_and_any_case() {
    let readable = curvkit::io::extensions(|f| f.reader.is_some());
    let dir = temp_dir("formats");
    let out = dir.join("out.vtp");
    let unknown = curvkit(&["curvature", "in.dae", "-o", s(&out)]);
    fails(&unknown, "curvkit: in.dae: ", "unknown input format `.dae`");
    let stderr = String::from_utf8_lossy(&unknown.stderr);
    let help = ok(&curvkit(&["curvature", "--help"]));
    for ext in &readable {
        assert!(stderr.contains(&format!(".{ext}")), "{stderr} lacks .{ext}");
        assert!(help.contains(&format!(".{ext}")), "help lacks .{ext}");
    }

    // Upper-case extensions, for level sets, point clouds and every output kind.
    let npy = dir.join("SPHERE.NPY");
    let args = ["shape", "sphere", "--radius", "3", "--spacing", "0.5"];
    ok(&curvkit(&[&args[..], &["-q", "-o", s(&npy)]].concat()));
    let upper_out = dir.join("OUT.VTP");
    ok(&curvkit(&[
        "curvature",
        s(&npy),
        "--npy-origin",
        "0,0,0",
        "--npy-spacing",
        "0.5",
        "-q",
        "-o",
        s(&upper_out),
    ]));
    assert!(!vtk::read_poly_data(&upper_out).unwrap().points.is_empty());
    // `.xyzn`, read by the library's point reader, is a point-cloud input like `.xyz`.
    let xyzn = dir.join("BUNNY.XYZN");
    std::fs::copy(common::example("bunny.xyz"), &xyzn).unwrap();
    let normals = dir.join("NORMALS.CSV");
    ok(&curvkit(&["normals", s(&xyzn), "-q", "-o", s(&normals)]));
    ok(&curvkit(&["curvature", s(&normals), "-q", "-o", s(&out)]));
    std::fs::remove_dir_all(&dir).unwrap();
}
