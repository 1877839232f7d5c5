//! Refinement regions written to files: the JSON follows `docs/regions.schema.json` (checked by a
//! small validator of the keywords the schema uses), agrees with the regions it came from, and
//! the `.vtu` of the boxes has one cell per box. Python's `jsonschema` and VTK check the same
//! files in `crates/curvkit-cli/tests/python_regions.rs`.

use std::path::{Path, PathBuf};

use curvkit::convert::{ShapeGridParams, sparse_grid_from_shape};
use curvkit::curvature::{level_set, mesh};
use curvkit::io::regions::{REGIONS_SCHEMA, regions_json, write_regions_json};
use curvkit::io::vtk::{Encoding, VtkWriteOptions, boxes_vtu, write_boxes_vtu};
use curvkit::regions::{RegionParams, Regions, find_regions};
use curvkit::shapes::{self, Sphere};
use curvkit::{CurvatureField, NoProgress, Vec3};
use serde_json::Value;

fn schema() -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/regions.schema.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Checks `value` against `schema` for the keywords docs/regions.schema.json uses; returns the
/// first violation with its JSON path.
fn validate(value: &Value, schema: &Value, root: &Value, at: &str) -> Result<(), String> {
    let fail = |what: String| Err(format!("{at}: {what}"));
    if let Some(reference) = schema.get("$ref").and_then(Value::as_str) {
        let name = reference.strip_prefix("#/$defs/").expect("local reference");
        return validate(value, &root["$defs"][name], root, at);
    }
    if let Some(expected) = schema.get("const") {
        if value != expected {
            return fail(format!("{value} is not {expected}"));
        }
    }
    if let Some(options) = schema.get("enum").and_then(Value::as_array) {
        if !options.contains(value) {
            return fail(format!("{value} is not one of {options:?}"));
        }
    }
    if let Some(types) = schema.get("type") {
        let types: Vec<&str> = match types {
            Value::String(t) => vec![t.as_str()],
            Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
            _ => panic!("bad type keyword"),
        };
        let matches = |t: &str| match t {
            "object" => value.is_object(),
            "array" => value.is_array(),
            "number" => value.is_number(),
            "integer" => value.is_i64() || value.is_u64(),
            "string" => value.is_string(),
            "null" => value.is_null(),
            "boolean" => value.is_boolean(),
            _ => panic!("unknown type {t}"),
        };
        if !types.iter().any(|t| matches(t)) {
            return fail(format!("{value} is not of type {types:?}"));
        }
    }
    if let Some(x) = value.as_f64() {
        let bound = |key: &str| schema.get(key).and_then(Value::as_f64);
        if bound("minimum").is_some_and(|m| x < m)
            || bound("exclusiveMinimum").is_some_and(|m| x <= m)
            || bound("maximum").is_some_and(|m| x > m)
        {
            return fail(format!("{x} is out of range"));
        }
    }
    if let Some(object) = value.as_object() {
        for key in schema["required"].as_array().into_iter().flatten() {
            let key = key.as_str().unwrap();
            if !object.contains_key(key) {
                return fail(format!("missing key `{key}`"));
            }
        }
        let properties = schema.get("properties").and_then(Value::as_object);
        for (key, item) in object {
            match properties.and_then(|p| p.get(key)) {
                Some(s) => validate(item, s, root, &format!("{at}.{key}"))?,
                None if schema["additionalProperties"] == Value::Bool(false) => {
                    return fail(format!("unexpected key `{key}`"));
                }
                None => {}
            }
        }
    }
    if let Some(array) = value.as_array() {
        let count = |key: &str| schema.get(key).and_then(Value::as_u64);
        if count("minItems").is_some_and(|m| (array.len() as u64) < m)
            || count("maxItems").is_some_and(|m| array.len() as u64 > m)
        {
            return fail(format!("{} items", array.len()));
        }
        if let Some(items) = schema.get("items") {
            for (i, item) in array.iter().enumerate() {
                validate(item, items, root, &format!("{at}[{i}]"))?;
            }
        }
    }
    Ok(())
}

/// The sphere R = 2 as a level set, Δx = 0.1, flagged on a cap (z > 1.5) and a band |x| < 0.12.
pub fn sphere_regions(margin: f64) -> (CurvatureField, Regions) {
    let sphere = Sphere::new(Vec3::zeros(), 2.0).unwrap();
    let grid = sparse_grid_from_shape(&sphere, 0.1, &ShapeGridParams::default()).unwrap();
    let field = level_set::estimate(&grid, &Default::default(), &NoProgress).unwrap();
    let flags: Vec<bool> = field
        .positions
        .iter()
        .map(|p| p.z > 1.5 || p.x.abs() < 0.12)
        .collect();
    let params = RegionParams {
        margin,
        min_region: 3,
        ..Default::default()
    };
    let regions = find_regions(&field, &flags, &params).unwrap();
    (field, regions)
}

fn temp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("curvkit-regions-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn regions_json_follows_the_schema_and_the_regions() {
    let schema = schema();
    let (field, regions) = sphere_regions(0.15);
    assert!(!regions.boxes.is_empty() && !regions.tiles.is_empty());
    let text = regions_json(&regions).unwrap();
    let json: Value = serde_json::from_str(&text).unwrap();
    validate(&json, &schema, &schema, "$").unwrap();
    assert_eq!(json["schema"], REGIONS_SCHEMA);
    assert_eq!(json["dimension"], 3);
    assert_eq!(json["base"]["source"], "level-set-grid");
    assert_eq!(
        json["regions"].as_array().unwrap().len(),
        regions.regions.len()
    );
    assert_eq!(json["summary"]["samples"], field.len());
    assert_eq!(json["summary"]["box_count"], regions.boxes.len());
    assert_eq!(json["tiles"]["size"], 8);
    let first = &json["boxes"][0];
    assert_eq!(first["lower"][0], regions.boxes[0].lower[0]);
    assert_eq!(first["world_upper"][2], regions.boxes[0].world_upper[2]);
    // a mesh: sample-bounds index space, no tiles, a flat region without a suggestion
    let mesh = shapes::mesh::icosphere(Vec3::zeros(), 1.0, 8).unwrap();
    let mut field = mesh::estimate(&mesh, &Default::default(), &NoProgress).unwrap();
    let flags: Vec<bool> = field.positions.iter().map(|p| p.x > 0.7).collect();
    for i in 0..field.len() {
        field.principal_first[i] = 0.0;
        field.principal_second[i] = 0.0;
    }
    let regions = find_regions(&field, &flags, &RegionParams::default()).unwrap();
    let json: Value = serde_json::from_str(&regions_json(&regions).unwrap()).unwrap();
    validate(&json, &schema, &schema, "$").unwrap();
    assert_eq!(json["base"]["source"], "sample-bounds");
    assert_eq!(json["tiles"]["entries"].as_array().unwrap().len(), 0);
    assert_eq!(json["regions"][0]["suggested_spacing"], Value::Null);
    assert_eq!(json["parameters"]["base_spacing"], Value::Null);
    // the validator does catch what the schema forbids
    let mut broken = json.clone();
    broken["boxes"][0]["lower"] = serde_json::json!([0, 0]);
    assert!(validate(&broken, &schema, &schema, "$").is_err());
    broken = json.clone();
    broken["summary"]
        .as_object_mut()
        .unwrap()
        .remove("max_level");
    assert!(validate(&broken, &schema, &schema, "$").is_err());
    broken = json;
    broken["schema"] = "curvkit-regions/2".into();
    assert!(validate(&broken, &schema, &schema, "$").is_err());
}

#[test]
fn files_are_written_whole_and_the_vtu_has_a_cell_per_box() {
    let (_, regions) = sphere_regions(0.0);
    let dir = temp_dir();
    let json_path = dir.join("regions.json");
    write_regions_json(&json_path, &regions).unwrap();
    let text = std::fs::read_to_string(&json_path).unwrap();
    assert_eq!(text, regions_json(&regions).unwrap());
    let vtu = dir.join("boxes.vtu");
    write_boxes_vtu(&vtu, &regions, &VtkWriteOptions::default()).unwrap();
    let bytes = std::fs::read(&vtu).unwrap();
    assert_eq!(
        bytes,
        boxes_vtu(&regions, &VtkWriteOptions::default()).unwrap()
    );
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4000)]).to_string();
    assert!(head.contains("type=\"UnstructuredGrid\""), "{head}");
    let cells = format!("NumberOfCells=\"{}\"", regions.boxes.len());
    assert!(head.contains(&cells), "{head}");
    let ascii = VtkWriteOptions {
        encoding: Encoding::Ascii,
        ..Default::default()
    };
    let text = String::from_utf8(boxes_vtu(&regions, &ascii).unwrap()).unwrap();
    let types = text.split("Name=\"types\"").nth(1).unwrap();
    let values = types.split('>').nth(1).unwrap().split('<').next().unwrap();
    let values: Vec<&str> = values.split_whitespace().collect();
    assert_eq!(values.len(), regions.boxes.len());
    assert!(values.iter().all(|&t| t == "12"), "hexahedra: {values:?}");
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(names.len(), 2, "no temporary file is left: {names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
