//! Checking models: LTL on infinite runs, LTLf on finite runs and traces, probabilistic
//! queries, bounded model checking with Z3, and property oracles for active learning.
//!
//! - [`spec`]: formula syntax and specification files.
//! - [`system`]: the support graph of any model, and atom resolution ([`system::Labeller`]).
//! - [`ltl`]: LTL → generalised Büchi (GPVW tableau), product emptiness, lasso counterexamples.
//! - [`ltlf`]: LTLf → DFA by progression, finite-run checking, trace monitoring.
//! - [`counterexample`]: printing runs as words, tables, JSON and DOT.
//! - [`prob`]: probabilistic reachability on PMMs (read as MDPs or, with an input
//!   distribution, Markov chains): sound interval iteration, exact solving, confidence.
//! - [`property_oracle`]: a specification used as an equivalence oracle during learning.
//! - `smt` (feature `smt`): bounded model checking with Z3.
//!
//! A [`Run`] is what the checkers return as counterexample: a prefix of steps, and for LTL
//! a cycle repeated forever.

pub mod counterexample;
pub mod ltl;
pub mod ltlf;
mod nnf;
pub mod prob;
pub mod property_oracle;
pub mod report;
mod semantics;
#[cfg(feature = "smt")]
pub mod smt;
pub mod spec;
pub mod system;

use crate::automata::StateId;
use system::TransitionSystem;

/// One step of a run: the state it starts in and the system step taken (a global step index,
/// see [`TransitionSystem::step`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunStep {
    /// The state the step starts in.
    pub from: StateId,
    /// The step's global index in the system.
    pub step: usize,
}

/// A run of a model: a finite prefix, then (for an LTL counterexample) a cycle repeated forever.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Run {
    /// The steps before the cycle (all the steps of a finite run).
    pub prefix: Vec<RunStep>,
    /// The cycle, empty for a finite run. It starts and ends in `end`.
    pub cycle: Vec<RunStep>,
    /// The state reached after the prefix: where the cycle starts, or where a finite run ends.
    pub end: StateId,
}

impl Run {
    /// A finite run from the initial state.
    pub fn finite(system: &TransitionSystem, steps: Vec<RunStep>) -> Run {
        let end = steps.last().map_or(system.initial(), |s| system.step(s.step).to);
        Run { prefix: steps, cycle: Vec::new(), end }
    }

    /// A lasso from `(from, step)` lists.
    pub(crate) fn lasso(system: &TransitionSystem, prefix: Vec<(StateId, usize)>, cycle: Vec<(StateId, usize)>) -> Run {
        let conv =
            |v: Vec<(StateId, usize)>| v.into_iter().map(|(from, step)| RunStep { from, step }).collect::<Vec<_>>();
        let prefix = conv(prefix);
        let end = prefix.last().map_or(system.initial(), |s| system.step(s.step).to);
        Run { prefix, cycle: conv(cycle), end }
    }

    /// Whether this is an infinite (lasso) run.
    pub fn is_lasso(&self) -> bool {
        !self.cycle.is_empty()
    }

    /// Whether the steps chain up from the initial state (and the cycle returns to its start).
    pub fn is_valid(&self, system: &TransitionSystem) -> bool {
        let mut q = system.initial();
        for s in &self.prefix {
            if s.from != q || !system.step_range(q).contains(&s.step) {
                return false;
            }
            q = system.step(s.step).to;
        }
        if q != self.end {
            return false;
        }
        for s in &self.cycle {
            if s.from != q || !system.step_range(q).contains(&s.step) {
                return false;
            }
            q = system.step(s.step).to;
        }
        q == self.end
    }

    /// The input word of the prefix and of the cycle.
    pub fn inputs(&self, system: &TransitionSystem) -> (Vec<String>, Vec<String>) {
        let w = |v: &[RunStep]| v.iter().map(|s| system.input_name(system.step(s.step).input).to_string()).collect();
        (w(&self.prefix), w(&self.cycle))
    }

    /// The output word of the prefix and of the cycle (`None` where a step has no output; a
    /// Moore machine's outputs are those of the states entered).
    pub fn outputs(&self, system: &TransitionSystem) -> (Vec<Option<String>>, Vec<Option<String>>) {
        let w = |v: &[RunStep]| {
            v.iter()
                .map(|s| {
                    let st = system.step(s.step);
                    system.step_output(st).map(str::to_string)
                })
                .collect()
        };
        (w(&self.prefix), w(&self.cycle))
    }
}
