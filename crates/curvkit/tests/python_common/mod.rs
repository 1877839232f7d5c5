//! Running the Python scripts of `tests/python/` that write test inputs with a format's own
//! tool (VTK's writers, ViennaLS). Without the Python packages a test prints why and passes,
//! unless `CI` is set: then it fails, so CI (whose `.ci/run` installs them) cannot skip it
//! silently. `CURVKIT_PYTHON` picks the interpreter (default `python3`).

// Each test binary compiles this module and uses only some of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The Python interpreter: `CURVKIT_PYTHON`, default `python3`.
pub fn python() -> String {
    std::env::var("CURVKIT_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// True when `python()` can `import {modules}`; otherwise the reason is printed (and under CI
/// the test panics). `install` names the pip packages in the messages.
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

/// Runs `tests/python/{script}` with `args`, asserting it succeeds and prints `ok:`.
pub fn run_script(script: &str, args: &[&str]) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/python")
        .join(script);
    let out = Command::new(python())
        .arg(&path)
        .args(args)
        .output()
        .expect("run python");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("ok:"),
        "{script} {args:?} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
