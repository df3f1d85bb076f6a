//! Reading input-distribution files (`enap.input-dist`, JSON) into
//! [`crate::check::prob::InputDist`], the data type the probabilistic checker uses. The file:
//!
//! ```json
//! {"format": "enap.input-dist", "version": 1,
//!  "default": {"c0": 0.5, "c4": 0.5},
//!  "states": {"q3": {"c0": 1.0}, "7": {"c4": 1.0}}}
//! ```
//!
//! `format` and `version` are optional; any other top-level field is an error. Each
//! distribution maps input names to probabilities in [0, 1] summing to 1 (within
//! [`crate::automata::PROB_SUM_TOLERANCE`]; checked by [`InputDist::new`]). Errors name the file
//! and the JSON path.

use std::path::Path;

use serde_json::Value;

use super::{IoError, Location};
use crate::check::prob::InputDist;

fn err(path: &Path, json_path: String, msg: impl Into<String>) -> IoError {
    IoError::new(path, Location::JsonPath(json_path), msg)
}

/// One distribution: an object of input names to numbers (validated by [`InputDist::new`]).
fn parse_one(path: &Path, jp: &str, v: &Value) -> Result<Vec<(String, f64)>, IoError> {
    let obj = v
        .as_object()
        .ok_or_else(|| err(path, jp.to_string(), "expected an object mapping input names to probabilities"))?;
    obj.iter()
        .map(|(name, p)| {
            let x = p.as_f64().ok_or_else(|| {
                err(path, format!("{jp}.{name}"), format!("expected a probability in [0, 1], found {p}"))
            })?;
            Ok((name.clone(), x))
        })
        .collect()
}

/// Parses the JSON text of an input distribution; `path` names it in errors (and in the errors
/// [`InputDist::resolve`] reports later).
pub fn parse_input_dist(text: &str, path: impl AsRef<Path>) -> Result<InputDist, IoError> {
    // A UTF-8 byte-order mark (Windows editors write one) is not part of the text.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let path = path.as_ref();
    let v: Value = serde_json::from_str(text).map_err(|e| {
        IoError::new(path, Location::Line { line: e.line(), column: e.column() }, format!("invalid JSON: {e}"))
    })?;
    let obj = v.as_object().ok_or_else(|| err(path, "$".into(), "expected a JSON object"))?;
    if let Some(f) = obj.get("format") {
        if f != "enap.input-dist" {
            return Err(err(path, "$.format".into(), format!("expected \"enap.input-dist\", found {f}")));
        }
    }
    if let Some(ver) = obj.get("version") {
        if ver != 1 {
            return Err(err(path, "$.version".into(), format!("unsupported version {ver}, expected 1")));
        }
    }
    for k in obj.keys() {
        if !["format", "version", "default", "states"].contains(&k.as_str()) {
            return Err(err(
                path,
                format!("$.{k}"),
                "unknown field (expected `format`, `version`, `default`, `states`)",
            ));
        }
    }
    let default = obj.get("default").map(|d| parse_one(path, "$.default", d)).transpose()?;
    let mut states = Vec::new();
    if let Some(st) = obj.get("states") {
        let st = st.as_object().ok_or_else(|| err(path, "$.states".into(), "expected an object keyed by state"))?;
        for (k, d) in st {
            states.push((k.clone(), parse_one(path, &format!("$.states.{k}"), d)?));
        }
    }
    InputDist::new(path, default, states)
}

/// Reads an input distribution file (see the module docs).
pub fn read_input_dist(path: impl AsRef<Path>) -> Result<InputDist, IoError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .map_err(|e| IoError::new(path, Location::File, format!("cannot read input distribution: {e}")))?;
    parse_input_dist(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_files_name_the_json_path() {
        for (text, needle) in [
            ("{\"default\": {\"a\": 0.5, \"b\": 0.4}}", "at $.default: probabilities sum to 0.9"),
            ("{\"default\": {\"a\": 1.5}}", "at $.default.a: expected a probability"),
            ("{\"states\": {\"q0\": []}}", "at $.states.q0: expected an object"),
            ("{\"format\": \"x\", \"default\": {\"a\": 1}}", "at $.format"),
            ("{\"defaults\": {}}", "at $.defaults: unknown field"),
            ("{}", "no distribution given"),
            ("{\"default\": ", "d.json:1:12: invalid JSON"),
        ] {
            let e = parse_input_dist(text, "d.json").unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
            assert!(e.starts_with("d.json"), "{e}");
        }
    }
}
