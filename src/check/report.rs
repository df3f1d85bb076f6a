//! Checking a list of properties on a model and reporting each verdict: what `enap check`
//! prints, as text or as one JSON object per property.

use std::fmt;
use std::path::PathBuf;

use serde_json::{json, Value};

use super::counterexample;
use super::ltl::check_ltl;
use super::ltlf::traces::{monitor, MonitorError, Trace};
use super::ltlf::{check_ltlf, RunEnd};
use super::prob::{evaluate, parse_query, pmm_from_det, ProbError, ProbOptions, QueryError};
use super::spec::{Property, PropertyBody, PropertyKind, SpecError};
use super::system::{Labeller, TransitionSystem};
use super::Run;
use crate::automata::Pmm;
use crate::io::{AnyModel, IoError};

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
    /// Human-readable details (counterexample table, probability, traces).
    pub details: String,
}

impl PropertyReport {
    /// The `check --json` object: `property`, `name`, `kind`, `result`, `value`, `counterexample`.
    pub fn to_json(&self) -> Value {
        json!({
            "property": self.property,
            "name": self.name,
            "kind": self.kind.keyword(),
            "result": self.result.name(),
            "value": self.value,
            "counterexample": self.counterexample,
        })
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
    /// before any verdict (probabilistic queries are only parsed here).
    pub fn validate(&self, property: &Property, options: &CheckOptions) -> Result<(), CheckError> {
        if let PropertyBody::Prob(q) = &property.body {
            parse_query(q).map_err(|e| CheckError::Spec(property.origin.place(query_error(q, &e))))?;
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
    /// Evaluates a probabilistic query with [`crate::check::prob`]; deterministic machines are
    /// read as Dirac PMMs.
    pub fn check_prob(&self, property: &Property, options: &CheckOptions) -> Result<PropertyReport, CheckError> {
        let PropertyBody::Prob(text) = &property.body else {
            return Err(CheckError::Other("not a probabilistic query".into()));
        };
        let query = parse_query(text).map_err(|e| CheckError::Spec(property.origin.place(query_error(text, &e))))?;
        let converted;
        let pmm = match self.model {
            AnyModel::Pmm(p) => p,
            AnyModel::Dfa(m) => {
                converted = pmm_from_det(m);
                &converted
            }
            AnyModel::Mealy(m) => {
                converted = pmm_from_det(m);
                &converted
            }
            AnyModel::Moore(m) => {
                converted = pmm_from_det(m);
                &converted
            }
        };
        let r = evaluate(pmm, &query, &options.prob).map_err(|e| match e {
            ProbError::Query(q) => CheckError::Spec(property.origin.place(query_error(&q.text, &q))),
            ProbError::InputDist(io) => CheckError::Io(io),
            other => CheckError::Other(format!("{}: {other}", property.origin.source)),
        })?;
        let result = r.verdict;
        let mut details = format!("{} ({}, {})", r, r.semantics, r.method);
        if !r.converged {
            details.push_str("\n(iteration budget exhausted: the interval is sound but wider than requested)");
        }
        Ok(PropertyReport {
            name: property.name.clone(),
            kind: property.kind,
            property: text.clone(),
            result,
            value: Some([r.lower, r.upper]),
            counterexample: None,
            details,
        })
    }
}

/// Whether some infinite run exists (a reachable cycle).
fn has_infinite_run(sys: &TransitionSystem) -> bool {
    // Iteratively remove states without successors among the remaining reachable states.
    let n = sys.num_states();
    let mut reach = vec![false; n];
    let mut stack = vec![sys.initial()];
    reach[sys.initial() as usize] = true;
    while let Some(q) = stack.pop() {
        for st in sys.steps(q) {
            if !std::mem::replace(&mut reach[st.to as usize], true) {
                stack.push(st.to);
            }
        }
    }
    let mut out_deg: Vec<usize> = (0..n as u32).map(|q| sys.steps(q).len()).collect();
    let mut preds: Vec<Vec<u32>> = vec![Vec::new(); n];
    for q in 0..n as u32 {
        for st in sys.steps(q) {
            preds[st.to as usize].push(q);
        }
    }
    let mut dead: Vec<u32> = (0..n as u32).filter(|&q| out_deg[q as usize] == 0).collect();
    let mut removed = vec![false; n];
    while let Some(q) = dead.pop() {
        if std::mem::replace(&mut removed[q as usize], true) {
            continue;
        }
        for &p in &preds[q as usize] {
            out_deg[p as usize] -= 1;
            if out_deg[p as usize] == 0 {
                dead.push(p);
            }
        }
    }
    (0..n).any(|q| reach[q] && !removed[q])
}
