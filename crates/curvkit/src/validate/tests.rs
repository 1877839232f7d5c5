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
    }
}

#[test]
fn bounds_catch_errors_orders_and_missing_families() {
    let r = report(vec![rung(0.2, 0.04), rung(0.1, 0.01)]);
    let bounds = |json: &str| Bounds::parse(json).unwrap().check(&r);
    let ok = r#"{"quick": {"sphere / test / m": {"max_mean_h": 0.02, "min_order": 1.8}}}"#;
    assert!(bounds(ok).is_empty());
    let tight = r#"{"quick": {"sphere / test / m": {"max_mean_h": 0.005}}}"#;
    assert!(bounds(tight)[0].what.contains("above its bound"));
    let order = r#"{"quick": {"sphere / test / m": {"min_order": 2.5}}}"#;
    assert!(bounds(order)[0].what.contains("order 2.00 is below"));
    let failure = r#"{"quick": {"sphere / test / m": {"min_mean_h": 0.5}}}"#;
    assert!(bounds(failure)[0].what.contains("below its bound"));
    assert!(bounds(r#"{"quick": {}}"#)[0].what.contains("no bound"));
    assert!(Bounds::parse(r#"{"quick": {"x": {"max_mean": 1}}}"#).is_err());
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
