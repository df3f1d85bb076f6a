//! Passive state merging: Alergia (Markov chains) and IOAlergia (stochastic Mealy machines).
//!
//! Use this module when all you have is recorded traces of discrete symbols and you want a
//! probabilistic model of them without an oracle: as a baseline beside the ENAP extended L*
//! (`crate::learn::extended`), or to learn an MDP / stochastic Mealy machine of a system from
//! logs.
//!
//! - [`io_alergia`]: traces of (input, output) pairs → a stochastic Mealy machine, a [`Pmm`]
//!   whose every (state, input, output) has exactly one next state (Mao et al., "Learning
//!   deterministic probabilistic automata from a model checking perspective", Machine Learning
//!   2016). Inputs are chosen by the environment and are not modelled; outputs are.
//! - [`alergia`]: traces of observed symbols → a deterministic probabilistic automaton over the
//!   symbols (Carrasco & Oncina, "Learning stochastic regular grammars by means of a state
//!   merging method", ICGI 1994). It is returned in the form the ENAP PMMs use: the observed
//!   symbol is the *input*, each (state, symbol) has one successor with probability 1, and how
//!   often each symbol was seen in a state is in the edge's [`EdgeStats::count`]. With
//!   [`alergia_markov_chain`] you get the same model as a Markov chain instead (one input, the
//!   symbols as outputs, `prob` = P(symbol | state)).
//!
//! The algorithm (both variants): build the frequency prefix tree acceptor (FPTA: one node per
//! distinct trace prefix, counting how many traces take each edge and how many end in each
//! node), then red/blue merging: the root is red; repeatedly take the smallest blue node (a
//! child of a red node, in length-lexicographic order of its prefix), merge it into the first
//! red node it is compatible with, or make it red when there is none. Two nodes are compatible
//! when their local distributions pass the [`CompatibilityTest`] (per input, the distribution
//! over outputs; optionally the end-of-trace frequency) and, recursively, so do the successors
//! they share. Merging redirects the blue node's incoming edge to the red node and folds the
//! blue subtree into it. Every order is sorted, so the result depends only on the traces and
//! the alphabets' index order, never on hashing.
//!
//! # Example
//! ```
//! use enap::automata::{Alphabet, SymbolIdx};
//! use enap::learn::alergia::{alergia, AlergiaConfig};
//! // Observed symbols of episodes "a, then k b's, then c", k with frequency 2^-(k+1) (the
//! // Hoeffding test needs a few hundred episodes to tell states apart; with four, everything
//! // would merge into one state).
//! let symbols = Alphabet::new(["a", "b", "c"]);
//! let (a, b, c) = (SymbolIdx(0), SymbolIdx(1), SymbolIdx(2));
//! let mut traces = Vec::new();
//! for k in 0..8 {
//!     let episode: Vec<SymbolIdx> = [a].into_iter().chain(vec![b; k]).chain([c]).collect();
//!     traces.extend(std::iter::repeat(episode).take(1 << (7 - k)));
//! }
//! let learned = alergia(&symbols, &traces, &AlergiaConfig::default()).unwrap();
//! // start --a--> phase (self-loop b) --c--> done
//! assert_eq!(learned.model.num_states(), 3);
//! ```

use crate::special::ln_gamma;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::fmt;

use crate::automata::{
    Alphabet, EdgeStats, ModelError, Pmm, PmmBranch, PmmState, Provenance, StateId, Symbol, SymbolIdx,
};

/// Decides whether two empirical distributions over the same outcomes may come from the same
/// distribution.
///
/// `a[k]` and `b[k]` count outcome `k` in two samples (their sums are the sample sizes). Return
/// `true` ("compatible") unless the samples are significantly different. An empty sample is
/// compatible with anything.
pub trait CompatibilityTest {
    /// Whether the two samples are compatible.
    fn compatible(&self, a: &[u64], b: &[u64]) -> bool;
    /// A short name for reports (`hoeffding`, `chi2`).
    fn name(&self) -> &'static str;
}

/// The Hoeffding-bound test of Alergia: outcome `k` differs when
/// `|a_k/n_a - b_k/n_b| > sqrt(ln(2/eps) / 2) * (1/sqrt(n_a) + 1/sqrt(n_b))`.
///
/// Smaller `eps` makes the bound wider: more merges, smaller models.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hoeffding {
    /// The confidence parameter, in (0, 2].
    pub eps: f64,
}

impl CompatibilityTest for Hoeffding {
    fn compatible(&self, a: &[u64], b: &[u64]) -> bool {
        let (na, nb) = (a.iter().sum::<u64>(), b.iter().sum::<u64>());
        if na == 0 || nb == 0 {
            return true;
        }
        let (na, nb) = (na as f64, nb as f64);
        let bound = (0.5 * (2.0 / self.eps).ln()).sqrt() * (1.0 / na.sqrt() + 1.0 / nb.sqrt());
        a.iter().zip(b).all(|(&x, &y)| (x as f64 / na - y as f64 / nb).abs() <= bound)
    }
    fn name(&self) -> &'static str {
        "hoeffding"
    }
}

/// Pearson's chi-squared test of homogeneity at significance level `alpha`: the samples are
/// compatible unless the p-value is below `alpha`. Outcomes seen in neither sample are ignored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChiSquared {
    /// Significance level, in (0, 1).
    pub alpha: f64,
}

impl CompatibilityTest for ChiSquared {
    fn compatible(&self, a: &[u64], b: &[u64]) -> bool {
        let (na, nb) = (a.iter().sum::<u64>() as f64, b.iter().sum::<u64>() as f64);
        if na == 0.0 || nb == 0.0 {
            return true;
        }
        let n = na + nb;
        let mut stat = 0.0;
        let mut cells = 0usize;
        for (&x, &y) in a.iter().zip(b) {
            let col = (x + y) as f64;
            if col == 0.0 {
                continue;
            }
            cells += 1;
            let (ea, eb) = (na * col / n, nb * col / n);
            stat += (x as f64 - ea).powi(2) / ea + (y as f64 - eb).powi(2) / eb;
        }
        if cells < 2 {
            return true;
        }
        chi2_survival(stat, (cells - 1) as f64) >= self.alpha
    }
    fn name(&self) -> &'static str {
        "chi2"
    }
}

/// P(X > x) for X ~ chi-squared with `k` degrees of freedom: the regularised upper incomplete
/// gamma function Q(k/2, x/2), by its series below s + 1 and its continued fraction above.
fn chi2_survival(x: f64, k: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let (s, z) = (k / 2.0, x / 2.0);
    let log_prefactor = s * z.ln() - z - ln_gamma(s);
    if z < s + 1.0 {
        // P(s, z) = z^s e^-z / Γ(s+1) * Σ z^n / ((s+1)...(s+n))
        let (mut term, mut sum, mut denom) = (1.0 / s, 1.0 / s, s);
        for _ in 0..500 {
            denom += 1.0;
            term *= z / denom;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        (1.0 - sum * log_prefactor.exp()).clamp(0.0, 1.0)
    } else {
        // Lentz's method for the continued fraction of Q(s, z).
        let tiny = 1e-300;
        let mut b = z + 1.0 - s;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..500 {
            let an = -(i as f64) * (i as f64 - s);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (log_prefactor.exp() * h).clamp(0.0, 1.0)
    }
}

/// Which compatibility test [`AlergiaConfig`] builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TestKind {
    /// [`Hoeffding`] with `eps` (Alergia's own test).
    #[default]
    Hoeffding,
    /// [`ChiSquared`] with `alpha = eps`.
    ChiSquared,
}

impl TestKind {
    /// The command-line name (`hoeffding`, `chi2`).
    pub fn name(self) -> &'static str {
        match self {
            TestKind::Hoeffding => "hoeffding",
            TestKind::ChiSquared => "chi2",
        }
    }
}

/// Settings of Alergia / IOAlergia.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct AlergiaConfig {
    /// The test's parameter: Hoeffding's `eps` (default 0.005, as in AALpy), or the
    /// chi-squared significance level.
    pub eps: f64,
    /// Which compatibility test to use.
    pub test: TestKind,
    /// Whether the frequency of traces *ending* in a node is part of the compatibility test.
    ///
    /// Say yes when a trace ends for a reason the model should capture (an episode ends at the
    /// goal: Carrasco & Oncina's Alergia); say no when traces were cut at arbitrary lengths
    /// (sampling a reactive system: Mao et al.'s IOAlergia). `None` (the default) picks yes for
    /// [`alergia`] and no for [`io_alergia`].
    pub compare_ends: Option<bool>,
}

impl Default for AlergiaConfig {
    fn default() -> Self {
        Self { eps: 0.005, test: TestKind::Hoeffding, compare_ends: None }
    }
}

impl AlergiaConfig {
    /// The default configuration with `eps` set.
    pub fn with_eps(eps: f64) -> Self {
        Self { eps, ..Self::default() }
    }

    fn build_test(&self) -> Result<Box<dyn CompatibilityTest>, AlergiaError> {
        match self.test {
            TestKind::Hoeffding if self.eps.is_finite() && self.eps > 0.0 && self.eps <= 2.0 => {
                Ok(Box::new(Hoeffding { eps: self.eps }))
            }
            TestKind::ChiSquared if self.eps.is_finite() && self.eps > 0.0 && self.eps < 1.0 => {
                Ok(Box::new(ChiSquared { alpha: self.eps }))
            }
            TestKind::Hoeffding => Err(AlergiaError::BadParameter(format!(
                "eps must be a number in (0, 2] for the Hoeffding test, got {}",
                self.eps
            ))),
            TestKind::ChiSquared => Err(AlergiaError::BadParameter(format!(
                "eps must be a significance level in (0, 1) for the chi-squared test, got {}",
                self.eps
            ))),
        }
    }
}

/// Why Alergia could not run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AlergiaError {
    /// No trace has a single step.
    #[error("no data: every trace is empty (Alergia needs at least one step)")]
    NoData,
    /// A symbol index is out of range of its alphabet.
    #[error("trace {trace}, step {step}: {alphabet} index {index} is not in the alphabet (size {size})")]
    UnknownSymbol {
        /// Trace index.
        trace: usize,
        /// Step index.
        step: usize,
        /// `input` or `output`.
        alphabet: &'static str,
        /// The offending index.
        index: u32,
        /// Alphabet size.
        size: usize,
    },
    /// Actions are given for some steps but not all, or with differing dimensions.
    #[error("trace {trace}: {message}")]
    BadActions {
        /// Trace index.
        trace: usize,
        /// What is wrong.
        message: String,
    },
    /// A configuration value is out of range.
    #[error("{0}")]
    BadParameter(String),
    /// The learned model failed validation (a bug; reported rather than hidden).
    #[error("learned model is invalid: {0}")]
    Model(String),
}

impl From<ModelError> for AlergiaError {
    fn from(e: ModelError) -> Self {
        AlergiaError::Model(e.to_string())
    }
}

/// One trace of (input, output) pairs, optionally with the continuous action of each step
/// (used only for the edge statistics of the result, never for merging).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct IoTrace {
    /// The (input, output) pair of each step.
    pub steps: Vec<(SymbolIdx, SymbolIdx)>,
    /// Empty, or one action vector per step (all of one dimension across the data set).
    pub actions: Vec<Vec<f64>>,
}

impl IoTrace {
    /// A trace without actions.
    pub fn new(steps: Vec<(SymbolIdx, SymbolIdx)>) -> Self {
        Self { steps, actions: Vec::new() }
    }
}

/// What a run of Alergia produced.
#[derive(Clone, Debug, PartialEq)]
pub struct AlergiaResult<I: Symbol, O: Symbol> {
    /// The learned model.
    pub model: Pmm<I, O>,
    /// Nodes of the frequency prefix tree acceptor.
    pub fpta_nodes: usize,
    /// Number of merges performed.
    pub merges: usize,
    /// Name of the compatibility test used.
    pub test: &'static str,
}

type Label = (SymbolIdx, SymbolIdx);

/// The outgoing edges of a prefix-tree node, label -> (count, child), sorted by label. Most
/// nodes have one or two, so a sorted vector takes a tenth of a `BTreeMap`'s memory (whose
/// smallest allocation holds eleven entries) and is faster to search.
#[derive(Clone, Debug, Default)]
struct Children(Vec<(Label, (u64, usize))>);

impl Children {
    fn get(&self, label: &Label) -> Option<&(u64, usize)> {
        self.0.binary_search_by(|(l, _)| l.cmp(label)).ok().map(|k| &self.0[k].1)
    }
    fn get_mut(&mut self, label: &Label) -> Option<&mut (u64, usize)> {
        self.0.binary_search_by(|(l, _)| l.cmp(label)).ok().map(|k| &mut self.0[k].1)
    }
    /// The edge labelled `label`, inserted as `(0, child())` when missing.
    fn get_or_insert(&mut self, label: Label, child: impl FnOnce() -> usize) -> &mut (u64, usize) {
        let k = match self.0.binary_search_by(|(l, _)| l.cmp(&label)) {
            Ok(k) => k,
            Err(k) => {
                // Grow one edge at a time: most nodes keep the one edge they get first.
                self.0.reserve_exact(1);
                self.0.insert(k, (label, (0, child())));
                k
            }
        };
        &mut self.0[k].1
    }
    fn values(&self) -> impl Iterator<Item = &(u64, usize)> {
        self.0.iter().map(|(_, v)| v)
    }
    fn iter(&self) -> impl Iterator<Item = (&Label, &(u64, usize))> {
        self.0.iter().map(|(l, v)| (l, v))
    }
}

#[derive(Clone, Debug, Default)]
struct Node {
    /// Outgoing edges: label -> (count, child).
    children: Children,
    /// Traces ending here.
    ends: u64,
    /// The tree parent and the label from it (redirected when the node is merged away).
    parent: Option<(usize, Label)>,
}

/// The frequency prefix tree acceptor being folded into the learned automaton.
struct Fpta {
    nodes: Vec<Node>,
    /// Length-lexicographic rank of each node's prefix (the red/blue order).
    rank: Vec<usize>,
}

impl Fpta {
    fn build(traces: &[IoTrace]) -> Self {
        let mut nodes = vec![Node::default()];
        for t in traces {
            let mut cur = 0usize;
            for &label in &t.steps {
                let fresh = nodes.len();
                let e = nodes[cur].children.get_or_insert(label, || fresh);
                e.0 += 1;
                let next = e.1;
                if next == fresh {
                    nodes.push(Node { parent: Some((cur, label)), ..Node::default() });
                }
                cur = next;
            }
            nodes[cur].ends += 1;
        }
        // Breadth-first with children in label order = length-lexicographic order of prefixes.
        let mut rank = vec![0usize; nodes.len()];
        let mut queue = VecDeque::from([0usize]);
        let mut r = 0;
        while let Some(n) = queue.pop_front() {
            rank[n] = r;
            r += 1;
            queue.extend(nodes[n].children.values().map(|&(_, c)| c));
        }
        Self { nodes, rank }
    }

    /// Per input, the output counts of `n` (aligned by output index over `outputs` outcomes).
    fn local(&self, n: usize) -> BTreeMap<SymbolIdx, BTreeMap<SymbolIdx, u64>> {
        let mut m: BTreeMap<SymbolIdx, BTreeMap<SymbolIdx, u64>> = BTreeMap::new();
        for (&(i, o), &(c, _)) in self.nodes[n].children.iter() {
            *m.entry(i).or_default().entry(o).or_default() += c;
        }
        m
    }

    fn continuing(&self, n: usize) -> u64 {
        self.nodes[n].children.values().map(|&(c, _)| c).sum()
    }

    fn locally_compatible(&self, a: usize, b: usize, test: &dyn CompatibilityTest, compare_ends: bool) -> bool {
        if compare_ends {
            let (ea, eb) = (self.nodes[a].ends, self.nodes[b].ends);
            if !test.compatible(&[ea, self.continuing(a)], &[eb, self.continuing(b)]) {
                return false;
            }
        }
        let (la, lb) = (self.local(a), self.local(b));
        for (i, da) in &la {
            let Some(db) = lb.get(i) else { continue };
            let outcomes: BTreeSet<SymbolIdx> = da.keys().chain(db.keys()).copied().collect();
            let va: Vec<u64> = outcomes.iter().map(|o| da.get(o).copied().unwrap_or(0)).collect();
            let vb: Vec<u64> = outcomes.iter().map(|o| db.get(o).copied().unwrap_or(0)).collect();
            if !test.compatible(&va, &vb) {
                return false;
            }
        }
        true
    }

    /// Recursive compatibility of red `r` and blue `b`, over the labels `b`'s subtree has.
    fn compatible(&self, r: usize, b: usize, test: &dyn CompatibilityTest, compare_ends: bool) -> bool {
        let mut stack = vec![(r, b)];
        while let Some((x, y)) = stack.pop() {
            if !self.locally_compatible(x, y, test, compare_ends) {
                return false;
            }
            for (label, &(_, yc)) in self.nodes[y].children.iter() {
                if let Some(&(_, xc)) = self.nodes[x].children.get(label) {
                    stack.push((xc, yc));
                }
            }
        }
        true
    }

    /// Redirects `b`'s incoming edge to `r` and folds `b`'s subtree into `r`.
    fn merge(&mut self, r: usize, b: usize) {
        let (p, label) = self.nodes[b].parent.expect("a blue node has a parent");
        self.nodes[p].children.get_mut(&label).expect("parent edge exists").1 = r;
        let mut stack = vec![(r, b)];
        while let Some((x, y)) = stack.pop() {
            let ends = self.nodes[y].ends;
            self.nodes[x].ends += ends;
            let ychildren = std::mem::take(&mut self.nodes[y].children);
            for (label, (count, yc)) in ychildren.0 {
                match self.nodes[x].children.get_mut(&label) {
                    Some(e) => {
                        e.0 += count;
                        stack.push((e.1, yc));
                    }
                    None => {
                        *self.nodes[x].children.get_or_insert(label, || yc) = (count, yc);
                        self.nodes[yc].parent = Some((x, label));
                    }
                }
            }
        }
    }
}

/// The merged automaton: red nodes in rank order, their edges.
struct MergedAutomaton {
    /// FPTA node of each state.
    reds: Vec<usize>,
    state_of: BTreeMap<usize, StateId>,
    fpta: Fpta,
    merges: usize,
}

fn run_merging(traces: &[IoTrace], test: &dyn CompatibilityTest, compare_ends: bool) -> MergedAutomaton {
    let mut fpta = Fpta::build(traces);
    let mut red: Vec<usize> = vec![0];
    let mut is_red = vec![false; fpta.nodes.len()];
    is_red[0] = true;
    let mut merges = 0;
    loop {
        let blue = red
            .iter()
            .flat_map(|&r| fpta.nodes[r].children.values().map(|&(_, c)| c))
            .filter(|&c| !is_red[c])
            .min_by_key(|&c| fpta.rank[c]);
        let Some(b) = blue else { break };
        match red.iter().copied().find(|&r| fpta.compatible(r, b, test, compare_ends)) {
            Some(r) => {
                fpta.merge(r, b);
                merges += 1;
            }
            None => {
                is_red[b] = true;
                // Keep reds in rank order, so "the first compatible red" is well defined.
                let pos = red.partition_point(|&x| fpta.rank[x] < fpta.rank[b]);
                red.insert(pos, b);
            }
        }
    }
    let state_of = red.iter().enumerate().map(|(k, &n)| (n, StateId(k as u32))).collect();
    MergedAutomaton { reds: red, state_of, fpta, merges }
}

/// Edge statistics gathered by replaying the traces through the quotient.
#[derive(Default)]
struct EdgeAcc {
    sum: Vec<f64>,
    sumsq: Vec<f64>,
    next_inputs: BTreeSet<SymbolIdx>,
    next_outputs: BTreeSet<SymbolIdx>,
    provenance: Vec<Provenance>,
}

impl MergedAutomaton {
    fn replay(&self, traces: &[IoTrace], dim: usize) -> BTreeMap<(StateId, Label), EdgeAcc> {
        let mut acc: BTreeMap<(StateId, Label), EdgeAcc> = BTreeMap::new();
        for (ti, t) in traces.iter().enumerate() {
            let mut node = 0usize;
            for (si, &label) in t.steps.iter().enumerate() {
                let q = self.state_of[&node];
                let e = acc.entry((q, label)).or_insert_with(|| EdgeAcc {
                    sum: vec![0.0; dim],
                    sumsq: vec![0.0; dim],
                    ..EdgeAcc::default()
                });
                if let Some(a) = t.actions.get(si) {
                    for (k, &x) in a.iter().enumerate() {
                        e.sum[k] += x;
                        e.sumsq[k] += x * x;
                    }
                }
                if let Some(&(next_in, next_out)) = t.steps.get(si + 1) {
                    e.next_inputs.insert(next_in);
                    e.next_outputs.insert(next_out);
                }
                e.provenance.push(Provenance { episode: ti as u32, step: si as u32 });
                node = self.fpta.nodes[node].children.get(&label).expect("replayed traces are in the tree").1;
            }
        }
        acc
    }

    /// `symbol_nis`: the next-input set holds the next step's *output* (Alergia over observed
    /// symbols, where the symbol is the chain's output and becomes the ENAP input).
    fn stats(acc: &EdgeAcc, count: u64, symbol_nis: bool) -> EdgeStats {
        let n = count as f64;
        let mean: Vec<f64> = acc.sum.iter().map(|s| s / n).collect();
        let var: Vec<f64> = acc.sumsq.iter().zip(&mean).map(|(sq, m)| (sq / n - m * m).max(0.0)).collect();
        EdgeStats {
            count,
            action_mean: mean,
            action_var: var,
            nis: if symbol_nis { &acc.next_outputs } else { &acc.next_inputs }.iter().copied().collect(),
            provenance: acc.provenance.clone(),
        }
    }

    fn states(&self) -> Vec<PmmState> {
        (0..self.reds.len()).map(|k| PmmState { label: format!("q{k}"), props: Vec::new() }).collect()
    }
}

fn validate(traces: &[IoTrace], inputs: usize, outputs: usize) -> Result<usize, AlergiaError> {
    if traces.iter().all(|t| t.steps.is_empty()) {
        return Err(AlergiaError::NoData);
    }
    let mut dim: Option<usize> = None;
    for (ti, t) in traces.iter().enumerate() {
        for (si, &(i, o)) in t.steps.iter().enumerate() {
            if i.index() >= inputs {
                return Err(AlergiaError::UnknownSymbol {
                    trace: ti,
                    step: si,
                    alphabet: "input",
                    index: i.0,
                    size: inputs,
                });
            }
            if o.index() >= outputs {
                return Err(AlergiaError::UnknownSymbol {
                    trace: ti,
                    step: si,
                    alphabet: "output",
                    index: o.0,
                    size: outputs,
                });
            }
        }
        if !t.actions.is_empty() && t.actions.len() != t.steps.len() {
            return Err(AlergiaError::BadActions {
                trace: ti,
                message: format!("{} actions for {} steps", t.actions.len(), t.steps.len()),
            });
        }
        for (si, a) in t.actions.iter().enumerate() {
            match dim {
                None => dim = Some(a.len()),
                Some(d) if d != a.len() => {
                    return Err(AlergiaError::BadActions {
                        trace: ti,
                        message: format!("step {si}: action has dimension {}, expected {d}", a.len()),
                    })
                }
                Some(_) => {}
            }
            if let Some(x) = a.iter().find(|x| !x.is_finite()) {
                return Err(AlergiaError::BadActions {
                    trace: ti,
                    message: format!("step {si}: action value {x} is not a finite number"),
                });
            }
        }
    }
    if dim.is_some() && traces.iter().any(|t| t.actions.is_empty() && !t.steps.is_empty()) {
        let ti = traces.iter().position(|t| t.actions.is_empty() && !t.steps.is_empty()).unwrap_or(0);
        return Err(AlergiaError::BadActions { trace: ti, message: "no actions, but other traces have them".into() });
    }
    Ok(dim.unwrap_or(0))
}

/// IOAlergia: learns a stochastic Mealy machine from traces of (input, output) index pairs.
///
/// Each state of the result has, per enabled input, a distribution over (output, next state),
/// with exactly one next state per output; `prob` is the relative frequency of the output
/// among the traces that took the input there. Edge statistics (count, action mean and
/// variance, next-input set, provenance) come from replaying the traces.
///
/// # Errors
/// [`AlergiaError::NoData`] when all traces are empty; [`AlergiaError::UnknownSymbol`] for an
/// index outside the alphabets; [`AlergiaError::BadActions`] for ragged or non-finite actions;
/// [`AlergiaError::BadParameter`] for `eps` out of range.
///
/// # Complexity
/// With N trace steps and R learned states: O(R · N) compatibility work in the worst case,
/// O(N) memory for the prefix tree.
pub fn io_alergia<I: Symbol, O: Symbol>(
    inputs: &Alphabet<I>,
    outputs: &Alphabet<O>,
    traces: &[IoTrace],
    config: &AlergiaConfig,
) -> Result<AlergiaResult<I, O>, AlergiaError> {
    let test = config.build_test()?;
    io_alergia_with(inputs, outputs, traces, test.as_ref(), config.compare_ends.unwrap_or(false))
}

/// [`io_alergia`] with a compatibility test of your own.
pub fn io_alergia_with<I: Symbol, O: Symbol>(
    inputs: &Alphabet<I>,
    outputs: &Alphabet<O>,
    traces: &[IoTrace],
    test: &dyn CompatibilityTest,
    compare_ends: bool,
) -> Result<AlergiaResult<I, O>, AlergiaError> {
    let learned = io_alergia_core(inputs.len(), outputs.len(), traces, test, compare_ends, false)?;
    let model = Pmm::from_parts(inputs.clone(), outputs.clone(), StateId(0), learned.states, learned.dist)?;
    Ok(AlergiaResult { model, fpta_nodes: learned.fpta_nodes, merges: learned.merges, test: test.name() })
}

/// The merged automaton as PMM tables, before they are validated into a [`Pmm`].
struct Tables {
    states: Vec<PmmState>,
    dist: Vec<Vec<PmmBranch>>,
    fpta_nodes: usize,
    merges: usize,
}

fn io_alergia_core(
    inputs: usize,
    outputs: usize,
    traces: &[IoTrace],
    test: &dyn CompatibilityTest,
    compare_ends: bool,
    symbol_nis: bool,
) -> Result<Tables, AlergiaError> {
    let dim = validate(traces, inputs, outputs)?;
    let q = run_merging(traces, test, compare_ends);
    let acc = q.replay(traces, dim);
    let k = inputs;
    let mut dist: Vec<Vec<PmmBranch>> = vec![Vec::new(); q.reds.len() * k];
    for (s, &node) in q.reds.iter().enumerate() {
        let local = q.fpta.local(node);
        for (&(i, o), &(count, child)) in q.fpta.nodes[node].children.iter() {
            let total: u64 = local[&i].values().sum();
            let key = (StateId(s as u32), (i, o));
            dist[s * k + i.index()].push(PmmBranch {
                output: Some(o),
                to: q.state_of[&child],
                prob: count as f64 / total as f64,
                stats: Some(MergedAutomaton::stats(&acc[&key], count, symbol_nis)),
            });
        }
    }
    Ok(Tables { states: q.states(), dist, fpta_nodes: q.fpta.nodes.len(), merges: q.merges })
}

fn symbol_traces(traces: &[Vec<SymbolIdx>]) -> Vec<IoTrace> {
    traces.iter().map(|t| IoTrace::new(t.iter().map(|&c| (SymbolIdx(0), c)).collect())).collect()
}

/// Alergia over observed symbols, returned in ENAP form: the symbols are the inputs, each
/// (state, symbol) has one branch (no output, probability 1), and [`EdgeStats::count`] says how
/// often the symbol was observed in the state (P(symbol | state) = count / the state's total).
///
/// `traces[e]` is the symbol sequence of episode `e`. See [`alergia_traces`] to also attach
/// the actions of each step to the edge statistics.
///
/// # Errors
/// As [`io_alergia`].
pub fn alergia<S: Symbol>(
    symbols: &Alphabet<S>,
    traces: &[Vec<SymbolIdx>],
    config: &AlergiaConfig,
) -> Result<AlergiaResult<S, S>, AlergiaError> {
    let actions = vec![Vec::new(); traces.len()];
    alergia_traces(symbols, traces, &actions, config)
}

/// [`alergia`] with the continuous action of every step (`actions[e]` is empty or has one
/// vector per step of episode `e`), summarised per edge as mean and variance.
pub fn alergia_traces<S: Symbol>(
    symbols: &Alphabet<S>,
    traces: &[Vec<SymbolIdx>],
    actions: &[Vec<Vec<f64>>],
    config: &AlergiaConfig,
) -> Result<AlergiaResult<S, S>, AlergiaError> {
    let test = config.build_test()?;
    let mut io = symbol_traces(traces);
    for (t, a) in io.iter_mut().zip(actions) {
        t.actions = a.clone();
    }
    let chain = io_alergia_core(1, symbols.len(), &io, test.as_ref(), config.compare_ends.unwrap_or(true), true)?;
    let (states, dist) = (chain.states, chain.dist);
    let k = symbols.len();
    let mut out: Vec<Vec<PmmBranch>> = vec![Vec::new(); states.len() * k];
    for (s, d) in dist.into_iter().enumerate() {
        for b in d {
            let c = b.output.expect("chain branches carry the symbol");
            out[s * k + c.index()].push(PmmBranch { output: None, to: b.to, prob: 1.0, stats: b.stats });
        }
    }
    let model = Pmm::from_parts(symbols.clone(), Alphabet::default(), StateId(0), states, out)?;
    Ok(AlergiaResult { model, fpta_nodes: chain.fpta_nodes, merges: chain.merges, test: test.name() })
}

/// Alergia over observed symbols, returned as a Markov chain: one input (`step`), the symbols as
/// outputs, `prob` = P(symbol | state). Same states and numbering as [`alergia`].
pub fn alergia_markov_chain<I: Symbol, S: Symbol>(
    step: I,
    symbols: &Alphabet<S>,
    traces: &[Vec<SymbolIdx>],
    config: &AlergiaConfig,
) -> Result<AlergiaResult<I, S>, AlergiaError> {
    let test = config.build_test()?;
    io_alergia_with(
        &Alphabet::new([step]),
        symbols,
        &symbol_traces(traces),
        test.as_ref(),
        config.compare_ends.unwrap_or(true),
    )
}

impl fmt::Display for TestKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TestKind::Hoeffding => "hoeffding",
            TestKind::ChiSquared => "chi2",
        })
    }
}

/// One episode of discrete symbols, as read for Alergia.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteEpisode {
    /// The episode id (its index when the file gives none).
    pub id: String,
    /// The observed input symbol of each step.
    pub inputs: Vec<String>,
    /// The output of each step, when the file gives outputs.
    pub outputs: Option<Vec<String>>,
    /// The action of each step (empty when the file gives none).
    pub actions: Vec<Vec<f64>>,
}

/// Learns from discrete episodes (as [`crate::io::traces::read_discrete_episodes`] reads them):
/// IOAlergia over (input, output) pairs when the episodes have outputs, Alergia over the
/// symbol sequences otherwise. Returns the PMM (episodes named by their ids when the model
/// keeps provenance) and a one-line summary of the run.
pub fn learn_episodes(episodes: &[DiscreteEpisode], config: &AlergiaConfig) -> Result<(Pmm, String), AlergiaError> {
    let steps: usize = episodes.iter().map(|e| e.inputs.len()).sum();
    // Sorted alphabets (digit runs by value: c2 < c10), so the result does not depend on the
    // order in which symbols first appear.
    let inputs = natural_alphabet(episodes.iter().flat_map(|e| e.inputs.iter().cloned()));
    let encode = |a: &Alphabet<String>, w: &[String]| -> Vec<SymbolIdx> {
        w.iter().map(|s| a.index_of(s).expect("symbol was collected")).collect()
    };
    let has_outputs = episodes.first().is_some_and(|e| e.outputs.is_some());
    let (model, kind, r_states, fpta, merges) = if has_outputs {
        let outputs = natural_alphabet(episodes.iter().flat_map(|e| e.outputs.iter().flatten().cloned()));
        let traces: Vec<IoTrace> = episodes
            .iter()
            .map(|e| IoTrace {
                steps: encode(&inputs, &e.inputs)
                    .into_iter()
                    .zip(encode(&outputs, e.outputs.as_deref().unwrap_or_default()))
                    .collect(),
                actions: e.actions.clone(),
            })
            .collect();
        let r = io_alergia(&inputs, &outputs, &traces, config)?;
        let n = r.model.num_states();
        (r.model, "ioalergia", n, r.fpta_nodes, r.merges)
    } else {
        let traces: Vec<Vec<SymbolIdx>> = episodes.iter().map(|e| encode(&inputs, &e.inputs)).collect();
        let actions: Vec<Vec<Vec<f64>>> = episodes.iter().map(|e| e.actions.clone()).collect();
        let r = alergia_traces(&inputs, &traces, &actions, config)?;
        let n = r.model.num_states();
        (r.model, "alergia", n, r.fpta_nodes, r.merges)
    };
    let summary = format!(
        "{kind}: {r_states} states, {} edges from {} episodes ({steps} steps); \
         prefix tree {fpta} nodes, {merges} merges; test {} eps {}",
        model.num_branches(),
        episodes.len(),
        config.test.name(),
        config.eps
    );
    // Provenance indexes the episodes in file order: name them as the file does.
    let has_provenance = model.state_ids().any(|q| {
        model.inputs().indices().any(|i| {
            model.distribution(q, i).iter().any(|b| b.stats.as_ref().is_some_and(|st| !st.provenance.is_empty()))
        })
    });
    let model =
        if has_provenance { model.with_episode_ids(episodes.iter().map(|e| e.id.clone()).collect()) } else { model };
    Ok((model, summary))
}

/// The distinct symbols, in natural order: runs of digits compare by value (`c2 < c10`).
fn natural_alphabet(symbols: impl Iterator<Item = String>) -> Alphabet<String> {
    let mut v: Vec<String> = symbols.collect::<BTreeSet<_>>().into_iter().collect();
    v.sort_by(|a, b| natural_key(a).cmp(&natural_key(b)).then_with(|| a.cmp(b)));
    Alphabet::new(v)
}

/// A key that orders digit runs by value (leading zeros ignored, then by length).
fn natural_key(s: &str) -> Vec<(bool, String)> {
    let mut out: Vec<(bool, String)> = Vec::new();
    for c in s.chars() {
        let digit = c.is_ascii_digit();
        match out.last_mut() {
            Some((d, run)) if *d == digit => run.push(c),
            _ => out.push((digit, c.to_string())),
        }
    }
    for (digit, run) in &mut out {
        if *digit {
            let trimmed = run.trim_start_matches('0');
            // Zero-padded to a fixed width so that string order is numeric order.
            *run = format!("{:0>40}", trimmed);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::compare::{delta_tv, isomorphism};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn branch(output: u32, to: u32, prob: f64) -> PmmBranch {
        PmmBranch { output: Some(SymbolIdx(output)), to: StateId(to), prob, stats: None }
    }

    fn states(n: usize) -> Vec<PmmState> {
        (0..n).map(|k| PmmState { label: format!("q{k}"), props: vec![] }).collect()
    }

    /// A 3-state stochastic Mealy machine (an MDP with outputs on edges) over inputs {x, y}
    /// and outputs {o1, o2, o3}; the states differ in their output distributions on `x`.
    fn smm() -> Pmm<String, String> {
        let ins = Alphabet::new(["x", "y"].map(String::from));
        let outs = Alphabet::new(["o1", "o2", "o3"].map(String::from));
        let dist = vec![
            vec![branch(0, 1, 0.8), branch(1, 0, 0.2)], // s0 x
            vec![branch(1, 0, 1.0)],                    // s0 y
            vec![branch(0, 1, 0.3), branch(2, 2, 0.7)], // s1 x
            vec![branch(1, 0, 0.5), branch(0, 1, 0.5)], // s1 y
            vec![branch(2, 2, 1.0)],                    // s2 x
            vec![branch(1, 0, 0.9), branch(2, 2, 0.1)], // s2 y
        ];
        Pmm::from_parts(ins, outs, StateId(0), states(3), dist).unwrap()
    }

    fn pick<'a>(d: &'a [PmmBranch], rng: &mut ChaCha8Rng) -> &'a PmmBranch {
        let mut u: f64 = rng.random();
        for b in d {
            if u < b.prob {
                return b;
            }
            u -= b.prob;
        }
        d.last().unwrap()
    }

    /// Traces with inputs chosen uniformly among the enabled ones, lengths uniform in 1..=max.
    fn sample(m: &Pmm<String, String>, traces: usize, max_len: usize, seed: u64) -> Vec<IoTrace> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..traces)
            .map(|_| {
                let len = rng.random_range(1..=max_len);
                let mut s = m.initial();
                let mut steps = Vec::with_capacity(len);
                for _ in 0..len {
                    let enabled: Vec<SymbolIdx> = m.enabled(s).collect();
                    let i = enabled[rng.random_range(0..enabled.len())];
                    let b = pick(m.distribution(s, i), &mut rng);
                    steps.push((i, b.output.unwrap()));
                    s = b.to;
                }
                IoTrace::new(steps)
            })
            .collect()
    }

    #[test]
    fn io_alergia_recovers_a_three_state_mdp_from_2000_traces() {
        let truth = smm();
        let traces = sample(&truth, 2000, 20, 7);
        let learned = io_alergia(truth.inputs(), truth.outputs(), &traces, &AlergiaConfig::default()).unwrap();
        assert_eq!(learned.model.num_states(), 3);
        let map = isomorphism(&learned.model, &truth).expect("same structure as the truth");
        let tv = delta_tv(&learned.model, &truth, &map).unwrap();
        // ~21000 steps, >= 1500 per (state, input): sampling error of a frequency ~0.013.
        assert!(tv.max < 0.05, "{tv:?}");
        for q in learned.model.state_ids() {
            for i in learned.model.inputs().indices() {
                // Both sorted by output index; the alphabets are the same.
                let l = learned.model.output_marginal(q, i);
                let t = truth.output_marginal(map.apply(q), i);
                assert_eq!(l.len(), t.len());
                for ((lo, lp), (to, tp)) in l.iter().zip(&t) {
                    assert_eq!(lo, to);
                    assert!((lp - tp).abs() < 0.05, "state {q}, input {i:?}: {lp} vs {tp}");
                }
            }
        }
        let total: u64 = learned
            .model
            .state_ids()
            .flat_map(|q| learned.model.inputs().indices().map(move |i| (q, i)))
            .flat_map(|(q, i)| learned.model.distribution(q, i).iter().map(|b| b.stats.as_ref().unwrap().count))
            .sum();
        assert_eq!(total as usize, traces.iter().map(|t| t.steps.len()).sum::<usize>());
    }

    #[test]
    fn io_alergia_is_deterministic_and_independent_of_trace_order() {
        let truth = smm();
        let traces = sample(&truth, 300, 15, 3);
        let a = io_alergia(truth.inputs(), truth.outputs(), &traces, &AlergiaConfig::default()).unwrap();
        let mut reversed = traces.clone();
        reversed.reverse();
        let b = io_alergia(truth.inputs(), truth.outputs(), &reversed, &AlergiaConfig::default()).unwrap();
        let strip = |m: &Pmm<String, String>| {
            let (i, o, init, s, mut d) = m.clone().into_parts();
            for b in d.iter_mut().flatten() {
                b.stats.as_mut().unwrap().provenance.clear();
            }
            Pmm::from_parts(i, o, init, s, d).unwrap()
        };
        assert_eq!(strip(&a.model), strip(&b.model));
    }

    #[test]
    fn a_huge_eps_splits_states_and_a_zero_eps_is_rejected() {
        let truth = smm();
        let traces = sample(&truth, 2000, 20, 7);
        // eps near 2 gives a tiny Hoeffding bound: almost every pair of nodes differs.
        let strict = io_alergia(truth.inputs(), truth.outputs(), &traces, &AlergiaConfig::with_eps(1.99)).unwrap();
        assert!(strict.model.num_states() > 3, "{}", strict.model.num_states());
        let bad = io_alergia(truth.inputs(), truth.outputs(), &traces, &AlergiaConfig::with_eps(0.0));
        assert!(matches!(bad, Err(AlergiaError::BadParameter(_))));
    }

    /// Episodes of "start, then a phase with a geometric number of b's, then c; then either end
    /// (0.5) or d and back to the phase (0.5)".
    fn phase_episodes(n: usize, seed: u64) -> Vec<Vec<SymbolIdx>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (a, b, c, d) = (SymbolIdx(0), SymbolIdx(1), SymbolIdx(2), SymbolIdx(3));
        (0..n)
            .map(|_| {
                let mut t = vec![a];
                loop {
                    while rng.random_bool(0.6) {
                        t.push(b);
                    }
                    t.push(c);
                    if rng.random_bool(0.5) {
                        break t;
                    }
                    t.push(d);
                }
            })
            .collect()
    }

    #[test]
    fn alergia_recovers_a_phase_chain_with_its_symbol_frequencies() {
        let symbols = Alphabet::new(["a", "b", "c", "d"]);
        let traces = phase_episodes(500, 11);
        let r = alergia(&symbols, &traces, &AlergiaConfig::default()).unwrap();
        let m = &r.model;
        // q0 -a-> q1 (b self-loop, c -> q2), q2 -d-> q1; q2 ends.
        assert_eq!(m.num_states(), 3, "{m:?}");
        let step = |q: StateId, s: u32| m.distribution(q, SymbolIdx(s)).first().map(|b| b.to);
        let q1 = step(StateId(0), 0).unwrap();
        assert_eq!(step(q1, 1), Some(q1));
        let q2 = step(q1, 2).unwrap();
        assert_eq!(step(q2, 3), Some(q1));
        assert!(m.is_deterministic());
        let freq = crate::learn::compare::input_frequencies(m, q1);
        assert_eq!(freq.len(), 2);
        assert!((freq[0].1 - 0.6).abs() < 0.03, "P(b | phase) = {}", freq[0].1);

        let chain = alergia_markov_chain("step", &symbols, &traces, &AlergiaConfig::default()).unwrap();
        assert_eq!(chain.model.num_states(), 3);
        let d = chain.model.distribution(q1, SymbolIdx(0));
        assert_eq!(d.len(), 2);
        assert!((d[0].prob - 0.6).abs() < 0.03 && (d[0].prob + d[1].prob - 1.0).abs() < 1e-9);
    }

    #[test]
    fn ignoring_ends_merges_the_terminal_state_away() {
        // Episodes "a b* c" that always end after c: the node after c has no continuation, so
        // only the end-of-trace test tells it from the start state.
        let symbols = Alphabet::new(["a", "b", "c"]);
        let traces: Vec<Vec<SymbolIdx>> = phase_episodes(300, 5)
            .into_iter()
            .map(|t| t.into_iter().take_while(|&s| s != SymbolIdx(2)).chain([SymbolIdx(2)]).collect())
            .collect();
        assert_eq!(alergia(&symbols, &traces, &AlergiaConfig::default()).unwrap().model.num_states(), 3);
        let cfg = AlergiaConfig { compare_ends: Some(false), ..AlergiaConfig::default() };
        let merged = alergia(&symbols, &traces, &cfg).unwrap().model;
        assert_eq!(merged.num_states(), 2);
        // ... and c now leads back to the start.
        let q1 = merged.distribution(StateId(0), SymbolIdx(0))[0].to;
        assert_eq!(merged.distribution(q1, SymbolIdx(2))[0].to, StateId(0));
    }

    #[test]
    fn actions_are_summarised_per_edge() {
        let symbols = Alphabet::new(["a", "b"]);
        let traces = vec![vec![SymbolIdx(0), SymbolIdx(1)], vec![SymbolIdx(0), SymbolIdx(1)]];
        let actions = vec![vec![vec![1.0], vec![0.0]], vec![vec![3.0], vec![0.0]]];
        let r = alergia_traces(&symbols, &traces, &actions, &AlergiaConfig::default()).unwrap();
        let e = r.model.distribution(StateId(0), SymbolIdx(0))[0].stats.clone().unwrap();
        assert_eq!((e.count, e.action_mean.clone(), e.action_var.clone()), (2, vec![2.0], vec![1.0]));
        assert_eq!(e.nis, vec![SymbolIdx(1)]);
        let ragged = vec![vec![vec![1.0], vec![0.0]], vec![vec![3.0, 1.0], vec![0.0]]];
        assert!(matches!(
            alergia_traces(&symbols, &traces, &ragged, &AlergiaConfig::default()),
            Err(AlergiaError::BadActions { trace: 1, .. })
        ));
    }

    #[test]
    fn empty_data_and_unknown_symbols_are_errors() {
        let symbols = Alphabet::new(["a"]);
        assert_eq!(alergia(&symbols, &[vec![], vec![]], &AlergiaConfig::default()), Err(AlergiaError::NoData));
        assert!(matches!(
            alergia(&symbols, &[vec![SymbolIdx(0), SymbolIdx(5)]], &AlergiaConfig::default()),
            Err(AlergiaError::UnknownSymbol { trace: 0, step: 1, index: 5, .. })
        ));
    }

    #[test]
    fn chi_squared_p_values_match_tables() {
        // 95% quantiles: 3.841 (1 dof), 5.991 (2 dof), 18.307 (10 dof).
        assert!((chi2_survival(3.841, 1.0) - 0.05).abs() < 1e-3);
        assert!((chi2_survival(5.991, 2.0) - 0.05).abs() < 1e-3);
        assert!((chi2_survival(18.307, 10.0) - 0.05).abs() < 1e-3);
        let t = ChiSquared { alpha: 0.05 };
        assert!(t.compatible(&[50, 50], &[48, 52]));
        assert!(!t.compatible(&[80, 20], &[20, 80]));
        let truth = smm();
        let traces = sample(&truth, 2000, 20, 7);
        const ALPHA: f64 = 1e-6;
        let cfg = AlergiaConfig { eps: ALPHA, test: TestKind::ChiSquared, compare_ends: None };
        let r = io_alergia(truth.inputs(), truth.outputs(), &traces, &cfg).unwrap();
        assert_eq!(r.test, "chi2");
        assert!(isomorphism(&r.model, &truth).is_some(), "{} states", r.model.num_states());
    }

    #[test]
    fn hoeffding_bound_matches_the_formula() {
        let h = Hoeffding { eps: 0.05 };
        // bound = sqrt(ln(40)/2) * 2/sqrt(100) = 0.2716...
        assert!(h.compatible(&[50, 50], &[77, 23]));
        assert!(!h.compatible(&[50, 50], &[78, 22]));
        assert!(h.compatible(&[], &[1]));
    }
}
