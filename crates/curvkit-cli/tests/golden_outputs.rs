//! Bit-for-bit regression of the files the command writes: the bundled examples and analytic
//! shapes through every output format, each file reduced to an FNV-1a digest of its bytes and
//! compared with `tests/data/golden_outputs.txt`. The library's own golden test covers the
//! fields; this one covers the readers, the writers and the CLI's wiring around them.
//!
//! A change that alters a file on purpose re-records the digests
//! (`CURVKIT_RECORD_GOLDEN=1 cargo test -p curvkit-cli --test golden_outputs`) and says in its
//! commit message which files changed and why.

mod common;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use common::{curvkit, example, ok, s, temp_dir};

/// FNV-1a, 64 bit, over a file's bytes.
fn digest(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in &bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x} {}", bytes.len())
}

/// (output file name, arguments before `-o`): every estimator family, every writer and encoding.
fn runs(dir: &Path) -> Vec<(&'static str, Vec<String>)> {
    let torus = s(&example("torus.vti")).to_owned();
    let bunny_mesh = s(&example("bunny.ply")).to_owned();
    let bunny_points = s(&example("bunny.xyz")).to_owned();
    let trench = s(&example("trench.vti")).to_owned();
    let sphere = s(&dir.join("sphere.vti")).to_owned();
    let circle = s(&dir.join("circle.vti")).to_owned();
    let args = |list: &[&str]| list.iter().map(|a| a.to_string()).collect::<Vec<_>>();
    vec![
        (
            "sphere.vti",
            args(&["shape", "sphere", "--radius", "2", "--spacing", "0.25"]),
        ),
        (
            "circle.vti",
            args(&["shape", "circle", "--radius", "1", "--spacing", "0.05"]),
        ),
        (
            "implicit.vti",
            args(&[
                "shape",
                "torus",
                "--major",
                "2",
                "--minor",
                "0.7",
                "--spacing",
                "0.2",
                "--implicit",
            ]),
        ),
        ("torus-general.vtp", args(&["curvature", &torus])),
        (
            "torus-shape-operator-ascii.vtp",
            args(&[
                "curvature",
                &torus,
                "--method",
                "shape-operator",
                "--encoding",
                "ascii",
            ]),
        ),
        (
            "torus-variation-base64.vtp",
            args(&[
                "curvature",
                &torus,
                "--method",
                "variation-of-normal",
                "--encoding",
                "base64",
            ]),
        ),
        (
            "sphere-float32.vtp",
            args(&["curvature", &sphere, "--float32", "--no-compress"]),
        ),
        ("circle.vtp", args(&["curvature", &circle])),
        ("bunny-operators.vtp", args(&["curvature", &bunny_mesh])),
        (
            "bunny-tensor.vtp",
            args(&["curvature", &bunny_mesh, "--method", "tensor"]),
        ),
        (
            "bunny-integrated.ply",
            args(&["curvature", &bunny_mesh, "--integrated"]),
        ),
        (
            "bunny-points.vtp",
            args(&["curvature", &bunny_points, "-k", "20", "--degree", "2"]),
        ),
        (
            "bunny-points-jet3.ply",
            args(&["curvature", &bunny_points, "-k", "20", "--degree", "3"]),
        ),
        ("bunny-normals.xyz", args(&["normals", &bunny_points])),
        ("bunny-normals.vtp", args(&["normals", &bunny_points])),
        (
            "trench-detect.vtp",
            args(&[
                "detect",
                &trench,
                "--regions",
                s(&dir.join(DETECT_SIDE_FILES[0])),
                "--boxes",
                s(&dir.join(DETECT_SIDE_FILES[1])),
            ]),
        ),
        (
            "bunny-detect.ply",
            args(&[
                "detect",
                &bunny_mesh,
                "--detector",
                "normal-angle",
                "--margin",
                "0.01",
                "--regions",
                s(&dir.join(DETECT_SIDE_FILES[2])),
            ]),
        ),
    ]
}

/// The files `curvkit detect` writes beside its `-o` in [`runs`], digested too.
const DETECT_SIDE_FILES: [&str; 3] = [
    "trench-regions.json",
    "trench-boxes.vtu",
    "bunny-regions.json",
];

fn recorded_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden_outputs.txt")
}

#[test]
fn every_output_file_reproduces_its_recorded_bytes() {
    let dir = temp_dir("golden");
    let mut cases = BTreeMap::new();
    for (name, mut args) in runs(&dir) {
        let path = dir.join(name);
        args.push("-o".into());
        args.push(s(&path).into());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        ok(&curvkit(&args));
        cases.insert(name, digest(&path));
    }
    for name in DETECT_SIDE_FILES {
        cases.insert(name, digest(&dir.join(name)));
    }
    let path = recorded_path();
    if std::env::var_os("CURVKIT_RECORD_GOLDEN").is_some() {
        let mut text = String::from(
            "# Digests of the files curvkit writes (tests/golden_outputs.rs): file, FNV-1a of its bytes, length\n",
        );
        for (name, value) in &cases {
            writeln!(text, "{name} {value}").unwrap();
        }
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        return;
    }
    let recorded = std::fs::read_to_string(&path).unwrap();
    let recorded: BTreeMap<&str, &str> = recorded
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.split_once(' '))
        .collect();
    let differences: Vec<String> = cases
        .iter()
        .filter(|(name, value)| recorded.get(*name) != Some(&value.as_str()))
        .map(|(name, value)| format!("{name}: recorded {:?}, now {value}", recorded.get(name)))
        .collect();
    assert!(
        differences.is_empty() && recorded.len() == cases.len(),
        "{} of {} files differ (recorded {}):\n{}",
        differences.len(),
        cases.len(),
        recorded.len(),
        differences.join("\n")
    );
}
