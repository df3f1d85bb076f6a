//! Input distributions: how the environment picks inputs, turning a PMM into a Markov chain.
//!
//! Without one, a PMM is read as an MDP whose inputs an adversary picks (`Pmax`/`Pmin`). With
//! one, every state draws its input at random and the PMM becomes a Markov chain (`P=?`). The
//! file is JSON:
//!
//! ```json
//! {"format": "enap.input-dist", "version": 1,
//!  "default": {"c0": 0.5, "c4": 0.5},
//!  "states": {"q3": {"c0": 1.0}, "7": {"c4": 1.0}}}
//! ```
//!
//! - `default` applies to every state not listed in `states`; either part may be missing, but
//!   every state with an enabled input must get a distribution.
//! - `states` keys are state labels, or decimal state indices when no label matches.
//! - Each distribution maps input names to probabilities in [0, 1] summing to 1 (within 1e-9).
//! - A learned PMM rarely enables every input everywhere: mass on inputs the state does not
//!   enable is dropped and the rest renormalised; a state whose enabled inputs all get 0 is an
//!   error.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::automata::{Pmm, SymbolIdx, PROB_SUM_TOLERANCE};
use crate::data::{IoError, Location};

/// One distribution: input names and their probabilities.
type Distribution = Vec<(String, f64)>;

/// A parsed input distribution (not yet matched against a model).
#[derive(Clone, Debug, PartialEq)]
pub struct InputDist {
    path: PathBuf,
    default: Option<Vec<(String, f64)>>,
    states: Vec<(String, Vec<(String, f64)>)>,
}

fn err(path: &Path, json_path: String, msg: impl Into<String>) -> IoError {
    IoError::new(path, Location::JsonPath(json_path), msg)
}

fn parse_one(path: &Path, jp: &str, v: &Value) -> Result<Vec<(String, f64)>, IoError> {
    let obj = v
        .as_object()
        .ok_or_else(|| err(path, jp.to_string(), "expected an object mapping input names to probabilities"))?;
    if obj.is_empty() {
        return Err(err(path, jp.to_string(), "empty distribution: give at least one input"));
    }
    let mut out = Vec::new();
    let mut sum = 0.0;
    for (name, p) in obj {
        let p = p
            .as_f64()
            .filter(|p| (0.0..=1.0).contains(p))
            .ok_or_else(|| err(path, format!("{jp}.{name}"), format!("expected a probability in [0, 1], found {p}")))?;
        sum += p;
        out.push((name.clone(), p));
    }
    if (sum - 1.0).abs() > PROB_SUM_TOLERANCE {
        return Err(err(path, jp.to_string(), format!("probabilities sum to {sum}, expected 1")));
    }
    Ok(out)
}

impl InputDist {
    /// Parses the JSON text of an input distribution; `path` is used in error messages.
    pub fn from_json_str(text: &str, path: impl AsRef<Path>) -> Result<Self, IoError> {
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
        if default.is_none() && states.is_empty() {
            return Err(err(path, "$".into(), "no distribution given: add `default` or `states`"));
        }
        Ok(Self { path: path.to_path_buf(), default, states })
    }

    /// Reads an input distribution file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, IoError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| IoError::new(path, Location::File, format!("cannot read input distribution: {e}")))?;
        Self::from_json_str(&text, path)
    }

    /// A distribution giving every state the same input probabilities (for programmatic use).
    pub fn uniform_default(weights: &[(&str, f64)]) -> Self {
        Self {
            path: PathBuf::from("<input distribution>"),
            default: Some(weights.iter().map(|(n, p)| (n.to_string(), *p)).collect()),
            states: Vec::new(),
        }
    }

    /// Per state, the probability of each enabled input (renormalised over the enabled ones).
    pub fn resolve(&self, pmm: &Pmm) -> Result<Vec<Vec<(SymbolIdx, f64)>>, IoError> {
        let n = pmm.num_states();
        let mut chosen: Vec<Option<(String, &Distribution)>> = vec![None; n];
        for (key, d) in &self.states {
            let jp = format!("$.states.{key}");
            let s = pmm
                .states()
                .iter()
                .position(|st| st.label == *key)
                .or_else(|| key.parse::<usize>().ok().filter(|&i| i < n))
                .ok_or_else(|| err(&self.path, jp.clone(), format!("the model has no state `{key}`")))?;
            chosen[s] = Some((jp, d));
        }
        let mut out = Vec::with_capacity(n);
        for s in pmm.state_ids() {
            let enabled: Vec<SymbolIdx> = pmm.enabled(s).collect();
            if enabled.is_empty() {
                out.push(Vec::new());
                continue;
            }
            let label = &pmm.state(s).label;
            let (jp, d) = match &chosen[s.index()] {
                Some((jp, d)) => (jp.clone(), *d),
                None => match &self.default {
                    Some(d) => ("$.default".to_string(), d),
                    None => {
                        return Err(err(
                            &self.path,
                            "$.states".into(),
                            format!("state {label} has no input distribution and there is no `default`"),
                        ))
                    }
                },
            };
            let mut w = Vec::new();
            let mut total = 0.0;
            for (name, p) in d {
                let i = pmm.inputs().index_of(name).ok_or_else(|| {
                    err(
                        &self.path,
                        format!("{jp}.{name}"),
                        format!("the model has no input `{name}` (inputs: {})", pmm.inputs().symbols().join(", ")),
                    )
                })?;
                if *p > 0.0 && enabled.contains(&i) {
                    w.push((i, *p));
                    total += p;
                }
            }
            if total <= 0.0 {
                return Err(err(
                    &self.path,
                    jp,
                    format!(
                        "state {label} enables inputs {} but the distribution gives them probability 0",
                        enabled.iter().map(|&i| pmm.inputs().symbol(i).as_str()).collect::<Vec<_>>().join(", ")
                    ),
                ));
            }
            w.sort_by_key(|x| x.0);
            for x in &mut w {
                x.1 /= total;
            }
            out.push(w);
        }
        Ok(out)
    }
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
            let e = InputDist::from_json_str(text, "d.json").unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
            assert!(e.starts_with("d.json"), "{e}");
        }
    }
}
