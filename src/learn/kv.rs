//! Kearns–Vazirani: learning with a classification tree (Kearns & Vazirani 1994), with
//! Rivest–Schapire counterexample analysis (Rivest & Schapire 1993).
//!
//! Use [`Kv`] to learn a DFA, Mealy or Moore machine from a [`MembershipOracle`] when you want
//! few queries per counterexample: each counterexample adds exactly one state and one
//! discriminator, found by binary search.
//!
//! The classification tree has the hypothesis states (their access words) at its leaves and
//! *discriminators* (suffixes) at its inner nodes; an inner node's children are keyed by the
//! outputs the system gives on the discriminator. To find where a word leads, it is *sifted*:
//! starting at the root, each inner node asks `word · discriminator` and follows the child for
//! the answer. A missing child means the word reaches a new state. For DFA and Moore machines
//! the root discriminator is the empty word (states differ by their own output); a Mealy
//! machine starts with a single leaf.

use crate::automata::{Alphabet, SymbolIdx};
use crate::learn::hypothesis::{LearnedMachine, OutputOrder};
use crate::learn::interner::Interner;
use crate::learn::traits::{Counterexample, Learner, MembershipOracle, OracleError, ShowTable};

const NONE: u32 = u32::MAX;

/// Configuration of [`Kv`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct KvConfig {
    /// Keep refining with the same counterexample until the hypothesis agrees with it (saves
    /// equivalence queries; default `true`).
    pub reuse_counterexample: bool,
}

impl Default for KvConfig {
    fn default() -> Self {
        Self { reuse_counterexample: true }
    }
}

#[derive(Clone, Debug)]
enum Node {
    Leaf { state: u32 },
    Inner { discriminator: Vec<SymbolIdx>, children: Vec<(Key, u32)> },
}

/// The outputs an inner node files a child under, with a fingerprint so that sifting
/// compares one number per child instead of the whole output word.
#[derive(Clone, Debug)]
struct Key {
    fingerprint: u64,
    outputs: Vec<u32>,
}

impl Key {
    fn new(outputs: Vec<u32>) -> Self {
        Self { fingerprint: fingerprint(&outputs), outputs }
    }

    #[inline]
    fn is(&self, fingerprint: u64, outputs: &[u32]) -> bool {
        self.fingerprint == fingerprint && self.outputs == outputs
    }
}

#[inline]
fn fingerprint(outputs: &[u32]) -> u64 {
    outputs
        .iter()
        .fold(outputs.len() as u64, |h, &o| (h.rotate_left(26) ^ o as u64).wrapping_mul(0xf135_7aea_2e62_a9c5))
}

/// The Kearns–Vazirani learner for DFA, Mealy and Moore machines (see the [module docs](self)).
#[derive(Clone, Debug)]
pub struct Kv<H: LearnedMachine> {
    config: KvConfig,
    inputs: Alphabet<H::Input>,
    outputs: Interner<H::Output>,
    nodes: Vec<Node>,
    /// Per tree node, the state output its subtree shares (DFA/Moore; `NONE` for Mealy).
    node_output: Vec<u32>,
    /// Per state: access word and leaf.
    access: Vec<Vec<SymbolIdx>>,
    leaf: Vec<u32>,
    /// Per transition `s * k + i`: the leaf it sifts to (`NONE` while unsifted), that leaf's
    /// state (kept alongside, so building a hypothesis reads no tree nodes) and its output.
    target: Vec<u32>,
    succ: Vec<u32>,
    trans_out: Vec<u32>,
    hypothesis: Option<H>,
    /// Reused by every query: the word asked, the system's answer and its output numbers.
    buf: QueryBuf<H::Output>,
    /// The hypotheses' output alphabet, carried from round to round.
    order: OutputOrder<H::Output>,
}

/// The buffers one query fills (kept between queries so sifting allocates nothing).
#[derive(Clone, Debug)]
struct QueryBuf<O> {
    word: Vec<SymbolIdx>,
    answer: Vec<O>,
    ids: Vec<u32>,
}

impl<O> Default for QueryBuf<O> {
    fn default() -> Self {
        Self { word: Vec::new(), answer: Vec::new(), ids: Vec::new() }
    }
}

/// Asks `prefix · suffix` and leaves the numbers of its outputs in `buf.ids`; for an empty
/// word (DFA/Moore), the number of the initial output. Returns where in `buf.ids` the key
/// starts that a classification node files the answer under: the outputs on `suffix`, or for
/// an empty suffix the output after `prefix`.
fn ask<O: crate::automata::Symbol>(
    oracle: &mut dyn MembershipOracle<Output = O>,
    outputs: &mut Interner<O>,
    buf: &mut QueryBuf<O>,
    prefix: &[SymbolIdx],
    suffix: &[SymbolIdx],
) -> Result<usize, OracleError> {
    buf.ids.clear();
    if prefix.is_empty() && suffix.is_empty() {
        let o = initial_output(oracle)?;
        buf.ids.push(outputs.id(&o));
        return Ok(0);
    }
    buf.word.clear();
    buf.word.extend_from_slice(prefix);
    buf.word.extend_from_slice(suffix);
    buf.answer.clear();
    oracle.answer_flat(&[&buf.word], &mut buf.answer)?;
    check_len(&buf.answer, buf.word.len())?;
    // Only the outputs from the last symbol of `prefix` on are needed; the rest is left 0.
    let from = prefix.len().saturating_sub(1);
    buf.ids.resize(from, 0);
    outputs.ids_into(&buf.answer[from..], &mut buf.ids);
    Ok(if suffix.is_empty() { buf.ids.len() - 1 } else { prefix.len() })
}

impl<H: LearnedMachine> Kv<H> {
    /// A learner over `inputs` (the order fixes the order in which inputs are tried).
    pub fn new(inputs: Alphabet<H::Input>, config: KvConfig) -> Self {
        Self {
            config,
            inputs,
            outputs: Interner::default(),
            nodes: Vec::new(),
            node_output: Vec::new(),
            access: Vec::new(),
            leaf: Vec::new(),
            target: Vec::new(),
            succ: Vec::new(),
            trans_out: Vec::new(),
            hypothesis: None,
            buf: QueryBuf::default(),
            order: OutputOrder::default(),
        }
    }

    /// A readable picture of the classification tree (for teaching output such as
    /// `--show-table`): one line per node, indented by depth.
    pub fn describe(&self) -> String {
        let show = |w: &[SymbolIdx]| {
            if w.is_empty() {
                "ε".to_string()
            } else {
                w.iter().map(|&i| format!("{:?}", self.inputs.symbol(i))).collect::<Vec<_>>().join(" ")
            }
        };
        let mut s = String::new();
        let mut stack = vec![(0u32, 0usize, String::new())];
        while let Some((n, depth, key)) = stack.pop() {
            let indent = "  ".repeat(depth);
            match &self.nodes[n as usize] {
                Node::Leaf { state } => {
                    s.push_str(&format!("{indent}{key}q{state} (access {})\n", show(&self.access[*state as usize])))
                }
                Node::Inner { discriminator, children } => {
                    s.push_str(&format!("{indent}{key}discriminator {}\n", show(discriminator)));
                    for (k, c) in children.iter().rev() {
                        let k: Vec<String> =
                            k.outputs.iter().map(|&o| format!("{:?}", self.outputs.symbol(o))).collect();
                        stack.push((*c, depth + 1, format!("[{}] ", k.join(" "))));
                    }
                }
            }
        }
        s
    }

    fn k(&self) -> usize {
        self.inputs.len()
    }

    fn add_node(&mut self, node: Node, output: u32) -> u32 {
        self.nodes.push(node);
        self.node_output.push(output);
        (self.nodes.len() - 1) as u32
    }

    fn add_state(&mut self, access: Vec<SymbolIdx>, leaf: u32, work: &mut Vec<(u32, u32)>) -> u32 {
        let s = self.access.len() as u32;
        self.access.push(access);
        self.leaf.push(leaf);
        self.target.extend(std::iter::repeat_n(NONE, self.k()));
        self.succ.extend(std::iter::repeat_n(NONE, self.k()));
        self.trans_out.extend(std::iter::repeat_n(NONE, self.k()));
        for i in 0..self.k() as u32 {
            work.push((s * self.k() as u32 + i, 0));
        }
        s
    }

    /// The system's outputs on `suffix` after `prefix` (see [`ask`]), and the output after
    /// the last symbol of `prefix` (`None` for an empty prefix).
    fn suffix_outputs(
        &mut self,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
        prefix: &[SymbolIdx],
        suffix: &[SymbolIdx],
    ) -> Result<(Vec<u32>, Option<u32>), OracleError> {
        let from = ask(oracle, &mut self.outputs, &mut self.buf, prefix, suffix)?;
        let key = self.buf.ids[from..].to_vec();
        let last_of_prefix = prefix.len().checked_sub(1).map(|p| self.buf.ids[p]);
        Ok((key, last_of_prefix))
    }

    /// Sifts every pending transition `(index, from node)` to a leaf; new states found on the
    /// way add their own transitions to the work list.
    fn close(
        &mut self,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
        mut work: Vec<(u32, u32)>,
    ) -> Result<(), OracleError> {
        let k = self.k();
        let mut word = Vec::new();
        // Process in order of discovery (the work list is used as a queue).
        let mut head = 0;
        while head < work.len() {
            let (t, from) = work[head];
            head += 1;
            let (s, i) = (t as usize / k, t as usize % k);
            word.clear();
            word.extend_from_slice(&self.access[s]);
            word.push(SymbolIdx(i as u32));
            let mut n = from;
            while let Node::Inner { discriminator, children } = &self.nodes[n as usize] {
                let from = ask(oracle, &mut self.outputs, &mut self.buf, &word, discriminator)?;
                if self.trans_out[t as usize] == NONE && !H::outputs_on_states() {
                    self.trans_out[t as usize] = self.buf.ids[word.len() - 1];
                }
                let key = &self.buf.ids[from..];
                let f = fingerprint(key);
                if let Some(&(_, c)) = children.iter().find(|(c, _)| c.is(f, key)) {
                    n = c;
                    continue;
                }
                let key = key.to_vec();
                let output = if self.node_output[n as usize] == NONE && H::outputs_on_states() {
                    key[0]
                } else {
                    self.node_output[n as usize]
                };
                let leaf = self.add_node(Node::Leaf { state: self.access.len() as u32 }, output);
                let Node::Inner { children, .. } = &mut self.nodes[n as usize] else { unreachable!() };
                children.push((Key::new(key), leaf));
                let mut tail = Vec::new();
                self.add_state(word.clone(), leaf, &mut tail);
                work.extend(tail);
                n = leaf;
                break;
            }
            self.target[t as usize] = n;
            self.succ[t as usize] = self.state_of_leaf(n);
            if !H::outputs_on_states() && self.trans_out[t as usize] == NONE {
                ask(oracle, &mut self.outputs, &mut self.buf, &word, &[])?;
                self.trans_out[t as usize] = self.buf.ids[word.len() - 1];
            }
        }
        Ok(())
    }

    fn state_of_leaf(&self, leaf: u32) -> u32 {
        match self.nodes[leaf as usize] {
            Node::Leaf { state } => state,
            Node::Inner { .. } => unreachable!("transitions point at leaves once closed"),
        }
    }

    /// DFA/Moore: each transition's output is the output of the state it enters (what
    /// [`Kv::refine_once`] compares counterexamples with). Mealy outputs are asked directly.
    fn sync_outputs(&mut self) {
        if H::outputs_on_states() {
            for (out, &state) in self.trans_out.iter_mut().zip(&self.succ) {
                *out = self.node_output[self.leaf[state as usize] as usize];
            }
        }
    }

    /// Builds the hypothesis from the tree (done once per equivalence query, not per
    /// refinement step).
    fn build(&mut self) {
        self.sync_outputs();
        let state_out: Vec<u32> = if H::outputs_on_states() {
            self.leaf.iter().map(|&l| self.node_output[l as usize]).collect()
        } else {
            Vec::new()
        };
        // The last round's machine goes first: the new one, a little larger, reuses its memory
        // instead of fresh pages.
        self.hypothesis = None;
        let symbols = self.outputs.symbols();
        self.hypothesis =
            Some(H::assemble_numbered(&self.inputs, &self.succ, &mut self.order, symbols, &state_out, &self.trans_out));
    }

    /// The hypothesis states along `word` (`word.len() + 1` of them).
    fn run(&self, word: &[SymbolIdx]) -> Vec<u32> {
        let k = self.k();
        let mut states = vec![0u32];
        for &i in word {
            let s = *states.last().expect("non-empty") as usize;
            states.push(self.succ[s * k + i.index()]);
        }
        states
    }

    /// One Rivest–Schapire step; `false` when the hypothesis already agrees with the word.
    fn refine_once(
        &mut self,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
        input: &[SymbolIdx],
        output: &[u32],
    ) -> Result<bool, OracleError> {
        let k = self.k();
        let states = self.run(input);
        let Some(m) =
            (0..input.len()).find(|&p| self.trans_out[states[p] as usize * k + input[p].index()] != output[p])
        else {
            return Ok(false);
        };
        let w = &input[..=m];
        let h = self.trans_out[states[m] as usize * k + w[m].index()];
        // f(i): the last output of access(q_i) · w[i..]; f(0) is the system's (≠ h), f(m) = h.
        let mut known: Vec<Option<Vec<u32>>> = vec![None; m + 1];
        known[0] = Some(output[..=m].to_vec());
        known[m] = Some(vec![h]);
        let (mut lo, mut hi) = (0usize, m);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            let prefix = self.access[states[mid] as usize].clone();
            let (outs, _) = self.suffix_outputs(oracle, &prefix, &w[mid..])?;
            let hit = *outs.last().expect("non-empty suffix") == h;
            known[mid] = Some(outs);
            if hit {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        // access(q_lo) · w[lo] reaches a new state; w[lo+1..] separates it from q_{lo+1}.
        let v = w[lo + 1..].to_vec();
        let old = states[lo + 1];
        let key_new = known[lo].as_ref().expect("lo is evaluated")[1..].to_vec();
        let key_old = match known[lo + 1].take() {
            Some(o) if o.len() == v.len() => o,
            _ => {
                let prefix = self.access[old as usize].clone();
                self.suffix_outputs(oracle, &prefix, &v)?.0
            }
        };
        let via = states[lo] as usize * k + w[lo].index();
        let mut access = self.access[states[lo] as usize].clone();
        access.push(w[lo]);
        self.split(oracle, old, v, key_old, key_new, access, via)?;
        Ok(true)
    }

    /// Splits the leaf of state `old` by discriminator `v` into `old` (answering `key_old`)
    /// and a new state with access word `access` (answering `key_new`), entered by transition
    /// `via`; then re-sifts the other transitions that led to the old leaf.
    #[allow(clippy::too_many_arguments)]
    fn split(
        &mut self,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
        old: u32,
        v: Vec<SymbolIdx>,
        key_old: Vec<u32>,
        key_new: Vec<u32>,
        access: Vec<SymbolIdx>,
        via: usize,
    ) -> Result<(), OracleError> {
        debug_assert_ne!(key_new, key_old);
        let old_leaf = self.leaf[old as usize];
        let out = self.node_output[old_leaf as usize];
        let leaf_old = self.add_node(Node::Leaf { state: old }, out);
        let new_state = self.access.len() as u32;
        let leaf_new = self.add_node(Node::Leaf { state: new_state }, out);
        self.nodes[old_leaf as usize] = Node::Inner {
            discriminator: v,
            children: vec![(Key::new(key_old), leaf_old), (Key::new(key_new), leaf_new)],
        };
        self.leaf[old as usize] = leaf_old;
        // The transitions into the split leaf are sifted before the new state's own: their
        // words are shorter, so states found on the way get the shorter access words.
        let mut work: Vec<(u32, u32)> = (0..self.target.len() as u32)
            .filter(|&t| self.target[t as usize] == old_leaf && t as usize != via)
            .map(|t| (t, old_leaf))
            .collect();
        self.add_state(access, leaf_new, &mut work);
        self.target[via] = leaf_new;
        self.succ[via] = new_state;
        self.close(oracle, work)
    }
}

fn initial_output<O: crate::automata::Symbol>(oracle: &mut dyn MembershipOracle<Output = O>) -> Result<O, OracleError> {
    oracle.initial_output()?.ok_or(OracleError::NoInitialOutput)
}

fn check_len<O>(answer: &[O], expected: usize) -> Result<(), OracleError> {
    if answer.len() == expected {
        Ok(())
    } else {
        Err(OracleError::AnswerLength { inputs: expected, outputs: answer.len() })
    }
}

impl<H: LearnedMachine> Learner for Kv<H> {
    type Hypothesis = H;
    type Output = H::Output;

    fn name(&self) -> String {
        "kv".into()
    }

    fn inputs(&self) -> &Alphabet<H::Input> {
        &self.inputs
    }

    fn start(&mut self, oracle: &mut dyn MembershipOracle<Output = H::Output>) -> Result<(), OracleError> {
        let mut work = Vec::new();
        if H::outputs_on_states() {
            let o = initial_output(oracle)?;
            let o = self.outputs.id(&o);
            self.add_node(Node::Inner { discriminator: Vec::new(), children: vec![(Key::new(vec![o]), 1)] }, NONE);
            let leaf = self.add_node(Node::Leaf { state: 0 }, o);
            self.add_state(Vec::new(), leaf, &mut work);
        } else {
            let leaf = self.add_node(Node::Leaf { state: 0 }, NONE);
            self.add_state(Vec::new(), leaf, &mut work);
        }
        self.close(oracle, work)?;
        self.build();
        Ok(())
    }

    fn refine(
        &mut self,
        counterexample: &Counterexample<H::Output>,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<bool, OracleError> {
        check_len(&counterexample.output, counterexample.input.len())?;
        let mut output = Vec::new();
        self.outputs.ids_into(&counterexample.output, &mut output);
        let mut changed = false;
        while self.refine_once(oracle, &counterexample.input, &output)? {
            changed = true;
            self.sync_outputs();
            if !self.config.reuse_counterexample {
                break;
            }
        }
        if changed {
            self.build();
        }
        Ok(changed)
    }

    fn hypothesis(&self) -> Option<&H> {
        self.hypothesis.as_ref()
    }
}

impl<H: LearnedMachine> ShowTable for Kv<H> {
    fn show_table(&self) -> String {
        self.describe()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{DetMachine, Dfa, Mealy, Moore};
    use crate::learn::testkit::{
        learn_exactly, random_dfa, random_mealy, random_moore, shortest_difference, MachineAnswers,
    };

    #[test]
    fn learns_random_machines_of_every_kind() {
        for seed in 0..30u64 {
            let (n, k) = (2 + seed as usize * 2, 2 + seed as usize % 4);
            for reuse in [true, false] {
                let config = KvConfig { reuse_counterexample: reuse };
                let mealy = random_mealy(n, k, 2 + seed as usize % 3, seed);
                let (h, _) = learn_exactly(&mealy, Kv::<Mealy<u32, u32>>::new(mealy.inputs().clone(), config));
                assert!(shortest_difference(&h, &mealy).is_none());
                assert!(h.num_states() <= mealy.num_states());
                let moore = random_moore(n, k, 3, seed);
                let (h, _) = learn_exactly(&moore, Kv::<Moore<u32, u32>>::new(moore.inputs().clone(), config));
                assert!(shortest_difference(&h, &moore).is_none());
                let dfa = random_dfa(n, k, seed);
                let (h, _) = learn_exactly(&dfa, Kv::<Dfa<u32>>::new(dfa.inputs().clone(), config));
                assert!(shortest_difference(&h, &dfa).is_none());
            }
        }
    }

    #[test]
    fn each_counterexample_step_adds_one_state() {
        let target = random_mealy(12, 3, 2, 5);
        let mut learner = Kv::<Mealy<u32, u32>>::new(target.inputs().clone(), KvConfig { reuse_counterexample: false });
        let mut oracle = MachineAnswers::new(&target);
        learner.start(&mut oracle).unwrap();
        while let Some(cex) = shortest_difference(learner.hypothesis().expect("started"), &target) {
            let before = learner.hypothesis().expect("started").num_states();
            assert!(learner.refine(&cex, &mut oracle).unwrap());
            assert!(learner.hypothesis().expect("started").num_states() > before);
        }
        assert!(learner.describe().contains("discriminator"));
    }
}
