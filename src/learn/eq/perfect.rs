//! The perfect (white-box) equivalence oracle.

use crate::automata::{DetMachine, Symbol, SymbolIdx};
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
    /// The target's successor and output tables.
    target_table: Vec<(u32, u32)>,
    /// The search's tables, kept between equivalence queries.
    search: Search,
}

/// Breadth-first search tables over (hypothesis, target) state pairs. A pair's entry is valid
/// only when its stamp is the current epoch, so a new search clears nothing.
#[derive(Debug, Default)]
struct Search {
    epoch: u32,
    /// Per pair: (stamp, previous pair, input); the start pair has input `u32::MAX`.
    seen: Vec<(u32, u32, u32)>,
    queue: Vec<(u32, u32)>,
}

impl<'m, M: DetMachine> PerfectOracle<'m, M, SymbolIdx> {
    /// Compares hypotheses whose outputs are `target`'s output indices.
    pub fn indices(target: &'m M) -> Self {
        Self::with_outputs(target, target.outputs().indices().collect())
    }
}

impl<'m, M: DetMachine> PerfectOracle<'m, M, M::Output> {
    /// Compares hypotheses whose outputs are `target`'s output symbols.
    pub fn symbols(target: &'m M) -> Self {
        Self::with_outputs(target, target.outputs().symbols().to_vec())
    }
}

/// A dense (successor, output) table (`NONE` where undefined), indexed `state * k + input`.
fn tables<M: DetMachine>(m: &M, output_of: impl Fn(SymbolIdx) -> u32) -> Vec<(u32, u32)> {
    let k = m.inputs().len();
    let mut table = vec![(NONE, NONE); m.num_states() * k];
    for s in m.states() {
        for i in m.inputs().indices() {
            if let Some(t) = m.successor(s, i) {
                table[s.index() * k + i.index()] = (t.0, m.step_output(s, i).map_or(NONE, &output_of));
            }
        }
    }
    table
}

const NONE: u32 = u32::MAX;

impl<'m, M: DetMachine, O: Symbol> PerfectOracle<'m, M, O> {
    fn with_outputs(target: &'m M, outputs: Vec<O>) -> Self {
        let target_table = tables(target, |o| o.0);
        Self { target, outputs, target_table, search: Search::default() }
    }
}

impl<M: DetMachine, O: Symbol> PerfectOracle<'_, M, O> {
    /// A shortest word on which `hypothesis` and the target differ, with the target's outputs.
    pub fn shortest_counterexample<H: DetMachine<Output = O>>(&self, hypothesis: &H) -> Option<Counterexample<O>> {
        self.search(hypothesis, &mut Search::default())
    }

    /// [`PerfectOracle::shortest_counterexample`] with the tables `search`.
    fn search<H: DetMachine<Output = O>>(&self, hypothesis: &H, search: &mut Search) -> Option<Counterexample<O>> {
        let target = self.target;
        // Hypothesis output index -> target output index (NONE: the target never emits it).
        let to_target: Vec<u32> = hypothesis
            .outputs()
            .symbols()
            .iter()
            .map(|o| self.outputs.iter().position(|t| t == o).map_or(NONE - 1, |p| p as u32))
            .collect();
        let h_initial = hypothesis.state_output(hypothesis.initial()).map(|o| to_target[o.index()]);
        if h_initial != target.state_output(target.initial()).map(|o| o.0) {
            return Some(Counterexample { input: Vec::new(), output: Vec::new() });
        }
        let k = target.inputs().len();
        let h_table = tables(hypothesis, |o| to_target[o.index()]);
        let nt = target.num_states();
        let pairs = hypothesis.num_states() * nt;
        if search.seen.len() < pairs {
            search.seen.resize(pairs, (0, u32::MAX, u32::MAX));
        }
        search.epoch = search.epoch.wrapping_add(1);
        if search.epoch == 0 {
            search.seen.fill((0, u32::MAX, u32::MAX));
            search.epoch = 1;
        }
        let epoch = search.epoch;
        let start = (hypothesis.initial().0, target.initial().0);
        let s0 = start.0 as usize * nt + start.1 as usize;
        search.seen[s0] = (epoch, s0 as u32, u32::MAX);
        search.queue.clear();
        search.queue.push(start);
        let mut head = 0;
        while head < search.queue.len() {
            let (h, t) = search.queue[head];
            head += 1;
            let here = h as usize * nt + t as usize;
            for i in 0..k {
                let (te, he) = (t as usize * k + i, h as usize * k + i);
                let (t2, t_out) = self.target_table[te];
                if t2 == NONE {
                    continue;
                }
                let (h2, h_out) = h_table[he];
                if h2 == NONE || h_out != t_out {
                    let mut word = vec![SymbolIdx(i as u32)];
                    let mut at = here;
                    while search.seen[at].2 != u32::MAX {
                        word.push(SymbolIdx(search.seen[at].2));
                        at = search.seen[at].1 as usize;
                    }
                    word.reverse();
                    return Some(Counterexample { output: self.run(&word), input: word });
                }
                let at = h2 as usize * nt + t2 as usize;
                if search.seen[at].0 != epoch {
                    search.seen[at] = (epoch, here as u32, i as u32);
                    search.queue.push((h2, t2));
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
        let mut search = std::mem::take(&mut self.search);
        let cex = self.search(hypothesis, &mut search);
        self.search = search;
        Ok(cex)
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
