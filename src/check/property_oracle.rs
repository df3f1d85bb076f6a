//! A specification used as an equivalence oracle during active learning (LearnLib's
//! `PropertyOracle`, AALpy's property-based equivalence checking).
//!
//! [`PropertyOracle`] checks each hypothesis against LTL/LTLf properties. A counterexample run
//! of the hypothesis is replayed on the system (an LTL lasso with its cycle unrolled
//! [`PropertyOracle::with_unroll`] times):
//! - the system answers differently: the violation is *spurious*, and the word is returned as
//!   an ordinary counterexample, so the learner refines the hypothesis;
//! - the system answers the same: the violation is *real*; learning ends (the oracle reports
//!   no counterexample) and [`PropertyOracle::violation`] holds the word.
//!
//! When every property holds on the hypothesis, the inner oracle is asked. An LTL witness is a
//! finite unrolling of a lasso: the system produced the same outputs for that long, which is
//! strong evidence but, for a black box, not a proof that it loops forever.

use std::collections::BTreeSet;
use std::fmt::Display;

use super::ltl::check_ltl_labelled;
use super::ltlf::{check_ltlf_labelled, RunEnd};
use super::spec::{Atom, ParsedFormula, PropertyKind};
use super::system::{Labeller, TransitionSystem};
use super::Run;
use crate::automata::{DetMachine, SymbolIdx};
use crate::learn::{Counterexample, EquivalenceOracle, MembershipOracle, OracleError};

/// A property violated by the system itself, found during learning.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PropertyViolation<O> {
    /// The property's name (or its text).
    pub property: String,
    /// The input word replayed on the system.
    pub input: Vec<SymbolIdx>,
    /// The system's outputs on it.
    pub output: Vec<O>,
    /// For an LTL lasso: how many of the inputs form the prefix, and the cycle length
    /// (the rest of the word is the cycle unrolled). `None` for an LTLf (finite) violation.
    pub lasso: Option<(usize, usize)>,
}

/// An equivalence oracle that checks properties first, then asks `inner`.
pub struct PropertyOracle<E, O> {
    properties: Vec<(String, PropertyKind, ParsedFormula)>,
    inner: E,
    unroll: usize,
    violation: Option<PropertyViolation<O>>,
    spurious: usize,
}

impl<E, O> PropertyOracle<E, O> {
    /// An oracle for `properties` (name, `Ltl` or `Ltlf`, formula) in front of `inner`.
    /// Probabilistic properties are not accepted here (hypotheses are deterministic).
    pub fn new(properties: Vec<(String, PropertyKind, ParsedFormula)>, inner: E) -> Self {
        assert!(
            properties.iter().all(|(_, k, _)| *k != PropertyKind::Prob),
            "property oracles check LTL and LTLf properties"
        );
        Self { properties, inner, unroll: 3, violation: None, spurious: 0 }
    }

    /// How many times an LTL lasso's cycle is repeated when replayed on the system (default 3).
    pub fn with_unroll(mut self, unroll: usize) -> Self {
        self.unroll = unroll.max(1);
        self
    }

    /// The real violation that ended learning, if any.
    pub fn violation(&self) -> Option<&PropertyViolation<O>> {
        self.violation.as_ref()
    }

    /// How many spurious violations were turned into counterexamples.
    pub fn spurious_counterexamples(&self) -> usize {
        self.spurious
    }

    /// The inner oracle.
    pub fn inner(&self) -> &E {
        &self.inner
    }
}

/// The input word of a run (prefix, then the cycle `unroll` times).
fn run_word(sys: &TransitionSystem, run: &Run, unroll: usize) -> Vec<SymbolIdx> {
    let mut w: Vec<SymbolIdx> = run.prefix.iter().map(|s| sys.step(s.step).input).collect();
    for _ in 0..if run.is_lasso() { unroll } else { 0 } {
        w.extend(run.cycle.iter().map(|s| sys.step(s.step).input));
    }
    w
}

impl<H, E> EquivalenceOracle<H> for PropertyOracle<E, H::Output>
where
    H: DetMachine,
    H::Input: Display,
    H::Output: Display,
    E: EquivalenceOracle<H, Output = H::Output>,
{
    type Output = H::Output;

    fn name(&self) -> String {
        "property".into()
    }

    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        system: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<Option<Counterexample<H::Output>>, OracleError> {
        if self.violation.is_some() {
            return Ok(None);
        }
        let sys = TransitionSystem::from_det(hypothesis);
        for (name, kind, formula) in &self.properties {
            // Outputs the hypothesis has not produced yet hold nowhere in it.
            let lenient: BTreeSet<Atom> =
                formula.formula.atoms().into_iter().filter(|a| matches!(a, Atom::Output(_))).collect();
            let labeller = Labeller::with_extra(&sys, formula, &lenient)
                .map_err(|e| OracleError::Property { name: name.clone(), message: e.to_string() })?;
            let run = match kind {
                PropertyKind::Ltl => check_ltl_labelled(&sys, formula, &labeller).map(|o| o.counterexample),
                _ => check_ltlf_labelled(&sys, formula, &RunEnd::Any, &labeller).map(|o| o.counterexample),
            }
            .map_err(|e| OracleError::Property { name: name.clone(), message: e.to_string() })?;
            let Some(run) = run else { continue };
            let word = run_word(&sys, &run, self.unroll);
            let observed = system.answer_one(&word)?;
            let mut state = hypothesis.initial();
            let mut mismatch = None;
            for (i, &x) in word.iter().enumerate() {
                let predicted = hypothesis.step_output(state, x).map(|o| hypothesis.outputs().symbol(o));
                if predicted != Some(&observed[i]) {
                    mismatch = Some(i);
                    break;
                }
                state = hypothesis.successor(state, x).expect("the run follows the hypothesis");
            }
            match mismatch {
                Some(i) => {
                    self.spurious += 1;
                    return Ok(Some(Counterexample { input: word[..=i].to_vec(), output: observed[..=i].to_vec() }));
                }
                None => {
                    self.violation = Some(PropertyViolation {
                        property: name.clone(),
                        input: word,
                        output: observed,
                        lasso: run.is_lasso().then_some((run.prefix.len(), run.cycle.len())),
                    });
                    return Ok(None);
                }
            }
        }
        self.inner.find_counterexample(hypothesis, system)
    }
}
