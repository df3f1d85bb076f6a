//! Discrete trajectory files: the episodes Alergia / IOAlergia learn from
//! ([`read_discrete_episodes`]) and the traces LTLf properties are monitored on
//! ([`read_traces`]). Both are views over the one JSON Lines reader, [`crate::io::jsonl`]
//! (its rules: unknown fields, non-finite numbers and empty episodes are errors; errors name
//! file, line, episode and step).
//!
//! For Alergia: `{"id": "ep0", "steps": [{"input": "c0", "action": [0.0, 1.0], "output": "ok"}, ...]}`,
//! or NumPy `.npz` (read by [`super::dataset`]: symbols and actions, no outputs). Only the
//! discrete symbols are learned from; `action` (optional here) is summarized per edge. Every
//! step needs an `input`; mixing steps with `output` and steps without is an error, as are
//! actions on some steps only or of different dimensions.
//!
//! For LTLf: `{"id": "ep0", "steps": [{"input": "a", "output": "x", "props": ["p"]}, ...]}`;
//! every step needs an `input`, `output` and `props` are optional.

use std::path::Path;

use super::jsonl::{parse_episodes, read_episodes, EpisodeRecord};
use super::{IoError, Location};
use crate::check::ltlf::traces::{Trace, TraceStep};
use crate::learn::alergia::DiscreteEpisode;

const SYMBOLIZE_FIRST: &str = "Alergia learns from discrete symbols, symbolize the features first";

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
                        Location::Episode { line: None, episode: ep.id().to_string(), step: None },
                        format!("the dataset has features but no `inputs`: {SYMBOLIZE_FIRST}"),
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
    let mut v = DiscreteView::default();
    read_episodes(path, |ep| v.push(path, ep))?;
    Ok(v.episodes)
}

/// [`read_discrete_episodes`] on JSON Lines text; `path` names the source in errors.
pub fn parse_discrete_episodes(text: &str, path: &Path) -> Result<Vec<DiscreteEpisode>, IoError> {
    let mut v = DiscreteView::default();
    parse_episodes(text, path, |ep| v.push(path, ep))?;
    Ok(v.episodes)
}

/// Alergia's view: the episodes so far, and where the first step with (and without) an output
/// and the first action were, to name them when a later step differs.
#[derive(Default)]
struct DiscreteView {
    episodes: Vec<DiscreteEpisode>,
    with_output: Option<(String, usize)>,
    without_output: Option<(String, usize)>,
    action_dim: Option<(usize, String, usize)>,
}

impl DiscreteView {
    fn push(&mut self, path: &Path, rec: EpisodeRecord) -> Result<(), IoError> {
        let id = rec.id.clone();
        let at = |step: usize, m: String| rec.error(path, Some(step), m);
        let mut ep = DiscreteEpisode { id: id.clone(), inputs: Vec::new(), outputs: None, actions: Vec::new() };
        let mut outputs = Vec::new();
        for (t, s) in rec.steps.iter().enumerate() {
            let input = match &s.input {
                Some(i) => i.clone(),
                None if s.features.is_some() => {
                    return Err(at(t, format!("the step has `features` but no `input`: {SYMBOLIZE_FIRST}")))
                }
                None => return Err(at(t, "missing field `input`".into())),
            };
            ep.inputs.push(input);
            match &s.output {
                Some(o) => {
                    outputs.push(o.clone());
                    self.with_output.get_or_insert((id.clone(), t));
                }
                None => {
                    self.without_output.get_or_insert((id.clone(), t));
                }
            }
            if let (Some((we, ws)), Some((ne, ns))) = (&self.with_output, &self.without_output) {
                return Err(at(
                    t,
                    format!(
                        "episode {we}, step {ws} has an `output` but episode {ne}, step {ns} has none: give every \
                         step an output (IOAlergia) or none (Alergia)"
                    ),
                ));
            }
            match (&s.action, &self.action_dim) {
                (Some(a), None) => self.action_dim = Some((a.len(), id.clone(), t)),
                (Some(a), Some((d, e0, t0))) if *d != a.len() => {
                    return Err(at(
                        t,
                        format!(
                            "ragged actions: action has {} dimensions, expected {d} (as in episode {e0}, step {t0})",
                            a.len()
                        ),
                    ))
                }
                (Some(_), Some(_)) => {}
                (None, Some((_, e0, t0))) => {
                    return Err(at(t, format!("missing field `action` (present in episode {e0}, step {t0})")))
                }
                (None, None) => {}
            }
            if let Some(a) = &s.action {
                ep.actions.push(a.clone());
            }
        }
        // Actions began after the first steps of this episode.
        if !ep.actions.is_empty() && ep.actions.len() != ep.inputs.len() {
            let (_, e0, t0) = self.action_dim.as_ref().expect("an action was seen");
            return Err(at(0, format!("missing field `action` (present in episode {e0}, step {t0})")));
        }
        if self.with_output.is_some() {
            ep.outputs = Some(outputs);
        }
        self.episodes.push(ep);
        Ok(())
    }
}

/// Reads a JSON Lines trace file for LTLf monitoring (see the module docs).
pub fn read_traces(path: &Path) -> Result<Vec<Trace>, IoError> {
    let mut out = Vec::new();
    read_episodes(path, |ep| {
        out.push(trace(path, ep)?);
        Ok(())
    })?;
    Ok(out)
}

/// Parses JSON Lines trace text; `path` names it in errors.
pub fn parse_traces(path: &Path, text: &str) -> Result<Vec<Trace>, IoError> {
    let mut out = Vec::new();
    parse_episodes(text, path, |ep| {
        out.push(trace(path, ep)?);
        Ok(())
    })?;
    Ok(out)
}

/// LTLf's view: every step has an input.
fn trace(path: &Path, rec: EpisodeRecord) -> Result<Trace, IoError> {
    let mut steps = Vec::with_capacity(rec.steps.len());
    for (t, s) in rec.steps.iter().enumerate() {
        let Some(input) = s.input.clone() else {
            return Err(rec.error(path, Some(t), "missing field `input`: traces are monitored over symbols"));
        };
        steps.push(TraceStep { input, output: s.output.clone(), props: s.props.clone().unwrap_or_default() });
    }
    Ok(Trace { id: rec.id, steps })
}
