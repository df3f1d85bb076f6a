//! Discrete trajectory files: the episodes Alergia / IOAlergia learn from
//! ([`read_discrete_episodes`]) and the traces LTLf properties are monitored on
//! ([`read_traces`]).
//!
//! For Alergia: JSON Lines, one episode per line,
//! `{"id": "ep0", "steps": [{"input": "c0", "action": [0.0, 1.0], "output": "ok"}, ...]}`, or
//! NumPy `.npz` (read by [`super::dataset`]: symbols and actions, no outputs).
//!
//! Only the discrete symbols are learned from; `action` (optional here) is summarised per edge.
//! Mixing steps with `output` and steps without is an error, as are unknown fields,
//! non-finite numbers, empty episodes and steps with `features` but no `input`. Errors name
//! the file and the line, episode and step.

use std::path::Path;

use serde_json::{Map, Value};

use super::{IoError, Location};
use crate::check::ltlf::traces::{Trace, TraceStep};
use crate::learn::alergia::DiscreteEpisode;

/// What a marked non-finite token reads as after parsing ...
const NON_FINITE_MARK: &str = "\u{1}enap-non-finite:";
/// ... and how it is written into the JSON text (a control character must be escaped).
const NON_FINITE_MARK_JSON: &str = "\\u0001enap-non-finite:";

/// Replaces the bare tokens `NaN`, `Infinity`, `-Infinity` outside strings (Python's `json`
/// writes them) by marked strings, so the line parses and the value is reported by step.
fn mark_non_finite(line: &str) -> String {
    let mut out = String::with_capacity(line.len() + 16);
    let (mut in_str, mut escaped) = (false, false);
    let mut rest = line;
    while let Some(c) = rest.chars().next() {
        if in_str {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_str = false;
            }
            rest = &rest[c.len_utf8()..];
            continue;
        }
        if c == '"' {
            in_str = true;
        }
        let token = ["-Infinity", "Infinity", "NaN"].into_iter().find(|t| rest.starts_with(t));
        if let Some(t) = token {
            out.push('"');
            out.push_str(NON_FINITE_MARK_JSON);
            out.push_str(t);
            out.push('"');
            rest = &rest[t.len()..];
        } else {
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

fn symbol(v: &Value) -> Option<String> {
    match v {
        Value::String(s) if !s.starts_with(NON_FINITE_MARK) => Some(s.clone()),
        Value::Number(n) if n.is_i64() || n.is_u64() => Some(n.to_string()),
        _ => None,
    }
}

fn describe(v: &Value) -> String {
    match v {
        Value::String(s) if s.starts_with(NON_FINITE_MARK) => s[NON_FINITE_MARK.len()..].to_string(),
        other => {
            let s = other.to_string();
            if s.len() > 40 {
                format!("{}...", &s[..40])
            } else {
                s
            }
        }
    }
}

/// Reads a dataset of discrete episodes for Alergia: JSON Lines (see the module docs for the
/// rules), or NumPy `.npz` through [`crate::io::dataset`] (symbols and actions; no outputs).
/// Errors name the file and the line, episode and step.
pub fn read_discrete_episodes(path: &Path) -> Result<Vec<DiscreteEpisode>, IoError> {
    if path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("npz")) {
        let data = crate::io::dataset::Dataset::read(path)?;
        return data
            .episodes()
            .map(|ep| {
                let symbols = ep.symbols().ok_or_else(|| {
                    IoError::new(
                        path,
                        Location::Episode { episode: ep.id().to_string(), step: None },
                        "the dataset has features but no `inputs`: Alergia learns from discrete symbols, \
                         symbolize the features first",
                    )
                })?;
                Ok(DiscreteEpisode {
                    id: ep.id().to_string(),
                    inputs: symbols.iter().map(|&c| data.inputs().symbol(c).clone()).collect(),
                    outputs: None,
                    actions: (0..ep.len()).map(|t| ep.action(t).to_vec()).collect(),
                })
            })
            .collect();
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| IoError::new(path, Location::File, format!("cannot read the dataset: {e}")))?;
    parse_discrete_episodes(&text, path)
}

/// [`read_discrete_episodes`] on text; `path` names the source in errors.
pub fn parse_discrete_episodes(text: &str, path: &Path) -> Result<Vec<DiscreteEpisode>, IoError> {
    // A UTF-8 byte-order mark (Windows editors write one) is not part of the text.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut episodes: Vec<DiscreteEpisode> = Vec::new();
    // Where the first step with an output was, and the first step without one.
    let mut with_output: Option<(String, usize)> = None;
    let mut without_output: Option<(String, usize)> = None;
    let mut action_dim: Option<(usize, String, usize)> = None;
    for (lineno, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let line_no = lineno + 1;
        let value: Value = serde_json::from_str(&mark_non_finite(line)).map_err(|e| {
            let msg = e.to_string();
            let msg = msg.split(" at line ").next().unwrap_or(&msg).to_string();
            IoError::new(
                path,
                Location::Line { line: line_no, column: e.column() },
                format!("not a JSON episode: {msg}"),
            )
        })?;
        let index = episodes.len();
        let Value::Object(obj) = value else {
            return Err(IoError::new(
                path,
                Location::Line { line: line_no, column: 1 },
                "expected an episode object {\"id\": ..., \"steps\": [...]}",
            ));
        };
        let id = match obj.get("id") {
            None => index.to_string(),
            Some(v) => symbol(v).ok_or_else(|| {
                IoError::new(
                    path,
                    Location::Line { line: line_no, column: 0 },
                    format!("episode {index}: `id` must be a string or an integer, got {}", describe(v)),
                )
            })?,
        };
        let at = |step: Option<usize>, msg: String| {
            IoError::new(path, Location::Episode { episode: format!("{id:?} (line {line_no})"), step }, msg)
        };
        if let Some(k) = obj.keys().find(|k| !matches!(k.as_str(), "id" | "steps")) {
            return Err(at(None, format!("unknown field `{k}`: an episode has `id` and `steps`")));
        }
        let steps = match obj.get("steps") {
            Some(Value::Array(s)) => s,
            Some(v) => return Err(at(None, format!("`steps` must be an array, got {}", describe(v)))),
            None => return Err(at(None, "missing field `steps`".into())),
        };
        if steps.is_empty() {
            return Err(at(None, "the episode has no steps".into()));
        }
        let mut ep = DiscreteEpisode { id: id.clone(), inputs: Vec::new(), outputs: None, actions: Vec::new() };
        let mut outputs = Vec::new();
        for (t, step) in steps.iter().enumerate() {
            let Value::Object(s) = step else {
                return Err(at(Some(t), format!("expected a step object, got {}", describe(step))));
            };
            check_step_fields(s).map_err(|m| at(Some(t), m))?;
            let input = match s.get("input") {
                Some(v) => symbol(v)
                    .ok_or_else(|| at(Some(t), format!("`input` must be a symbol name, got {}", describe(v))))?,
                None if s.contains_key("features") => {
                    return Err(at(
                        Some(t),
                        "the step has `features` but no `input`: Alergia learns from discrete symbols, \
                         symbolize the features first"
                            .into(),
                    ))
                }
                None => return Err(at(Some(t), "missing field `input`".into())),
            };
            ep.inputs.push(input);
            match s.get("output") {
                Some(v) if !v.is_null() => {
                    let o = symbol(v)
                        .ok_or_else(|| at(Some(t), format!("`output` must be a symbol name, got {}", describe(v))))?;
                    outputs.push(o);
                    with_output.get_or_insert((id.clone(), t));
                }
                _ => {
                    without_output.get_or_insert((id.clone(), t));
                }
            }
            if let (Some((we, ws)), Some((ne, ns))) = (&with_output, &without_output) {
                return Err(at(
                    Some(t),
                    format!(
                        "episode {we:?} step {ws} has an `output` but episode {ne:?} step {ns} has none: \
                         give every step an output (IOAlergia) or none (Alergia)"
                    ),
                ));
            }
            for key in ["features", "embedding"] {
                if let Some(v) = s.get(key) {
                    numbers(v).map_err(|m| at(Some(t), format!("`{key}`{m}")))?;
                }
            }
            if let Some(v) = s.get("action") {
                let a = numbers(v).map_err(|m| at(Some(t), format!("`action`{m}")))?;
                match &action_dim {
                    None => action_dim = Some((a.len(), id.clone(), t)),
                    Some((d, e0, t0)) if *d != a.len() => {
                        return Err(at(
                            Some(t),
                            format!(
                                "`action` has dimension {}, but episode {e0:?} step {t0} has dimension {d}",
                                a.len()
                            ),
                        ))
                    }
                    Some(_) => {}
                }
                ep.actions.push(a);
            } else if action_dim.is_some() || !ep.actions.is_empty() {
                return Err(at(Some(t), "missing field `action` (other steps have one)".into()));
            }
        }
        if !ep.actions.is_empty() && ep.actions.len() != ep.inputs.len() {
            let first_missing = ep.actions.len();
            return Err(at(Some(first_missing), "missing field `action` (other steps have one)".into()));
        }
        if let Some((e0, t0)) = action_dim.as_ref().map(|(_, e, t)| (e.clone(), *t)) {
            if ep.actions.is_empty() {
                return Err(at(Some(0), format!("missing field `action` (episode {e0:?} step {t0} has one)")));
            }
        }
        if with_output.is_some() {
            ep.outputs = Some(outputs);
        }
        episodes.push(ep);
    }
    if episodes.is_empty() {
        return Err(IoError::new(
            path,
            Location::File,
            "the dataset has no episodes (expected one JSON object per line)",
        ));
    }
    Ok(episodes)
}

fn check_step_fields(s: &Map<String, Value>) -> Result<(), String> {
    match s.keys().find(|k| !matches!(k.as_str(), "input" | "output" | "action" | "features" | "embedding")) {
        Some(k) => Err(format!("unknown field `{k}`: a step has `input`, `output`, `action`, `features`, `embedding`")),
        None => Ok(()),
    }
}

/// An array of finite numbers; the error starts where the field name ends (`[2] is NaN ...`).
fn numbers(v: &Value) -> Result<Vec<f64>, String> {
    let Value::Array(xs) = v else { return Err(format!(" must be an array of numbers, got {}", describe(v))) };
    xs.iter()
        .enumerate()
        .map(|(i, x)| match x.as_f64() {
            Some(f) if f.is_finite() => Ok(f),
            _ => Err(format!("[{i}] is {}: expected a finite number", describe(x))),
        })
        .collect()
}

/// Reads a JSON Lines trace file for LTLf monitoring: `{"id": "ep0", "steps": [{"input": "a",
/// "output": "x", "props": ["p"]}, ...]}`; `output` and `props` are optional, other fields
/// (`action`, `features`, ...) are ignored.
pub fn read_traces(path: &Path) -> Result<Vec<Trace>, IoError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| IoError::new(path, Location::File, format!("cannot read: {e}")))?;
    parse_traces(path, &text)
}

/// Parses JSON Lines trace text; `path` names it in errors.
pub fn parse_traces(path: &Path, text: &str) -> Result<Vec<Trace>, IoError> {
    // A UTF-8 byte-order mark (Windows editors write one) is not part of the text.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let lineno = n + 1;
        let v: Value = serde_json::from_str(line).map_err(|e| {
            IoError::new(path, Location::Line { line: lineno, column: e.column() }, format!("not JSON: {e}"))
        })?;
        let id = match v.get("id") {
            Some(Value::String(s)) => s.clone(),
            Some(Value::Number(x)) => x.to_string(),
            _ => format!("line {lineno}"),
        };
        let ep =
            |step: Option<usize>, msg: String| IoError::new(path, Location::Episode { episode: id.clone(), step }, msg);
        let steps =
            v.get("steps").and_then(Value::as_array).ok_or_else(|| ep(None, "expected a `steps` array".into()))?;
        let mut trace = Trace { id: id.clone(), steps: Vec::with_capacity(steps.len()) };
        for (i, st) in steps.iter().enumerate() {
            let input = match st.get("input") {
                Some(Value::String(s)) => s.clone(),
                Some(Value::Number(x)) => x.to_string(),
                _ => return Err(ep(Some(i), "expected `input` (a string): traces are monitored over symbols".into())),
            };
            let output = match st.get("output") {
                None | Some(Value::Null) => None,
                Some(Value::String(s)) => Some(s.clone()),
                Some(Value::Number(x)) => Some(x.to_string()),
                Some(_) => return Err(ep(Some(i), "expected `output` to be a string or null".into())),
            };
            let props = match st.get("props") {
                None | Some(Value::Null) => Vec::new(),
                Some(Value::Array(a)) => {
                    a.iter()
                        .map(|p| p.as_str().map(str::to_string))
                        .collect::<Option<Vec<_>>>()
                        .ok_or_else(|| ep(Some(i), "expected `props` to be an array of strings".into()))?
                }
                Some(_) => return Err(ep(Some(i), "expected `props` to be an array of strings".into())),
            };
            trace.steps.push(TraceStep { input, output, props });
        }
        out.push(trace);
    }
    if out.is_empty() {
        // As the dataset reader: "0 of 0 traces satisfy it" would read as a passed check.
        return Err(IoError::new(path, Location::File, "the trace file has no traces (no non-empty line)"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_tokens_are_marked_only_outside_strings() {
        let s = mark_non_finite(r#"{"id": "NaN", "a": [NaN, -Infinity, 1]}"#);
        assert_eq!(s, format!(r#"{{"id": "NaN", "a": ["{m}NaN", "{m}-Infinity", 1]}}"#, m = NON_FINITE_MARK_JSON));
    }
}
