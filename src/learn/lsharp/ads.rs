//! Adaptive distinguishing sequences (ADS) over a block of basis states, computed from the
//! observation tree.
//!
//! Two ways to choose the inputs:
//! - [`ScoredRun`] builds the whole ADS before the query, scoring each input by the subtree below
//!   it (Vaandrager, Garhewal, Rot, Wißmann, TACAS 2022): the score of a block is the expected
//!   number of its states an ADS rules out, so an input that splits the block but leads to
//!   successors the tree cannot tell apart loses to one that keeps splitting. Building it costs
//!   about `inputs * (sum of the block's subtree sizes)`, so L# uses it for blocks of at most
//!   [`SCORED_MAX_BLOCK`] states and for the extension rule ranks inputs by their split first.
//! - [`AdaptiveRun`] chooses step by step, on the split alone; it is cheap for any block.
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

/// The largest block [`ScoredRun`] scores in full (larger blocks use [`AdaptiveRun`]): every
/// block of the benchmark suite fits, while a 1000-state machine's blocks of hundreds of
/// candidates would take seconds.
pub(crate) const SCORED_MAX_BLOCK: usize = 64;

/// An ADS built in full before the query from scored subtrees (see the module docs).
pub(crate) struct ScoredRun<'a, O: Symbol> {
    tree: &'a ObservationTree,
    outputs: &'a Alphabet<O>,
    block: Vec<u32>,
    prefix_len: usize,
    /// Only score the subtrees of the inputs that split the block most (ties broken by score).
    split_first: bool,
    nodes: Vec<ScoredNode>,
    /// The ADS node whose input was sent last, `NONE` before the first step.
    at: u32,
}

#[derive(Clone, Debug)]
struct ScoredNode {
    /// The input to send, `NONE` for a leaf.
    input: u32,
    /// (output, child node) for the outputs seen on this input in the block; an output
    /// outside the list ends the query.
    children: Vec<(u32, u32)>,
}

impl<'a, O: Symbol> ScoredRun<'a, O> {
    /// An ADS over the tree nodes `block`, run after a prefix of `prefix_len` inputs.
    pub(crate) fn new(
        tree: &'a ObservationTree,
        outputs: &'a Alphabet<O>,
        block: Vec<u32>,
        prefix_len: usize,
        split_first: bool,
    ) -> Self {
        Self { tree, outputs, block, prefix_len, split_first, nodes: Vec::new(), at: NONE }
    }

    /// The next input, given the outputs observed so far in this query; `None` to stop.
    pub(crate) fn next_input(&mut self, outputs: &[O]) -> Option<crate::automata::SymbolIdx> {
        let last = outputs.last().and_then(|o| self.outputs.index_of(o)).map_or(NONE, |o| o.0);
        let node = if self.at == NONE {
            // Built once the prefix is answered: with state outputs, the prefix's last output
            // already rules some of the block out.
            let tree = self.tree;
            if tree.state_outputs() && self.prefix_len > 0 {
                self.block.retain(|&n| tree.own_output(n) == last);
            }
            let block = std::mem::take(&mut self.block);
            self.build(&block).1
        } else {
            let node = &self.nodes[self.at as usize];
            node.children.iter().find(|&&(o, _)| o == last)?.1
        };
        self.at = node;
        let input = self.nodes[node as usize].input;
        (input != NONE).then_some(crate::automata::SymbolIdx(input))
    }

    /// Builds the ADS of `block` into the arena; returns its score and root. The score of input
    /// `i` is `sum over its output classes c of |c| * (n - |c| + score(c)) / n`, `n` the block
    /// nodes that have input `i`; ties go to the lower input.
    fn build(&mut self, block: &[u32]) -> (f64, u32) {
        let root = self.nodes.len() as u32;
        self.nodes.push(ScoredNode { input: NONE, children: Vec::new() });
        if block.len() < 2 {
            return (0.0, root);
        }
        let full = (block.len() - 1) as f64;
        let k = self.tree.inputs();
        let mut parts: Vec<(u32, Vec<u32>)> = Vec::new();
        let mut split = vec![0.0; k];
        let (mut best_input, mut best_split) = (0u32, 0.0);
        for (i, s) in split.iter_mut().enumerate() {
            self.partition(block, i, &mut parts);
            *s = split_score(&parts);
            if *s > best_split {
                (best_input, best_split) = (i as u32, *s);
            }
        }
        self.nodes[root as usize].input = best_input;
        // One input splits the block into singletons: nothing scores higher.
        if best_split >= full {
            return (best_split, root);
        }
        let ranked = self.split_first && best_split > 0.0;
        let mut best_score = if ranked { 0.0 } else { best_split };
        let mut best_children = Vec::new();
        for (i, &s) in split.iter().enumerate() {
            if ranked && s < best_split {
                continue;
            }
            self.partition(block, i, &mut parts);
            let seen: usize = parts.iter().map(|(_, p)| p.len()).sum();
            if seen == 0 {
                continue;
            }
            let mark = self.nodes.len();
            let mut score = 0.0;
            let mut children = Vec::with_capacity(parts.len());
            for (o, part) in std::mem::take(&mut parts) {
                let (sub, child) = self.build(&part);
                let n = part.len() as f64;
                score += n * (seen as f64 - n + sub) / seen as f64;
                children.push((o, child));
            }
            if score > best_score {
                // An earlier best's subtrees stay in the arena, unreferenced.
                (best_input, best_score, best_children) = (i as u32, score, children);
                if best_score >= full {
                    break;
                }
            } else {
                self.nodes.truncate(mark);
            }
        }
        let node = &mut self.nodes[root as usize];
        node.input = best_input;
        node.children = best_children;
        (best_score.max(best_split), root)
    }

    /// The successors of `block` on input `i`, grouped by output (in order of first appearance);
    /// nodes without the input are left out.
    fn partition(&self, block: &[u32], i: usize, parts: &mut Vec<(u32, Vec<u32>)>) {
        parts.clear();
        for &n in block {
            let c = self.tree.child(n, i);
            if c == NONE {
                continue;
            }
            let o = self.tree.output(n, i);
            match parts.iter_mut().find(|(p, _)| *p == o) {
                Some((_, v)) => v.push(c),
                None => parts.push((o, vec![c])),
            }
        }
    }
}

/// The split alone: `sum over classes c of |c| * (n - |c|) / n`, `n` the nodes in all classes.
fn split_score(parts: &[(u32, Vec<u32>)]) -> f64 {
    let seen: usize = parts.iter().map(|(_, p)| p.len()).sum();
    if seen == 0 {
        return 0.0;
    }
    parts.iter().map(|(_, p)| p.len() as f64 * (seen - p.len()) as f64 / seen as f64).sum()
}
