//! Checking a list of properties on a model and reporting each verdict: what `enap check`
//! prints, as text or as one JSON object per property.

use std::fmt;
use std::path::PathBuf;

use serde_json::{json, Value};

use super::counterexample;
use super::ltl::check_ltl;
use super::ltlf::traces::{monitor, MonitorError, Trace};
use super::ltlf::{check_ltlf, RunEnd};
use super::prob::{
    evaluate, parse_query, pmm_from_det, validate, Opt, PathKind, ProbError, ProbOptions, QueryError, SchedulerKind,
    ValueCheck, Witness,
};
use super::spec::{Property, PropertyBody, PropertyKind, SpecError};
use super::system::{Labeller, TransitionSystem};
use super::{Run, RunStep};
use crate::automata::AnyModel;
use crate::automata::{Pmm, StateId};
use crate::data::IoError;

/// A property's verdict: the probabilistic engine's verdict serves temporal properties too
/// (`Unknown` also for a bounded search that found nothing).
pub use super::prob::Verdict;

/// How properties are checked.
#[derive(Clone, Debug, Default)]
pub struct CheckOptions {
    /// Options of the probabilistic engine (input distribution, precision).
    pub prob: ProbOptions,
    /// Which finite runs LTLf properties are checked on.
    pub ends: RunEnd,
    /// Monitor LTLf properties over these traces instead of checking all finite runs.
    pub traces: Option<(PathBuf, Vec<Trace>)>,
}

/// The outcome for one property.
#[derive(Clone, Debug)]
pub struct PropertyReport {
    /// The property's name, if it has one.
    pub name: Option<String>,
    /// Its logic.
    pub kind: PropertyKind,
    /// The formula or query text.
    pub property: String,
    /// The verdict.
    pub result: Verdict,
    /// For probabilistic queries: the probability interval `[lower, upper]`.
    pub value: Option<[f64; 2]>,
    /// The counterexample as JSON (`null` when none).
    pub counterexample: Option<Value>,
    /// For probabilistic queries: the scheduler and most probable path as JSON, when computed
    /// (violated thresholds, or `--witness`).
    pub witness: Option<Value>,
    /// Human-readable details (counterexample table, probability, traces).
    pub details: String,
}

impl PropertyReport {
    /// The `check --json` object: `property`, `name`, `kind`, `result`, `value`, `counterexample`,
    /// and `witness` when there is one.
    pub fn to_json(&self) -> Value {
        let mut v = json!({
            "property": self.property,
            "name": self.name,
            "kind": self.kind.keyword(),
            "result": self.result.name(),
            "value": self.value,
            "counterexample": self.counterexample,
        });
        if let Some(w) = &self.witness {
            v["witness"] = w.clone();
        }
        v
    }
}

impl fmt::Display for PropertyReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = self.name.as_ref().map(|n| format!("{n}: ")).unwrap_or_default();
        write!(f, "{:<9} {name}{}: {}", self.result.name(), self.kind.keyword(), self.property)?;
        for line in self.details.lines() {
            write!(f, "\n    {line}")?;
        }
        Ok(())
    }
}

/// Why a property could not be checked (bad input: exit code 2).
#[derive(Debug)]
#[non_exhaustive]
pub enum CheckError {
    /// The formula is malformed or names something the model lacks.
    Spec(SpecError),
    /// A file (traces, input distribution) is malformed.
    Io(IoError),
    /// Anything else about the input.
    Other(String),
}

impl fmt::Display for CheckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CheckError::Spec(e) => write!(f, "{e}"),
            CheckError::Io(e) => write!(f, "{e}"),
            CheckError::Other(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for CheckError {}

/// A model prepared for checking: the support graph and, for a PMM, the PMM itself (for
/// probabilities and provenance).
pub struct Checker<'a> {
    /// The model as read.
    pub model: &'a AnyModel,
    /// Its support graph.
    pub system: TransitionSystem,
}

impl<'a> Checker<'a> {
    /// Prepares `model`.
    pub fn new(model: &'a AnyModel) -> Self {
        Checker { model, system: TransitionSystem::from_model(model) }
    }

    fn pmm(&self) -> Option<&Pmm> {
        match self.model {
            AnyModel::Pmm(p) => Some(p),
            _ => None,
        }
    }

    /// Parses and resolves a property without checking it, so that input errors are reported
    /// before any verdict: formulas are parsed and their propositions, inputs and outputs
    /// resolved against the model; probabilistic queries also against the input distribution
    /// and the options (`P=?` needs one on a model with choices).
    pub fn validate(&self, property: &Property, options: &CheckOptions) -> Result<(), CheckError> {
        if let PropertyBody::Prob(q) = &property.body {
            let query = parse_query(q).map_err(|e| CheckError::Spec(property.origin.place(query_error(q, &e))))?;
            validate(&self.prob_model(), &query, &options.prob).map_err(|e| prob_error(property, e))?;
        }
        if let PropertyBody::Temporal(f) = &property.body {
            if property.kind == PropertyKind::Ltlf && options.traces.is_some() {
                return Ok(()); // trace propositions are resolved when monitoring
            }
            Labeller::new(&self.system, f).map_err(|e| CheckError::Spec(property.origin.place(e)))?;
        }
        Ok(())
    }

    /// The report of a counterexample run.
    fn run_details(&self, run: &Run) -> (Value, String) {
        let json = counterexample::to_json(&self.system, self.pmm(), run);
        let text = format!(
            "counterexample: {}\n{}",
            counterexample::to_words(&self.system, run),
            counterexample::to_table(&self.system, self.pmm(), run)
        );
        (json, text)
    }

    /// Checks an LTL or LTLf property (probabilistic ones go to [`crate::check::prob`]).
    pub fn check_temporal(
        &self,
        property: &Property,
        options: &CheckOptions,
    ) -> Result<(PropertyReport, Option<Run>), CheckError> {
        let PropertyBody::Temporal(f) = &property.body else {
            return Err(CheckError::Other("not a temporal property".into()));
        };
        let place = |e: SpecError| CheckError::Spec(property.origin.place(e));
        let mut report = PropertyReport {
            name: property.name.clone(),
            kind: property.kind,
            property: f.text.clone(),
            result: Verdict::Holds,
            value: None,
            counterexample: None,
            witness: None,
            details: String::new(),
        };
        let run = match (property.kind, &options.traces) {
            (PropertyKind::Ltl, _) => {
                let out = check_ltl(&self.system, f).map_err(place)?;
                if out.holds && !has_infinite_run(&self.system) {
                    report.details =
                        "(the model has no infinite run: LTL holds vacuously; use ltlf for finite runs)".into();
                }
                out.counterexample
            }
            (_, Some((path, traces))) => {
                let verdicts = monitor(&self.system, f, traces, path).map_err(|e| match e {
                    MonitorError::Spec(s) => place(s),
                    MonitorError::Trace(io) => CheckError::Io(io),
                })?;
                let failed: Vec<String> = verdicts.iter().filter(|v| !v.holds).map(|v| v.id.clone()).collect();
                report.details = format!("{} of {} traces satisfy it", verdicts.len() - failed.len(), verdicts.len());
                if !failed.is_empty() {
                    let shown: Vec<&str> = failed.iter().take(10).map(String::as_str).collect();
                    report.details.push_str(&format!(
                        "; violated by {}{}",
                        shown.join(", "),
                        if failed.len() > 10 { format!(" (+{} more)", failed.len() - 10) } else { String::new() }
                    ));
                }
                let first = verdicts.into_iter().find(|v| !v.holds);
                if let Some(v) = &first {
                    let (mut json, text) = self.run_details(&v.run);
                    json["trace"] = json!(v.id);
                    json["violating_traces"] = json!(failed);
                    report.result = Verdict::Violated;
                    report.counterexample = Some(json);
                    report.details.push_str(&format!("\ntrace {}: {text}", v.id));
                }
                return Ok((report, first.map(|v| v.run)));
            }
            (_, None) => check_ltlf(&self.system, f, &options.ends).map_err(place)?.counterexample,
        };
        if let Some(r) = &run {
            let (json, text) = self.run_details(r);
            report.result = Verdict::Violated;
            report.counterexample = Some(json);
            report.details = text;
        }
        Ok((report, run))
    }
}

#[cfg(feature = "smt")]
impl Checker<'_> {
    /// Checks an LTL or LTLf property by bounded model checking with Z3 up to `bound` steps:
    /// violated with a counterexample, or unknown when none exists within the bound.
    pub fn check_temporal_smt(
        &self,
        property: &Property,
        options: &CheckOptions,
        bound: usize,
    ) -> Result<PropertyReport, CheckError> {
        let PropertyBody::Temporal(f) = &property.body else {
            return Err(CheckError::Other("not a temporal property".into()));
        };
        let place = |e: SpecError| CheckError::Spec(property.origin.place(e));
        let out = match property.kind {
            PropertyKind::Ltl => super::smt::bmc_ltl(&self.system, f, bound),
            _ => super::smt::bmc_ltlf(&self.system, f, &options.ends, bound),
        }
        .map_err(place)?;
        let mut report = PropertyReport {
            name: property.name.clone(),
            kind: property.kind,
            property: f.text.clone(),
            result: Verdict::Unknown,
            value: None,
            counterexample: None,
            witness: None,
            details: format!("no counterexample within {bound} steps (bounded model checking with Z3)"),
        };
        if let Some(run) = &out.counterexample {
            let (json, mut text) = self.run_details(run);
            if property.kind == PropertyKind::Ltl && !run.is_lasso() {
                text.push_str("(a bad prefix: every infinite continuation violates the formula)\n");
            }
            report.result = Verdict::Violated;
            report.counterexample = Some(json);
            report.details = text;
        }
        Ok(report)
    }
}

/// A probabilistic engine error as a [`SpecError`] at the same column.
fn query_error(text: &str, e: &QueryError) -> SpecError {
    let start = text.char_indices().nth(e.column.saturating_sub(1)).map_or(text.len(), |(b, _)| b);
    let end = text[start..].chars().next().map_or(start, |c| start + c.len_utf8());
    SpecError::at(text, start, end, e.message.clone())
}

impl Checker<'_> {
    /// Checks one property with the explicit engines (what `enap check` does without `--engine
    /// smt`): probabilistic queries by [`Checker::check_prob_run`], LTL and LTLf by
    /// [`Checker::check_temporal`]. Also returns the counterexample or witness run, if any.
    pub fn check(
        &self,
        property: &Property,
        options: &CheckOptions,
    ) -> Result<(PropertyReport, Option<Run>), CheckError> {
        match property.kind {
            PropertyKind::Prob => self.check_prob_run(property, options),
            _ => self.check_temporal(property, options),
        }
    }

    /// Evaluates a probabilistic query with [`crate::check::prob`]; deterministic machines are
    /// read as Dirac PMMs.
    pub fn check_prob(&self, property: &Property, options: &CheckOptions) -> Result<PropertyReport, CheckError> {
        self.check_prob_run(property, options).map(|(report, _)| report)
    }

    /// Like [`Checker::check_prob`], and also returns the witness path of a violated query as a
    /// run (for `--dot`).
    pub fn check_prob_run(
        &self,
        property: &Property,
        options: &CheckOptions,
    ) -> Result<(PropertyReport, Option<Run>), CheckError> {
        let PropertyBody::Prob(text) = &property.body else {
            return Err(CheckError::Other("not a probabilistic query".into()));
        };
        let query = parse_query(text).map_err(|e| CheckError::Spec(property.origin.place(query_error(text, &e))))?;
        let pmm = self.prob_model();
        let r = evaluate(&pmm, &query, &options.prob).map_err(|e| prob_error(property, e))?;
        let result = r.verdict;
        let mut details = format!("{} ({}, {})", r, r.semantics, r.method);
        if !r.converged {
            details.push_str("\n(iteration budget exhausted: the interval is sound but wider than requested)");
        }
        let mut run = None;
        let witness = r.witness.as_ref().map(|w| {
            let (json, text, path) = self.witness_details(&pmm, w, r.confidence.is_some());
            details.push('\n');
            details.push_str(&text);
            if result == Verdict::Violated {
                run = path;
            }
            json
        });
        let report = PropertyReport {
            name: property.name.clone(),
            kind: property.kind,
            property: text.clone(),
            result,
            value: Some([r.lower, r.upper]),
            counterexample: None,
            witness,
            details,
        };
        Ok((report, run))
    }

    /// The model as a PMM for the probabilistic engine (deterministic machines as Dirac PMMs).
    fn prob_model(&self) -> std::borrow::Cow<'_, Pmm> {
        use std::borrow::Cow;
        match self.model {
            AnyModel::Pmm(p) => Cow::Borrowed(p),
            AnyModel::Dfa(m) => Cow::Owned(pmm_from_det(m)),
            AnyModel::Mealy(m) => Cow::Owned(pmm_from_det(m)),
            AnyModel::Moore(m) => Cow::Owned(pmm_from_det(m)),
        }
    }

    /// A witness as JSON and as text: the scheduler's value check, its choices, and the most
    /// probable path as a step table (with the demonstrations behind each edge of a learned PMM).
    fn witness_details(&self, pmm: &Pmm, w: &Witness, robust: bool) -> (Value, String, Option<Run>) {
        let sys = &self.system;
        let name = |s: StateId| sys.state_name(s).to_string();
        let mut text = String::new();
        let mut json = serde_json::Map::new();
        let goal = &w.formula;
        let single_choice = pmm.state_ids().all(|s| pmm.enabled(s).nth(1).is_none());
        let quantity = match (w.kind, w.optimizes) {
            (SchedulerKind::InputDistribution, _) => format!("P({goal})"),
            _ if single_choice => format!("P({goal})"),
            (_, Opt::Max) => format!("Pmax({goal})"),
            (_, Opt::Min) => format!("Pmin({goal})"),
        };
        json.insert("scheduler_kind".into(), json!(w.kind.name()));
        json.insert(
            "optimizes".into(),
            json!(match w.optimizes {
                Opt::Max => "max",
                Opt::Min => "min",
            }),
        );
        let mut scheduler = serde_json::Map::new();
        // Only the states where the scheduler has a choice (one enabled input decides itself).
        for &(s, i) in w.scheduler.iter().filter(|(s, _)| pmm.enabled(*s).nth(1).is_some()) {
            scheduler.insert(name(s), json!(pmm.inputs().symbol(i)));
        }
        json.insert(
            "scheduler".into(),
            if w.kind == SchedulerKind::Memoryless { Value::Object(scheduler) } else { Value::Null },
        );
        let which = match w.optimizes {
            Opt::Max => "maximising",
            Opt::Min => "minimising",
        };
        let robust_note = if robust { " (on the learned probabilities, without confidence intervals)" } else { "" };
        match w.kind {
            SchedulerKind::Memoryless => {
                let choices: Vec<String> = w
                    .scheduler
                    .iter()
                    .filter(|(s, _)| pmm.enabled(*s).nth(1).is_some())
                    .map(|&(s, i)| format!("{} → {}", name(s), pmm.inputs().symbol(i)))
                    .collect();
                const SHOWN: usize = 12;
                if choices.is_empty() {
                    text.push_str(&format!("witness: no state on the way has a choice of input{robust_note}\n"));
                } else {
                    let more = if choices.len() > SHOWN {
                        format!(" (+{} more)", choices.len() - SHOWN)
                    } else {
                        String::new()
                    };
                    let shown: Vec<&str> = choices.iter().take(SHOWN).map(String::as_str).collect();
                    text.push_str(&format!(
                        "witness: memoryless scheduler {which} {quantity}{robust_note}: {}{more}\n",
                        shown.join(", ")
                    ));
                }
            }
            SchedulerKind::StepDependent if w.note.is_some() => {}
            SchedulerKind::StepDependent => {
                text.push_str(&format!(
                    "witness: step-dependent scheduler {which} {quantity}{robust_note} (bounded query: its choices \
                     are the inputs along the path)\n"
                ));
            }
            SchedulerKind::InputDistribution => {
                text.push_str("witness: inputs drawn from the input distribution (Markov chain)\n");
            }
        }
        match &w.value_check {
            Some(c) => {
                let (v, line) = value_check_details(c, goal);
                text.push_str(&line);
                json.insert("value_check".into(), v);
            }
            None => {
                json.insert("value_check".into(), Value::Null);
            }
        }
        json.insert("path_kind".into(), json!(w.path_kind.name()));
        let formula = &w.formula;
        let mut path_run = None;
        let path_json = match &w.path {
            None => {
                match &w.note {
                    Some(note) => text.push_str(&format!("{note}\n")),
                    None => text.push_str(&format!("({})\n", w.end_note(&name))),
                }
                Value::Null
            }
            Some(path) => {
                let steps: Vec<RunStep> = path
                    .steps
                    .iter()
                    .map(|st| {
                        let step = sys
                            .step_range(st.from)
                            .find(|&id| {
                                let x = sys.step(id);
                                x.input == st.input && x.branch as usize == st.branch
                            })
                            .expect("every PMM branch is a step of the support graph");
                        RunStep { from: st.from, step }
                    })
                    .collect();
                let run = Run::finite(sys, steps);
                let probs: Vec<(f64, f64)> = path.steps.iter().map(|s| (s.prob, s.cumulative)).collect();
                let holds = match w.path_kind {
                    PathKind::Satisfies => "holds",
                    PathKind::Violates => "fails",
                };
                text.push_str(&format!(
                    "most probable path on which {formula} {holds} (probability {}):\n",
                    counterexample::format_probability(path.probability)
                ));
                if !path.steps.is_empty() {
                    text.push_str(&counterexample::to_table_with_probabilities(sys, self.pmm(), &run, &probs));
                }
                text.push_str(&format!("({})\n", w.end_note(&name)));
                let mut v = counterexample::to_json(sys, self.pmm(), &run);
                if let Some(arr) = v["steps"].as_array_mut() {
                    for (o, s) in arr.iter_mut().zip(&path.steps) {
                        o["prob"] = json!(s.prob);
                        o["cumulative"] = json!(s.cumulative);
                    }
                }
                v["probability"] = json!(path.probability);
                v["ends"] = json!(path.end.name());
                v["explanation"] = json!(w.end_note(&name));
                path_run = Some(run);
                v
            }
        };
        json.insert("path".into(), path_json);
        json.insert("note".into(), json!(w.note));
        (Value::Object(json), text.trim_end().to_string(), path_run)
    }
}

/// The value check of a witness as JSON and as one line of text.
fn value_check_details(c: &ValueCheck, formula: &str) -> (Value, String) {
    let show = |b: [f64; 2], exact: Option<&String>| match exact {
        Some(e) => e.clone(),
        None if b[0] == b[1] && b[0].to_string().len() <= 11 => b[0].to_string(),
        None if b[0] == b[1] => format!("{:.9}", b[0]),
        None => format!("∈ [{:.9}, {:.9}]", b[0], b[1]),
    };
    let how = match c.method {
        "exact" => "its chain solved exactly".to_string(),
        "forward-propagation" => "its steps pushed forward".to_string(),
        m => format!("its chain solved by {m}"),
    };
    let sched = show(c.scheduler, c.scheduler_exact.as_ref());
    let sched = if sched.starts_with('∈') { sched } else { format!("= {sched}") };
    let verdict = match (c.agrees, c.scheduler_exact.is_some()) {
        (true, true) => "= the optimum, exactly".to_string(),
        (true, false) => format!("= the optimum within {:e}", c.tolerance),
        (false, _) => format!("≠ the optimum {} (off by more than {:e})", show(c.optimum, None), c.tolerance),
    };
    let json = json!({
        "scheduler": c.scheduler,
        "scheduler_exact": c.scheduler_exact,
        "optimum": c.optimum,
        "method": c.method,
        "tolerance": c.tolerance,
        "agrees": c.agrees,
    });
    (json, format!("value check: P({formula}) {sched} under this scheduler ({how}) {verdict}\n"))
}

/// A probabilistic engine error as a [`CheckError`] placed at the property's origin.
fn prob_error(property: &Property, e: ProbError) -> CheckError {
    match e {
        ProbError::Query(q) => CheckError::Spec(property.origin.place(query_error(&q.text, &q))),
        ProbError::InputDist(io) => CheckError::Io(io),
        other => CheckError::Other(format!("{}: {other}", property.origin.source)),
    }
}

/// Whether some infinite run exists (a reachable cycle).
fn has_infinite_run(sys: &TransitionSystem) -> bool {
    let n = sys.num_states();
    let mut reach = vec![false; n];
    let mut stack = vec![sys.initial()];
    reach[sys.initial().index()] = true;
    while let Some(q) = stack.pop() {
        for st in sys.steps(q) {
            if !std::mem::replace(&mut reach[st.to.index()], true) {
                stack.push(st.to);
            }
        }
    }
    let live = sys.infinite_run_states();
    (0..n).any(|q| reach[q] && live[q])
}
