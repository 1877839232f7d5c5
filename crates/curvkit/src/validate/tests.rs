use super::*;

fn rung(h: f64, mean_h: f64) -> Rung {
    Rung {
        h,
        samples: 10,
        invalid: 0,
        mean_h,
        max_h: 2.0 * mean_h,
        mean_k: 0.0,
        max_k: 0.0,
        max_k1: 0.0,
        max_k2: 0.0,
        mean_direction_degrees: None,
        seconds: 1.0,
    }
}

#[test]
fn the_order_is_the_slope_of_the_log_errors() {
    let rungs = [rung(0.4, 0.16), rung(0.2, 0.04), rung(0.1, 0.01)];
    assert!((convergence_order(&rungs).unwrap() - 2.0).abs() < 1e-12);
    assert_eq!(convergence_order(&rungs[..1]), None);
    // errors at rounding carry no order
    assert_eq!(convergence_order(&[rung(0.2, 0.0), rung(0.1, 1e-16)]), None);
}

fn report(rungs: Vec<Rung>) -> Report {
    Report {
        mode: Mode::Quick,
        families: vec![FamilyResult {
            name: "sphere / test / m".into(),
            shape: "sphere",
            representation: "test",
            method: "m".into(),
            order: convergence_order(&rungs),
            rungs,
        }],
        detection: vec![DetectionRow {
            shape: "box 0°".into(),
            representation: "mesh",
            detector: "curvature, N = 4".into(),
            default: true,
            score: Score {
                precision: 0.9,
                recall: 0.8,
                flagged_fraction: 0.1,
            },
        }],
    }
}

#[test]
fn bounds_catch_errors_orders_and_missing_families() {
    let r = report(vec![rung(0.2, 0.04), rung(0.1, 0.01)]);
    let detection = r#""detection": {"quick": {"box 0° / mesh / curvature, N = 4":
        {"min_precision": 0.85, "min_recall": 0.75}}}"#;
    let bounds = |families: &str| {
        let json = format!(r#"{{"families": {{"quick": {{{families}}}}}, {detection}}}"#);
        Bounds::parse(&json).unwrap().check(&r)
    };
    let family = r#""sphere / test / m""#;
    assert!(
        bounds(&format!(
            r#"{family}: {{"max_mean_h": 0.02, "min_order": 1.8}}"#
        ))
        .is_empty()
    );
    let tight = bounds(&format!(r#"{family}: {{"max_mean_h": 0.005}}"#));
    assert!(tight[0].what.contains("above its bound"));
    let order = bounds(&format!(r#"{family}: {{"min_order": 2.5}}"#));
    assert!(order[0].what.contains("order 2.00 is below"));
    let failure = bounds(&format!(r#"{family}: {{"min_mean_h": 0.5}}"#));
    assert!(failure[0].what.contains("below its bound"));
    assert!(bounds("")[0].what.contains("no bound"));
    assert!(Bounds::parse(r#"{"families": {"quick": {"x": {"max_mean": 1}}}}"#).is_err());
    // detection: a recall below its bound, and a default row without a bound
    let strict = r#"{"families": {"quick": {"sphere / test / m": {}}}, "detection": {"quick":
        {"box 0° / mesh / curvature, N = 4": {"min_recall": 0.9}}}}"#;
    let v = Bounds::parse(strict).unwrap().check(&r);
    assert!(
        v[0].what.contains("recall 0.800 is below its bound 0.900"),
        "{v:?}"
    );
    let none = Bounds::parse(r#"{"families": {"quick": {"sphere / test / m": {}}}}"#).unwrap();
    assert!(none.check(&r)[0].what.contains("no bound"));
}

#[test]
fn csv_quotes_names_with_commas() {
    let csv = report(vec![rung(0.1, 0.01)]).csv();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("family,shape"));
    let row = lines.next().unwrap();
    assert!(
        row.starts_with("sphere / test / m,sphere,test,m,0.1,10,0,"),
        "{row}"
    );
}

#[test]
fn the_stored_bounds_parse() {
    Bounds::stored().unwrap();
}
