//! Adaptive distinguishing sequences, computed from the observation tree while the query runs.
//!
//! An [`AdaptiveRun`] tracks the candidate basis states that are still consistent with what the
//! system answered, each at its tree node. Before each step it picks the input that splits
//! the tracked candidates most (the sum over output classes of `size * (tracked - size)`, the
//! expected number of candidates ruled out), so the sequence is only ever built along the branch
//! the system actually takes. When no input splits, it follows a shortest witness of two
//! candidates; it stops when fewer than two candidates are tracked.

use crate::automata::{Alphabet, Symbol};

use super::tree::{ObservationTree, NONE};

/// One adaptive query in progress.
pub(crate) struct AdaptiveRun<'a, O: Symbol> {
    tree: &'a ObservationTree,
    outputs: &'a Alphabet<O>,
    /// (basis index, tree node the candidate is at).
    tracked: Vec<(u32, u32)>,
    pending: Option<usize>,
    started: bool,
    prefix_len: usize,
    counts: Vec<u32>,
    touched: Vec<u32>,
}

impl<'a, O: Symbol> AdaptiveRun<'a, O> {
    pub(crate) fn new(
        tree: &'a ObservationTree,
        outputs: &'a Alphabet<O>,
        tracked: Vec<(u32, u32)>,
        prefix_len: usize,
    ) -> Self {
        Self {
            tree,
            outputs,
            tracked,
            pending: None,
            started: false,
            prefix_len,
            counts: vec![0; outputs.len()],
            touched: Vec::new(),
        }
    }

    /// The next input, given the outputs observed so far in this query; `None` to stop.
    pub(crate) fn next_input(&mut self, outputs: &[O]) -> Option<crate::automata::SymbolIdx> {
        let last = outputs.last().and_then(|o| self.outputs.index_of(o)).map_or(NONE, |o| o.0);
        let tree = self.tree;
        if !self.started {
            self.started = true;
            if tree.state_outputs() && self.prefix_len > 0 {
                self.tracked.retain(|&(_, n)| tree.own_output(n) == last);
            }
        } else if let Some(i) = self.pending.take() {
            self.tracked.retain_mut(|(_, n)| {
                let c = tree.child(*n, i);
                if c == NONE || tree.output(*n, i) != last {
                    return false;
                }
                *n = c;
                true
            });
        }
        self.choose().map(|i| {
            self.pending = Some(i);
            crate::automata::SymbolIdx(i as u32)
        })
    }

    fn choose(&mut self) -> Option<usize> {
        loop {
            if self.tracked.len() < 2 {
                return None;
            }
            let mut best: Option<(u64, usize, usize)> = None;
            for i in 0..self.tree.inputs() {
                let mut seen = 0usize;
                for &(_, n) in &self.tracked {
                    if self.tree.child(n, i) == NONE {
                        continue;
                    }
                    let o = self.tree.output(n, i) as usize;
                    if self.counts[o] == 0 {
                        self.touched.push(o as u32);
                    }
                    self.counts[o] += 1;
                    seen += 1;
                }
                let mut score = 0u64;
                for &o in &self.touched {
                    let c = self.counts[o as usize] as u64;
                    score += c * (seen as u64 - c);
                    self.counts[o as usize] = 0;
                }
                self.touched.clear();
                if best.is_none_or(|(s, n, _)| (score, seen) > (s, n)) {
                    best = Some((score, seen, i));
                }
            }
            if let Some((score, _, i)) = best {
                if score > 0 {
                    return Some(i);
                }
            }
            // No single input splits: follow a witness of the first two candidates, or give up on
            // the second when the tree cannot tell them apart from here.
            match self.tree.witness(self.tracked[0].1, self.tracked[1].1) {
                Some(w) if !w.is_empty() => return Some(w[0].index()),
                _ => {
                    self.tracked.remove(1);
                }
            }
        }
    }
}
