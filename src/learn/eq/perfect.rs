//! The perfect (white-box) equivalence oracle.

use crate::automata::{DetMachine, Symbol, SymbolIdx};
use crate::learn::fxhash::FxHashMap;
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
    /// The position of each output in `outputs`.
    output_index: FxHashMap<O, u32>,
    /// The search's tables, kept between equivalence queries.
    search: Search,
}

/// Breadth-first search over (hypothesis, target) state pairs: a visited bit per pair, and
/// the queue of visits, each pointing at the visit it was reached from; and the hypothesis's
/// tables (filled anew for each hypothesis, in memory kept from the last one).
#[derive(Debug, Default)]
struct Search {
    visited: Vec<u64>,
    queue: Vec<Visit>,
    to_target: Vec<u32>,
    h_table: Vec<(u32, u32)>,
}

/// A visited pair: hypothesis and target state, the visit before it and the input between
/// (`u32::MAX` for the start).
#[derive(Clone, Copy, Debug)]
struct Visit {
    h: u32,
    t: u32,
    parent: u32,
    input: u32,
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
    let mut table = Vec::new();
    tables_into(m, output_of, &mut table);
    table
}

/// [`tables`] written into `table`.
fn tables_into<M: DetMachine>(m: &M, output_of: impl Fn(SymbolIdx) -> u32, table: &mut Vec<(u32, u32)>) {
    let k = m.inputs().len();
    table.clear();
    table.resize(m.num_states() * k, (NONE, NONE));
    for s in m.states() {
        for i in m.inputs().indices() {
            if let Some(t) = m.successor(s, i) {
                table[s.index() * k + i.index()] = (t.0, m.step_output(s, i).map_or(NONE, &output_of));
            }
        }
    }
}

const NONE: u32 = u32::MAX;

impl<'m, M: DetMachine, O: Symbol> PerfectOracle<'m, M, O> {
    fn with_outputs(target: &'m M, outputs: Vec<O>) -> Self {
        let target_table = tables(target, |o| o.0);
        let mut output_index = FxHashMap::default();
        for (p, o) in outputs.iter().enumerate() {
            output_index.entry(o.clone()).or_insert(p as u32);
        }
        Self { target, outputs, output_index, target_table, search: Search::default() }
    }
}

impl<M: DetMachine, O: Symbol> PerfectOracle<'_, M, O> {
    /// A shortest word on which `hypothesis` and the target differ, with the target's outputs.
    pub fn shortest_counterexample<H: DetMachine<Output = O>>(&self, hypothesis: &H) -> Option<Counterexample<O>> {
        self.search(hypothesis, &mut Search::default())
    }

    /// [`PerfectOracle::shortest_counterexample`] with the tables `search`.
    fn search<H: DetMachine<Output = O>>(&self, hypothesis: &H, search: &mut Search) -> Option<Counterexample<O>> {
        // Hypothesis output index -> target output index (NONE: the target never emits it).
        let (mut to_target, mut h_table) = (std::mem::take(&mut search.to_target), std::mem::take(&mut search.h_table));
        to_target.clear();
        to_target
            .extend(hypothesis.outputs().symbols().iter().map(|o| self.output_index.get(o).map_or(NONE - 1, |&p| p)));
        tables_into(hypothesis, |o| to_target[o.index()], &mut h_table);
        let cex = self.product_search(hypothesis, &to_target, &h_table, search);
        (search.to_target, search.h_table) = (to_target, h_table);
        cex
    }

    /// The search itself, with the hypothesis's outputs mapped to the target's (`to_target`)
    /// and its table `h_table`.
    fn product_search<H: DetMachine<Output = O>>(
        &self,
        hypothesis: &H,
        to_target: &[u32],
        h_table: &[(u32, u32)],
        search: &mut Search,
    ) -> Option<Counterexample<O>> {
        let target = self.target;
        let h_initial = hypothesis.state_output(hypothesis.initial()).map(|o| to_target[o.index()]);
        if h_initial != target.state_output(target.initial()).map(|o| o.0) {
            return Some(Counterexample { input: Vec::new(), output: Vec::new() });
        }
        let k = target.inputs().len();
        let nt = target.num_states();
        let pairs = hypothesis.num_states() * nt;
        // A bit per visited pair (small enough to stay in cache); the queue keeps the tree.
        search.visited.clear();
        search.visited.resize(pairs.div_ceil(64), 0);
        let visit = |visited: &mut Vec<u64>, pair: usize| {
            let (word, bit) = (pair / 64, 1u64 << (pair % 64));
            let new = visited[word] & bit == 0;
            visited[word] |= bit;
            new
        };
        let (h0, t0) = (hypothesis.initial().0, target.initial().0);
        visit(&mut search.visited, h0 as usize * nt + t0 as usize);
        search.queue.clear();
        search.queue.push(Visit { h: h0, t: t0, parent: u32::MAX, input: u32::MAX });
        let mut head = 0;
        while head < search.queue.len() {
            let Visit { h, t, .. } = search.queue[head];
            for i in 0..k {
                let (te, he) = (t as usize * k + i, h as usize * k + i);
                let (t2, t_out) = self.target_table[te];
                if t2 == NONE {
                    continue;
                }
                let (h2, h_out) = h_table[he];
                if h2 == NONE || h_out != t_out {
                    let mut word = vec![SymbolIdx(i as u32)];
                    let mut at = head;
                    while search.queue[at].parent != u32::MAX {
                        word.push(SymbolIdx(search.queue[at].input));
                        at = search.queue[at].parent as usize;
                    }
                    word.reverse();
                    return Some(Counterexample { output: self.run(&word), input: word });
                }
                if visit(&mut search.visited, h2 as usize * nt + t2 as usize) {
                    search.queue.push(Visit { h: h2, t: t2, parent: head as u32, input: i as u32 });
                }
            }
            head += 1;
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

    fn name(&self) -> String {
        "perfect".into()
    }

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
