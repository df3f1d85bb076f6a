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
//! A [`ScoredRun`] keeps what it builds in an [`AdsCache`] that outlives the query: the ADS of a
//! block depends only on the subtrees of its nodes, so it stays valid until one of them grows,
//! which the tree records per node. Later queries meet the same blocks again (the successors
//! of the basis below the same words) and rebuild only what the new answers changed.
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
    cache: &'a mut AdsCache,
    outputs: &'a Alphabet<O>,
    /// The tree nodes the candidates are at (split first: after the inputs sent so far).
    block: Vec<u32>,
    prefix_len: usize,
    split_first: bool,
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
    /// The witness [`Self::build_pair`] found, reversed.
    witness: Vec<u32>,
}

/// The pair witnesses of [`ScoredRun::build_pair`] from earlier queries, each kept while
/// neither node's subtree grows (the search reads nothing else).
///
/// The ADS of larger blocks are kept the same way: an arena of ADS nodes that lives across
/// queries, and per block (sorted, with how its top was chosen) its score and root there.
#[derive(Clone, Debug, Default)]
pub(crate) struct AdsCache {
    /// (smaller node, larger node) -> (tree version, start in `words`, length or `NONE` when
    /// the pair is not apart).
    map: std::collections::HashMap<u64, (u32, u32, u32), BuildKeyHasher>,
    /// The witnesses, reversed, one after the other.
    words: Vec<u32>,
    /// The ADS nodes of every block built since the arena last started over.
    nodes: Vec<ScoredNode>,
    /// (tag, sorted block) -> (tree version, score, root in `nodes`).
    blocks: std::collections::HashMap<Box<[u32]>, (u32, f64, u32), BuildKeyHasher>,
    key: Vec<u32>,
}

/// Beyond this many ADS nodes the block cache starts over.
const BLOCK_CACHE_NODES: usize = 1 << 20;

/// Beyond this many stored inputs the cache starts over (it only saves time).
const PAIR_CACHE_WORDS: usize = 1 << 22;

impl AdsCache {
    /// Forgets everything (for a new tree, whose versions start over).
    pub(crate) fn clear(&mut self) {
        self.map.clear();
        self.words.clear();
        self.clear_blocks();
    }

    /// Forgets the blocks and their ADS nodes (only between queries: a query walks the arena).
    fn clear_blocks(&mut self) {
        self.nodes.clear();
        self.blocks.clear();
    }

    fn set_key(&mut self, tag: u32, block: &[u32]) {
        self.key.clear();
        self.key.push(tag);
        self.key.extend_from_slice(block);
    }

    /// The score and root of the ADS of `block` (sorted), if kept and still valid.
    fn block(&mut self, tree: &ObservationTree, tag: u32, block: &[u32]) -> Option<(f64, u32)> {
        self.set_key(tag, block);
        let &(v, score, root) = self.blocks.get(&self.key[..])?;
        block.iter().all(|&n| !tree.grown_since(n, v)).then_some((score, root))
    }

    fn insert_block(&mut self, tree: &ObservationTree, tag: u32, block: &[u32], score: f64, root: u32) {
        self.set_key(tag, block);
        self.blocks.insert(self.key.as_slice().into(), (tree.version(), score, root));
    }

    /// Sets `out` to the reversed first witness of `x` and `y` (see [`pair_witness`]); false
    /// when the tree does not show them apart.
    fn pair_witness(&mut self, tree: &ObservationTree, x: u32, y: u32, out: &mut Vec<u32>) -> bool {
        out.clear();
        let key = (x.min(y) as u64) << 32 | x.max(y) as u64;
        if let Some(&(v, start, len)) = self.map.get(&key) {
            if !tree.grown_since(x, v) && !tree.grown_since(y, v) {
                if len == NONE {
                    return false;
                }
                out.extend_from_slice(&self.words[start as usize..(start + len) as usize]);
                return true;
            }
        }
        let found = pair_witness(tree, x, y, out);
        if self.words.len() + out.len() > PAIR_CACHE_WORDS {
            self.clear();
        }
        let start = self.words.len() as u32;
        self.words.extend_from_slice(out);
        self.map.insert(key, (tree.version(), start, if found { out.len() as u32 } else { NONE }));
        found
    }
}

/// A multiplicative hash for the cache keys (no need for SipHash's resistance here).
#[derive(Clone, Copy, Debug, Default)]
struct BuildKeyHasher;

impl std::hash::BuildHasher for BuildKeyHasher {
    type Hasher = KeyHasher;
    fn build_hasher(&self) -> KeyHasher {
        KeyHasher(0)
    }
}

struct KeyHasher(u64);

impl std::hash::Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.write_u64(u64::from_le_bytes(c.try_into().expect("8 bytes")));
        }
        for &b in chunks.remainder() {
            self.write_u64(b as u64);
        }
    }
    fn write_usize(&mut self, n: usize) {
        self.write_u64(n as u64);
    }
    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0 ^ n).wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(26);
    }
}

/// Pushes, reversed, the first witness in depth-first order that `x` and `y` give different
/// outputs on (see [`ScoredRun::build_pair`]); false when the tree does not show them apart.
fn pair_witness(tree: &ObservationTree, x: u32, y: u32, out: &mut Vec<u32>) -> bool {
    let k = tree.inputs();
    for i in 0..k {
        if tree.child(x, i) != NONE && tree.child(y, i) != NONE && tree.output(x, i) != tree.output(y, i) {
            out.push(i as u32);
            return true;
        }
    }
    for i in 0..k {
        let (cx, cy) = (tree.child(x, i), tree.child(y, i));
        if cx != NONE && cy != NONE && pair_witness(tree, cx, cy, out) {
            out.push(i as u32);
            return true;
        }
    }
    false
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
        cache: &'a mut AdsCache,
    ) -> Self {
        Self {
            tree,
            cache,
            outputs,
            block,
            prefix_len,
            split_first,
            at: NONE,
            started: false,
            stop: false,
            members: Vec::new(),
            classes: Vec::new(),
            split_scores: Vec::new(),
            pairs: Vec::new(),
            counts: vec![0; outputs.len()],
            touched: Vec::new(),
            witness: Vec::new(),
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
            let next = self.cache.nodes[self.at as usize].children.iter().find(|&&(o, _)| o == last)?.1;
            self.at = next;
            let input = self.cache.nodes[next as usize].input;
            return (input != NONE).then_some(crate::automata::SymbolIdx(input));
        } else {
            if self.stop {
                return None;
            }
            let i = self.cache.nodes[self.at as usize].input as usize;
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
        if self.cache.nodes.len() > BLOCK_CACHE_NODES {
            self.cache.clear_blocks();
        }
        self.members.clear();
        self.members.extend_from_slice(&self.block);
        // The order of a block does not change its ADS; sorted, it is the cache's key.
        self.members.sort_unstable();
        let len = self.members.len();
        let (score, root) = self.build(0, len, 0);
        self.at = root;
        // Nothing splits: one input is sent and the query ends, as a full ADS does.
        self.stop = score == 0.0;
        let input = self.cache.nodes[root as usize].input;
        (input != NONE).then_some(crate::automata::SymbolIdx(input))
    }

    /// Builds the ADS of the block `members[start..start + len]` into the arena; returns its
    /// score and root. The score of input `i` is `sum over its output classes c of
    /// |c| * (n - |c| + score(c)) / n`, `n` the block nodes that have input `i`; ties go to the
    /// lower input. Split first, only the inputs that split most are scored in full, and at
    /// the top (`depth` 0) not at all when one input splits most: the next step decides.
    fn build(&mut self, start: usize, len: usize, depth: usize) -> (f64, u32) {
        if len == 2 {
            return self.build_pair(self.members[start], self.members[start + 1]);
        }
        if len < 2 {
            let root = self.cache.nodes.len() as u32;
            self.cache.nodes.push(ScoredNode { input: NONE, children: Vec::new() });
            return (0.0, root);
        }
        // Split first, the top of the ADS is chosen differently from the rest.
        let tag = match (self.split_first, depth) {
            (false, _) => 0,
            (true, 0) => 1,
            (true, _) => 2,
        };
        if let Some(hit) = self.cache.block(self.tree, tag, &self.members[start..start + len]) {
            return hit;
        }
        let (score, root) = self.build_block(start, len, depth);
        self.cache.insert_block(self.tree, tag, &self.members[start..start + len], score, root);
        (score, root)
    }

    /// [`Self::build`] for a block of three or more, not found in the cache.
    fn build_block(&mut self, start: usize, len: usize, depth: usize) -> (f64, u32) {
        let root = self.cache.nodes.len() as u32;
        self.cache.nodes.push(ScoredNode { input: NONE, children: Vec::new() });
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
        self.cache.nodes[root as usize].input = best_input;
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
            let (members_mark, classes_mark) = (self.members.len(), self.classes.len());
            let seen = self.push_classes(start, len, i);
            if seen == 0 {
                continue;
            }
            // Branch and bound: a class of `n` scores at most `n * (seen - 1) / seen` (its
            // subtree splitting it completely), so once even that for the classes left cannot
            // beat the best, the input loses (the margin keeps rounding from deciding a tie).
            let seen_f = seen as f64;
            let per_member = (seen_f - 1.0) / seen_f;
            let margin = 1e-9 * len as f64;
            let mut left = seen;
            let mut lost = false;
            let mut score = 0.0;
            let mut children = Vec::with_capacity(self.classes.len() - classes_mark);
            for c in classes_mark..self.classes.len() {
                if score + left as f64 * per_member < best_score - margin {
                    lost = true;
                    break;
                }
                let (o, from, n) = self.classes[c];
                left -= n as usize;
                // A single state is a leaf, which the query ends at as it does on an output
                // outside the list: it needs no node.
                let sub = if n < 2 {
                    0.0
                } else {
                    let (sub, child) = self.build(from as usize, n as usize, depth + 1);
                    children.push((o, child));
                    sub
                };
                let n = n as f64;
                score += n * (seen_f - n + sub) / seen_f;
            }
            self.members.truncate(members_mark);
            self.classes.truncate(classes_mark);
            // A loser's subtrees stay in the arena (the cache may name them).
            if !lost && score > best_score {
                (best_input, best_score, best_children) = (i as u32, score, children);
                if best_score >= full {
                    break;
                }
            }
        }
        self.split_scores[depth] = split;
        let node = &mut self.cache.nodes[root as usize];
        node.input = best_input;
        node.children = best_children;
        (best_score.max(best_split), root)
    }

    /// [`Self::build`] for a block of two: the score is 1 when the tree shows them apart, and
    /// the ADS is then the first witness in depth-first order (at each node an input that
    /// splits the pair before any that leads deeper), else 0 with a lone node on input 0.
    fn build_pair(&mut self, x: u32, y: u32) -> (f64, u32) {
        let root = self.cache.nodes.len() as u32;
        let found = self.cache.pair_witness(self.tree, x, y, &mut self.witness);
        if !found {
            self.cache.nodes.push(ScoredNode { input: 0, children: Vec::new() });
            return (0.0, root);
        }
        // The witness is reversed: its first input is last.
        let mut a = x;
        for j in (0..self.witness.len()).rev() {
            let i = self.witness[j];
            let id = self.cache.nodes.len() as u32;
            let children = if j > 0 { vec![(self.tree.output(a, i as usize), id + 1)] } else { Vec::new() };
            self.cache.nodes.push(ScoredNode { input: i, children });
            a = self.tree.child(a, i as usize);
        }
        (1.0, root)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::SymbolIdx;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The ADS below `root` in pre-order: (input, output leading to the next node or `NONE`).
    fn flatten(nodes: &[ScoredNode], root: u32, out: &mut Vec<(u32, u32)>) {
        let node = &nodes[root as usize];
        out.push((node.input, NONE));
        for &(o, c) in &node.children {
            out.push((NONE, o));
            flatten(nodes, c, out);
        }
    }

    /// The first input and the whole ADS a scored run chooses for `block`.
    fn ads_of(
        tree: &ObservationTree,
        outputs: &Alphabet<u32>,
        block: &[u32],
        split_first: bool,
        cache: &mut AdsCache,
    ) -> (Option<SymbolIdx>, bool, Vec<(u32, u32)>) {
        let mut run = ScoredRun::new(tree, outputs, block.to_vec(), 0, split_first, cache);
        let first = run.next_input(&[]);
        let (stop, at) = (run.stop, run.at);
        let mut flat = Vec::new();
        flatten(&run.cache.nodes, at, &mut flat);
        (first, stop, flat)
    }

    /// A cache kept while the tree grows gives the same ADS as a fresh one, on random trees of
    /// random machines and random blocks.
    #[test]
    fn a_kept_cache_builds_what_a_fresh_one_does() {
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        for _machine in 0..20 {
            let (states, k) = (rng.random_range(3..8usize), rng.random_range(2..4usize));
            let succ: Vec<usize> = (0..states * k).map(|_| rng.random_range(0..states)).collect();
            let out: Vec<u32> = (0..states * k).map(|_| rng.random_range(0..2u32)).collect();
            let mut outputs = Alphabet::default();
            outputs.insert(0u32);
            outputs.insert(1u32);
            let mut tree = ObservationTree::new(k, NONE, false);
            let mut kept = AdsCache::default();
            for _ in 0..60 {
                let len = rng.random_range(1..9);
                let word: Vec<SymbolIdx> = (0..len).map(|_| SymbolIdx(rng.random_range(0..k as u32))).collect();
                let mut q = 0;
                let answer: Vec<u32> = word
                    .iter()
                    .map(|i| {
                        let e = q * k + i.index();
                        q = succ[e];
                        out[e]
                    })
                    .collect();
                tree.insert(&word, &answer).unwrap();
                for _ in 0..4 {
                    let size = rng.random_range(2..6).min(tree.len());
                    let mut block: Vec<u32> = Vec::new();
                    while block.len() < size {
                        let n = rng.random_range(0..tree.len() as u32);
                        if !block.contains(&n) {
                            block.push(n);
                        }
                    }
                    for split_first in [false, true] {
                        let fresh = ads_of(&tree, &outputs, &block, split_first, &mut AdsCache::default());
                        assert_eq!(ads_of(&tree, &outputs, &block, split_first, &mut kept), fresh);
                    }
                }
            }
        }
    }
}
