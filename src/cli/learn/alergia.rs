//! `enap learn alergia`: the passive baseline (Alergia / IOAlergia) on a trajectory dataset.
//!
//! The dataset is JSON Lines, one episode per line, as in DESIGN.md (or a NumPy `.npz`, read by
//! `crate::io::dataset`, which carries symbols and actions but no outputs):
//! `{"id": "ep0", "steps": [{"input": "c0", "action": [0.0, 1.0], "output": "ok"}, ...]}`.
//! Only the discrete symbols are learned from; `action` (optional here) is summarised per edge.
//!
//! - Every step has an `output`: IOAlergia over the (input, output) pairs gives a stochastic
//!   Mealy machine (traces are treated as cut at arbitrary lengths: ends are not compared).
//! - No step has one: the observed symbol *is* what the model must predict, so Alergia runs on
//!   the symbol sequences (a Markov chain whose output is the observed symbol, episode ends
//!   compared, as an episode ends at its goal) and the result is written in the ENAP form of
//!   `learn pmm`: the symbol is the input, output null, δ = 1 per (state, symbol), and
//!   `count` holds how often the symbol was seen there.
//!
//! Mixing the two (some steps with `output`, some without) is an error, as are unknown
//! fields, non-finite numbers, empty episodes and steps with `features` but no `input`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde_json::{Map, Value};

use crate::automata::{Alphabet, SymbolIdx};
use crate::cli::CliError;
use crate::io::{AnyModel, IoError, Location};
use crate::learn::alergia::{alergia_traces, io_alergia, AlergiaConfig, AlergiaError, IoTrace, TestKind};

/// Arguments of `enap learn alergia`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Learns from the discrete symbols only (each step's `action` is summarised per edge). When every
step has an `output`, IOAlergia learns a stochastic Mealy machine over (input, output); when none
has, Alergia learns a chain over the observed symbols, written in the ENAP form of `learn pmm`.
With --out, a one-line summary (states, edges, merges) is printed instead of the model.

Exit status: 0 learned, 2 bad input (unreadable dataset, with the episode and step; some steps
with an output and some without).

Example:
  enap learn alergia --data examples/data/frozenlake.jsonl --eps 0.05 --out fl-alergia.json")]
pub struct Args {
    /// The trajectory dataset (JSON Lines, one episode per line; or NumPy `.npz`).
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// The compatibility test's parameter: Hoeffding's eps, or the chi-squared significance
    /// level. Larger values keep more states apart.
    #[arg(long, default_value_t = 0.005, value_name = "F")]
    pub eps: f64,
    /// The compatibility test.
    #[arg(long, value_enum, default_value_t = TestArg::Hoeffding)]
    pub test: TestArg,
    /// Whether the frequency of episodes ending in a state is compared (default: compare for
    /// symbol traces, ignore for input/output traces).
    #[arg(long, value_enum)]
    pub ends: Option<EndsArg>,
    /// Where to write the learned PMM (`.json` or `.dot`); JSON on stdout when absent.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `--test`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TestArg {
    /// Hoeffding bound (Alergia's test).
    Hoeffding,
    /// Pearson chi-squared.
    Chi2,
}

/// `--ends`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EndsArg {
    /// Compare how often traces end in a state.
    Compare,
    /// Ignore where traces end.
    Ignore,
}

/// One episode of discrete symbols, as read for Alergia.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteEpisode {
    /// The episode id (its index when the file gives none).
    pub id: String,
    /// The observed input symbol of each step.
    pub inputs: Vec<String>,
    /// The output of each step, when the file gives outputs.
    pub outputs: Option<Vec<String>>,
    /// The action of each step (empty when the file gives none).
    pub actions: Vec<Vec<f64>>,
}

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

/// The learned model and a one-line summary of the run.
pub fn learn(episodes: &[DiscreteEpisode], args: &Args) -> Result<(AnyModel, String), AlergiaError> {
    let test = match args.test {
        TestArg::Hoeffding => TestKind::Hoeffding,
        TestArg::Chi2 => TestKind::ChiSquared,
    };
    let compare_ends = args.ends.map(|e| e == EndsArg::Compare);
    let config = AlergiaConfig { eps: args.eps, test, compare_ends };
    let steps: usize = episodes.iter().map(|e| e.inputs.len()).sum();
    // Sorted alphabets (digit runs by value: c2 < c10), so the result does not depend on the
    // order in which symbols first appear.
    let inputs = natural_alphabet(episodes.iter().flat_map(|e| e.inputs.iter().cloned()));
    let encode = |a: &Alphabet<String>, w: &[String]| -> Vec<SymbolIdx> {
        w.iter().map(|s| a.index_of(s).expect("symbol was collected")).collect()
    };
    let has_outputs = episodes.first().is_some_and(|e| e.outputs.is_some());
    let (model, kind, r_states, fpta, merges) = if has_outputs {
        let outputs = natural_alphabet(episodes.iter().flat_map(|e| e.outputs.iter().flatten().cloned()));
        let traces: Vec<IoTrace> = episodes
            .iter()
            .map(|e| IoTrace {
                steps: encode(&inputs, &e.inputs)
                    .into_iter()
                    .zip(encode(&outputs, e.outputs.as_deref().unwrap_or_default()))
                    .collect(),
                actions: e.actions.clone(),
            })
            .collect();
        let r = io_alergia(&inputs, &outputs, &traces, &config)?;
        let n = r.model.num_states();
        (r.model, "ioalergia", n, r.fpta_nodes, r.merges)
    } else {
        let traces: Vec<Vec<SymbolIdx>> = episodes.iter().map(|e| encode(&inputs, &e.inputs)).collect();
        let actions: Vec<Vec<Vec<f64>>> = episodes.iter().map(|e| e.actions.clone()).collect();
        let r = alergia_traces(&inputs, &traces, &actions, &config)?;
        let n = r.model.num_states();
        (r.model, "alergia", n, r.fpta_nodes, r.merges)
    };
    let summary = format!(
        "{kind}: {r_states} states, {} edges from {} episodes ({steps} steps); \
         prefix tree {fpta} nodes, {merges} merges; test {} eps {}",
        model.num_branches(),
        episodes.len(),
        args.test.name(),
        args.eps
    );
    // Provenance indexes the episodes in file order: name them as the file does.
    let has_provenance = model.state_ids().any(|q| {
        model.inputs().indices().any(|i| {
            model.distribution(q, i).iter().any(|b| b.stats.as_ref().is_some_and(|st| !st.provenance.is_empty()))
        })
    });
    let model =
        if has_provenance { model.with_episode_ids(episodes.iter().map(|e| e.id.clone()).collect()) } else { model };
    Ok((AnyModel::Pmm(model), summary))
}

/// The distinct symbols, in natural order: runs of digits compare by value (`c2 < c10`).
fn natural_alphabet(symbols: impl Iterator<Item = String>) -> Alphabet<String> {
    let mut v: Vec<String> = symbols.collect::<BTreeSet<_>>().into_iter().collect();
    v.sort_by(|a, b| natural_key(a).cmp(&natural_key(b)).then_with(|| a.cmp(b)));
    Alphabet::new(v)
}

/// A key that orders digit runs by value (leading zeros ignored, then by length).
fn natural_key(s: &str) -> Vec<(bool, String)> {
    let mut out: Vec<(bool, String)> = Vec::new();
    for c in s.chars() {
        let digit = c.is_ascii_digit();
        match out.last_mut() {
            Some((d, run)) if *d == digit => run.push(c),
            _ => out.push((digit, c.to_string())),
        }
    }
    for (digit, run) in &mut out {
        if *digit {
            let trimmed = run.trim_start_matches('0');
            // Zero-padded to a fixed width so that string order is numeric order.
            *run = format!("{:0>40}", trimmed);
        }
    }
    out
}

impl TestArg {
    fn name(self) -> &'static str {
        match self {
            TestArg::Hoeffding => "hoeffding",
            TestArg::Chi2 => "chi2",
        }
    }
}

/// Runs `enap learn alergia`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    crate::cli::refuse_clobber(&[("--data", &args.data)], &[("--out", args.out.as_deref())])?;
    let episodes = read_discrete_episodes(&args.data).map_err(CliError::bad_input)?;
    let (model, summary) =
        learn(&episodes, &args).map_err(|e| CliError::bad_input(format!("{}: {e}", args.data.display())))?;
    let text = match &args.out {
        Some(out) => {
            crate::cli::write_model(&model, out)?;
            format!("{summary}; written to {}", out.display())
        }
        None => crate::io::to_json_string(&model),
    };
    outln!("{text}");
    Ok(ExitCode::SUCCESS)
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
