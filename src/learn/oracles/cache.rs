//! A prefix-tree cache in front of a membership oracle, which also detects non-determinism.

use crate::automata::{Alphabet, Symbol, SymbolIdx};
use crate::learn::traits::{MembershipOracle, OracleError};

const NONE: u32 = u32::MAX;
/// Tree nodes room is made for up front: little, so that a short run in a fresh process does
/// not pay for mapping (and unmapping) megabytes it never uses; the tables grow by
/// [`make_room`].
const RESERVED_NODES: usize = 1 << 10;

/// Makes room in `v` for `additional` more elements: doubling, except that a table that
/// would pass 64 KiB goes straight to 1 MiB, and one of 1 MiB or more grows fourfold.
///
/// Why: in a fresh process nearly all the cost of a growing table is faulting in memory the
/// allocator has not used yet, and each block size between those two bounds gets pages of its
/// own from the allocator (mimalloc, in the `enap` binary: 4 MiB pages per size class, backed
/// by 2 MiB transparent huge pages, each zeroed on first touch), so plain doubling touched a
/// fresh huge page at every step. A block of 1 MiB or more is carved out of address space on
/// its own and faulted in only as far as it is written; growing it fourfold halves the copies.
fn make_room<T>(v: &mut Vec<T>, additional: usize) {
    let needed = v.len() + additional;
    if needed <= v.capacity() {
        return;
    }
    let size = std::mem::size_of::<T>().max(1);
    let (small, large) = ((64 << 10) / size, (1 << 20) / size);
    let doubled = (2 * v.capacity()).max(needed).max(16);
    let cap = if doubled > small && doubled < large {
        large
    } else if doubled >= large {
        (4 * v.capacity()).max(needed)
    } else {
        doubled
    };
    v.reserve_exact(cap - v.len());
}

/// Answers a word from memory when it (or a longer word it is a prefix of) was asked before.
///
/// The cache is a prefix tree of every trace seen. Within one batch, words are sent longest
/// first and a word that is a prefix of another word of the batch is not sent at all. When the
/// system answers a word differently from what the tree already holds, the query fails with
/// [`OracleError::NonDeterministic`] carrying the input and both output traces, up to the first
/// position where they differ.
///
/// # Example
/// ```
/// use enap::automata::{MealyBuilder, SymbolIdx, DetMachine};
/// use enap::learn::{CachedOracle, CountingOracle, MachineOracle, MembershipOracle};
/// let mut b = MealyBuilder::<String, String>::new();
/// b.add_transition("s0", "a", "x", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// let mut cache = CachedOracle::new(CountingOracle::new(MachineOracle::indices(&m)), m.inputs());
/// let a = SymbolIdx(0);
/// cache.answer(&[&[a, a, a], &[a]]).unwrap();
/// assert_eq!(cache.inner().counts().queries, 1); // [a] is a prefix of [a, a, a]
/// assert_eq!(cache.hits(), 1);
/// ```
#[derive(Debug)]
pub struct CachedOracle<M: MembershipOracle> {
    inner: M,
    k: usize,
    input_names: Vec<String>,
    /// The edges of the tree (see [`Children`]).
    children: Children,
    /// The output on the edge into each node (`None` only for the root and, transiently,
    /// for nodes of words being asked).
    outputs: Vec<Option<M::Output>>,
    initial: Option<Option<M::Output>>,
    hits: u64,
    recording: bool,
    scratch: Scratch<M::Output>,
    /// The words (and answers) the system answered in the last batch asked while recording
    /// was off (see [`CachedOracle::adopt_tested`]).
    tested: Tested<M::Output>,
    /// The path of the last word asked alone (see [`CachedOracle::answer_one_flat`]).
    last: LastPath<M::Output>,
}

/// The last single word's path through the tree: `nodes[d]` is the node after `d` symbols
/// (`nodes[0]` the root) and `outputs[d]` the output on symbol `d`. Learners that sift ask
/// many words in a row that share a long prefix (an access word); the next such word starts
/// where it leaves this path instead of at the root. Emptied whenever nodes are removed.
#[derive(Debug)]
struct LastPath<O> {
    word: Vec<SymbolIdx>,
    nodes: Vec<u32>,
    outputs: Vec<O>,
}

impl<O> LastPath<O> {
    fn clear(&mut self) {
        self.word.clear();
        self.nodes.truncate(1);
        self.outputs.clear();
    }

    /// Keeps the first `len` symbols of the path.
    fn truncate(&mut self, len: usize) {
        self.word.truncate(len);
        self.nodes.truncate(len + 1);
        self.outputs.truncate(len);
    }

    fn push(&mut self, input: SymbolIdx, node: u32, output: O) {
        self.word.push(input);
        self.nodes.push(node);
        self.outputs.push(output);
    }
}

/// The edges of the prefix tree, compact: most nodes have at most one child (a query's
/// suffix is a chain of fresh nodes), so each node keeps its first child inline and only a
/// node with two or more children gets a row of `k` entries. A dense row per node made the
/// tree `4k` bytes a node, and a learning run spent a third of its time faulting in that
/// memory as it grew.
#[derive(Debug)]
struct Children {
    k: usize,
    /// Per node: the input of its inline child (`NONE`: none), that child, and its row in
    /// `rows` (`NONE`: no row). A node with a row has all its children there too.
    nodes: Vec<Edges>,
    /// `rows[r * k + i]`: the child on input `i` of the node with row `r`, or `NONE`.
    rows: Vec<u32>,
}

#[derive(Clone, Copy, Debug)]
struct Edges {
    input: u32,
    child: u32,
    row: u32,
}

const LEAF: Edges = Edges { input: NONE, child: NONE, row: NONE };

/// The size of the tree before a batch, to roll it back to.
#[derive(Clone, Copy, Debug)]
struct Mark {
    nodes: usize,
    rows: usize,
}

impl Children {
    /// The tree of the root alone.
    fn new(k: usize) -> Self {
        let mut nodes = Vec::with_capacity(RESERVED_NODES);
        nodes.push(LEAF);
        Self { k, nodes, rows: Vec::new() }
    }

    /// The child of `node` on input `i` (`i < k`), or `NONE`.
    #[inline]
    fn get(&self, node: usize, i: usize) -> u32 {
        let e = self.nodes[node];
        if e.input == i as u32 {
            e.child
        } else if e.row == NONE {
            NONE
        } else {
            self.rows[e.row as usize * self.k + i]
        }
    }

    /// Makes `child` the child of `node` on input `i` (which has none).
    #[inline]
    fn set(&mut self, node: usize, i: usize, child: u32) {
        let k = self.k;
        let e = &mut self.nodes[node];
        if e.row != NONE {
            self.rows[e.row as usize * k + i] = child;
            if e.input == NONE {
                (e.input, e.child) = (i as u32, child);
            }
        } else if e.input == NONE {
            (e.input, e.child) = (i as u32, child);
        } else {
            let r = self.rows.len() / k;
            e.row = r as u32;
            make_room(&mut self.rows, k);
            self.rows.resize(self.rows.len() + k, NONE);
            self.rows[r * k + e.input as usize] = e.child;
            self.rows[r * k + i] = child;
        }
    }

    /// Adds a node with no children.
    #[inline]
    fn push_node(&mut self) {
        make_room(&mut self.nodes, 1);
        self.nodes.push(LEAF);
    }

    fn mark(&self) -> Mark {
        Mark { nodes: self.nodes.len(), rows: self.rows.len() / self.k }
    }

    /// Removes the edges `created` (as `node * k + input`) and the nodes and rows added
    /// since `before`. A node older than the mark that got its row since keeps only what it
    /// had: at most one child, inline.
    fn roll_back(&mut self, created: &[usize], before: Mark) {
        let k = self.k;
        for &slot in created {
            let (node, i) = (slot / k, (slot % k) as u32);
            if node >= before.nodes {
                continue;
            }
            let e = &mut self.nodes[node];
            if e.input == i {
                (e.input, e.child) = (NONE, NONE);
            }
            if e.row != NONE && e.row as usize >= before.rows {
                e.row = NONE;
            } else if e.row != NONE {
                self.rows[e.row as usize * k + i as usize] = NONE;
            }
        }
        self.nodes.truncate(before.nodes);
        self.rows.truncate(before.rows * k);
    }
}

/// Flat copies of a batch of words and their answers: word `j` ends at `ends[j]`.
#[derive(Debug)]
struct Tested<O> {
    words: Vec<SymbolIdx>,
    outputs: Vec<O>,
    ends: Vec<usize>,
}

impl<M: MembershipOracle> CachedOracle<M> {
    /// A cache over `inner` for words over `inputs` (used for the size and for naming
    /// symbols in non-determinism errors).
    pub fn new<I: Symbol>(inner: M, inputs: &Alphabet<I>) -> Self {
        let input_names = inputs.symbols().iter().map(|s| crate::learn::symbol_text(s)).collect();
        let k = inputs.len();
        Self {
            inner,
            k,
            input_names,
            children: Children::new(k),
            outputs: {
                let mut outputs = Vec::with_capacity(RESERVED_NODES);
                outputs.push(None);
                outputs
            },
            initial: None,
            hits: 0,
            recording: true,
            scratch: Scratch::default(),
            tested: Tested { words: Vec::new(), outputs: Vec::new(), ends: Vec::new() },
            last: LastPath { word: Vec::new(), nodes: vec![0], outputs: Vec::new() },
        }
    }

    /// Queries answered from the cache so far (a word that was a prefix of another word of
    /// the same batch counts as a hit).
    pub fn hits(&self) -> u64 {
        self.hits
    }

    /// Whether new answers are kept (the default). When off, answers are still checked
    /// against the tree (so non-determinism is still caught) and words of one batch still
    /// share answers, but nothing new is remembered: the experiment loop turns recording off
    /// while the equivalence oracle tests, so that millions of test words do not fill memory.
    pub fn set_recording(&mut self, recording: bool) {
        self.recording = recording;
        if !recording {
            self.tested.words.clear();
            self.tested.outputs.clear();
            self.tested.ends.clear();
        }
    }

    /// Number of nodes in the prefix tree (one per distinct non-empty prefix seen, plus the root).
    pub fn size(&self) -> usize {
        self.outputs.len()
    }

    /// The wrapped oracle.
    pub fn inner(&self) -> &M {
        &self.inner
    }

    /// The wrapped oracle, mutably.
    pub fn inner_mut(&mut self) -> &mut M {
        &mut self.inner
    }

    /// The node reached by `word`, if its whole path is in the tree.
    fn node_of(&self, word: &[SymbolIdx]) -> Option<usize> {
        let mut node = 0usize;
        for &i in word {
            if i.index() >= self.k {
                return None;
            }
            let next = self.children.get(node, i.index());
            if next == NONE {
                return None;
            }
            node = next as usize;
        }
        Some(node)
    }

    /// The answer to `word` if it is in the tree.
    pub fn lookup(&self, word: &[SymbolIdx]) -> Option<Vec<M::Output>> {
        self.node_of(word)?;
        Some(self.trace(word))
    }

    /// Writes the system's `answer` to `word` into its (already added) path; an answer that
    /// differs from a known output is non-determinism.
    fn store(&mut self, word: &[SymbolIdx], answer: &[M::Output]) -> Result<(), OracleError> {
        if answer.len() != word.len() {
            return Err(OracleError::AnswerLength { inputs: word.len(), outputs: answer.len() });
        }
        let mut node = 0usize;
        for (pos, (&i, o)) in word.iter().zip(answer).enumerate() {
            let next = self.children.get(node, i.index());
            debug_assert!(next != NONE, "paths are added before answers are stored");
            node = next as usize;
            match &self.outputs[node] {
                Some(old) if old != o => return Err(self.conflict(word, answer, pos)),
                Some(_) => {}
                None => self.outputs[node] = Some(o.clone()),
            }
        }
        Ok(())
    }

    /// Removes the nodes added for a batch (the edges `created`, as `node * k + input`, and
    /// the nodes from `before` on), so no path with unknown outputs remains.
    fn roll_back(&mut self, created: &[usize], before: Mark) {
        self.last.clear();
        self.children.roll_back(created, before);
        self.outputs.truncate(before.nodes);
    }

    /// Adds a node with no children (output unknown) as the child of `node` on input `i`.
    #[inline]
    fn add_child(&mut self, node: usize, i: usize, output: Option<M::Output>) -> usize {
        let n = self.outputs.len();
        self.children.set(node, i, n as u32);
        self.children.push_node();
        make_room(&mut self.outputs, 1);
        self.outputs.push(output);
        n
    }

    /// Adds the path of `word` with the system's `answer` (checked against what the tree
    /// knows), keeping it only when `keep`.
    fn insert_trace(&mut self, word: &[SymbolIdx], answer: &[M::Output], keep: bool) -> Result<(), OracleError> {
        let before = self.children.mark();
        let mut created = Vec::new();
        let mut node = 0usize;
        for &i in word {
            node = match self.children.get(node, i.index()) {
                NONE => {
                    created.push(node * self.k + i.index());
                    self.add_child(node, i.index(), None)
                }
                next => next as usize,
            };
        }
        let stored = self.store(word, answer);
        if stored.is_err() || !keep {
            self.roll_back(&created, before);
        }
        stored
    }

    /// Keeps the trace of `word` if the system itself answered it (or a longer word it is a
    /// prefix of) in the last batch asked while recording was off, with these `outputs`;
    /// returns whether it did. The experiment loop calls this with the counterexample an
    /// equivalence oracle found by testing, so that the learner's own query of it is
    /// answered from the cache, as when the tests are cached (AALpy); a counterexample the
    /// oracle did not get from the system (the perfect oracle's) is not adopted, and asking
    /// it costs the learner a query.
    pub fn adopt_tested(&mut self, word: &[SymbolIdx], outputs: &[M::Output]) -> bool {
        if outputs.len() != word.len() || word.iter().any(|i| i.index() >= self.k) {
            return false;
        }
        let tested = &self.tested;
        let mut start = 0;
        let mut seen = false;
        for &end in &tested.ends {
            let (w, o) = (&tested.words[start..end], &tested.outputs[start..end]);
            start = end;
            if w.len() >= word.len() && w[..word.len()] == *word && o[..word.len()] == *outputs {
                seen = true;
                break;
            }
        }
        seen && self.insert_trace(word, outputs, true).is_ok()
    }

    fn conflict(&self, word: &[SymbolIdx], answer: &[M::Output], pos: usize) -> OracleError {
        let mut node = 0usize;
        let mut first = Vec::with_capacity(pos + 1);
        for &i in &word[..=pos] {
            node = self.children.get(node, i.index()) as usize;
            first.push(self.outputs[node].as_ref().map_or_else(|| "?".to_string(), crate::learn::symbol_text));
        }
        OracleError::NonDeterministic {
            input: word[..=pos].iter().map(|i| self.input_names[i.index()].clone()).collect(),
            first,
            second: answer[..=pos].iter().map(crate::learn::symbol_text).collect(),
        }
    }
}

impl<M: MembershipOracle> CachedOracle<M> {
    /// [`MembershipOracle::answer_flat`] for one word while recording (what sifting learners
    /// ask): a known word is answered in the walk that finds it; an unknown one is asked of
    /// the system, then checked against the known part of its path and added in one walk.
    /// The walk starts where the word leaves the previous single word's path.
    fn answer_one_flat(&mut self, word: &[SymbolIdx], out: &mut Vec<M::Output>) -> Result<(), OracleError> {
        let k = self.k;
        let start = out.len();
        let shared = word.iter().zip(&self.last.word).take_while(|(a, b)| a == b).count();
        self.last.truncate(shared);
        out.extend_from_slice(&self.last.outputs);
        let mut node = self.last.nodes[shared] as usize;
        let mut depth = shared;
        while depth < word.len() {
            let i = word[depth].index();
            if i >= k {
                break;
            }
            let next = self.children.get(node, i);
            if next == NONE {
                break;
            }
            node = next as usize;
            let o = self.outputs[node].clone().expect("stored paths carry outputs");
            out.push(o.clone());
            self.last.push(word[depth], next, o);
            depth += 1;
        }
        if depth == word.len() {
            self.hits += 1;
            return Ok(());
        }
        out.truncate(start);
        if word[depth..].iter().any(|i| i.index() >= k) {
            return Err(OracleError::InputOutsideAlphabet { word: word.iter().map(|i| i.0).collect(), alphabet: k });
        }
        self.inner.answer_flat(&[word], out)?;
        if out.len() - start != word.len() {
            let n = out.len() - start;
            out.truncate(start);
            return Err(OracleError::AnswerLength { inputs: word.len(), outputs: n });
        }
        let answer = &out[start..];
        // The known part of the path is `self.last` up to `depth`.
        if let Some(pos) = (0..depth).find(|&p| self.last.outputs[p] != answer[p]) {
            let e = self.conflict(word, answer, pos);
            out.truncate(start);
            return Err(e);
        }
        for (pos, &i) in word.iter().enumerate().skip(depth) {
            let n = self.add_child(node, i.index(), Some(answer[pos].clone()));
            self.last.push(i, n as u32, answer[pos].clone());
            node = n;
        }
        Ok(())
    }

    /// The outputs along the (stored) path of `word`.
    fn trace(&self, word: &[SymbolIdx]) -> Vec<M::Output> {
        let mut out = Vec::with_capacity(word.len());
        self.trace_into(word, &mut out);
        out
    }

    /// Appends the outputs along the (stored) path of `word` to `out`.
    fn trace_into(&self, word: &[SymbolIdx], out: &mut Vec<M::Output>) {
        let mut node = 0usize;
        out.extend(word.iter().map(|&i| {
            node = self.children.get(node, i.index()) as usize;
            self.outputs[node].clone().expect("stored paths carry outputs")
        }));
    }

    /// Answers a batch: calls `take(cache, word index, end node, answer if the system just
    /// gave it)` for every word, in order, while the word's path is in the tree.
    ///
    /// Each word is walked once to find where it leaves the tree; missing words then get their
    /// paths (outputs unknown for now), the system answers all of them in one flat batch, and
    /// the answers are written along the recorded paths. Scratch space is kept between calls,
    /// so a batch allocates nothing once the cache has warmed up.
    fn answer_with(
        &mut self,
        words: &[&[SymbolIdx]],
        mut take: impl FnMut(&Self, usize, usize, Option<&[M::Output]>),
    ) -> Result<(), OracleError> {
        let k = self.k;
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.clear();
        // Pass 1: the end node of every known word; for the others, where they leave the tree.
        let mut missing = 0usize;
        for w in words {
            let mut node = 0usize;
            let mut depth = 0usize;
            while depth < w.len() {
                let i = w[depth].index();
                if i >= k {
                    self.scratch = scratch;
                    return Err(OracleError::InputOutsideAlphabet {
                        word: w.iter().map(|i| i.0).collect(),
                        alphabet: k,
                    });
                }
                let next = self.children.get(node, i);
                if next == NONE {
                    break;
                }
                node = next as usize;
                depth += 1;
            }
            if depth == w.len() {
                scratch.ends.push(node);
            } else {
                scratch.ends.push(usize::MAX);
                scratch.leave.push((node, depth));
                missing += 1;
            }
        }
        self.hits += (words.len() - missing) as u64;
        if missing == 0 {
            for (j, &node) in scratch.ends.iter().enumerate() {
                take(self, j, node, None);
            }
            self.scratch = scratch;
            return Ok(());
        }
        // Pass 2: add the missing words' paths, recording each path's nodes. A word whose
        // last node got a child in this batch is a prefix of a longer word and is not sent.
        let before = self.children.mark();
        let nodes_before = before.nodes;
        let mut leave = scratch.leave.iter();
        for (j, w) in words.iter().enumerate() {
            if scratch.ends[j] != usize::MAX {
                continue;
            }
            let &(mut node, from) = leave.next().expect("one entry per missing word");
            for &i in &w[from..] {
                let next = self.children.get(node, i.index());
                node = if next == NONE {
                    if node >= nodes_before {
                        scratch.extended[node - nodes_before] = true;
                    }
                    scratch.extended.push(false);
                    scratch.created.push(node * k + i.index());
                    self.add_child(node, i.index(), None)
                } else {
                    next as usize
                };
            }
            scratch.ends[j] = node;
            scratch.missing.push(j);
        }
        // `sent[new node]`: 1 + the position in the system's batch of the word ending there.
        scratch.sent.resize(self.outputs.len() - nodes_before, 0);
        for &j in &scratch.missing {
            let end = scratch.ends[j] - nodes_before;
            if !scratch.extended[end] && scratch.sent[end] == 0 {
                scratch.ask.push(j);
                scratch.sent[end] = scratch.ask.len() as u32;
            }
        }
        self.hits += (missing - scratch.ask.len()) as u64;
        // Where each asked word's answer starts in `flat`.
        let mut at = 0;
        for &j in &scratch.ask {
            scratch.offsets.push(at);
            at += words[j].len();
        }
        let expected = at;
        // One word (the common case for sifting learners) needs no list of slices.
        let many: Vec<&[SymbolIdx]>;
        let asked: &[&[SymbolIdx]] = if let [j] = scratch.ask[..] {
            std::slice::from_ref(&words[j])
        } else {
            many = scratch.ask.iter().map(|&j| words[j]).collect();
            &many
        };
        let result = self.inner.answer_flat(asked, &mut scratch.flat).and_then(|()| {
            if scratch.flat.len() != expected {
                return Err(OracleError::TooFewAnswers);
            }
            for (w, &at) in asked.iter().zip(&scratch.offsets) {
                self.store(w, &scratch.flat[at..at + w.len()])?;
            }
            Ok(())
        });
        if let Err(e) = result {
            self.roll_back(&scratch.created, before);
            self.scratch = scratch;
            return Err(e);
        }
        if !self.recording {
            let tested = &mut self.tested;
            tested.words.clear();
            tested.ends.clear();
            tested.outputs.clear();
            tested.outputs.extend_from_slice(&scratch.flat);
            for w in asked {
                tested.words.extend_from_slice(w);
                tested.ends.push(tested.words.len());
            }
        }
        let offsets = &scratch.offsets;
        for (j, &end) in scratch.ends.iter().enumerate() {
            let fresh = match end.checked_sub(nodes_before).map(|e| std::mem::take(&mut scratch.sent[e])) {
                Some(p) if p > 0 && scratch.ask[p as usize - 1] == j => {
                    let from = offsets[p as usize - 1];
                    Some(&scratch.flat[from..from + words[j].len()])
                }
                _ => None,
            };
            take(self, j, end, fresh);
        }
        if !self.recording {
            self.roll_back(&scratch.created, before);
        }
        self.scratch = scratch;
        Ok(())
    }
}

/// Reusable buffers of [`CachedOracle::answer_with`].
#[derive(Debug)]
struct Scratch<O> {
    ends: Vec<usize>,
    leave: Vec<(usize, usize)>,
    missing: Vec<usize>,
    created: Vec<usize>,
    extended: Vec<bool>,
    sent: Vec<u32>,
    ask: Vec<usize>,
    offsets: Vec<usize>,
    flat: Vec<O>,
}

impl<O> Default for Scratch<O> {
    fn default() -> Self {
        Self {
            ends: Vec::new(),
            leave: Vec::new(),
            missing: Vec::new(),
            created: Vec::new(),
            extended: Vec::new(),
            sent: Vec::new(),
            ask: Vec::new(),
            offsets: Vec::new(),
            flat: Vec::new(),
        }
    }
}

impl<O> Scratch<O> {
    fn clear(&mut self) {
        self.ends.clear();
        self.leave.clear();
        self.missing.clear();
        self.created.clear();
        self.extended.clear();
        self.sent.clear();
        self.ask.clear();
        self.offsets.clear();
        self.flat.clear();
    }
}

impl<M: MembershipOracle> MembershipOracle for CachedOracle<M> {
    type Output = M::Output;

    fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<M::Output>>, OracleError> {
        let mut out = Vec::with_capacity(words.len());
        self.answer_with(words, |cache, j, _, fresh| {
            out.push(fresh.map_or_else(|| cache.trace(words[j]), <[_]>::to_vec))
        })?;
        Ok(out)
    }

    fn answer_flat(&mut self, words: &[&[SymbolIdx]], out: &mut Vec<M::Output>) -> Result<(), OracleError> {
        if let ([word], true) = (words, self.recording) {
            return self.answer_one_flat(word, out);
        }
        self.answer_with(words, |cache, j, _, fresh| match fresh {
            Some(a) => out.extend_from_slice(a),
            None => cache.trace_into(words[j], out),
        })
    }

    fn answer_last(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<M::Output>, OracleError> {
        if words.iter().any(|w| w.is_empty()) {
            return Err(OracleError::EmptyWord);
        }
        let mut out = Vec::with_capacity(words.len());
        self.answer_with(words, |cache, _, node, _| out.push(cache.outputs[node].clone().expect("stored")))?;
        Ok(out)
    }

    fn initial_output(&mut self) -> Result<Option<M::Output>, OracleError> {
        if let Some(o) = &self.initial {
            self.hits += 1;
            return Ok(o.clone());
        }
        let o = self.inner.initial_output()?;
        if self.recording {
            self.initial = Some(o.clone());
        }
        Ok(o)
    }

    /// Follows `next` through the cache as long as it knows the answers, and hands the rest of
    /// the session to the system as one adaptive query.
    fn answer_adaptive(
        &mut self,
        prefix: &[SymbolIdx],
        next: &mut dyn FnMut(&[M::Output]) -> Option<SymbolIdx>,
    ) -> Result<(Vec<SymbolIdx>, Vec<M::Output>), OracleError> {
        if prefix.iter().any(|i| i.index() >= self.k) {
            return Err(OracleError::InputOutsideAlphabet {
                word: prefix.iter().map(|i| i.0).collect(),
                alphabet: self.k,
            });
        }
        let mut ask = prefix.to_vec();
        if let Some(mut outputs) = self.lookup(prefix) {
            let mut node = 0usize;
            for &i in prefix {
                node = self.children.get(node, i.index()) as usize;
            }
            loop {
                let Some(i) = next(&outputs) else {
                    self.hits += 1;
                    return Ok((ask, outputs));
                };
                ask.push(i);
                let child = if i.index() < self.k { self.children.get(node, i.index()) } else { NONE };
                match (child != NONE).then(|| self.outputs[child as usize].clone()).flatten() {
                    Some(o) => {
                        outputs.push(o);
                        node = child as usize;
                    }
                    None => break,
                }
            }
        }
        let (word, answer) = self.inner.answer_adaptive(&ask, next)?;
        if word.iter().any(|i| i.index() >= self.k) {
            return Err(OracleError::InputOutsideAlphabet {
                word: word.iter().map(|i| i.0).collect(),
                alphabet: self.k,
            });
        }
        let stored = self.insert_trace(&word, &answer, self.recording);
        stored.map(|()| (word, answer))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::oracles::CountingOracle;

    /// Answers `1` for every symbol, except that the n-th query (1-based) answers `2` at its
    /// first position: a system that is not deterministic.
    struct Flaky {
        calls: usize,
        flip_at: usize,
    }

    impl MembershipOracle for Flaky {
        type Output = u8;
        fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<u8>>, OracleError> {
            Ok(words
                .iter()
                .map(|w| {
                    self.calls += 1;
                    let mut v = vec![1u8; w.len()];
                    if self.calls == self.flip_at {
                        if let Some(l) = v.first_mut() {
                            *l = 2;
                        }
                    }
                    v
                })
                .collect())
        }
        fn initial_output(&mut self) -> Result<Option<u8>, OracleError> {
            Ok(None)
        }
    }

    fn ab() -> Alphabet<char> {
        Alphabet::new(['a', 'b'])
    }

    #[test]
    fn prefixes_and_repeats_are_answered_from_the_tree() {
        let mut c = CachedOracle::new(CountingOracle::new(Flaky { calls: 0, flip_at: 0 }), &ab());
        let (a, b) = (SymbolIdx(0), SymbolIdx(1));
        let got = c.answer(&[&[a], &[a, b, a], &[a, b], &[b]]).unwrap();
        assert_eq!(got, vec![vec![1], vec![1, 1, 1], vec![1, 1], vec![1]]);
        assert_eq!(c.inner().counts(), QueryCounts { queries: 2, symbols: 4 });
        assert_eq!(c.hits(), 2);
        c.answer(&[&[a, b]]).unwrap();
        assert_eq!(c.inner().counts().queries, 2);
        assert_eq!(c.hits(), 3);
        assert_eq!(c.size(), 5);
    }

    use crate::learn::oracles::QueryCounts;

    #[test]
    fn without_recording_answers_are_checked_but_not_kept() {
        let mut c = CachedOracle::new(CountingOracle::new(Flaky { calls: 0, flip_at: 0 }), &ab());
        let (a, b) = (SymbolIdx(0), SymbolIdx(1));
        c.answer(&[&[a]]).unwrap();
        c.set_recording(false);
        c.answer(&[&[a, b], &[a, b, b], &[a]]).unwrap();
        assert_eq!(c.inner().counts().queries, 2, "one new query; [a, b] is its prefix, [a] is known");
        assert_eq!(c.size(), 2);
        assert_eq!(c.lookup(&[a, b]), None);
    }

    #[test]
    fn a_conflicting_answer_is_non_determinism_with_both_traces() {
        let mut c = CachedOracle::new(Flaky { calls: 0, flip_at: 2 }, &ab());
        let (a, b) = (SymbolIdx(0), SymbolIdx(1));
        c.answer(&[&[a, b]]).unwrap();
        let e = c.answer(&[&[a, b, b]]).unwrap_err();
        match &e {
            OracleError::NonDeterministic { input, first, second } => {
                assert_eq!(input, &vec!["a".to_string()]);
                assert_eq!(first, &vec!["1".to_string()]);
                assert_eq!(second, &vec!["2".to_string()]);
            }
            other => panic!("unexpected {other}"),
        }
        assert!(e.to_string().contains("input [a] gave [1] and later [2]"), "{e}");
        // The failed batch left nothing behind: the old trace is still answered, the new one is not.
        assert_eq!(c.lookup(&[a, b]), Some(vec![1, 1]));
        assert_eq!(c.lookup(&[a, b, b]), None);
        assert_eq!(c.size(), 3);
    }

    #[test]
    fn one_word_flat_answers_are_cached_and_checked() {
        let mut c = CachedOracle::new(CountingOracle::new(Flaky { calls: 0, flip_at: 3 }), &ab());
        let (a, b) = (SymbolIdx(0), SymbolIdx(1));
        let mut out = vec![9];
        c.answer_flat(&[&[a, b]], &mut out).unwrap();
        c.answer_flat(&[&[a]], &mut out).unwrap();
        assert_eq!(out, vec![9, 1, 1, 1]);
        assert_eq!((c.inner().counts().queries, c.hits(), c.size()), (1, 1, 3));
        c.answer_flat(&[&[a, b, a]], &mut out).unwrap();
        assert_eq!(c.lookup(&[a, b, a]), Some(vec![1, 1, 1]));
        // The third query reaches the system and contradicts the known first output.
        match c.answer_flat(&[&[a, a]], &mut out).unwrap_err() {
            OracleError::NonDeterministic { input, first, second } => {
                assert_eq!(
                    (input, first, second),
                    (vec!["a".to_string()], vec!["1".to_string()], vec!["2".to_string()])
                );
            }
            other => panic!("unexpected {other}"),
        }
        assert_eq!(out.len(), 1 + 2 + 1 + 3, "a failed query appends nothing");
        assert_eq!(c.lookup(&[a, a]), None);
        assert!(c.answer_flat(&[&[SymbolIdx(2)]], &mut out).is_err());
    }

    #[test]
    fn a_batch_rolled_back_leaves_branching_nodes_as_they_were() {
        let mut c = CachedOracle::new(CountingOracle::new(CountB), &Alphabet::new(['a', 'b', 'c']));
        let (a, b, cc) = (SymbolIdx(0), SymbolIdx(1), SymbolIdx(2));
        c.answer(&[&[a, b, b]]).unwrap();
        let (size, rows) = (c.size(), c.children.rows.len());
        assert_eq!((size, rows), (4, 0), "a chain needs no rows");
        // Unrecorded batches branch the chain's nodes (and new ones) and are rolled back,
        // every time to the same tree.
        c.set_recording(false);
        for _ in 0..3 {
            let got = c.answer(&[&[a, a, cc], &[a, b, a], &[cc, cc], &[a, b, b, a]]).unwrap();
            assert_eq!(got, vec![vec![0, 0, 2], vec![0, 1, 1], vec![2, 4], vec![0, 1, 2, 2]]);
            assert_eq!((c.size(), c.children.rows.len()), (size, rows));
        }
        c.set_recording(true);
        assert_eq!(c.lookup(&[a, b, b]), Some(vec![0, 1, 2]));
        assert_eq!(c.lookup(&[a, a]), None);
        // Recorded branching keeps every child, inline and in rows.
        let words: [&[SymbolIdx]; 4] = [&[a, a, cc], &[a, b, a], &[a, cc], &[b]];
        c.answer(&words).unwrap();
        for w in words.iter().chain([&[a, b, b][..]].iter()) {
            assert_eq!(c.lookup(w), Some(CountB.answer_one(w).unwrap()), "{w:?}");
        }
        assert_eq!(c.inner().counts().queries, 1 + 3 * 4 + 4, "unrecorded batches are asked every time");
    }

    /// Counts, per query, how many `b`s the word has seen so far (a deterministic system
    /// whose outputs differ along different paths).
    struct CountB;

    impl MembershipOracle for CountB {
        type Output = u8;
        fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<u8>>, OracleError> {
            Ok(words
                .iter()
                .map(|w| {
                    let mut seen = 0u8;
                    w.iter()
                        .map(|i| {
                            seen += i.0 as u8;
                            seen
                        })
                        .collect()
                })
                .collect())
        }
        fn initial_output(&mut self) -> Result<Option<u8>, OracleError> {
            Ok(None)
        }
    }

    #[test]
    fn single_words_that_share_a_prefix_with_the_last_one_are_answered_right() {
        let mut c = CachedOracle::new(CountingOracle::new(CountB), &ab());
        let (a, b) = (SymbolIdx(0), SymbolIdx(1));
        let words: [&[SymbolIdx]; 6] = [&[b, a, b], &[b, a, a, b], &[b, b], &[b, a], &[a, b, b], &[b, a, a, b, b]];
        for w in words {
            let mut out = Vec::new();
            c.answer_flat(&[w], &mut out).unwrap();
            assert_eq!(out, CountB.answer_one(w).unwrap(), "{w:?}");
        }
        assert_eq!(c.inner().counts().queries, 5, "[b, a] is a prefix of [b, a, b]");
        // A batch asked without recording adds nodes and removes them again; single words
        // asked afterwards still find the right path.
        c.set_recording(false);
        c.answer(&[&[a, a, a], &[b, b, b]]).unwrap();
        c.set_recording(true);
        for w in [&[b, b, a][..], &[a, a], &[b, a, a, b, b, a]] {
            let mut out = Vec::new();
            c.answer_flat(&[w], &mut out).unwrap();
            assert_eq!(out, CountB.answer_one(w).unwrap(), "{w:?}");
            assert_eq!(c.lookup(w), Some(out));
        }
    }
}
