//! The W-method and the Wp-method (Chow 1978; Fujiwara et al. 1991), streamed.

use crate::automata::{ops, DetMachine, SymbolIdx};
use crate::learn::traits::{Counterexample, EquivalenceOracle, MembershipOracle, OracleError};

use super::{for_each_word_up_to, TestStructure, Tester};

/// The W-method: every word `p · m · w` with `p` in the transition cover, `m` any word of
/// length `0..=extra_states`, `w` in a characterisation set of the hypothesis.
///
/// Exact when the system has at most `hypothesis states + extra_states` states. Tests are
/// generated one at a time, never stored as a suite.
#[derive(Clone, Debug)]
pub struct WMethodOracle {
    extra_states: usize,
}

impl WMethodOracle {
    /// A W-method oracle that assumes at most `extra_states` states more than the hypothesis.
    pub fn new(extra_states: usize) -> Self {
        Self { extra_states }
    }
}

impl<H: DetMachine> EquivalenceOracle<H> for WMethodOracle {
    type Output = H::Output;

    fn name(&self) -> String {
        format!("w:{}", self.extra_states)
    }

    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        system: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<Option<Counterexample<H::Output>>, OracleError> {
        let k = hypothesis.inputs().len();
        let TestStructure { access, characterisation: w_set, .. } = TestStructure::of(hypothesis);
        let mut tester = Tester::new(hypothesis, system)?;
        if tester.done() {
            return tester.finish();
        }
        // Transition cover: each access sequence, then each of its one-symbol extensions.
        'cover: for q in &access {
            for ext in std::iter::once(None).chain((0..k as u32).map(|i| Some(SymbolIdx(i)))) {
                let mut p = q.clone();
                p.extend(ext);
                let stop = for_each_word_up_to(k, self.extra_states, |m| {
                    for w in &w_set {
                        let test: Vec<SymbolIdx> = p.iter().chain(m).chain(w).copied().collect();
                        if tester.push(test)? {
                            return Ok(true);
                        }
                    }
                    Ok(false)
                })?;
                if stop {
                    break 'cover;
                }
            }
        }
        tester.finish()
    }
}

/// The Wp-method: the W-method's tests from the state cover, then, for the remaining
/// transitions, only the identification set of the state each test word reaches.
///
/// As exact as the W-method (at most `hypothesis states + extra_states` states) with far
/// fewer tests. `wp:K` on the command line.
#[derive(Clone, Debug)]
pub struct WpMethodOracle {
    extra_states: usize,
    budget: Option<usize>,
}

impl WpMethodOracle {
    /// A Wp-method oracle that assumes at most `extra_states` states more than the hypothesis.
    pub fn new(extra_states: usize) -> Self {
        Self { extra_states, budget: None }
    }

    /// A Wp-method oracle whose bound is derived from each hypothesis: the largest number of
    /// extra states, from 1 up to `max_extra_states`, whose test suite is estimated to need
    /// at most `budget` tests (small hypotheses are tested deeper than large ones).
    pub fn budgeted(budget: usize, max_extra_states: usize) -> Self {
        Self { extra_states: max_extra_states.max(1), budget: Some(budget) }
    }

    /// The number of extra states used for `hypothesis` (see [`WpMethodOracle::budgeted`]).
    pub fn extra_states_for<H: DetMachine>(&self, hypothesis: &H) -> usize {
        let Some(budget) = self.budget else { return self.extra_states };
        self.bound_within(
            budget,
            hypothesis.num_states(),
            hypothesis.inputs().len(),
            &ops::separating_family(hypothesis),
        )
    }

    fn bound_within(&self, budget: usize, n: usize, k: usize, family: &[Vec<Vec<SymbolIdx>>]) -> usize {
        let mean_ids = family.iter().map(|f| f.len().max(1)).sum::<usize>() as f64 / n.max(1) as f64;
        let mut best = 1;
        for extra in 1..=self.extra_states {
            let middles: f64 = (0..=extra).map(|i| (k as f64).powi(i as i32)).sum();
            let estimate = n as f64 * (k as f64 + 1.0) * middles * mean_ids;
            if estimate <= budget as f64 {
                best = extra;
            }
        }
        best
    }
}

impl<H: DetMachine> EquivalenceOracle<H> for WpMethodOracle {
    type Output = H::Output;

    fn name(&self) -> String {
        match self.budget {
            None => format!("wp:{}", self.extra_states),
            Some(budget) => format!("wp:1-{} within {budget} tests", self.extra_states),
        }
    }

    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        system: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<Option<Counterexample<H::Output>>, OracleError> {
        let k = hypothesis.inputs().len();
        let TestStructure { access_by_state, access, family, characterisation: w_set } = TestStructure::of(hypothesis);
        let extra_states = match self.budget {
            Some(budget) => self.bound_within(budget, hypothesis.num_states(), k, &family),
            None => self.extra_states,
        };
        let empty = vec![Vec::new()];
        let local = |state: usize| if family[state].is_empty() { &empty } else { &family[state] };
        let mut tester = Tester::new(hypothesis, system)?;
        if tester.done() {
            return tester.finish();
        }
        // Phase 1: state cover · Σ^{≤K} · W.
        for q in &access {
            let stop = for_each_word_up_to(k, extra_states, |m| {
                for w in &w_set {
                    if tester.push(q.iter().chain(m).chain(w).copied().collect())? {
                        return Ok(true);
                    }
                }
                Ok(false)
            })?;
            if stop {
                return tester.finish();
            }
        }
        // Phase 2: (transition cover minus state cover) · Σ^{≤K} · W_state.
        for q in &access {
            for i in 0..k as u32 {
                let mut p = q.clone();
                p.push(SymbolIdx(i));
                let Some(after_p) = hypothesis.walk(hypothesis.initial(), &p) else { continue };
                if access_by_state[after_p.index()].as_ref() == Some(&p) {
                    continue; // p is itself in the state cover
                }
                let stop = for_each_word_up_to(k, extra_states, |m| {
                    let Some(s) = hypothesis.walk(after_p, m) else { return Ok(false) };
                    for w in local(s.index()) {
                        if tester.push(p.iter().chain(m).chain(w).copied().collect())? {
                            return Ok(true);
                        }
                    }
                    Ok(false)
                })?;
                if stop {
                    return tester.finish();
                }
            }
        }
        tester.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::ladder;
    use super::*;
    use crate::automata::Mealy;
    use crate::learn::hypothesis::LearnedMachine;
    use crate::learn::{CachedOracle, CountingOracle, MachineOracle};

    #[test]
    fn w_and_wp_find_a_deep_difference_within_their_bound_only() {
        let target = ladder(2);
        let hyp: Mealy<char, u8> = Mealy::assemble(target.inputs(), &[0, 0], &[], &[0, 0]);
        for extra in [1usize, 2] {
            let mut sys = CachedOracle::new(CountingOracle::new(MachineOracle::symbols(&target)), target.inputs());
            let w = WMethodOracle::new(extra).find_counterexample(&hyp, &mut sys).unwrap();
            let wp = WpMethodOracle::new(extra).find_counterexample(&hyp, &mut sys).unwrap();
            // The only differences start with `b b a`: a test of length 3 needs two extra states.
            assert_eq!(w.is_some(), extra >= 2, "W with {extra} extra states");
            assert_eq!(wp.is_some(), extra >= 2, "Wp with {extra} extra states");
            for cex in w.into_iter().chain(wp) {
                assert_eq!(cex.input, vec![SymbolIdx(1), SymbolIdx(1), SymbolIdx(0)]);
                assert_eq!(cex.output, vec![0, 0, 1]);
            }
        }
        let mut sys = MachineOracle::symbols(&target);
        assert!(WpMethodOracle::new(2).find_counterexample(&target, &mut sys).unwrap().is_none());
        assert!(WMethodOracle::new(1).find_counterexample(&target, &mut sys).unwrap().is_none());
    }
}
