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

/// An ADS over a block of tree nodes, chosen by scored subtrees (see the module docs).
///
/// In full, the whole ADS is built once the prefix is answered (its score needs every
/// subtree anyway). Split first, it is chosen one step at a time: the inputs that split the
/// current block most, and only when several tie, the best of their subtrees.
pub(crate) struct ScoredRun<'a, O: Symbol> {
    tree: &'a ObservationTree,
    outputs: &'a Alphabet<O>,
    /// The tree nodes the candidates are at (split first: after the inputs sent so far).
    block: Vec<u32>,
    prefix_len: usize,
    split_first: bool,
    nodes: Vec<ScoredNode>,
    /// The ADS node whose input was sent last.
    at: u32,
    started: bool,
    /// Split first: the last input sent split nothing, so the query ends.
    stop: bool,
    /// The blocks being scored, one after the other (a stack: each level appends its classes).
    members: Vec<u32>,
    /// (output, start in `members`, size) of the classes being scored (a stack too).
    classes: Vec<(u32, u32, u32)>,
    /// Per depth, the split score of each input (kept to save allocations).
    split_scores: Vec<Vec<f64>>,
    pairs: Vec<(u32, u32)>,
    counts: Vec<u32>,
    touched: Vec<u32>,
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
        Self {
            tree,
            outputs,
            block,
            prefix_len,
            split_first,
            nodes: Vec::new(),
            at: NONE,
            started: false,
            stop: false,
            members: Vec::new(),
            classes: Vec::new(),
            split_scores: Vec::new(),
            pairs: Vec::new(),
            counts: vec![0; outputs.len()],
            touched: Vec::new(),
        }
    }

    /// The next input, given the outputs observed so far in this query; `None` to stop.
    pub(crate) fn next_input(&mut self, outputs: &[O]) -> Option<crate::automata::SymbolIdx> {
        let last = outputs.last().and_then(|o| self.outputs.index_of(o)).map_or(NONE, |o| o.0);
        let tree = self.tree;
        if !self.started {
            // Chosen once the prefix is answered: with state outputs, the prefix's last output
            // already rules some of the block out.
            self.started = true;
            if tree.state_outputs() && self.prefix_len > 0 {
                self.block.retain(|&n| tree.own_output(n) == last);
            }
        } else if !self.split_first {
            let next = self.nodes[self.at as usize].children.iter().find(|&&(o, _)| o == last)?.1;
            self.at = next;
            let input = self.nodes[next as usize].input;
            return (input != NONE).then_some(crate::automata::SymbolIdx(input));
        } else {
            if self.stop {
                return None;
            }
            let i = self.nodes[self.at as usize].input as usize;
            self.block.retain_mut(|n| {
                let c = tree.child(*n, i);
                if c == NONE || tree.output(*n, i) != last {
                    return false;
                }
                *n = c;
                true
            });
        }
        // The whole ADS (in full) or its next step (split first) for the current block.
        self.nodes.clear();
        self.members.clear();
        self.members.extend_from_slice(&self.block);
        let len = self.members.len();
        let (score, root) = self.build(0, len, 0);
        self.at = root;
        // Nothing splits: one input is sent and the query ends, as a full ADS does.
        self.stop = score == 0.0;
        let input = self.nodes[root as usize].input;
        (input != NONE).then_some(crate::automata::SymbolIdx(input))
    }

    /// Builds the ADS of the block `members[start..start + len]` into the arena; returns its
    /// score and root. The score of input `i` is `sum over its output classes c of
    /// |c| * (n - |c| + score(c)) / n`, `n` the block nodes that have input `i`; ties go to the
    /// lower input. Split first, only the inputs that split most are scored in full, and at
    /// the top (`depth` 0) not at all when one input splits most: the next step decides.
    fn build(&mut self, start: usize, len: usize, depth: usize) -> (f64, u32) {
        let root = self.nodes.len() as u32;
        self.nodes.push(ScoredNode { input: NONE, children: Vec::new() });
        if len < 2 {
            return (0.0, root);
        }
        let full = (len - 1) as f64;
        let k = self.tree.inputs();
        if self.split_scores.len() <= depth {
            self.split_scores.resize(depth + 1, Vec::new());
        }
        let mut split = std::mem::take(&mut self.split_scores[depth]);
        split.clear();
        let (mut best_input, mut best_split) = (0u32, 0.0);
        for i in 0..k {
            let s = self.split_score(start, len, i);
            split.push(s);
            if s > best_split {
                (best_input, best_split) = (i as u32, s);
            }
        }
        self.nodes[root as usize].input = best_input;
        let ranked = self.split_first && best_split > 0.0;
        // One input splits the block into singletons: nothing scores higher.
        let settled =
            best_split >= full || (ranked && depth == 0 && split.iter().filter(|&&s| s == best_split).count() == 1);
        if settled {
            self.split_scores[depth] = split;
            return (best_split, root);
        }
        let mut best_score = if ranked { 0.0 } else { best_split };
        let mut best_children = Vec::new();
        for (i, &s) in split.iter().enumerate() {
            if ranked && s < best_split {
                continue;
            }
            let (members_mark, classes_mark, nodes_mark) = (self.members.len(), self.classes.len(), self.nodes.len());
            let seen = self.push_classes(start, len, i);
            if seen == 0 {
                continue;
            }
            let mut score = 0.0;
            let mut children = Vec::with_capacity(self.classes.len() - classes_mark);
            for c in classes_mark..self.classes.len() {
                let (o, from, n) = self.classes[c];
                let (sub, child) = self.build(from as usize, n as usize, depth + 1);
                let n = n as f64;
                score += n * (seen as f64 - n + sub) / seen as f64;
                children.push((o, child));
            }
            self.members.truncate(members_mark);
            self.classes.truncate(classes_mark);
            if score > best_score {
                // An earlier best's subtrees stay in the arena, unreferenced.
                (best_input, best_score, best_children) = (i as u32, score, children);
                if best_score >= full {
                    break;
                }
            } else {
                self.nodes.truncate(nodes_mark);
            }
        }
        self.split_scores[depth] = split;
        let node = &mut self.nodes[root as usize];
        node.input = best_input;
        node.children = best_children;
        (best_score.max(best_split), root)
    }

    /// The split score of input `i` on the block `members[start..start + len]`:
    /// `sum over output classes c of |c| * (n - |c|) / n`, `n` the nodes that have input `i`.
    fn split_score(&mut self, start: usize, len: usize, i: usize) -> f64 {
        let mut seen = 0usize;
        for j in start..start + len {
            let n = self.members[j];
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
        let mut score = 0.0;
        for &o in &self.touched {
            let c = std::mem::take(&mut self.counts[o as usize]) as f64;
            score += c * (seen as f64 - c);
        }
        self.touched.clear();
        if seen == 0 {
            0.0
        } else {
            score / seen as f64
        }
    }

    /// Appends the successors of the block on input `i` to `members`, grouped by output, with
    /// one `(output, start, size)` entry per class in `classes`; returns how many there are.
    fn push_classes(&mut self, start: usize, len: usize, i: usize) -> usize {
        self.pairs.clear();
        for j in start..start + len {
            let n = self.members[j];
            let c = self.tree.child(n, i);
            if c != NONE {
                self.pairs.push((self.tree.output(n, i), c));
            }
        }
        self.pairs.sort_unstable();
        let mut p = 0;
        while p < self.pairs.len() {
            let o = self.pairs[p].0;
            let from = self.members.len() as u32;
            while p < self.pairs.len() && self.pairs[p].0 == o {
                self.members.push(self.pairs[p].1);
                p += 1;
            }
            self.classes.push((o, from, self.members.len() as u32 - from));
        }
        self.pairs.len()
    }
}
