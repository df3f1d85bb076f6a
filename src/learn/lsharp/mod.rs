//! L#: active learning by apartness (Vaandrager, Garhewal, Rot, Wißmann, "A New Approach for
//! Active Automata Learning Based on Apartness", TACAS 2022).
//!
//! Use [`LSharp`] to learn a [`Mealy`](crate::automata::Mealy) machine (or, through the output
//! convention of [`crate::learn`], a [`Moore`](crate::automata::Moore) machine or
//! [`Dfa`](crate::automata::Dfa)) from a [`MembershipOracle`]. It usually needs fewer queries
//! than L* or Kearns–Vazirani, because it never asks a query whose answer it already knows and
//! it picks its queries to tell states apart.
//!
//! The learner keeps every answer in an observation tree. Two tree nodes are *apart*
//! when some word defined below both gives different outputs: then they are different states.
//! The *basis* is a set of pairwise apart nodes (the hypothesis states); the *frontier* are the
//! basis nodes' children outside the basis, each with its *candidates* (the basis nodes it is
//! not yet apart from). The rules, applied until none does, in this order of priority:
//! - **extension**: a basis node without a child on some input gets one (a query);
//! - **separation**: a frontier node with two or more candidates is queried with a separating
//!   word ([`SeparationRule::SeparatingSequence`]) or an adaptive distinguishing sequence
//!   ([`SeparationRule::Ads`]) until it is apart from all but one;
//! - **promotion**: a frontier node apart from every basis node joins the basis;
//! - **equivalence**: with every frontier node identified, the hypothesis is built, checked
//!   against the whole tree, and handed to the equivalence oracle.
//!
//! Counterexamples are processed by binary search on the tree (the paper's `ProcCounterEx`).
//! Apartness is kept up to date incrementally: a new answer is only compared along its own
//! path, so no word is ever hashed on the hot path.

mod ads;
pub(crate) mod tree;

use std::collections::VecDeque;

use crate::automata::{Alphabet, Symbol, SymbolIdx};
use crate::learn::hypothesis::LearnedMachine;
use crate::learn::traits::{Counterexample, Learner, MembershipOracle, OracleError, ShowTable};
use tree::{ObservationTree, NONE};

/// How L# tells a frontier node apart from its candidates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SeparationRule {
    /// Query the node with a shortest witness that separates two of its candidates.
    SeparatingSequence,
    /// Run an adaptive distinguishing sequence over all its candidates, computed from the
    /// tree, in one adaptive query (with exactly two candidates, a shortest witness, which is
    /// what an ADS of two states comes to).
    #[default]
    Ads,
}

/// What L# appends when it extends a basis node with a new input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ExtensionRule {
    /// Only the new input.
    Plain,
    /// The new input, then a witness separating the basis node from another basis node.
    SeparatingSequence,
    /// The new input, then an adaptive distinguishing sequence over the whole basis.
    #[default]
    Ads,
}

/// Configuration of [`LSharp`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct LSharpConfig {
    /// The separation rule (default: ADS).
    pub separation: SeparationRule,
    /// The extension rule (default: ADS).
    pub extension: ExtensionRule,
}

const FRONTIER: u32 = 1 << 31;

/// How an adaptive query picks its inputs (see [`ads`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scoring {
    /// The input that splits the tracked candidates most, step by step.
    Greedy,
    /// The input whose whole subtree scores best (Vaandrager et al.'s construction).
    Full,
    /// Among the inputs that split most at once, the one whose subtree scores best.
    SplitFirst,
}

/// A set of basis indices as a bitset: O(1) membership, which the incremental apartness
/// update asks for every related frontier node.
#[derive(Clone, Debug, Default)]
struct CandidateSet {
    bits: Vec<u64>,
    len: u32,
}

impl CandidateSet {
    #[inline]
    fn contains(&self, b: u32) -> bool {
        self.bits.get(b as usize / 64).is_some_and(|w| w >> (b % 64) & 1 == 1)
    }
    fn insert(&mut self, b: u32) {
        let w = b as usize / 64;
        if self.bits.len() <= w {
            self.bits.resize(w + 1, 0);
        }
        if self.bits[w] >> (b % 64) & 1 == 0 {
            self.bits[w] |= 1 << (b % 64);
            self.len += 1;
        }
    }
    fn remove(&mut self, b: u32) {
        if self.contains(b) {
            self.bits[b as usize / 64] &= !(1 << (b % 64));
            self.len -= 1;
        }
    }
    #[inline]
    fn len(&self) -> usize {
        self.len as usize
    }
    #[inline]
    fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The members in increasing order.
    fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        self.bits.iter().enumerate().flat_map(|(w, &bits)| {
            let mut rest = bits;
            std::iter::from_fn(move || {
                (rest != 0).then(|| {
                    let t = rest.trailing_zeros();
                    rest &= rest - 1;
                    w as u32 * 64 + t
                })
            })
        })
    }
}

#[derive(Clone, Debug)]
struct FrontierNode {
    node: u32,
    /// Basis indices this node is not apart from.
    candidates: CandidateSet,
    alive: bool,
}

/// The L# learner for DFA, Mealy and Moore machines (see the [module docs](self)).
///
/// # Example
/// ```
/// use enap::automata::{DetMachine, Mealy, MealyBuilder, SymbolIdx};
/// use enap::learn::{Counterexample, Learner, MembershipOracle, OracleError};
/// use enap::learn::lsharp::{LSharp, LSharpConfig};
///
/// // A toy oracle over a known machine.
/// struct Answer(Mealy);
/// impl MembershipOracle for Answer {
///     type Output = String;
///     fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<String>>, OracleError> {
///         let m = &self.0;
///         Ok(words.iter().map(|w| {
///             m.run_indices(w).unwrap().into_iter().map(|o| m.outputs().symbol(o).clone()).collect()
///         }).collect())
///     }
///     fn initial_output(&mut self) -> Result<Option<String>, OracleError> { Ok(None) }
/// }
/// let mut b = MealyBuilder::new();
/// b.add_transition("s0", "a", "0", "s1").unwrap();
/// b.add_transition("s1", "a", "1", "s0").unwrap();
/// let target: Mealy = b.build("s0").unwrap();
/// let mut oracle = Answer(target.clone());
/// let mut learner: LSharp<Mealy> = LSharp::new(target.inputs().clone(), LSharpConfig::default());
/// learner.start(&mut oracle).unwrap();
/// assert_eq!(learner.hypothesis().unwrap().num_states(), 1); // it has only seen `a / 0`
/// // `a a` gives `0 1`, which one state cannot do.
/// let cex = Counterexample { input: vec![SymbolIdx(0), SymbolIdx(0)], output: vec!["0".into(), "1".into()] };
/// assert!(learner.refine(&cex, &mut oracle).unwrap());
/// assert_eq!(learner.hypothesis().unwrap().num_states(), 2);
/// ```
#[derive(Clone, Debug)]
pub struct LSharp<H: LearnedMachine> {
    config: LSharpConfig,
    inputs: Alphabet<H::Input>,
    outputs: Alphabet<H::Output>,
    tree: ObservationTree,
    /// Basis index -> tree node.
    basis: Vec<u32>,
    /// Tree node -> basis index, or `FRONTIER | slot`, or `NONE`.
    role: Vec<u32>,
    frontier: Vec<FrontierNode>,
    /// Basis index -> frontier slots that (may) have it as a candidate.
    candidate_of: Vec<Vec<u32>>,
    to_promote: VecDeque<u32>,
    to_extend: VecDeque<(u32, u32)>,
    unidentified: VecDeque<u32>,
    hyp_succ: Vec<u32>,
    hyp_out: Vec<u32>,
    hypothesis: Option<H>,
    stack: Vec<(u32, u32)>,
    rounds: usize,
    /// What the scored ADS can reuse from earlier queries.
    ads_cache: ads::AdsCache,
}

impl<H: LearnedMachine> LSharp<H> {
    /// A learner over `inputs` (the order fixes the order in which inputs are tried).
    pub fn new(inputs: Alphabet<H::Input>, config: LSharpConfig) -> Self {
        let k = inputs.len();
        Self {
            config,
            inputs,
            outputs: Alphabet::default(),
            tree: ObservationTree::new(k, NONE, H::outputs_on_states()),
            basis: Vec::new(),
            role: Vec::new(),
            frontier: Vec::new(),
            candidate_of: Vec::new(),
            to_promote: VecDeque::new(),
            to_extend: VecDeque::new(),
            unidentified: VecDeque::new(),
            hyp_succ: Vec::new(),
            hyp_out: Vec::new(),
            hypothesis: None,
            stack: Vec::new(),
            rounds: 0,
            ads_cache: ads::AdsCache::default(),
        }
    }

    /// Number of nodes in the observation tree.
    pub fn tree_size(&self) -> usize {
        self.tree.len()
    }

    /// Number of hypotheses built so far.
    pub fn hypotheses_built(&self) -> usize {
        self.rounds
    }

    /// A readable summary of the basis and frontier (for teaching output such as
    /// `--show-table`): one line per basis state and per frontier node with its candidates.
    pub fn describe(&self) -> String {
        let word = |n: u32| {
            let w = self.tree.access(n);
            if w.is_empty() {
                "ε".to_string()
            } else {
                w.iter().map(|&i| format!("{:?}", self.inputs.symbol(i))).collect::<Vec<_>>().join(" ")
            }
        };
        let mut s = format!("observation tree: {} nodes\n", self.tree.len());
        for (b, &n) in self.basis.iter().enumerate() {
            s.push_str(&format!("basis q{b}: {}\n", word(n)));
        }
        for f in self.frontier.iter().filter(|f| f.alive) {
            let c: Vec<String> = f.candidates.iter().map(|c| format!("q{c}")).collect();
            s.push_str(&format!("frontier {}: candidates {{{}}}\n", word(f.node), c.join(", ")));
        }
        s
    }

    fn k(&self) -> usize {
        self.inputs.len()
    }

    #[inline]
    fn basis_index(&self, node: u32) -> Option<u32> {
        let r = self.role[node as usize];
        (r != NONE && r & FRONTIER == 0).then_some(r)
    }

    #[inline]
    fn frontier_slot(&self, node: u32) -> Option<u32> {
        let r = self.role[node as usize];
        (r != NONE && r & FRONTIER != 0).then_some(r & !FRONTIER)
    }

    /// Asks `word` unless the tree already holds it.
    fn query(
        &mut self,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
        word: &[SymbolIdx],
    ) -> Result<(), OracleError> {
        if self.tree.walk(0, word) != NONE {
            return Ok(());
        }
        let answer = oracle.answer_one(word)?;
        self.observe(word, &answer)
    }

    /// Adds an answer to the tree and updates apartness along its path.
    fn observe(&mut self, word: &[SymbolIdx], answer: &[H::Output]) -> Result<(), OracleError> {
        if answer.len() != word.len() {
            return Err(OracleError::AnswerLength { inputs: word.len(), outputs: answer.len() });
        }
        let outs = intern(&mut self.outputs, answer);
        let first_new = match self.tree.insert(word, &outs) {
            Ok(p) => p,
            Err(c) => {
                let mut first: Vec<String> =
                    self.tree.outputs_along(&word[..c.position]).iter().map(|&o| self.show_output(o)).collect();
                first.push(self.show_output(c.known));
                return Err(OracleError::NonDeterministic {
                    input: word[..=c.position].iter().map(|&i| format!("{:?}", self.inputs.symbol(i))).collect(),
                    first,
                    second: answer[..=c.position].iter().map(|o| format!("{o:?}")).collect(),
                });
            }
        };
        self.role.resize(self.tree.len(), NONE);
        if first_new < word.len() {
            self.update_apartness(word, first_new);
        }
        Ok(())
    }

    fn show_output(&self, o: u32) -> String {
        format!("{:?}", self.outputs.symbol(SymbolIdx(o)))
    }

    /// Compares the new edges `word[first_new..]` with the nodes related to each basis or
    /// frontier node on the path.
    fn update_apartness(&mut self, word: &[SymbolIdx], first_new: usize) {
        // The nodes along the whole word (it is in the tree now).
        let mut path = Vec::with_capacity(word.len() + 1);
        let mut n = 0u32;
        path.push(n);
        for &i in word {
            n = self.tree.child(n, i.index());
            path.push(n);
        }
        for d in 0..=first_new {
            let a = path[d];
            if let Some(b) = self.basis_index(a) {
                let mut slots = std::mem::take(&mut self.candidate_of[b as usize]);
                slots.retain(|&slot| {
                    let f = &self.frontier[slot as usize];
                    if !f.alive || !f.candidates.contains(b) {
                        return false;
                    }
                    if self.differs_along(&path, f.node, word, d, first_new) {
                        self.drop_candidate(slot, b);
                        return false;
                    }
                    true
                });
                self.candidate_of[b as usize] = slots;
            } else if let Some(slot) = self.frontier_slot(a) {
                let cands: Vec<u32> = self.frontier[slot as usize].candidates.iter().collect();
                for b in cands {
                    if self.differs_along(&path, self.basis[b as usize], word, d, first_new) {
                        self.drop_candidate(slot, b);
                    }
                }
            }
        }
        // A new child of a basis node is a new frontier node.
        let last = path[first_new];
        if self.basis_index(last).is_some() {
            let child = self.tree.child(last, word[first_new].index());
            self.add_frontier(child);
        }
    }

    /// Whether `other`, followed along `word[depth..]`, shows an output different from the path
    /// (`path[j]` is the node reached by `word[..j]`) on one of the new edges (`j >= first_new`).
    #[inline]
    fn differs_along(&self, path: &[u32], other: u32, word: &[SymbolIdx], depth: usize, first_new: usize) -> bool {
        let mut y = other;
        for j in depth..word.len() {
            let i = word[j].index();
            let c = self.tree.child(y, i);
            if c == NONE {
                return false;
            }
            if j >= first_new && self.tree.output(y, i) != self.tree.output(path[j], i) {
                return true;
            }
            y = c;
        }
        false
    }

    fn drop_candidate(&mut self, slot: u32, b: u32) {
        let f = &mut self.frontier[slot as usize];
        f.candidates.remove(b);
        if f.candidates.is_empty() {
            self.to_promote.push_back(slot);
        }
    }

    fn add_frontier(&mut self, node: u32) {
        let slot = self.frontier.len() as u32;
        let mut candidates = CandidateSet::default();
        for (b, &bn) in self.basis.iter().enumerate() {
            if !self.tree.apart(node, bn, &mut self.stack) {
                candidates.insert(b as u32);
                self.candidate_of[b].push(slot);
            }
        }
        if candidates.is_empty() {
            self.to_promote.push_back(slot);
        } else if candidates.len() >= 2 {
            self.unidentified.push_back(slot);
        }
        self.role[node as usize] = FRONTIER | slot;
        self.frontier.push(FrontierNode { node, candidates, alive: true });
    }

    fn promote(&mut self, slot: u32) {
        let node = self.frontier[slot as usize].node;
        self.frontier[slot as usize].alive = false;
        let b = self.basis.len() as u32;
        self.basis.push(node);
        self.candidate_of.push(Vec::new());
        self.role[node as usize] = b;
        for g in 0..self.frontier.len() {
            let f = &self.frontier[g];
            if !f.alive || self.tree.apart(f.node, node, &mut self.stack) {
                continue;
            }
            let f = &mut self.frontier[g];
            f.candidates.insert(b);
            if f.candidates.len() == 2 {
                self.unidentified.push_back(g as u32);
            }
            self.candidate_of[b as usize].push(g as u32);
        }
        for i in 0..self.k() {
            let c = self.tree.child(node, i);
            if c == NONE {
                self.to_extend.push_back((b, i as u32));
            } else {
                self.add_frontier(c);
            }
        }
    }

    fn extend(
        &mut self,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
        b: u32,
        input: u32,
    ) -> Result<(), OracleError> {
        let node = self.basis[b as usize];
        let mut word = self.tree.access(node);
        word.push(SymbolIdx(input));
        match self.config.extension {
            ExtensionRule::Plain => self.query(oracle, &word),
            ExtensionRule::SeparatingSequence => {
                if let Some(other) = (0..self.basis.len() as u32).find(|&c| c != b) {
                    let w = self.tree.witness(node, self.basis[other as usize]).expect("basis nodes are apart");
                    word.extend(w);
                }
                self.query(oracle, &word)
            }
            ExtensionRule::Ads => {
                let all: Vec<u32> = (0..self.basis.len() as u32).collect();
                let scoring = if all.len() <= ads::SCORED_MAX_BLOCK { Scoring::SplitFirst } else { Scoring::Greedy };
                self.adaptive_query(oracle, &word, &all, scoring)
            }
        }
    }

    fn separate(
        &mut self,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
        slot: u32,
    ) -> Result<(), OracleError> {
        let f = &self.frontier[slot as usize];
        let node = f.node;
        let word = self.tree.access(node);
        match self.config.separation {
            SeparationRule::SeparatingSequence => {
                let (b1, b2) = {
                    let mut two = f.candidates.iter();
                    (two.next().expect("two candidates"), two.next().expect("two candidates"))
                };
                let (b1, b2) = (self.basis[b1 as usize], self.basis[b2 as usize]);
                let mut w = word;
                w.extend(self.tree.witness(b1, b2).expect("basis nodes are apart"));
                self.query(oracle, &w)
            }
            SeparationRule::Ads => {
                let cands: Vec<u32> = f.candidates.iter().collect();
                if let [b1, b2] = cands[..] {
                    // Two candidates: a shortest witness is the best an ADS can do.
                    let mut w = word;
                    w.extend(
                        self.tree
                            .witness(self.basis[b1 as usize], self.basis[b2 as usize])
                            .expect("basis nodes are apart"),
                    );
                    return self.query(oracle, &w);
                }
                let scoring = if cands.len() <= ads::SCORED_MAX_BLOCK { Scoring::Full } else { Scoring::Greedy };
                self.adaptive_query(oracle, &word, &cands, scoring)
            }
        }
    }

    /// Runs `prefix`, then an adaptive distinguishing sequence over the basis states `cands`.
    fn adaptive_query(
        &mut self,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
        prefix: &[SymbolIdx],
        cands: &[u32],
        scoring: Scoring,
    ) -> Result<(), OracleError> {
        let (word, answer) = match scoring {
            Scoring::Greedy => {
                let start: Vec<(u32, u32)> = cands.iter().map(|&b| (b, self.basis[b as usize])).collect();
                let mut ads = ads::AdaptiveRun::new(&self.tree, &self.outputs, start, prefix.len());
                oracle.answer_adaptive(prefix, &mut |outs: &[H::Output]| ads.next_input(outs))?
            }
            Scoring::Full | Scoring::SplitFirst => {
                let block: Vec<u32> = cands.iter().map(|&b| self.basis[b as usize]).collect();
                let split_first = scoring == Scoring::SplitFirst;
                let mut ads = ads::ScoredRun::new(
                    &self.tree,
                    &self.outputs,
                    block,
                    prefix.len(),
                    split_first,
                    &mut self.ads_cache,
                );
                oracle.answer_adaptive(prefix, &mut |outs: &[H::Output]| ads.next_input(outs))?
            }
        };
        if word.is_empty() {
            return Ok(());
        }
        self.observe(&word, &answer)
    }

    /// Applies promotion, extension and separation until every frontier node is identified,
    /// then builds a hypothesis consistent with the whole tree.
    fn saturate(&mut self, oracle: &mut dyn MembershipOracle<Output = H::Output>) -> Result<(), OracleError> {
        // Extension and separation before promotion (the order of AALpy's loop): a frontier node
        // apart from the whole basis waits until every other node is identified, so the
        // separating queries are chosen against the basis they will be checked against, and the
        // new basis state then joins the candidates of the nodes it is not apart from.
        loop {
            if let Some((b, i)) = self.to_extend.pop_front() {
                if self.tree.child(self.basis[b as usize], i as usize) == NONE {
                    self.extend(oracle, b, i)?;
                }
                continue;
            }
            if let Some(&slot) = self.unidentified.front() {
                let f = &self.frontier[slot as usize];
                if f.alive && f.candidates.len() >= 2 {
                    self.separate(oracle, slot)?;
                } else {
                    self.unidentified.pop_front();
                }
                continue;
            }
            if let Some(slot) = self.to_promote.pop_front() {
                let f = &self.frontier[slot as usize];
                if f.alive && f.candidates.is_empty() {
                    self.promote(slot);
                }
                continue;
            }
            self.build_hypothesis();
            match self.find_conflict() {
                Some(word) => self.process_conflict(oracle, word)?,
                None => break,
            }
        }
        self.rounds += 1;
        let symbol = |o: u32| self.outputs.symbol(SymbolIdx(o)).clone();
        let (state_out, trans_out): (Vec<H::Output>, Vec<H::Output>) = if H::outputs_on_states() {
            (self.basis.iter().map(|&n| symbol(self.tree.own_output(n))).collect(), Vec::new())
        } else {
            (Vec::new(), self.hyp_out.iter().map(|&o| symbol(o)).collect())
        };
        self.hypothesis = Some(H::assemble(&self.inputs, &self.hyp_succ, &state_out, &trans_out));
        Ok(())
    }

    fn build_hypothesis(&mut self) {
        let k = self.k();
        self.hyp_succ.clear();
        self.hyp_out.clear();
        for &node in &self.basis {
            for i in 0..k {
                let c = self.tree.child(node, i);
                let target = match self.basis_index(c) {
                    Some(b) => b,
                    None => {
                        let slot = self.frontier_slot(c).expect("children of basis nodes are basis or frontier");
                        self.frontier[slot as usize].candidates.iter().next().expect("identified")
                    }
                };
                self.hyp_succ.push(target);
                self.hyp_out.push(self.tree.output(node, i));
            }
        }
    }

    /// A shortest word of the tree on which the hypothesis gives a different output at the end.
    fn find_conflict(&self) -> Option<Vec<SymbolIdx>> {
        let k = self.k();
        let mut queue = vec![(0u32, 0u32)];
        let mut head = 0;
        while head < queue.len() {
            let (x, q) = queue[head];
            head += 1;
            for i in 0..k {
                let c = self.tree.child(x, i);
                if c == NONE {
                    continue;
                }
                let e = q as usize * k + i;
                if self.tree.output(x, i) != self.hyp_out[e] {
                    let mut w = self.tree.access(x);
                    w.push(SymbolIdx(i as u32));
                    return Some(w);
                }
                queue.push((c, self.hyp_succ[e]));
            }
        }
        None
    }

    fn hyp_state(&self, word: &[SymbolIdx]) -> u32 {
        let k = self.k();
        word.iter().fold(0u32, |q, &i| self.hyp_succ[q as usize * k + i.index()])
    }

    /// `word` is in the tree and the hypothesis disagrees with it on its last output: find, by
    /// binary search on the tree, a frontier node apart from its hypothesis state.
    fn process_conflict(
        &mut self,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
        mut word: Vec<SymbolIdx>,
    ) -> Result<(), OracleError> {
        word.pop();
        loop {
            let r = self.tree.walk(0, &word);
            if self.role[r as usize] != NONE {
                return Ok(());
            }
            let q = self.basis[self.hyp_state(&word) as usize];
            // The prefix of `word` that reaches the frontier.
            let mut rho = 0;
            let mut n = 0u32;
            while self.basis_index(n).is_some() {
                n = self.tree.child(n, word[rho].index());
                rho += 1;
            }
            let h = (rho + word.len()) / 2;
            let (sigma1, sigma2) = word.split_at(h);
            let q1 = self.basis[self.hyp_state(sigma1) as usize];
            let r1 = self.tree.walk(0, sigma1);
            if self.tree.apart(r1, q1, &mut self.stack) {
                word.truncate(h);
                continue;
            }
            let eta = self.tree.witness(r, q).expect("the invariant keeps the node apart from its state");
            let mut probe = self.tree.access(q1);
            probe.extend_from_slice(sigma2);
            let next = probe.clone();
            probe.extend(eta);
            self.query(oracle, &probe)?;
            if self.tree.apart(r1, q1, &mut self.stack) {
                word.truncate(h);
            } else {
                word = next;
            }
        }
    }
}

impl<H: LearnedMachine> Learner for LSharp<H> {
    type Hypothesis = H;
    type Output = H::Output;

    fn name(&self) -> String {
        "lsharp".into()
    }

    fn inputs(&self) -> &Alphabet<H::Input> {
        &self.inputs
    }

    fn start(&mut self, oracle: &mut dyn MembershipOracle<Output = H::Output>) -> Result<(), OracleError> {
        let root_output = if H::outputs_on_states() {
            let o = oracle.initial_output()?.ok_or(OracleError::NoInitialOutput)?;
            intern(&mut self.outputs, std::slice::from_ref(&o))[0]
        } else {
            NONE
        };
        self.tree = ObservationTree::new(self.k(), root_output, H::outputs_on_states());
        self.ads_cache.clear();
        self.role = vec![0];
        self.basis = vec![0];
        self.candidate_of = vec![Vec::new()];
        self.to_extend = (0..self.k() as u32).map(|i| (0, i)).collect();
        self.saturate(oracle)
    }

    fn refine(
        &mut self,
        counterexample: &Counterexample<H::Output>,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<bool, OracleError> {
        let word = &counterexample.input;
        self.observe(word, &counterexample.output)?;
        let outs = self.tree.outputs_along(word);
        let k = self.k();
        let mut q = 0usize;
        let mut mismatch = None;
        for (pos, &i) in word.iter().enumerate() {
            let e = q * k + i.index();
            if self.hyp_out[e] != outs[pos] {
                mismatch = Some(pos);
                break;
            }
            q = self.hyp_succ[e] as usize;
        }
        let Some(pos) = mismatch else { return Ok(false) };
        self.process_conflict(oracle, word[..=pos].to_vec())?;
        self.saturate(oracle)?;
        Ok(true)
    }

    fn hypothesis(&self) -> Option<&H> {
        self.hypothesis.as_ref()
    }
}

impl<H: LearnedMachine> ShowTable for LSharp<H> {
    fn show_table(&self) -> String {
        self.describe()
    }
}

/// Interns a system's outputs, turning an answer into output indices.
pub(crate) fn intern<O: Symbol>(outputs: &mut Alphabet<O>, answer: &[O]) -> Vec<u32> {
    answer.iter().map(|o| outputs.index_of(o).unwrap_or_else(|| outputs.insert(o.clone())).0).collect()
}

#[cfg(test)]
mod tests;
