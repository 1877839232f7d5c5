//! `curvkit convert`, `curvkit reinit` and `--as` on `curvkit curvature`: every representation
//! into every other one it can honestly become, checked against the analytic sphere.

use std::f64::consts::PI;
use std::path::Path;

use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::point_formats::read_point_cloud;
use curvkit::io::stl::WeldTolerance;

mod common;
use common::{curvkit, example, ok, s, temp_dir, valid_mean_curvature};

const R: f64 = 5.0;

/// A signed-distance sphere of radius 5 at spacing 0.25 (20 voxels per radius), or its
/// implicit function |x|² − R².
fn sphere(dir: &Path, name: &str, implicit: bool) -> std::path::PathBuf {
    let path = dir.join(name);
    let mut args = vec!["shape", "sphere", "--radius", "5", "--spacing", "0.25"];
    if implicit {
        args.push("--implicit");
    }
    args.extend(["-o", s(&path)]);
    ok(&curvkit(&args));
    path
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn failure(args: &[&str]) -> (Option<i32>, String) {
    let output = curvkit(args);
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn a_level_set_becomes_a_closed_outward_mesh_and_points_on_the_sphere() {
    let dir = temp_dir("level-set-out");
    let vti = sphere(&dir, "sphere.vti", false);
    for ext in ["ply", "stl", "obj", "off"] {
        let out = dir.join(format!("sphere.{ext}"));
        let stdout = ok(&curvkit(&["convert", s(&vti), "-o", s(&out)]));
        assert!(stdout.contains("mesh of"), "{stdout}");
        let mesh = read_mesh(&out, WeldTolerance::Exact)
            .unwrap()
            .into_mesh()
            .unwrap();
        assert!(mesh.report().is_closed_manifold(), "{ext}");
        let (mut area, mut volume) = (0.0, 0.0);
        for t in mesh.triangles() {
            let [a, b, c] = t.map(|v| mesh.positions()[v as usize]);
            area += 0.5 * (b - a).cross(&(c - a)).norm();
            volume += a.dot(&b.cross(&c)) / 6.0;
        }
        assert!(
            (area / (4.0 * PI * R * R) - 1.0).abs() < 0.01,
            "{ext}: area {area}"
        );
        assert!(
            (volume / (4.0 / 3.0 * PI * R.powi(3)) - 1.0).abs() < 0.01,
            "{ext}: volume {volume} (negative: inward)"
        );
    }
    let xyz = dir.join("sphere.xyz");
    ok(&curvkit(&[
        "convert",
        s(&vti),
        "--to",
        "points",
        "-o",
        s(&xyz),
    ]));
    let cloud = read_point_cloud(&xyz).unwrap();
    let normals = cloud.normals().unwrap();
    assert!(cloud.len() > 1000);
    for (p, n) in cloud.points().iter().zip(&normals) {
        assert!((p.norm() - R).abs() < 0.01 * 0.25, "{p}");
        assert!(n.dot(&(p / p.norm())) > 0.99, "{n} at {p}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The distance to a polyhedron is smooth only at scales above its facets: at a spacing equal to
/// the edge length the level sets near its vertices are spheres of radius |φ| and bias H high
/// (8% here at Δx = 0.25), at twice the edge length the median is within 1%.
#[test]
fn a_mesh_becomes_a_level_set_whose_curvature_matches_the_mesh() {
    let dir = temp_dir("mesh-in");
    let vti = sphere(&dir, "sphere.vti", false);
    let ply = dir.join("sphere.ply");
    ok(&curvkit(&["convert", s(&vti), "-o", s(&ply)]));
    let back = dir.join("back.vti");
    ok(&curvkit(&[
        "convert",
        s(&ply),
        "--spacing",
        "0.5",
        "-o",
        s(&back),
    ]));
    let from_mesh_grid = dir.join("back.vtp");
    ok(&curvkit(&["curvature", s(&back), "-o", s(&from_mesh_grid)]));
    let converted_first = valid_mean_curvature(&from_mesh_grid);
    let h = median(converted_first.clone());
    assert!((h * R - 1.0).abs() < 0.02, "median H {h}");
    // --as converts in memory what convert writes: the same curvature, to the f32 of the band
    let on_the_fly = dir.join("as-level-set.vtp");
    let stdout = ok(&curvkit(&[
        "curvature",
        s(&ply),
        "--as",
        "level-set",
        "--spacing",
        "0.5",
        "-o",
        s(&on_the_fly),
    ]));
    assert!(stdout.contains("narrow-band level set"), "{stdout}");
    // the samples come in tile order from the band and in raster order from the dense file
    let sorted = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v
    };
    let (in_memory, converted_first) = (
        sorted(valid_mean_curvature(&on_the_fly)),
        sorted(converted_first),
    );
    assert_eq!(in_memory.len(), converted_first.len());
    for (a, b) in in_memory.iter().zip(&converted_first) {
        assert!((a - b).abs() <= 1e-9 * b.abs(), "{a} vs {b}");
    }
    // the bundled scan converts with the defaults
    let bunny = dir.join("bunny.vti");
    ok(&curvkit(&[
        "convert",
        s(&example("bunny.ply")),
        "-o",
        s(&bunny),
    ]));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn curvature_as_mesh_and_as_points_agree_with_the_level_set() {
    let dir = temp_dir("as");
    let vti = sphere(&dir, "sphere.vti", false);
    for (what, extra) in [("mesh", vec![]), ("points", vec!["-k", "30"])] {
        let out = dir.join(format!("as-{what}.vtp"));
        let mut args = vec!["curvature", s(&vti), "--as", what, "-o", s(&out)];
        args.extend(extra);
        ok(&curvkit(&args));
        let h = median(valid_mean_curvature(&out));
        assert!((h * R - 1.0).abs() < 0.02, "--as {what}: median H {h}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reinitialization_makes_an_implicit_sphere_a_distance_for_the_shape_operator() {
    let dir = temp_dir("reinit");
    let implicit = sphere(&dir, "implicit.vti", true);
    let vti = dir.join("distance.vti");
    let stdout = ok(&curvkit(&["reinit", s(&implicit), "-o", s(&vti)]));
    assert!(
        stdout.contains("before") && stdout.contains("after"),
        "{stdout}"
    );
    let curvature = |input: &Path, name: &str| {
        let out = dir.join(name);
        ok(&curvkit(&[
            "curvature",
            s(input),
            "--method",
            "shape-operator",
            "-o",
            s(&out),
        ]));
        valid_mean_curvature(&out)
            .into_iter()
            .map(|h| (h * R - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let before = curvature(&implicit, "implicit.vtp");
    let after = curvature(&vti, "distance.vtp");
    assert!(after < 0.02 && after * 10.0 < before, "{before} → {after}");
    let band = dir.join("band.vtu");
    ok(&curvkit(&[
        "reinit",
        s(&implicit),
        "--band",
        "4",
        "-o",
        s(&band),
    ]));
    assert!(band.metadata().unwrap().len() > 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn conversions_that_cannot_be_done_honestly_are_refused_before_any_work() {
    let dir = temp_dir("refused");
    let vti = sphere(&dir, "sphere.vti", false);
    let xyz = dir.join("sphere.xyz");
    ok(&curvkit(&["convert", s(&vti), "-o", s(&xyz)]));
    let out = |name: &str| dir.join(name).to_str().unwrap().to_string();
    for (args, needle) in [
        (vec!["convert", s(&xyz), "-o", &out("x.stl")], "point cloud"),
        (
            vec!["convert", s(&xyz), "--to", "level-set", "-o", &out("x.vti")],
            "point cloud",
        ),
        (vec!["convert", s(&vti), "-o", &out("x.pts")], "`.pts`"),
        (
            vec!["convert", s(&vti), "--to", "mesh", "-o", &out("x.xyz")],
            "`.xyz`",
        ),
        (
            vec!["convert", s(&vti), "--spacing", "0.1", "-o", &out("x.ply")],
            "--spacing",
        ),
        (
            vec![
                "curvature",
                s(&vti),
                "--spacing",
                "0.1",
                "-o",
                &out("x.vtp"),
            ],
            "--spacing",
        ),
        (vec!["reinit", s(&xyz), "-o", &out("x.vti")], "level set"),
        (
            vec!["reinit", s(&vti), "--band", "0", "-o", &out("x.vti")],
            "--band",
        ),
        (vec!["reinit", s(&vti), "-o", &out("x.ply")], "`.ply`"),
    ] {
        let (code, stderr) = failure(&args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    for name in ["x.stl", "x.vti", "x.pts", "x.xyz", "x.ply", "x.vtp"] {
        assert!(!dir.join(name).exists(), "{name}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_closed_stdout_ends_the_run_without_a_panic() {
    use std::process::{Command, Stdio};
    let dir = temp_dir("pipe");
    let vti = sphere(&dir, "sphere.vti", false);
    let mut child = Command::new(env!("CARGO_BIN_EXE_curvkit"))
        .args(["curvature", s(&vti), "-o", s(&dir.join("out.vtp"))])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_ne!(output.status.code(), Some(101), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// ViennaLS's own files: curvature on its band where the band allows it, every sample flagged
/// where it does not, and `reinit` widening the band so that the estimator can run.
#[test]
fn viennals_files_run_from_the_command_line_and_reinit_widens_their_band() {
    if !common::python_modules_available("viennals", "viennals==5.10.0") {
        return;
    }
    let dir = temp_dir("lvst");
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../curvkit/tests/python/viennals_inputs.py");
    ok(&std::process::Command::new(common::python())
        .arg(&script)
        .arg(&dir)
        .output()
        .unwrap());
    // the sphere of the script: R = 2 at Δx = 0.25, its band expanded by ViennaLS
    let out = dir.join("sphere.vtp");
    let stdout = ok(&curvkit(&[
        "curvature",
        s(&dir.join("sphere.lvst")),
        "-o",
        s(&out),
    ]));
    assert!(stdout.contains("narrow band of"), "{stdout}");
    let h = median(valid_mean_curvature(&out));
    assert!((h * 2.0 - 1.0).abs() < 0.03, "median H {h}");
    // ViennaLS's default band is too narrow for any stencil: nothing valid, nothing invented
    let narrow = dir.join("narrow.vtp");
    ok(&curvkit(&[
        "curvature",
        s(&dir.join("sphere_narrow.lvst")),
        "-o",
        s(&narrow),
    ]));
    assert!(valid_mean_curvature(&narrow).is_empty());
    let hint = ok(&curvkit(&[
        "curvature",
        s(&dir.join("sphere_narrow.lvst")),
        "-o",
        s(&narrow),
    ]));
    assert!(hint.contains("curvkit reinit"), "{hint}");
    // ViennaLS's ParaView export of the same level set: the same curvature, ViennaLS's own beside it
    let exported = dir.join("exported.vtp");
    let stdout = ok(&curvkit(&[
        "curvature",
        s(&dir.join("sphere.vtu")),
        "-o",
        s(&exported),
    ]));
    assert!(stdout.contains("narrow band of"), "{stdout}");
    let (from_lvst, from_vtu) = (valid_mean_curvature(&out), valid_mean_curvature(&exported));
    assert_eq!(from_lvst.len(), from_vtu.len());
    for (a, b) in from_lvst.iter().zip(&from_vtu) {
        assert!((a - b).abs() < 1e-4, "{a} {b}");
    }
    let cloud = read_point_cloud(&exported).unwrap();
    assert!(
        cloud.field("ViennaLS:MeanCurvatures").is_some(),
        "{:?}",
        cloud.fields().iter().map(|f| &f.name).collect::<Vec<_>>()
    );
    // a sphere through a periodic side (x = ±3 at Δx = 0.25): samples on both sides of the
    // domain, all valid, none at the ghost points beyond it (index −13 or 12: more than Δx/2
    // past the sides, where no sample of the domain's points lies)
    let wrapped = dir.join("periodic.vtp");
    ok(&curvkit(&[
        "curvature",
        s(&dir.join("periodic_sphere.lvst")),
        "-o",
        s(&wrapped),
    ]));
    let samples = curvkit::io::vtk::read_poly_data(&wrapped).unwrap().points;
    let x = samples.iter().map(|p| p.x);
    let (low, high) = x.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    assert!(low < -2.5 && high > 2.5, "x from {low} to {high}");
    assert!(low > -3.125 && high < 2.875, "x from {low} to {high}");
    assert_eq!(valid_mean_curvature(&wrapped).len(), samples.len());
    let widened = dir.join("widened.vti");
    ok(&curvkit(&[
        "reinit",
        s(&dir.join("sphere_narrow.lvst")),
        "-o",
        s(&widened),
    ]));
    let out = dir.join("widened.vtp");
    ok(&curvkit(&["curvature", s(&widened), "-o", s(&out)]));
    assert!(valid_mean_curvature(&out).len() > 600);
    std::fs::remove_dir_all(&dir).unwrap();
}
