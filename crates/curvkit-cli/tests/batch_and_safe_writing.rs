//! Several inputs in one call, deterministic output files whatever the thread count, outputs
//! that are never seen half-written, and the usage errors found before any work.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{curvkit, example, ok, s, temp_dir};

/// A level set, a mesh and a point cloud, small enough for a debug build.
fn three_inputs(dir: &Path) -> [PathBuf; 3] {
    let level_set = dir.join("sphere.vti");
    let mesh = dir.join("trench.ply");
    let cloud = dir.join("bunny.xyz");
    ok(&curvkit(&[
        "shape",
        "sphere",
        "--radius",
        "3",
        "--spacing",
        "0.5",
        "-q",
        "-o",
        s(&level_set),
    ]));
    ok(&curvkit(&[
        "shape",
        "trench",
        "--spacing",
        "0.1",
        "--as",
        "mesh",
        "-q",
        "-o",
        s(&mesh),
    ]));
    std::fs::copy(example("bunny.xyz"), &cloud).unwrap();
    [level_set, mesh, cloud]
}

/// `curvkit ARGS` with `RAYON_NUM_THREADS=threads`.
fn with_threads(threads: usize, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_curvkit"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .expect("run curvkit")
}

/// Exit code 2 and one stderr line holding `needle`.
fn usage_error(args: &[&str], needle: &str) {
    let output = curvkit(args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
    assert!(stderr.contains(needle), "{args:?}: {stderr} lacks {needle}");
}

#[test]
fn one_and_three_threads_write_identical_files_for_every_representation() {
    let dir = temp_dir("threads");
    for input in three_inputs(&dir) {
        let mut written = Vec::new();
        for threads in [1, 3] {
            let out = dir.join(format!("t{threads}"));
            std::fs::create_dir_all(&out).unwrap();
            ok(&with_threads(
                threads,
                &["curvature", s(&input), "-O", s(&out), "-q"],
            ));
            let detect_dir = dir.join(format!("d{threads}"));
            std::fs::create_dir_all(&detect_dir).unwrap();
            ok(&with_threads(
                threads,
                &["detect", s(&input), "-O", s(&detect_dir), "-q"],
            ));
            let name = input.file_name().unwrap().to_str().unwrap();
            let files = [
                out.join(format!("{name}.vtp")),
                detect_dir.join(format!("{name}.vtp")),
                detect_dir.join(format!("{name}.regions.json")),
                detect_dir.join(format!("{name}.boxes.vtu")),
            ];
            written.push(files.map(|f| std::fs::read(f).unwrap()));
        }
        assert!(
            written[0] == written[1],
            "{}: the outputs differ between 1 and 3 threads",
            input.display()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_batch_writes_what_separate_calls_write_and_a_summary_row_per_input() {
    let dir = temp_dir("batch");
    let inputs = three_inputs(&dir);
    let batch = dir.join("batch");
    std::fs::create_dir_all(&batch).unwrap();
    let summary = batch.join("summary.csv");
    let mut args = vec!["curvature"];
    args.extend(inputs.iter().map(|i| s(i)));
    args.extend(["-O", s(&batch), "--summary", s(&summary), "-q"]);
    ok(&curvkit(&args));
    for input in &inputs {
        let name = input.file_name().unwrap().to_str().unwrap();
        let single = dir.join(format!("single-{name}.vtp"));
        ok(&curvkit(&["curvature", s(input), "-o", s(&single), "-q"]));
        assert_eq!(
            std::fs::read(batch.join(format!("{name}.vtp"))).unwrap(),
            std::fs::read(&single).unwrap(),
            "{name}"
        );
    }
    let table = std::fs::read_to_string(&summary).unwrap();
    let rows: Vec<Vec<&str>> = table.lines().map(|l| l.split(',').collect()).collect();
    let header = &rows[0];
    assert_eq!(rows.len(), 4, "{table}");
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let representations: Vec<&str> = rows[1..]
        .iter()
        .map(|r| r[column("representation")])
        .collect();
    assert_eq!(
        representations,
        ["level-set grid", "triangle mesh", "point cloud"]
    );
    for row in &rows[1..] {
        assert_eq!(row.len(), header.len(), "{table}");
        assert_eq!(row[column("status")], "ok");
        let valid: usize = row[column("valid_samples")].parse().unwrap();
        let samples: usize = row[column("samples")].parse().unwrap();
        assert!(valid > 0 && valid <= samples, "{table}");
        let h: Vec<f64> = ["h_min", "h_p1", "h_p50", "h_p99", "h_max"]
            .iter()
            .map(|c| row[column(c)].parse().unwrap())
            .collect();
        assert!(
            h.windows(2).all(|w| w[0] <= w[1]),
            "quantiles in order: {h:?}"
        );
    }
    // the sphere of radius 3: H = 1/3 at the median
    let sphere_h: f64 = rows[1][column("h_p50")].parse().unwrap();
    assert!((sphere_h - 1.0 / 3.0).abs() < 0.01, "{sphere_h}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_input_is_tried_and_the_failures_listed_in_the_json_summary() {
    let dir = temp_dir("failures");
    let [level_set, _, cloud] = three_inputs(&dir);
    let missing = dir.join("missing.xyz");
    let summary = dir.join("summary.json");
    let output = curvkit(&[
        "curvature",
        s(&level_set),
        s(&missing),
        s(&cloud),
        "-O",
        s(&dir),
        "--summary",
        s(&summary),
        "-q",
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("missing.xyz") && stderr.contains("1 of 3 inputs failed"),
        "{stderr}"
    );
    assert!(dir.join("sphere.vti.vtp").exists() && dir.join("bunny.xyz.vtp").exists());
    let text = std::fs::read_to_string(&summary).unwrap();
    for (status, count) in [("\"ok\"", 2), ("\"failed\"", 1)] {
        assert_eq!(
            text.matches(&format!("\"status\": {status}")).count(),
            count,
            "{text}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn options_apply_to_the_inputs_they_fit_and_are_refused_when_they_fit_none() {
    let dir = temp_dir("fit");
    let [level_set, mesh, cloud] = three_inputs(&dir);
    // -k fits the cloud; --method tensor fits the mesh: both accepted in one batch
    ok(&curvkit(&[
        "curvature",
        s(&level_set),
        s(&mesh),
        s(&cloud),
        "-O",
        s(&dir),
        "-k",
        "15",
        "--method",
        "tensor",
        "-q",
    ]));
    usage_error(
        &[
            "curvature",
            s(&level_set),
            s(&cloud),
            "-O",
            s(&dir),
            "--rings",
            "2",
        ],
        "none of the 2 inputs",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn usage_errors_exit_2_with_one_line_before_any_work() {
    let dir = temp_dir("usage");
    let [level_set, mesh, cloud] = three_inputs(&dir);
    let out = dir.join("out.vtp");
    let npy = dir.join("phi.npy");
    ok(&curvkit(&[
        "shape",
        "sphere",
        "--radius",
        "3",
        "--spacing",
        "0.5",
        "-q",
        "-o",
        s(&npy),
    ]));
    let (normals_out, text_out, summary_txt, ply_out) = (
        dir.join("n.xyz"),
        dir.join("out.txt"),
        dir.join("s.txt"),
        dir.join("o.ply"),
    );
    let respelled = format!("{}/./trench.ply", s(&dir));
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "curvature",
                s(&level_set),
                "--npy-spacing",
                "1",
                "-o",
                s(&out),
            ],
            ".npy level sets",
        ),
        (
            vec!["curvature", s(&cloud), "--method", "general", "-o", s(&out)],
            "--method general",
        ),
        (
            vec!["curvature", s(&cloud), "--method", "tensor", "-o", s(&out)],
            "--method tensor",
        ),
        (
            vec![
                "curvature",
                s(&mesh),
                "--weld-tolerance",
                "0",
                "-o",
                s(&out),
            ],
            ".stl meshes",
        ),
        (
            vec!["normals", s(&cloud), "--degree", "3", "-o", s(&normals_out)],
            "--jet-degree",
        ),
        (
            vec!["curvature", s(&level_set), "-o", s(&text_out)],
            "cannot write `.txt`",
        ),
        (
            vec!["curvature", s(&npy), "--npy-spacing", "0.5", "-o", s(&out)],
            "--npy-origin",
        ),
        (vec!["curvature", s(&mesh), "-o", s(&mesh)], "is an input"),
        (vec!["curvature", s(&mesh), "-o", &respelled], "is an input"),
        (
            vec!["curvature", s(&level_set), s(&cloud), "-o", s(&out)],
            "-O DIR",
        ),
        (
            vec![
                "curvature",
                s(&level_set),
                "--input-format",
                "dae",
                "-o",
                s(&out),
            ],
            "`dae`",
        ),
        (
            vec![
                "curvature",
                s(&level_set),
                "-O",
                s(&dir),
                "--summary",
                s(&summary_txt),
            ],
            ".csv or .json",
        ),
        (
            vec!["curvature", s(&cloud), "--float32", "-o", s(&ply_out)],
            "--float32",
        ),
        (
            vec![
                "curvature",
                s(&cloud),
                "--offset",
                "1,2,3",
                "-o",
                s(&ply_out),
            ],
            "--offset",
        ),
        (
            vec!["curvature", s(&cloud), "--offset", "1,2", "-o", s(&out)],
            "--offset",
        ),
    ];
    for (args, needle) in &cases {
        usage_error(args, needle);
    }
    assert!(!out.exists(), "nothing written by a refused command");
    // no extension: named, with the way out
    let bare = dir.join("bunny");
    std::fs::copy(&cloud, &bare).unwrap();
    let output = curvkit(&["curvature", s(&bare), "-o", s(&out), "-q"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("no extension") && stderr.contains("--input-format"),
        "{stderr}"
    );
    ok(&curvkit(&[
        "curvature",
        s(&bare),
        "--input-format",
        "xyz",
        "-o",
        s(&out),
        "-q",
    ]));
    // a level set under another extension is read as the format it is given
    let bare_grid = dir.join("phi.dat");
    std::fs::copy(&level_set, &bare_grid).unwrap();
    ok(&curvkit(&[
        "curvature",
        s(&bare_grid),
        "--input-format",
        "vti",
        "-o",
        s(&out),
        "-q",
    ]));
    // a missing output folder is reported at once
    let started = Instant::now();
    let output = curvkit(&["curvature", s(&mesh), "-o", s(&dir.join("no/such/out.vtp"))]);
    assert_eq!(output.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&output.stderr).contains("does not exist"));
    assert!(started.elapsed() < Duration::from_secs(5));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_radius_holding_no_neighbours_gets_a_hint() {
    let dir = temp_dir("hint");
    let cloud = dir.join("bunny.xyz");
    std::fs::copy(example("bunny.xyz"), &cloud).unwrap();
    let stdout = ok(&curvkit(&[
        "curvature",
        s(&cloud),
        "--radius",
        "1e-9",
        "-o",
        s(&dir.join("o.vtp")),
    ]));
    assert!(
        stdout.contains("0 valid")
            && stdout.contains("hint")
            && stdout.contains("would hold about 20"),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The temporary files in `dir` (the `.NAME.curvkit-PID.tmp` of a run).
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.to_str()
                .is_some_and(|n| n.contains(".curvkit-") && n.ends_with(".tmp"))
        })
        .collect()
}

#[test]
fn a_killed_run_leaves_no_partial_output_and_the_next_run_cleans_up() {
    let dir = temp_dir("killed");
    let out = dir.join("big.vti");
    // a large ASCII grid: seconds of writing in a debug build
    let mut child = Command::new(env!("CARGO_BIN_EXE_curvkit"))
        .args([
            "shape",
            "sphere",
            "--radius",
            "10",
            "--spacing",
            "0.1",
            "--encoding",
            "ascii",
            "-q",
            "-o",
            s(&out),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while temporaries(&dir).is_empty() && Instant::now() < deadline {
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before it could be killed"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // Child::kill sends SIGKILL on Unix
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.exists(), "a partial file at the output path");
    assert_eq!(
        temporaries(&dir).len(),
        1,
        "the killed run's temporary is recognisable"
    );
    let small = dir.join("small.vti");
    ok(&curvkit(&[
        "shape",
        "sphere",
        "--radius",
        "1",
        "--spacing",
        "0.5",
        "-q",
        "-o",
        s(&small),
    ]));
    assert!(
        temporaries(&dir).is_empty(),
        "the stale temporary was removed"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
