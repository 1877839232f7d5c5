//! `curvkit validate --quick`: the accuracy bounds hold for this version, and a broken bound
//! fails the command with the family named (docs/validation.md).

mod common;

use common::{curvkit, ok, s, temp_dir};

#[test]
fn the_quick_validation_holds_its_stored_bounds() {
    let dir = temp_dir("quick");
    ok(&curvkit(&["validate", "--quick", "-o", s(&dir), "--quiet"]));
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("Every family is within its stored bounds."));
    // every family with three rungs, every estimator kind present
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows.len() >= 3 * 20, "{}", rows.len());
    for method in [
        "general",
        "shape-operator",
        "variation-of-normal",
        "operators",
        "tensor",
        "/ fit",
        "auto",
        "jet d = 4",
    ] {
        assert!(rows.iter().any(|r| r.contains(method)), "{method}");
    }
    // directions are measured where the estimator gives them and κ1 ≠ κ2
    let tensor_torus = rows
        .iter()
        .map(|r| fields(r))
        .find(|f| f[0] == "torus / mesh, torus grid / tensor")
        .unwrap();
    assert!(
        tensor_torus[13].parse::<f64>().unwrap() < 10.0,
        "{tensor_torus:?}"
    );
}

/// The fields of a CSV row, quoted fields unquoted.
fn fields(row: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    for c in row.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            _ => out.last_mut().unwrap().push(c),
        }
    }
    out
}

#[test]
fn a_broken_bound_fails_the_command_and_names_the_family() {
    let dir = temp_dir("broken");
    let stored = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../curvkit/src/validate/bounds.json"
    ))
    .unwrap();
    let mut bounds: serde_json::Value = serde_json::from_str(&stored).unwrap();
    let family = "sphere / level set, signed distance / general";
    bounds["families"]["quick"][family]["max_mean_h"] = serde_json::json!(1e-9);
    let path = dir.join("tight.json");
    std::fs::write(&path, bounds.to_string()).unwrap();
    let out = curvkit(&[
        "validate",
        "--quick",
        "-o",
        s(&dir),
        "--bounds",
        s(&path),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("out of bounds: {family}: mean |ΔH|")),
        "{stderr}"
    );
    assert!(stderr.contains("1 of "), "{stderr}");
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("**out of bounds:**"));
    // a bounds file that is not one is bad input, not a pass
    std::fs::write(&path, "{\"families\": 3}").unwrap();
    let out = curvkit(&["validate", "--quick", "-o", s(&dir), "--bounds", s(&path)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("tight.json"));
}
