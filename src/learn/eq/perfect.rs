//! The perfect (white-box) equivalence oracle.

use std::collections::VecDeque;

use crate::automata::{DetMachine, StateId, Symbol, SymbolIdx};
use crate::learn::traits::{Counterexample, EquivalenceOracle, MembershipOracle, OracleError};

/// Knows the true model and returns a shortest counterexample (breadth-first search over
/// the product of hypothesis and target, inputs in alphabet order), without querying the
/// system. Exact: `Ok(None)` means the hypothesis is equivalent to the target.
///
/// Use it to measure learners (queries per model) apart from the cost of testing.
/// Like [`crate::learn::MachineOracle`], it compares outputs as `O`: build it with
/// [`PerfectOracle::indices`] when learning from output indices, [`PerfectOracle::symbols`]
/// when learning from output symbols.
#[derive(Debug)]
pub struct PerfectOracle<'m, M: DetMachine, O> {
    target: &'m M,
    outputs: Vec<O>,
}

impl<'m, M: DetMachine> PerfectOracle<'m, M, SymbolIdx> {
    /// Compares hypotheses whose outputs are `target`'s output indices.
    pub fn indices(target: &'m M) -> Self {
        Self { target, outputs: target.outputs().indices().collect() }
    }
}

impl<'m, M: DetMachine> PerfectOracle<'m, M, M::Output> {
    /// Compares hypotheses whose outputs are `target`'s output symbols.
    pub fn symbols(target: &'m M) -> Self {
        Self { target, outputs: target.outputs().symbols().to_vec() }
    }
}

impl<M: DetMachine, O: Symbol> PerfectOracle<'_, M, O> {
    /// A shortest word on which `hypothesis` and the target differ, with the target's outputs.
    pub fn shortest_counterexample<H: DetMachine<Output = O>>(&self, hypothesis: &H) -> Option<Counterexample<O>> {
        let target = self.target;
        // Hypothesis output index -> target output index (None: the target never emits it).
        let to_target: Vec<Option<SymbolIdx>> = hypothesis
            .outputs()
            .symbols()
            .iter()
            .map(|o| self.outputs.iter().position(|t| t == o).map(|p| SymbolIdx(p as u32)))
            .collect();
        let h_out = |o: Option<SymbolIdx>| o.map(|o| to_target[o.index()]);
        if h_out(hypothesis.state_output(hypothesis.initial())) != target.state_output(target.initial()).map(Some) {
            return Some(Counterexample { input: Vec::new(), output: Vec::new() });
        }
        let nt = target.num_states();
        let idx = |h: StateId, t: StateId| h.index() * nt + t.index();
        // parent[pair] = (previous pair, input); the start pair points to itself.
        let mut parent: Vec<(u32, u32)> = vec![(u32::MAX, u32::MAX); hypothesis.num_states() * nt];
        let start = (hypothesis.initial(), target.initial());
        parent[idx(start.0, start.1)] = (idx(start.0, start.1) as u32, u32::MAX);
        let mut queue = VecDeque::from([start]);
        while let Some((h, t)) = queue.pop_front() {
            for i in target.inputs().indices() {
                let Some(t2) = target.successor(t, i) else { continue };
                let differs = match hypothesis.successor(h, i) {
                    None => true,
                    Some(_) => h_out(hypothesis.step_output(h, i)) != target.step_output(t, i).map(Some),
                };
                if differs {
                    let mut word = vec![i];
                    let mut at = idx(h, t);
                    while parent[at].1 != u32::MAX {
                        word.push(SymbolIdx(parent[at].1));
                        at = parent[at].0 as usize;
                    }
                    word.reverse();
                    return Some(Counterexample { output: self.run(&word), input: word });
                }
                let h2 = hypothesis.successor(h, i).expect("checked above");
                let at = idx(h2, t2);
                if parent[at].0 == u32::MAX {
                    parent[at] = (idx(h, t) as u32, i.0);
                    queue.push_back((h2, t2));
                }
            }
        }
        None
    }

    fn run(&self, word: &[SymbolIdx]) -> Vec<O> {
        let mut s = self.target.initial();
        word.iter()
            .map(|&i| {
                let o = self.target.step_output(s, i).expect("defined on the search path");
                s = self.target.successor(s, i).expect("defined on the search path");
                self.outputs[o.index()].clone()
            })
            .collect()
    }
}

impl<M: DetMachine, H: DetMachine> EquivalenceOracle<H> for PerfectOracle<'_, M, H::Output> {
    type Output = H::Output;

    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        _system: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<Option<Counterexample<H::Output>>, OracleError> {
        Ok(self.shortest_counterexample(hypothesis))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{Alphabet, Dfa};
    use crate::learn::hypothesis::LearnedMachine;

    #[test]
    fn shortest_counterexample_of_two_parity_automata() {
        let ab = Alphabet::new(['a', 'b']);
        // Target: even number of a's and of b's (4 states); hypothesis: even number of a's.
        let target = Dfa::assemble(&ab, &[1, 2, 0, 3, 3, 0, 2, 1], &[true, false, false, false], &[]);
        let hyp = Dfa::assemble(&ab, &[1, 0, 0, 1], &[true, false], &[]);
        let oracle = PerfectOracle::symbols(&target);
        let cex = oracle.shortest_counterexample(&hyp).unwrap();
        assert_eq!(cex.input, vec![SymbolIdx(1)]);
        assert_eq!(cex.output, vec![false]);
        assert!(oracle.shortest_counterexample(&target).is_none());
    }
}
