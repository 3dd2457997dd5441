//! `nse-check schema COMMAND` against the command's real `--json` output: each command run on
//! `examples/spectrum_access.toml` (and every stored golden output) validates against the
//! printed JSON Schema, leads with `schema_version: 1`, and mutated outputs (a required key
//! removed, a string where a number is, a wrong `schema_version`) are rejected.
//!
//! The validator is the small one below, for the subset of draft 2020-12 that schemars emits
//! (type, properties, required, additionalProperties, items, prefixItems, minItems, maxItems,
//! enum, const, oneOf, anyOf, allOf, $ref into $defs, minimum, maximum; format and the
//! annotations are ignored), written here instead of the `jsonschema` crate as a dev-dependency
//! (about 35 more crates). Any other keyword fails the test, so a schema it cannot judge is
//! never passed silently.

mod common;

use serde_json::{json, Value};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn example() -> PathBuf {
    root().join("examples/spectrum_access.toml")
}

/// The schema `nse-check schema <command>` prints.
fn schema_of(command: &str) -> Value {
    let out = common::cli::nse()
        .args(["schema", command])
        .output()
        .expect("runs");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("the schema is JSON")
}

/// `nse-check <command> <example> <args> --json`, parsed; its first key is `schema_version`.
fn output_of(command: &str, args: &[&str]) -> Value {
    let out = common::cli::nse()
        .arg(command)
        .arg(example())
        .args(args)
        .arg("--json")
        .output()
        .expect("runs");
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{command}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("UTF-8");
    assert!(
        text.starts_with("{\n  \"schema_version\": 1,\n"),
        "{command}: schema_version is not first: {}",
        &text[..text.len().min(80)]
    );
    serde_json::from_str(&text).expect("the output is JSON")
}

/// The errors of `value` against `schema` (empty: valid).
fn validate(schema: &Value, value: &Value) -> Vec<String> {
    let mut errors = Vec::new();
    check(schema, schema, value, "$", &mut errors);
    errors
}

fn type_matches(name: &str, v: &Value) -> bool {
    match name {
        "null" => v.is_null(),
        "boolean" => v.is_boolean(),
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "number" => v.is_number(),
        "integer" => v.is_i64() || v.is_u64() || v.as_f64().is_some_and(|x| x.fract() == 0.0),
        other => panic!("unknown type {other}"),
    }
}

fn check(root: &Value, schema: &Value, v: &Value, at: &str, errors: &mut Vec<String>) {
    let s = match schema {
        Value::Bool(true) => return,
        Value::Bool(false) => {
            errors.push(format!("{at}: schema false"));
            return;
        }
        Value::Object(s) => s,
        other => panic!("not a schema at {at}: {other}"),
    };
    for (key, k) in s {
        match key.as_str() {
            "$schema" | "title" | "description" | "$defs" | "format" | "default" | "examples"
            | "readOnly" | "writeOnly" | "deprecated" => {}
            "$ref" => {
                let r = k.as_str().expect("a $ref is a string");
                let path = r.strip_prefix("#").expect("a local $ref");
                let target = root
                    .pointer(path)
                    .unwrap_or_else(|| panic!("{at}: $ref {r} does not resolve"));
                check(root, target, v, at, errors);
            }
            "type" => {
                let names: Vec<&str> = match k {
                    Value::String(t) => vec![t.as_str()],
                    Value::Array(ts) => ts.iter().map(|t| t.as_str().unwrap()).collect(),
                    _ => panic!("bad type"),
                };
                if !names.iter().any(|t| type_matches(t, v)) {
                    errors.push(format!("{at}: {v} is not of type {names:?}"));
                }
            }
            "const" => {
                if v != k {
                    errors.push(format!("{at}: {v} is not the constant {k}"));
                }
            }
            "enum" => {
                if !k.as_array().unwrap().contains(v) {
                    errors.push(format!("{at}: {v} is not one of {k}"));
                }
            }
            "minimum" | "maximum" => {
                if let (Some(x), Some(b)) = (v.as_f64(), k.as_f64()) {
                    if (key == "minimum" && x < b) || (key == "maximum" && x > b) {
                        errors.push(format!("{at}: {x} breaks {key} {b}"));
                    }
                }
            }
            "required" => {
                if let Some(o) = v.as_object() {
                    for name in k.as_array().unwrap() {
                        let name = name.as_str().unwrap();
                        if !o.contains_key(name) {
                            errors.push(format!("{at}: required key {name:?} is missing"));
                        }
                    }
                }
            }
            "properties" => {
                if let Some(o) = v.as_object() {
                    for (name, sub) in k.as_object().unwrap() {
                        if let Some(x) = o.get(name) {
                            check(root, sub, x, &format!("{at}.{name}"), errors);
                        }
                    }
                }
            }
            "additionalProperties" => {
                if let Some(o) = v.as_object() {
                    let known = s.get("properties").and_then(Value::as_object);
                    for (name, x) in o {
                        if !known.is_some_and(|p| p.contains_key(name)) {
                            check(root, k, x, &format!("{at}.{name}"), errors);
                        }
                    }
                }
            }
            "items" | "prefixItems" => {
                if let Some(a) = v.as_array() {
                    let skip = if key == "items" {
                        s.get("prefixItems")
                            .and_then(Value::as_array)
                            .map_or(0, Vec::len)
                    } else {
                        0
                    };
                    for (i, x) in a.iter().enumerate() {
                        let sub = if key == "prefixItems" {
                            match k.as_array().unwrap().get(i) {
                                Some(sub) => sub,
                                None => continue,
                            }
                        } else if i < skip {
                            continue;
                        } else {
                            k
                        };
                        check(root, sub, x, &format!("{at}[{i}]"), errors);
                    }
                }
            }
            "minItems" | "maxItems" => {
                if let Some(a) = v.as_array() {
                    let n = k.as_u64().unwrap() as usize;
                    if (key == "minItems" && a.len() < n) || (key == "maxItems" && a.len() > n) {
                        errors.push(format!("{at}: {} items breaks {key} {n}", a.len()));
                    }
                }
            }
            "anyOf" | "oneOf" | "allOf" => {
                let passing = k
                    .as_array()
                    .unwrap()
                    .iter()
                    .filter(|sub| {
                        let mut e = Vec::new();
                        check(root, sub, v, at, &mut e);
                        e.is_empty()
                    })
                    .count();
                let n = k.as_array().unwrap().len();
                let ok = match key.as_str() {
                    "anyOf" => passing >= 1,
                    "oneOf" => passing == 1,
                    _ => passing == n,
                };
                if !ok {
                    errors.push(format!("{at}: {passing} of {n} {key} branches match {v}"));
                }
            }
            other => panic!("{at}: keyword {other:?} is not supported by this validator"),
        }
    }
}

/// `value` validates against `schema`, leads with `schema_version: 1`, and mutations of it
/// are rejected.
fn assert_valid_and_strict(command: &str, schema: &Value, value: &Value) {
    let errors = validate(schema, value);
    assert!(errors.is_empty(), "{command}: {errors:#?}");
    assert_eq!(value["schema_version"], json!(1));

    // every required top-level key removed in turn is rejected
    let required = schema["required"].as_array().expect("required keys");
    assert!(required.contains(&json!("schema_version")));
    for key in required {
        let mut m = value.clone();
        m.as_object_mut().unwrap().remove(key.as_str().unwrap());
        assert!(
            !validate(schema, &m).is_empty(),
            "{command}: accepted without {key}"
        );
    }
    // a string where a number is, everywhere the output has a number
    let mut paths = Vec::new();
    numbers(value, String::new(), &mut paths);
    assert!(!paths.is_empty(), "{command}: no numbers");
    for p in &paths {
        let mut m = value.clone();
        *m.pointer_mut(p).unwrap() = json!("1.0");
        assert!(
            !validate(schema, &m).is_empty(),
            "{command}: accepted a string at {p}"
        );
    }
    // a wrong schema version
    let mut m = value.clone();
    m["schema_version"] = json!(2);
    assert!(!validate(schema, &m).is_empty());
}

/// The JSON pointers of the numbers in `v` (at most a few per array, to stay quick).
fn numbers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Number(_) => out.push(at),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate().take(3) {
                numbers(x, format!("{at}/{i}"), out);
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                let k = k.replace('~', "~0").replace('/', "~1");
                numbers(x, format!("{at}/{k}"), out);
            }
        }
        _ => {}
    }
}

#[test]
fn bounds_output_validates() {
    let schema = schema_of("bounds");
    assert_eq!(
        schema["$schema"],
        json!("https://json-schema.org/draft/2020-12/schema")
    );
    assert_valid_and_strict("bounds", &schema, &output_of("bounds", &[]));
}

#[test]
fn ne_output_validates() {
    assert_valid_and_strict("ne", &schema_of("ne"), &output_of("ne", &[]));
}

#[test]
fn simulate_output_validates() {
    let schema = schema_of("simulate");
    assert_valid_and_strict(
        "simulate",
        &schema,
        &output_of("simulate", &["--runs", "2"]),
    );
}

#[test]
fn simulate_out_output_validates() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("out");
    let schema = schema_of("simulate");
    let value = output_of("simulate", &["--runs", "2", "--out", d.to_str().unwrap()]);
    assert!(value.get("out").is_some(), "--out adds the key out");
    assert_valid_and_strict("simulate --out", &schema, &value);
    let mut m = value.clone();
    m["out"]["files"] = json!("not a list");
    assert!(!validate(&schema, &m).is_empty());
}

#[test]
fn compare_output_validates() {
    let schema = schema_of("compare");
    assert_valid_and_strict("compare", &schema, &output_of("compare", &["--runs", "2"]));
}

#[cfg(feature = "sdp")]
#[test]
fn certify_output_validates() {
    let schema = schema_of("certify");
    let value = output_of("certify", &["--mode", "continuous"]);
    assert_valid_and_strict("certify", &schema, &value);
}

#[cfg(not(feature = "sdp"))]
#[test]
fn certify_schema_needs_sdp() {
    let out = common::cli::nse()
        .args(["schema", "certify"])
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("sdp"), "{err}");
    assert!(out.stdout.is_empty());
}

/// Every stored golden output (other games, modes and laws) validates against its command's
/// schema.
#[test]
fn golden_outputs_validate() {
    let dir = root().join("tests/data/golden");
    let mut seen = 0;
    for command in ["bounds", "ne", "simulate", "compare", "certify"] {
        if command == "certify" && !cfg!(feature = "sdp") {
            continue;
        }
        let schema = schema_of(command);
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if !(name.starts_with(&format!("{command}_")) && name.ends_with(".json")) {
                continue;
            }
            let value: Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            let errors = validate(&schema, &value);
            assert!(errors.is_empty(), "{name}: {errors:#?}");
            seen += 1;
        }
    }
    assert!(seen >= 8, "only {seen} golden files");
}

#[test]
fn the_validator_rejects_what_it_should() {
    let schema = json!({
        "type": "object",
        "properties": {
            "a": {"type": "number"},
            "b": {"$ref": "#/$defs/B"},
            "c": {"anyOf": [{"type": "string", "enum": ["x", "y"]}, {"type": "null"}]}
        },
        "required": ["a", "b"],
        "$defs": {"B": {"type": "array", "items": {"type": "integer", "minimum": 0}}}
    });
    assert!(validate(&schema, &json!({"a": 1.5, "b": [1, 2], "c": "x"})).is_empty());
    assert!(!validate(&schema, &json!({"a": "1.5", "b": [1]})).is_empty());
    assert!(!validate(&schema, &json!({"b": [1]})).is_empty());
    assert!(!validate(&schema, &json!({"a": 1, "b": [-1]})).is_empty());
    assert!(!validate(&schema, &json!({"a": 1, "b": [1.5]})).is_empty());
    assert!(!validate(&schema, &json!({"a": 1, "b": [], "c": "z"})).is_empty());
}

#[test]
fn robust_and_tune_outputs_validate() {
    assert_valid_and_strict(
        "robust",
        &schema_of("robust"),
        &output_of("robust", &["--runs", "2"]),
    );
    // checks every 2e-5: the example's parameters can then be certified by the theorem
    let tune = output_of(
        "tune",
        &[
            "--certificate",
            "theorem",
            "--set",
            "simulation.check_period=0.00002",
            "--set",
            "simulation.step=0.00002",
            "--set",
            "simulation.horizon=0.02",
            "--runs",
            "1",
        ],
    );
    assert_eq!(tune["certified"], true);
    assert_valid_and_strict("tune", &schema_of("tune"), &tune);
}
