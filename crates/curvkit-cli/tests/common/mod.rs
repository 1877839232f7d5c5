//! Helpers shared by the CLI integration tests: run the built binary, a scratch folder per test
//! binary and tag, and the success check that shows what the command printed.

// Each test binary compiles this module and uses only some of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `curvkit` binary built for these tests.
pub fn curvkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_curvkit"))
        .args(args)
        .output()
        .expect("run curvkit")
}

/// A fresh scratch folder, distinct per test binary, tag and process.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "curvkit-{}-{tag}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A path as a command-line argument.
pub fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Asserts the command succeeded (showing its output otherwise) and returns its stdout.
pub fn ok(output: &Output) -> String {
    assert!(
        output.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        output.status.code(),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// A file of the bundled examples in `examples/data/`.
pub fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/data")
        .join(name)
}

/// The Python interpreter of the independent checks: `CURVKIT_PYTHON`, default `python3`.
pub fn python() -> String {
    std::env::var("CURVKIT_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// True when `python()` can run `import {modules}`; otherwise the check is skipped with the
/// reason printed, except under CI (`CI` set), where it panics: CI must not skip it silently.
/// `install` names the pip packages in the messages.
pub fn python_modules_available(modules: &str, install: &str) -> bool {
    let probe = Command::new(python())
        .args(["-c", &format!("import {modules}")])
        .output();
    let reason = match probe {
        Ok(out) if out.status.success() => return true,
        Ok(out) => {
            let stderr = String::from_utf8_lossy(&out.stderr);
            stderr.trim().lines().last().unwrap_or_default().to_string()
        }
        Err(e) => format!("cannot run {}: {e}", python()),
    };
    if std::env::var_os("CI").is_some() {
        panic!("CI is set but `import {modules}` fails ({reason}); .ci/run installs {install}");
    }
    eprintln!("skipping a Python check: {reason} (pip install {install})");
    false
}

/// The mean curvature of the valid samples of a written `.vtp` curvature file.
pub fn valid_mean_curvature(path: &Path) -> Vec<f64> {
    use curvkit::io::vtk::names;
    let poly = curvkit::io::vtk::read_poly_data(path).unwrap();
    let h = &poly.array(names::MEAN).unwrap().values;
    let q = &poly.array(names::QUALITY).unwrap().values;
    let invalid = curvkit::Quality::INVALID.bits();
    h.iter()
        .zip(q)
        .filter(|&(_, &q)| (q as u32) & invalid == 0)
        .map(|(&h, _)| h)
        .collect()
}
