//! Rendering of the reports of [`crate::audit`]: readable text tables; JSON is the serde form of
//! the same types, led by [`SCHEMA_VERSION`] ([`Versioned`]); [`figures`] writes the CSV and
//! SVG files of `--out`; [`schema`] is the JSON Schema (draft 2020-12) of each command's
//! `--json` object, generated from the same types with `schemars`.

mod bounds;
mod certify;
pub mod csv;
mod explore;
pub mod figures;
mod ne;
pub mod plots;
mod simulate;

pub use bounds::render_bounds;
pub use certify::render_certify;
pub use explore::{render_robust, render_tune};
pub use ne::render_ne;
pub use simulate::{render_compare, render_simulate};

use crate::audit::explore::robust::RobustReport;
use crate::audit::explore::tune::TuneReport;
use crate::audit::{BoundsReport, CertifyReport, CompareReport, NeReport, SimReport};
use schemars::JsonSchema;
use serde::Serialize;

/// The version of the `--json` objects, their first key `schema_version`: raised when a key
/// changes meaning or is removed.
pub const SCHEMA_VERSION: u32 = 1;

/// The key `schema_version`, always [`SCHEMA_VERSION`]; its schema is the constant.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SchemaVersion;

impl Serialize for SchemaVersion {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u32(SCHEMA_VERSION)
    }
}

impl JsonSchema for SchemaVersion {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "SchemaVersion".into()
    }
    fn inline_schema() -> bool {
        true
    }
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "The version of this JSON object's layout.",
            "type": "integer",
            "const": SCHEMA_VERSION,
        })
    }
}

/// A report as printed by `--json`: `schema_version` first, then the report's own keys.
#[derive(Serialize, JsonSchema)]
pub struct Versioned<'a, T> {
    pub schema_version: SchemaVersion,
    #[serde(flatten)]
    pub report: &'a T,
}

/// A command's report: its text form, its JSON form (serde) and its exit code.
pub trait Report: Serialize {
    /// The readable text report.
    fn text(&self) -> String;
    /// The process exit code the report implies (0 or 1).
    fn exit_code(&self) -> i32;
}

macro_rules! report {
    ($($t:ty => $render:ident),* $(,)?) => {$(
        impl Report for $t {
            fn text(&self) -> String {
                $render(self)
            }
            fn exit_code(&self) -> i32 {
                <$t>::exit_code(self)
            }
        }
    )*};
}
report!(
    BoundsReport => render_bounds,
    CertifyReport => render_certify,
    NeReport => render_ne,
    SimReport => render_simulate,
    CompareReport => render_compare,
    RobustReport => render_robust,
    TuneReport => render_tune,
);

/// The schema form of the `--json` object of `simulate` and `compare`: the report, and with
/// `--out` the key `out` of [`WithOut`] (what was written).
#[derive(JsonSchema)]
#[allow(dead_code)] // only its schema is used
struct MaybeOut<R> {
    #[serde(flatten)]
    report: R,
    /// With `--out`: the files written.
    #[serde(skip_serializing_if = "Option::is_none")]
    out: Option<figures::Written>,
}

/// The JSON Schema (draft 2020-12, pretty-printed) of the `--json` object of `command`, with
/// its `schema_version`; `certify` needs the `sdp` feature, as the command does.
pub fn schema(command: crate::cli::SchemaOf) -> Result<String, crate::Error> {
    use crate::cli::SchemaOf;
    fn of<T: JsonSchema>(name: &str) -> Result<String, crate::Error> {
        // the serialize contract: a key under `skip_serializing_if` is optional, an `Option`
        // is required (written as null)
        let mut schema = schemars::generate::SchemaSettings::draft2020_12()
            .for_serialize()
            .into_generator()
            .into_root_schema_for::<T>();
        schema.insert("title".into(), format!("nse-check {name} --json").into());
        let mut value = schema.to_value();
        timing_optional(&mut value);
        to_json(&value).map(|s| s + "\n")
    }
    type V<T> = Versioned<'static, T>;
    match command {
        SchemaOf::Bounds => of::<V<BoundsReport>>("bounds"),
        SchemaOf::Ne => of::<V<NeReport>>("ne"),
        SchemaOf::Simulate => of::<V<MaybeOut<SimReport>>>("simulate"),
        SchemaOf::Compare => of::<V<MaybeOut<CompareReport>>>("compare"),
        SchemaOf::Certify if cfg!(feature = "sdp") => of::<V<CertifyReport>>("certify"),
        SchemaOf::Certify => Err(crate::certify::sdp_missing().into()),
        SchemaOf::Robust => of::<V<RobustReport>>("robust"),
        SchemaOf::Tune => of::<V<TuneReport>>("tune"),
    }
}

/// A report with what `--out` wrote beside it: JSON key `out`, and the list of the files after
/// the text report.
#[derive(Serialize, schemars::JsonSchema)]
pub struct WithOut<'a, R: Report> {
    #[serde(flatten)]
    pub report: &'a R,
    pub out: &'a figures::Written,
}

impl<R: Report> Report for WithOut<'_, R> {
    /// The report with the list of the files written after its first line (the verdict).
    fn text(&self) -> String {
        let text = self.report.text();
        let (first, rest) = text.split_once('\n').unwrap_or((&text, ""));
        let w = self.out;
        let mut s = format!(
            "{first}\nwrote {} files to {} (listed in {}):\n",
            w.files.len(),
            w.dir,
            w.manifest
        );
        for f in &w.files {
            s.push_str("  ");
            s.push_str(f);
            s.push('\n');
        }
        s.push_str(rest);
        s
    }
    fn exit_code(&self) -> i32 {
        self.report.exit_code()
    }
}

/// How a report is printed: `--json` or text, and with `--timing` the wall-clock keys.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Format {
    pub json: bool,
    pub timing: bool,
}

/// The report as printed: one JSON object and a newline with `json` (without its wall-clock
/// keys unless `timing`), else the text report.
pub fn emit<R: Report>(report: &R, format: Format) -> Result<String, crate::Error> {
    if format.json {
        let mut value = serde_json::to_value(Versioned {
            schema_version: SchemaVersion,
            report,
        })
        .map_err(|e| crate::Error::Computation(e.to_string()))?;
        if !format.timing {
            drop_timing(&mut value);
        }
        Ok(to_json(&value)? + "\n")
    } else {
        Ok(report.text())
    }
}

/// A key that reports wall-clock time: `seconds` or `*_seconds`.
pub fn is_timing_key(key: &str) -> bool {
    key == "seconds" || key.ends_with("_seconds")
}

/// Removes every wall-clock key ([`is_timing_key`]) from the objects of `value`, at any depth,
/// so that two runs on the same input print the same bytes (the other keys keep their order:
/// serde_json's `preserve_order`).
pub fn drop_timing(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Object(map) => {
            map.retain(|k, _| !is_timing_key(k));
            map.values_mut().for_each(drop_timing);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(drop_timing),
        _ => {}
    }
}

/// The schema of `--json` as printed by default: wall-clock keys are only there with
/// `--timing`, so no object requires them.
fn timing_optional(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Object(map) => {
            if let Some(serde_json::Value::Array(required)) = map.get_mut("required") {
                required.retain(|k| !k.as_str().is_some_and(is_timing_key));
            }
            for v in map.values_mut() {
                timing_optional(v);
            }
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(timing_optional),
        _ => {}
    }
}

/// The JSON form of any report (pretty-printed, one object; [`emit`] adds `schema_version`).
pub fn to_json<T: Serialize>(report: &T) -> Result<String, crate::Error> {
    serde_json::to_string_pretty(report).map_err(|e| crate::Error::Computation(e.to_string()))
}

/// A number for a table, `—` when it does not exist.
pub fn fmt_opt(v: Option<f64>) -> String {
    match v {
        Some(x) => fmt_num(x),
        None => "—".to_string(),
    }
}

/// Six significant digits, scientific when very large or small (defined beside the other
/// number formats in [`crate::config`], so that engines can use it too).
pub use crate::config::fmt_num;

/// `decimals` fixed decimals for ordinary magnitudes, scientific beyond 10^6 or below
/// 10^(−decimals) (never a 301-digit decimal for 1e300).
pub fn fmt_fixed(x: f64, decimals: usize) -> String {
    let a = x.abs();
    if x != 0.0 && x.is_finite() && (a >= 1e6 || a < 10f64.powi(-(decimals as i32))) {
        format!("{x:.prec$e}", prec = decimals.min(6))
    } else {
        format!("{x:.decimals$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timing_keys_are_dropped_at_every_depth_and_order_is_kept() {
        let mut v: serde_json::Value = serde_json::from_str(
            r#"{"z": 1, "solver_seconds": 0.5, "b": {"x": 2, "seconds": 1.25, "rows": [{"seconds": 3, "y": 4}]}, "s": "seconds"}"#,
        )
        .unwrap();
        drop_timing(&mut v);
        assert_eq!(
            serde_json::to_string(&v).unwrap(),
            r#"{"z":1,"b":{"x":2,"rows":[{"y":4}]},"s":"seconds"}"#
        );
    }
}
