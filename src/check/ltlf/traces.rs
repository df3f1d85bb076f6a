//! Monitoring recorded traces with an LTLf formula.
//!
//! Trace files (JSON Lines, one episode per line) are read by [`crate::io::traces::read_traces`]
//! into [`Trace`]s: `{"id": "ep0", "steps": [{"input": "a", "output": "x", "props": ["p"]}, ...]}`,
//! `output` and `props` optional. Each trace is
//! replayed on the model from its initial state, so a position also holds the propositions of
//! the state the model is in, and the trace ends with the last position of the state reached
//! (see the module docs of [`crate::check::ltlf`]). `props` of a step add propositions at that
//! position; propositions the model does not know may be used when some trace mentions them.

use std::collections::BTreeSet;
use std::path::Path;

use super::{LtlfAutomaton, Run, RunStep};
use crate::check::spec::{Atom, ParsedFormula, SpecError};
use crate::check::system::{Labeller, TransitionSystem};
use crate::data::{IoError, Location};

/// One step of a recorded trace.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TraceStep {
    /// The input symbol.
    pub input: String,
    /// The output symbol, when recorded.
    pub output: Option<String>,
    /// Extra propositions true at this position.
    pub props: Vec<String>,
}

/// A recorded trace (episode).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Trace {
    /// The episode id (`id` field, or its 0-based index among the episodes).
    pub id: String,
    /// Its steps.
    pub steps: Vec<TraceStep>,
}

/// The verdict on one trace.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TraceVerdict {
    /// The trace id.
    pub id: String,
    /// Whether the trace satisfies the formula.
    pub holds: bool,
    /// The run of the model that the trace replays.
    pub run: Run,
}

/// Why a trace could not be monitored.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum MonitorError {
    /// The formula uses an atom neither the model nor the traces know.
    Spec(SpecError),
    /// A trace is not a run of the model (names the episode and step).
    Trace(IoError),
}

/// Monitors every trace with `formula` (traces replayed on `system`). `path` names the trace
/// file in errors.
pub fn monitor(
    system: &TransitionSystem,
    formula: &ParsedFormula,
    traces: &[Trace],
    path: &Path,
) -> Result<Vec<TraceVerdict>, MonitorError> {
    let trace_props: BTreeSet<Atom> = traces
        .iter()
        .flat_map(|t| t.steps.iter().flat_map(|s| s.props.iter().map(|p| Atom::Prop(p.clone()))))
        .collect();
    let labeller = Labeller::with_extra(system, formula, &trace_props).map_err(MonitorError::Spec)?;
    let bit_of = |a: &Atom| labeller.bit_of(a).expect("resolved");
    let mut aut = LtlfAutomaton::new(&formula.formula, &bit_of);
    let mut out = Vec::with_capacity(traces.len());
    for t in traces {
        let err = |step: usize, msg: String| {
            MonitorError::Trace(IoError::new(
                path,
                Location::Episode { line: None, episode: t.id.clone(), step: Some(step) },
                msg,
            ))
        };
        let mut q = system.initial();
        let mut d = aut.initial();
        let mut run_steps = Vec::with_capacity(t.steps.len());
        for (i, st) in t.steps.iter().enumerate() {
            let input = system.input_index(&st.input).ok_or_else(|| err(i, format!("unknown input `{}`", st.input)))?;
            let output = match &st.output {
                Some(o) => Some(system.output_index(o).ok_or_else(|| err(i, format!("unknown output `{o}`")))?),
                None => None,
            };
            let matching: Vec<usize> = system
                .step_range(q)
                .filter(|&id| {
                    let s = system.step(id);
                    s.input == input && output.is_none_or(|o| s.output == Some(o))
                })
                .collect();
            let Some(&first) = matching.first() else {
                return Err(err(
                    i,
                    format!(
                        "the model has no step from state `{}` on input `{}`{}",
                        system.state_name(q),
                        st.input,
                        st.output.as_ref().map(|o| format!(" with output `{o}`")).unwrap_or_default()
                    ),
                ));
            };
            let to = system.step(first).to;
            if matching.iter().any(|&id| system.step(id).to != to) {
                return Err(err(
                    i,
                    format!(
                        "the trace does not determine the model's state after this step (state `{}`, input `{}`): record outputs",
                        system.state_name(q),
                        st.input
                    ),
                ));
            }
            let mut letter = labeller.letter(q, system.step(first));
            for p in &st.props {
                if let Some(b) = labeller.bit_of(&Atom::Prop(p.clone())) {
                    letter |= 1 << b;
                }
            }
            d = aut.step(d, letter);
            run_steps.push(RunStep { from: q, step: first });
            q = to;
        }
        d = aut.step(d, labeller.final_letter(q));
        out.push(TraceVerdict { id: t.id.clone(), holds: aut.accepts_here(d), run: Run::finite(system, run_steps) });
    }
    Ok(out)
}
