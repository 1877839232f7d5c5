//! Running the Python scripts of `tests/python/` that write test inputs with a format's own
//! tool (VTK's writers, ViennaLS). Without the Python packages a test prints why and passes,
//! unless `CI` is set: then it fails, so CI (whose `.ci/run` installs them) cannot skip it
//! silently. `CURVKIT_PYTHON` picks the interpreter (default `python3`); scripts that need a
//! Debian package's Python module (python3-openvdb serves Debian's own Python only) run under
//! [`debian_python`].

// Each test binary compiles this module and uses only some of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The Python interpreter: `CURVKIT_PYTHON`, default `python3`.
pub fn python() -> String {
    std::env::var("CURVKIT_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Debian's own Python, which Debian's Python packages (python3-openvdb) serve:
/// `CURVKIT_DEBIAN_PYTHON`, default `/usr/bin/python3`.
pub fn debian_python() -> String {
    std::env::var("CURVKIT_DEBIAN_PYTHON").unwrap_or_else(|_| "/usr/bin/python3".into())
}

/// True when `python()` can `import {modules}`; otherwise the reason is printed (and under CI
/// the test panics). `install` names the pip packages in the messages.
pub fn python_modules_available(modules: &str, install: &str) -> bool {
    modules_available_in(&python(), modules, &format!("pip install {install}"))
}

/// True when `interpreter` can `import {modules}`; otherwise the reason is printed (and under
/// CI the test panics). `install` is the command that installs them, for the messages.
pub fn modules_available_in(interpreter: &str, modules: &str, install: &str) -> bool {
    let probe = Command::new(interpreter)
        .args(["-c", &format!("import {modules}")])
        .output();
    let reason = match probe {
        Ok(out) if out.status.success() => return true,
        Ok(out) => {
            let stderr = String::from_utf8_lossy(&out.stderr);
            stderr.trim().lines().last().unwrap_or_default().to_string()
        }
        Err(e) => format!("cannot run {interpreter}: {e}"),
    };
    skip(&format!("`import {modules}` fails ({reason})"), install)
}

/// True when `program --help` runs; otherwise the reason is printed (and under CI the test
/// panics).
pub fn program_available(program: &str, install: &str) -> bool {
    match Command::new(program).arg("--help").output() {
        Ok(_) => true,
        Err(e) => skip(&format!("cannot run {program} ({e})"), install),
    }
}

/// Prints why a check is skipped and returns false, or panics under CI.
fn skip(reason: &str, install: &str) -> bool {
    if std::env::var_os("CI").is_some() {
        panic!("CI is set but {reason}; .ci/run does `{install}`");
    }
    eprintln!("skipping a Python check: {reason} ({install})");
    false
}

/// Runs `tests/python/{script}` with `args`, asserting it succeeds and prints `ok:`.
pub fn run_script(script: &str, args: &[&str]) {
    run_script_with(&python(), script, args);
}

/// Runs `tests/python/{script}` under `interpreter` with `args`, asserting it succeeds and
/// prints `ok:`.
pub fn run_script_with(interpreter: &str, script: &str, args: &[&str]) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/python")
        .join(script);
    let out = Command::new(interpreter)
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
