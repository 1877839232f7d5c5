//! Replays every committed fuzz input — the minimized corpora `fuzz/corpus/<target>/` and the
//! crash reproducers `fuzz/regressions/<target>/` — through the fuzz targets' own bodies
//! (`curvkit::fuzzing`), so that `cargo test` keeps what the fuzzer found without a nightly
//! toolchain or libFuzzer (docs/fuzzing.md).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use curvkit::fuzzing::TARGETS;

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

/// The files of `dir`, sorted; none when it does not exist.
fn inputs(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.expect("readable corpus folder").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Runs `body` on every file, returning the files it panicked on with the panic's message.
fn failures(body: fn(&[u8]), files: &[PathBuf]) -> Vec<String> {
    files
        .iter()
        .filter_map(|file| {
            let data = std::fs::read(file).expect("readable corpus file");
            catch_unwind(AssertUnwindSafe(|| body(&data)))
                .err()
                .map(|panic| {
                    let message = panic
                        .downcast_ref::<String>()
                        .map(String::as_str)
                        .or_else(|| panic.downcast_ref::<&str>().copied())
                        .unwrap_or("(no message)");
                    format!("{}: {message}", file.display())
                })
        })
        .collect()
}

#[test]
fn every_target_has_a_committed_corpus() {
    for (name, _) in TARGETS {
        let corpus = inputs(&fuzz_dir().join("corpus").join(name));
        assert!(!corpus.is_empty(), "fuzz/corpus/{name}/ holds no inputs");
    }
}

#[test]
fn committed_corpora_and_crash_reproducers_keep_every_property() {
    let mut broken = Vec::new();
    for &(name, body) in TARGETS {
        for folder in ["corpus", "regressions"] {
            let files = inputs(&fuzz_dir().join(folder).join(name));
            broken.extend(failures(body, &files));
        }
    }
    assert!(broken.is_empty(), "{}", broken.join("\n"));
}
