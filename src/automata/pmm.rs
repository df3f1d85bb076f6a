//! Probabilistic Mealy machines (PMMs).
//!
//! A PMM gives, per (state, input), a distribution over (output, next state). That is the
//! general form: the ENAP paper's factorised δ(q'|q,σ) and λ(γ|q,σ) are its marginals
//! ([`Pmm::next_state_marginal`]). An MDP is a PMM read with inputs as actions; a Markov
//! chain is a PMM with one input. Learned PMMs carry per-edge [`EdgeStats`]: how many
//! demonstration steps support the edge, the continuous action statistics, the next-input set
//! (NIS) and the provenance of every step.

use super::alphabet::{Alphabet, Symbol, SymbolIdx};
use super::error::{ModelError, ModelErrorKind};
use super::ids::StateId;

/// Tolerance on the sum of a distribution.
pub const PROB_SUM_TOLERANCE: f64 = 1e-9;

/// A state of a PMM: its name and the atomic propositions that hold in it.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct PmmState {
    /// Display name (`q0`, or the label read from a file).
    pub label: String,
    /// Atomic propositions true in this state.
    pub props: Vec<String>,
}

/// Where a learned edge came from: one step of one demonstration episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Provenance {
    /// Episode index in the dataset (its id: [`Pmm::episode_name`]).
    pub episode: u32,
    /// Step index within the episode.
    pub step: u32,
}

/// Statistics of a learned edge.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct EdgeStats {
    /// Number of demonstration steps that took this edge.
    pub count: u64,
    /// Mean of the continuous actions taken on this edge.
    pub action_mean: Vec<f64>,
    /// Per-dimension variance of those actions.
    pub action_var: Vec<f64>,
    /// Next-input set: the inputs observed right after this edge.
    pub nis: Vec<SymbolIdx>,
    /// The steps behind the edge.
    pub provenance: Vec<Provenance>,
}

/// One outcome of a (state, input) distribution.
#[derive(Clone, Debug, PartialEq)]
pub struct PmmBranch {
    /// The output emitted (`None` when outputs are continuous actions, see [`EdgeStats`]).
    pub output: Option<SymbolIdx>,
    /// The next state.
    pub to: StateId,
    /// Probability of this outcome, in (0, 1].
    pub prob: f64,
    /// Learned statistics, when the model was learned from data (boxed: most models have none,
    /// and a branch without them stays small).
    pub stats: Option<Box<EdgeStats>>,
}

/// A probabilistic Mealy machine.
///
/// An empty distribution means the input is not enabled in that state.
#[derive(Clone, Debug, PartialEq)]
pub struct Pmm<I: Symbol = String, O: Symbol = String> {
    inputs: Alphabet<I>,
    outputs: Alphabet<O>,
    initial: StateId,
    states: Vec<PmmState>,
    /// `dist[s * k + i]`.
    dist: Vec<Vec<PmmBranch>>,
    /// The ids of the dataset episodes [`Provenance::episode`] indexes (empty: not known).
    episode_ids: Vec<String>,
}

impl<I: Symbol, O: Symbol> Pmm<I, O> {
    /// Builds a PMM from dense tables, validating it: every target and symbol exists, every
    /// probability is in (0, 1], every non-empty distribution sums to 1 within
    /// [`PROB_SUM_TOLERANCE`].
    pub fn from_parts(
        inputs: Alphabet<I>,
        outputs: Alphabet<O>,
        initial: StateId,
        states: Vec<PmmState>,
        dist: Vec<Vec<PmmBranch>>,
    ) -> Result<Self, ModelError> {
        let n = states.len();
        let k = inputs.len();
        if dist.len() != n * k {
            return Err(ModelError::new(ModelErrorKind::SizeMismatch {
                expected: n * k,
                found: dist.len(),
                what: "distribution table",
            }));
        }
        if initial.index() >= n {
            return Err(ModelError::new(ModelErrorKind::NoInitial));
        }
        for (idx, d) in dist.iter().enumerate() {
            let (s, i) = (idx / k, idx % k);
            let sname = || states[s].label.clone();
            let iname = || format!("{:?}", inputs.symbol(SymbolIdx(i as u32)));
            let mut sum = 0.0;
            for b in d {
                if !(b.prob.is_finite() && b.prob > 0.0 && b.prob <= 1.0 + PROB_SUM_TOLERANCE) {
                    return Err(ModelError::new(ModelErrorKind::BadProbability {
                        state: sname(),
                        input: iname(),
                        prob: b.prob,
                    }));
                }
                if b.to.index() >= n {
                    return Err(ModelError::new(ModelErrorKind::DanglingState {
                        from: sname(),
                        input: iname(),
                        to: b.to.0,
                    }));
                }
                if let Some(o) = b.output {
                    if o.index() >= outputs.len() {
                        return Err(ModelError::new(ModelErrorKind::UnknownSymbol { alphabet: "output", index: o.0 }));
                    }
                }
                if let Some(st) = &b.stats {
                    if let Some(x) = st.nis.iter().find(|x| x.index() >= k) {
                        return Err(ModelError::new(ModelErrorKind::UnknownSymbol { alphabet: "input", index: x.0 }));
                    }
                }
                sum += b.prob;
            }
            if !d.is_empty() && (sum - 1.0).abs() > PROB_SUM_TOLERANCE {
                return Err(ModelError::new(ModelErrorKind::DistributionSum { state: sname(), input: iname(), sum }));
            }
        }
        Ok(Self { inputs, outputs, initial, states, dist, episode_ids: Vec::new() })
    }

    /// The PMM with the ids of the episodes its provenance indexes (the dataset's, in order), so
    /// counterexamples can name the demonstrations as the data file does.
    pub fn with_episode_ids(mut self, ids: Vec<String>) -> Self {
        self.episode_ids = ids;
        self
    }

    /// The ids of the episodes behind the edges' provenance (empty when not known).
    pub fn episode_ids(&self) -> &[String] {
        &self.episode_ids
    }

    /// How to name episode `episode` of the provenance: its id when known, else `ep{index}`.
    pub fn episode_name(&self, episode: u32) -> String {
        self.episode_ids.get(episode as usize).cloned().unwrap_or_else(|| format!("ep{episode}"))
    }

    /// The input alphabet.
    pub fn inputs(&self) -> &Alphabet<I> {
        &self.inputs
    }
    /// The output alphabet (empty when outputs are continuous actions).
    pub fn outputs(&self) -> &Alphabet<O> {
        &self.outputs
    }
    /// The initial state.
    pub fn initial(&self) -> StateId {
        self.initial
    }
    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.states.len()
    }
    /// The states `0..num_states()`.
    pub fn state_ids(&self) -> impl ExactSizeIterator<Item = StateId> + Clone {
        (0..self.states.len() as u32).map(StateId)
    }
    /// The state record of `s`.
    pub fn state(&self, s: StateId) -> &PmmState {
        &self.states[s.index()]
    }
    /// All state records.
    pub fn states(&self) -> &[PmmState] {
        &self.states
    }
    /// The distribution of `state` on `input` (empty when the input is not enabled).
    #[inline]
    pub fn distribution(&self, state: StateId, input: SymbolIdx) -> &[PmmBranch] {
        &self.dist[state.index() * self.inputs.len() + input.index()]
    }
    /// Inputs enabled in `state` (non-empty distribution).
    pub fn enabled(&self, state: StateId) -> impl Iterator<Item = SymbolIdx> + '_ {
        self.inputs.indices().filter(move |&i| !self.distribution(state, i).is_empty())
    }
    /// Number of (state, input, output, next) branches.
    pub fn num_branches(&self) -> usize {
        self.dist.iter().map(Vec::len).sum()
    }
    /// δ(·|q, σ): the next-state distribution, summed over outputs, sorted by state.
    pub fn next_state_marginal(&self, state: StateId, input: SymbolIdx) -> Vec<(StateId, f64)> {
        let mut m: std::collections::BTreeMap<StateId, f64> = Default::default();
        for b in self.distribution(state, input) {
            *m.entry(b.to).or_default() += b.prob;
        }
        m.into_iter().collect()
    }
    /// λ(·|q, σ): the output distribution, summed over next states, sorted by output.
    pub fn output_marginal(&self, state: StateId, input: SymbolIdx) -> Vec<(Option<SymbolIdx>, f64)> {
        let mut m: std::collections::BTreeMap<Option<SymbolIdx>, f64> = Default::default();
        for b in self.distribution(state, input) {
            *m.entry(b.output).or_default() += b.prob;
        }
        m.into_iter().collect()
    }
    /// Whether every (state, input) has exactly one branch (the PMM is a deterministic Mealy
    /// machine in disguise).
    pub fn is_deterministic(&self) -> bool {
        self.dist.iter().all(|d| d.len() <= 1)
    }
    /// Whether every input is enabled in every state.
    pub fn is_complete(&self) -> bool {
        self.dist.iter().all(|d| !d.is_empty())
    }
    /// Decomposes into parts (for transformations that rebuild with [`Pmm::from_parts`]).
    #[allow(clippy::type_complexity)]
    pub fn into_parts(self) -> (Alphabet<I>, Alphabet<O>, StateId, Vec<PmmState>, Vec<Vec<PmmBranch>>) {
        (self.inputs, self.outputs, self.initial, self.states, self.dist)
    }
}
