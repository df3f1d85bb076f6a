//! Input distributions: how the environment picks inputs, turning a PMM into a Markov chain.
//!
//! Without one, a PMM is read as an MDP whose inputs an adversary picks (`Pmax`/`Pmin`). With
//! one, every state draws its input at random and the PMM becomes a Markov chain (`P=?`).
//! Files (`enap.input-dist` JSON) are read by [`crate::io::input_dist`]; in code, build one
//! with [`InputDist::new`] or [`InputDist::uniform_default`].
//!
//! - `default` applies to every state not listed in `states`; either part may be missing, but
//!   every state with an enabled input must get a distribution.
//! - `states` keys are state labels, or decimal state indices when no label matches.
//! - Each distribution maps input names to probabilities in [0, 1] summing to 1 (within 1e-9).
//! - A learned PMM rarely enables every input everywhere: mass on inputs the state does not
//!   enable is dropped and the rest renormalized; a state whose enabled inputs all get 0 is an
//!   error.

use std::path::{Path, PathBuf};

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

/// Checks one distribution: non-empty, probabilities in [0, 1] summing to 1.
fn check_one(path: &Path, jp: &str, d: &[(String, f64)]) -> Result<(), IoError> {
    if d.is_empty() {
        return Err(err(path, jp.to_string(), "empty distribution: give at least one input"));
    }
    let mut sum = 0.0;
    for (name, p) in d {
        if !(0.0..=1.0).contains(p) {
            return Err(err(path, format!("{jp}.{name}"), format!("expected a probability in [0, 1], found {p}")));
        }
        sum += p;
    }
    if (sum - 1.0).abs() > PROB_SUM_TOLERANCE {
        return Err(err(path, jp.to_string(), format!("probabilities sum to {sum}, expected 1")));
    }
    Ok(())
}

impl InputDist {
    /// A distribution: `default` for every state not in `states` (keyed by state label, or
    /// decimal index), each mapping input names to probabilities. `source` names it in errors
    /// (a file, or any name). Each distribution must be non-empty with probabilities in [0, 1]
    /// summing to 1; errors name the JSON path (`$.default.c0`, `$.states.q3`).
    pub fn new(
        source: impl AsRef<Path>,
        default: Option<Vec<(String, f64)>>,
        states: Vec<(String, Vec<(String, f64)>)>,
    ) -> Result<Self, IoError> {
        let path = source.as_ref();
        if let Some(d) = &default {
            check_one(path, "$.default", d)?;
        }
        for (k, d) in &states {
            check_one(path, &format!("$.states.{k}"), d)?;
        }
        if default.is_none() && states.is_empty() {
            return Err(err(path, "$".into(), "no distribution given: add `default` or `states`"));
        }
        Ok(Self { path: path.to_path_buf(), default, states })
    }

    /// A distribution giving every state the same input probabilities (for programmatic use).
    pub fn uniform_default(weights: &[(&str, f64)]) -> Self {
        Self {
            path: PathBuf::from("<input distribution>"),
            default: Some(weights.iter().map(|(n, p)| (n.to_string(), *p)).collect()),
            states: Vec::new(),
        }
    }

    /// Per state, the probability of each enabled input (renormalized over the enabled ones).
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
