//! The file layout every saved network shares: one JSON object with a `format`, a `version`,
//! the model's header fields and `weights` (`{"encoding": "safetensors+base64", "data": …}`).
//!
//! Use these helpers when a new kind of network file is added (the behaviour-cloning policy,
//! the ENAP policy and the trained history encoder read and write through them), so that every
//! file names its problems the same way: a JSON path and what was expected there. Each helper
//! returns a [`FieldError`] that the caller wraps in its own error type with the file's path.

use base64::Engine as _;
use serde_json::{json, Value};

use super::Standardizer;

/// The `weights.encoding` written and read.
pub const WEIGHTS_ENCODING: &str = "safetensors+base64";

/// A problem at one place of a network file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldError {
    /// The JSON path (`$.weights.data`).
    pub path: String,
    /// What is wrong there.
    pub message: String,
}

impl FieldError {
    /// A problem at `path`.
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self { path: path.into(), message: message.into() }
    }
}

/// The `weights` object for safetensors bytes.
pub fn weights_json(bytes: &[u8]) -> Value {
    json!({"encoding": WEIGHTS_ENCODING, "data": base64::engine::general_purpose::STANDARD.encode(bytes)})
}

/// The safetensors bytes of a file's `weights` object.
pub fn read_weights(file: &Value) -> Result<Vec<u8>, FieldError> {
    if file.pointer("/weights/encoding").and_then(Value::as_str) != Some(WEIGHTS_ENCODING) {
        return Err(FieldError::new(
            "$.weights.encoding",
            format!("expected \"{WEIGHTS_ENCODING}\", got {}", show(file.pointer("/weights/encoding"))),
        ));
    }
    let data = file
        .pointer("/weights/data")
        .and_then(Value::as_str)
        .ok_or_else(|| FieldError::new("$.weights.data", "missing: expected a base64 string"))?;
    base64::engine::general_purpose::STANDARD
        .decode(data)
        .map_err(|e| FieldError::new("$.weights.data", format!("not base64: {e}")))
}

/// Checks `format` and `version`. `noun` names the expected kind with its article ("a
/// behaviour-cloning policy"), `kind` the family ("policy", "encoder").
pub fn check_format(file: &Value, format: &str, version: u64, noun: &str, kind: &str) -> Result<(), FieldError> {
    match file.get("format").and_then(Value::as_str) {
        Some(f) if f == format => {}
        Some(other) => {
            return Err(FieldError::new("$.format", format!("this is a `{other}` file, not {noun} (`{format}`)")))
        }
        None => {
            return Err(FieldError::new(
                "$.format",
                format!("not a {kind} file: no \"format\" field ({noun} has \"{format}\")"),
            ))
        }
    }
    if file.get("version").and_then(Value::as_u64) != Some(version) {
        return Err(FieldError::new(
            "$.version",
            format!("version {} is not supported (this enap reads version {version})", show(file.get("version"))),
        ));
    }
    Ok(())
}

/// A count (non-negative integer) at `path` (`$.a.b`, read at the pointer `/a/b`).
pub fn read_count(file: &Value, path: &str) -> Result<usize, FieldError> {
    let x = file.pointer(&pointer(path));
    x.and_then(Value::as_u64)
        .map(|n| n as usize)
        .ok_or_else(|| FieldError::new(path, format!("expected a count, got {}", show(x))))
}

/// `n` finite numbers (positive ones when `positive`) at `path`.
pub fn read_numbers(file: &Value, path: &str, n: usize, positive: bool) -> Result<Vec<f64>, FieldError> {
    let arr = file
        .pointer(&pointer(path))
        .and_then(Value::as_array)
        .ok_or_else(|| FieldError::new(path, "missing: expected an array of numbers"))?;
    if arr.len() != n {
        return Err(FieldError::new(path, format!("{} values, expected {n}", arr.len())));
    }
    arr.iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64().filter(|x| x.is_finite() && (!positive || *x > 0.0)).ok_or_else(|| {
                FieldError::new(
                    format!("{path}[{i}]"),
                    format!("expected a finite{} number, got {x}", if positive { " positive" } else { "" }),
                )
            })
        })
        .collect()
}

/// A standardizer as `{"mean": […], "std": […]}`.
pub fn standardizer_json(s: &Standardizer) -> Value {
    json!({"mean": s.mean, "std": s.std})
}

/// The `n`-dimensional standardizer at `path` (its `mean` and positive `std`).
pub fn read_standardizer(file: &Value, path: &str, n: usize) -> Result<Standardizer, FieldError> {
    Ok(Standardizer {
        mean: read_numbers(file, &format!("{path}.mean"), n, false)?,
        std: read_numbers(file, &format!("{path}.std"), n, true)?,
    })
}

/// A JSON value for messages (`nothing` when absent).
pub fn show(v: Option<&Value>) -> String {
    v.map_or_else(|| "nothing".to_string(), Value::to_string)
}

/// `$.a.b` → `/a/b`.
fn pointer(path: &str) -> String {
    path.strip_prefix('$').unwrap_or(path).replace('.', "/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_read_and_refused_with_their_path() {
        let v = json!({"format": "x", "version": 1, "n": 2, "s": {"mean": [0.0, 1.0], "std": [1.0, 0.0]},
                       "weights": weights_json(&[1, 2, 3])});
        assert_eq!(check_format(&v, "x", 1, "an X", "thing"), Ok(()));
        assert_eq!(check_format(&v, "y", 1, "a Y", "thing").unwrap_err().message, "this is a `x` file, not a Y (`y`)");
        assert_eq!(check_format(&v, "x", 2, "an X", "thing").unwrap_err().path, "$.version");
        assert_eq!(read_count(&v, "$.n"), Ok(2));
        assert_eq!(read_weights(&v), Ok(vec![1, 2, 3]));
        let e = read_standardizer(&v, "$.s", 2).unwrap_err();
        assert_eq!((e.path.as_str(), e.message.as_str()), ("$.s.std[1]", "expected a finite positive number, got 0.0"));
        assert_eq!(read_numbers(&v, "$.s.mean", 3, false).unwrap_err().message, "2 values, expected 3");
    }
}
