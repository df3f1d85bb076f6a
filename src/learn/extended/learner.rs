//! Algorithm 1 of the ENAP paper: closedness loop, hypothesis, non-deterministic EQ, stable-phase
//! pruning. See the module docs of [`super`] for the precise reading of the paper used here.

use std::collections::{BTreeSet, HashMap};
use std::time::Instant;

use rayon::prelude::*;

use super::database::EmbeddingDatabase;
use super::encoder::HistoryEmbeddings;
use super::{ActionCheck, CexRows, Closedness, EqOrder, ExtendedConfig, ExtendedError, NisScope, PruneRule, Support};
use crate::automata::{Alphabet, EdgeStats, Pmm, PmmBranch, PmmState, Provenance, StateId, SymbolIdx};
use crate::data::Dataset;

/// One edge (q, c, q') of a hypothesis with the steps that support it.
#[derive(Clone, Debug, PartialEq)]
pub struct HypothesisEdge {
    /// Source node.
    pub from: u32,
    /// Input symbol.
    pub input: SymbolIdx,
    /// Destination node.
    pub to: u32,
    /// Global rows of the steps taking this edge, ascending.
    pub rows: Vec<u32>,
    /// Mean action.
    pub mean: Vec<f64>,
    /// Per-dimension (population) variance of the actions.
    pub var: Vec<f64>,
    /// Inputs observed right after the edge, ascending.
    pub nis: Vec<SymbolIdx>,
}

/// A hypothesis: nodes `0..num_nodes` (0 = the empty history), edges sorted by (from, input, to),
/// and the node every step of the dataset ends in.
#[derive(Clone, Debug, PartialEq)]
pub struct Hypothesis {
    num_nodes: usize,
    edges: Vec<HypothesisEdge>,
    /// (from, input) -> range of `edges`.
    index: HashMap<(u32, u32), (u32, u32)>,
    /// Node reached by each step (global row).
    row_node: Vec<u32>,
    /// With [`Support::Similar`]: the nodes each step leaves (CSR over rows); `None`: each step
    /// leaves the node its previous step reached (q0 for a first step).
    sources: Option<StepSources>,
    /// What the edges' next-input sets hold.
    nis: NisScope,
}

/// The nodes each step leaves, as one flat list with per-row offsets.
#[derive(Clone, Debug, PartialEq)]
struct StepSources {
    start: Vec<u32>,
    nodes: Vec<u32>,
}

impl StepSources {
    fn of(&self, r: usize) -> &[u32] {
        &self.nodes[self.start[r] as usize..self.start[r + 1] as usize]
    }
    fn from_lists(lists: impl Iterator<Item = Vec<u32>>) -> Self {
        let mut start = vec![0u32];
        let mut nodes = Vec::new();
        for mut l in lists {
            l.sort_unstable();
            l.dedup();
            nodes.extend(l);
            start.push(nodes.len() as u32);
        }
        Self { start, nodes }
    }
}

impl Hypothesis {
    /// Builds the hypothesis of a node assignment (`raw[r]` = node after step `r`; any ids, node 0
    /// reserved for the empty history): each step leaves the node of the previous step (q0 for a
    /// first step); δ by normalised frequency, action statistics, per-edge NIS, provenance. Nodes
    /// are renumbered breadth-first from q0.
    pub fn from_assignment(data: &Dataset, raw: &[u32]) -> Self {
        Self::build(data, raw.iter().copied(), None, NisScope::Edge)
    }

    /// Builds a hypothesis in which step `r` leaves every node of `sources[r]` (Eq. 2 support)
    /// or, without `sources`, the node of the previous step; `raw[r]` is the node it reaches
    /// (read once, in row order: a caller can map another table on the fly instead of
    /// copying it).
    fn build(
        data: &Dataset,
        raw: impl IntoIterator<Item = u32>,
        sources: Option<&StepSources>,
        nis_scope: NisScope,
    ) -> Self {
        let symbols = data.symbols().expect("checked by the learner");
        let n = data.num_steps();
        let mut renum: HashMap<u32, u32> = HashMap::new();
        renum.insert(0, 0);
        let mut row_node = Vec::with_capacity(n);
        for x in raw {
            let next = renum.len() as u32;
            row_node.push(*renum.entry(x).or_insert(next));
        }
        let sources: Option<StepSources> = sources.map(|s| {
            StepSources::from_lists((0..n).map(|r| {
                s.of(r)
                    .iter()
                    .map(|x| {
                        let next = renum.len() as u32;
                        *renum.entry(*x).or_insert(next)
                    })
                    .collect()
            }))
        });
        let num_nodes = renum.len();
        let d = data.action_dim();
        let mut slot: HashMap<(u32, u32, u32), usize> = HashMap::new();
        let mut acc: Vec<(HypothesisEdge, Vec<f64>)> = Vec::new();
        let mut nis: Vec<BTreeSet<u32>> = Vec::new();
        // The steps each edge leaves from, counted first so that every edge's row list is
        // allocated once at its size (grown by doubling, the lists held up to twice their rows:
        // 4 MB more at a million steps, at the peak of the run).
        let mut count: Vec<usize> = Vec::new();
        // Every step an edge is built from, in row order: (source node, row, end of its episode).
        let each_edge_step = |visit: &mut dyn FnMut(u32, usize, usize)| {
            for ep in data.episodes() {
                let rows = ep.rows();
                for r in rows.clone() {
                    let prev = [if r == rows.start { 0 } else { row_node[r - 1] }];
                    let from_nodes: &[u32] = match &sources {
                        Some(s) => s.of(r),
                        None => &prev,
                    };
                    for &from in from_nodes {
                        visit(from, r, rows.end);
                    }
                }
            }
        };
        each_edge_step(&mut |from, r, _| {
            let i = *slot.entry((from, symbols[r].0, row_node[r])).or_insert_with(|| {
                count.push(0);
                count.len() - 1
            });
            count[i] += 1;
        });
        each_edge_step(&mut |from, r, end| {
            let i = slot[&(from, symbols[r].0, row_node[r])];
            // Edges are numbered in the order the count met them, which is this order.
            if i == acc.len() {
                acc.push((
                    HypothesisEdge {
                        from,
                        input: symbols[r],
                        to: row_node[r],
                        rows: Vec::with_capacity(count[i]),
                        mean: vec![0.0; d],
                        var: vec![0.0; d],
                        nis: Vec::new(),
                    },
                    vec![0.0; d],
                ));
                nis.push(BTreeSet::new());
            }
            let (e, m2) = &mut acc[i];
            e.rows.push(r as u32);
            // Welford: numerically stable, and sequential in row order, hence deterministic.
            let k = e.rows.len() as f64;
            for (j, &a) in data.action(r).iter().enumerate() {
                let delta = a - e.mean[j];
                e.mean[j] += delta / k;
                m2[j] += delta * (a - e.mean[j]);
            }
            if r + 1 < end {
                nis[i].insert(symbols[r + 1].0);
            }
        });
        let mut edges: Vec<HypothesisEdge> = acc
            .into_iter()
            .zip(nis)
            .map(|((mut e, m2), nis)| {
                let k = e.rows.len() as f64;
                e.var = m2.into_iter().map(|x| (x / k).max(0.0)).collect();
                e.nis = nis.into_iter().map(SymbolIdx).collect();
                e
            })
            .collect();
        edges.sort_by_key(|e| (e.from, e.input, e.to));
        // Renumber nodes breadth-first from q0 (inputs in alphabet order, then targets), so the
        // numbering follows the structure rather than the order of the data.
        let mut order = vec![u32::MAX; num_nodes];
        order[0] = 0;
        let mut queue = std::collections::VecDeque::from([0u32]);
        let mut next_id = 1;
        let mut first_edge = vec![usize::MAX; num_nodes];
        for (i, e) in edges.iter().enumerate().rev() {
            first_edge[e.from as usize] = i;
        }
        while let Some(q) = queue.pop_front() {
            let mut i = first_edge[q as usize];
            while i < edges.len() && edges[i].from == q {
                let to = edges[i].to as usize;
                if order[to] == u32::MAX {
                    order[to] = next_id;
                    next_id += 1;
                    queue.push_back(to as u32);
                }
                i += 1;
            }
        }
        // Every node is reached when each step leaves the node of its previous step; with Eq. 2
        // support a node might not be (no case is known): it is numbered after the reached ones.
        debug_assert!(sources.is_some() || next_id as usize == num_nodes, "every node is reached by some episode");
        for o in order.iter_mut().filter(|o| **o == u32::MAX) {
            *o = next_id;
            next_id += 1;
        }
        for e in &mut edges {
            e.from = order[e.from as usize];
            e.to = order[e.to as usize];
        }
        for q in &mut row_node {
            *q = order[*q as usize];
        }
        let sources = sources
            .map(|s| StepSources { start: s.start, nodes: s.nodes.into_iter().map(|q| order[q as usize]).collect() });
        edges.sort_by_key(|e| (e.from, e.input, e.to));
        let mut index = HashMap::new();
        let mut i = 0;
        while i < edges.len() {
            let mut j = i;
            while j < edges.len() && edges[j].from == edges[i].from && edges[j].input == edges[i].input {
                j += 1;
            }
            index.insert((edges[i].from, edges[i].input.0), (i as u32, j as u32));
            i = j;
        }
        if nis_scope == NisScope::Node {
            // NIS(q′): the inputs q′ accepts (its outgoing edges), on every edge into q′.
            let mut accepts: Vec<Vec<SymbolIdx>> = vec![Vec::new(); num_nodes];
            for e in &edges {
                let a = &mut accepts[e.from as usize];
                if a.last() != Some(&e.input) {
                    a.push(e.input);
                }
            }
            for e in &mut edges {
                e.nis = accepts[e.to as usize].clone();
                e.nis.sort_unstable();
            }
        }
        Self { num_nodes, edges, index, row_node, sources, nis: nis_scope }
    }

    /// The same steps with nodes renamed by `map` (merged nodes share a name): rebuilt, so
    /// distributions, statistics and NIS are recomputed and empty edges disappear.
    fn remap(&self, data: &Dataset, map: impl Fn(u32) -> u32) -> Self {
        let raw: Vec<u32> = self.row_node.iter().map(|&q| map(q)).collect();
        let sources = self.sources.as_ref().map(|s| {
            StepSources::from_lists((0..self.row_node.len()).map(|r| s.of(r).iter().map(|&q| map(q)).collect()))
        });
        Self::build(data, raw, sources.as_ref(), self.nis)
    }

    /// Number of nodes.
    pub fn num_nodes(&self) -> usize {
        self.num_nodes
    }
    /// The edges, sorted by (from, input, to).
    pub fn edges(&self) -> &[HypothesisEdge] {
        &self.edges
    }
    /// The node each step ends in.
    pub fn row_nodes(&self) -> &[u32] {
        &self.row_node
    }
    /// The edges leaving `from` on `input`.
    pub fn out_edges(&self, from: u32, input: SymbolIdx) -> &[HypothesisEdge] {
        match self.index.get(&(from, input.0)) {
            Some(&(a, b)) => &self.edges[a as usize..b as usize],
            None => &[],
        }
    }

    /// The hypothesis as a [`Pmm`]: outputs are continuous (`output: None`), every branch has
    /// its [`EdgeStats`].
    pub fn to_pmm(&self, data: &Dataset) -> Pmm {
        let inputs: Alphabet<String> = data.inputs().clone();
        let k = inputs.len();
        let mut dist: Vec<Vec<PmmBranch>> = vec![Vec::new(); self.num_nodes * k];
        for e in &self.edges {
            dist[e.from as usize * k + e.input.index()].push(PmmBranch {
                output: None,
                to: StateId(e.to),
                prob: 0.0,
                stats: Some(Box::new(EdgeStats {
                    count: e.rows.len() as u64,
                    action_mean: e.mean.clone(),
                    action_var: e.var.clone(),
                    nis: e.nis.clone(),
                    provenance: e
                        .rows
                        .iter()
                        .map(|&r| {
                            let (ep, t) = data.locate(r as usize);
                            Provenance { episode: ep as u32, step: t as u32 }
                        })
                        .collect(),
                })),
            });
        }
        for d in &mut dist {
            let total: u64 = d.iter().map(|b| b.stats.as_ref().map_or(0, |s| s.count)).sum();
            for b in d.iter_mut() {
                b.prob = b.stats.as_ref().map_or(0, |s| s.count) as f64 / total as f64;
            }
        }
        let states = (0..self.num_nodes).map(|i| PmmState { label: format!("q{i}"), props: Vec::new() }).collect();
        Pmm::from_parts(inputs, Alphabet::default(), StateId(0), states, dist)
            .expect("a learned hypothesis is a valid PMM by construction")
            .with_episode_ids(data.episode_ids().to_vec())
    }
}

/// Where the non-deterministic EQ failed: no path of the hypothesis explains the episode's
/// first `step + 1` steps.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EqFailure {
    /// Episode index.
    pub episode: usize,
    /// The first step no path survives (the counterexample is the symbol prefix c_0 … c_step).
    pub step: usize,
}

/// Whether `action` fits `edge`: near its mean ([`ActionCheck::Mean`]), or near one of the actions
/// behind it, read from `train` ([`ActionCheck::Nearest`]). `own_row` is the step's row in
/// `train` when the step is training data (its own action is on the edge: distance 0).
fn action_fits(
    train: &Dataset,
    edge: &HypothesisEdge,
    action: &[f64],
    own_row: Option<usize>,
    config: &ExtendedConfig,
) -> bool {
    let dist2 = |b: &[f64]| action.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
    let tol2 = config.action_tol * config.action_tol;
    match config.action_check {
        ActionCheck::Mean => dist2(&edge.mean) <= tol2,
        ActionCheck::Nearest => {
            own_row.is_some_and(|r| edge.rows.binary_search(&(r as u32)).is_ok())
                || edge.rows.iter().any(|&s| dist2(train.action(s as usize)) <= tol2)
        }
    }
}

/// Tracks every path of `hyp` (learned from `train`) consistent with episode `e` of `data`
/// (symbols, and actions within the tolerance); returns the first step where none survives.
fn track(
    train: &Dataset,
    data: &Dataset,
    is_train: bool,
    hyp: &Hypothesis,
    e: usize,
    config: &ExtendedConfig,
) -> Option<usize> {
    let symbols = data.symbols().expect("checked by the learner");
    let mut current: Vec<u32> = vec![0];
    let mut next: Vec<u32> = Vec::new();
    for (t, r) in data.episode_range(e).enumerate() {
        next.clear();
        for &q in &current {
            for edge in hyp.out_edges(q, symbols[r]) {
                if action_fits(train, edge, data.action(r), is_train.then_some(r), config) {
                    next.push(edge.to);
                }
            }
        }
        if next.is_empty() {
            return Some(t);
        }
        next.sort_unstable();
        next.dedup();
        std::mem::swap(&mut current, &mut next);
    }
    None
}

/// Tracks every path of `hyp` consistent with episode `e` (symbols, and actions within the
/// tolerance); returns the first step where none survives.
pub fn track_episode(data: &Dataset, hyp: &Hypothesis, e: usize, config: &ExtendedConfig) -> Option<usize> {
    track(data, data, true, hyp, e, config)
}

/// The EQ on episodes the hypothesis was not learned from: every episode of `held_out` that
/// `hyp` (learned from `train`) cannot explain, shortest failing prefix first (ties: lowest
/// episode). `held_out` must use `train`'s input alphabet (see [`Dataset::split_held_out`]).
pub fn held_out_failures(
    train: &Dataset,
    held_out: &Dataset,
    hyp: &Hypothesis,
    config: &ExtendedConfig,
) -> Vec<EqFailure> {
    failures(train, held_out, false, hyp, config)
}

/// Every episode of `data` that `hyp` (learned from `train`) cannot explain, shortest failing
/// prefix first (ties: lowest episode).
fn failures(
    train: &Dataset,
    data: &Dataset,
    is_train: bool,
    hyp: &Hypothesis,
    config: &ExtendedConfig,
) -> Vec<EqFailure> {
    let mut v: Vec<EqFailure> = (0..data.num_episodes())
        .into_par_iter()
        .filter_map(|e| track(train, data, is_train, hyp, e, config).map(|step| EqFailure { episode: e, step }))
        .collect();
    v.sort_by_key(|f| (f.step, f.episode));
    v
}

/// The non-deterministic EQ over every episode: the counterexample [`ExtendedConfig::eq_order`]
/// picks (by default the shortest failing prefix, ties: lowest episode).
pub fn equivalence_query(data: &Dataset, hyp: &Hypothesis, config: &ExtendedConfig) -> Option<EqFailure> {
    equivalence_failures(data, hyp, config).into_iter().next()
}

/// Every episode the hypothesis fails, in the order of [`ExtendedConfig::eq_order`]: shortest
/// failing prefix first (ties: lowest episode), or by episode.
pub fn equivalence_failures(data: &Dataset, hyp: &Hypothesis, config: &ExtendedConfig) -> Vec<EqFailure> {
    let mut v = failures(data, data, true, hyp, config);
    if config.eq_order == EqOrder::FirstEpisode {
        v.sort_by_key(|f| f.episode);
    }
    v
}

/// A counterexample returned by the EQ and what it added to 𝒰.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CounterexampleInfo {
    /// Episode index.
    pub episode: usize,
    /// Episode id.
    pub episode_id: String,
    /// First failing step.
    pub step: usize,
    /// The failing symbol prefix c_0 … c_step.
    pub prefix: Vec<String>,
    /// How many of its prefixes became new representatives.
    pub added: usize,
}

/// The hypothesis after one round of the main loop.
#[derive(Clone, Debug, PartialEq)]
pub struct IterationSnapshot {
    /// Round, from 1.
    pub round: usize,
    /// |𝒰| after the closedness loop.
    pub representatives: usize,
    /// The hypothesis.
    pub pmm: Pmm,
    /// The EQ's counterexample (`None`: the hypothesis passed).
    pub counterexample: Option<CounterexampleInfo>,
}

/// Figures of one learning run.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LearnStats {
    /// Encoder name.
    pub encoder: String,
    /// Episodes and steps learned from.
    pub episodes: usize,
    /// Total steps.
    pub steps: usize,
    /// Main-loop rounds (hypotheses built and tested).
    pub rounds: usize,
    /// Final |𝒰|.
    pub representatives: usize,
    /// Node count of the hypothesis of every round, in order (before pruning).
    pub hypotheses: Vec<usize>,
    /// The counterexample of every round that failed the EQ, in order, as its input symbols.
    pub counterexamples: Vec<Vec<String>>,
    /// Whether the last hypothesis before pruning passed the EQ on every episode.
    pub eq_passed: bool,
    /// Whether the loop stopped because a counterexample added no new representative.
    pub stalled: bool,
    /// Nodes before stable-phase pruning.
    pub states_before_pruning: usize,
    /// Nodes merged by pruning.
    pub merged_by_pruning: usize,
    /// Final states and branches.
    pub states: usize,
    /// Final (state, input, next state) branches.
    pub transitions: usize,
    /// Seconds spent encoding histories.
    pub encode_seconds: f64,
    /// Seconds spent in the algorithm (closedness, hypotheses, EQ, pruning).
    pub learn_seconds: f64,
    /// Of which: building the database and the closedness loops.
    pub closure_seconds: f64,
    /// Of which: building hypotheses.
    pub hypothesis_seconds: f64,
    /// Of which: equivalence queries.
    pub eq_seconds: f64,
    /// Of which: pruning and the final replay.
    pub prune_seconds: f64,
}

/// The result of [`super::learn_pmm`].
#[derive(Clone, Debug, PartialEq)]
pub struct LearnedPmm {
    /// The final PMM.
    pub pmm: Pmm,
    /// The final hypothesis (edges with their rows, and the state after every step).
    pub hypothesis: Hypothesis,
    /// Figures.
    pub stats: LearnStats,
    /// The hypothesis of every round (when [`ExtendedConfig::record_iterations`] is set).
    pub iterations: Vec<IterationSnapshot>,
}

impl LearnedPmm {
    /// The state each step of the dataset ends in (global row order).
    pub fn step_states(&self) -> impl ExactSizeIterator<Item = StateId> + '_ {
        self.hypothesis.row_nodes().iter().map(|&q| StateId(q))
    }
}

/// The extended L* on one dataset, step by step (use [`super::learn_pmm`] for the whole loop).
#[derive(Debug)]
pub struct ExtendedLStar<'d> {
    data: &'d Dataset,
    db: EmbeddingDatabase,
    config: ExtendedConfig,
}

impl<'d> ExtendedLStar<'d> {
    /// Starts from embeddings of `data` (one row per step) with 𝒰 holding only the empty history.
    pub fn new(
        data: &'d Dataset,
        embeddings: HistoryEmbeddings,
        config: ExtendedConfig,
    ) -> Result<Self, ExtendedError> {
        if data.symbols().is_none() {
            return Err(ExtendedError::NoSymbols { file: data.source().display().to_string() });
        }
        if embeddings.len() != data.num_steps() {
            return Err(ExtendedError::EmbeddingRows { rows: embeddings.len(), steps: data.num_steps() });
        }
        if !(config.tau_sim.is_finite() && config.tau_sim > -1.0 && config.tau_sim <= 1.0) {
            return Err(ExtendedError::BadConfig(format!("tau_sim must be in (-1, 1], got {}", config.tau_sim)));
        }
        if !(config.action_tol.is_finite() && config.action_tol >= 0.0) {
            return Err(ExtendedError::BadConfig(format!("action_tol must be ≥ 0, got {}", config.action_tol)));
        }
        Ok(Self { data, db: EmbeddingDatabase::new(embeddings), config })
    }

    /// The embedding database.
    pub fn database(&self) -> &EmbeddingDatabase {
        &self.db
    }

    /// Phase 1, closedness: every history reachable from 𝒰 (its source history is τ-similar to a
    /// representative) must itself be τ-similar to one; a dissimilar one joins 𝒰. Scanning rows
    /// in dataset order visits each history after its source, so one pass closes 𝒰. With
    /// [`Closedness::Initial`] only the first step of each episode is examined.
    /// Returns how many representatives were added.
    pub fn close(&mut self) -> usize {
        match self.config.closedness {
            Closedness::All => self.db.close(self.config.tau_sim),
            Closedness::Initial => {
                let starts: Vec<usize> =
                    (0..self.data.num_episodes()).map(|e| self.data.episode_range(e).start).collect();
                self.db.close_rows(self.config.tau_sim, &starts)
            }
        }
    }

    /// The hypothesis of the current (closed) 𝒰: each step goes to its nearest representative and
    /// leaves the node of its previous step ([`Support::Nearest`]) or every node whose
    /// representative its previous history is τ-similar to ([`Support::Similar`], Eq. 2).
    pub fn hypothesis(&mut self) -> Hypothesis {
        match self.config.support {
            Support::Nearest => {
                // Node `rep + 1` for each row, read straight from the database (a copy of the
                // per-row table was 4 MB at a million steps, at the peak of the run).
                let nearest = self.db.nearest_all_ref();
                Hypothesis::build(self.data, nearest.iter().map(|x| x.wrapping_add(1)), None, self.config.nis)
            }
            Support::Similar => {
                let raw: Vec<u32> = self.db.nearest_any().into_iter().map(|x| x.wrapping_add(1)).collect();
                let (db, data, tau) = (&self.db, self.data, self.config.tau_sim);
                let lists: Vec<Vec<u32>> = (0..data.num_steps())
                    .into_par_iter()
                    .map(|r| {
                        if data.locate(r).1 == 0 {
                            vec![0]
                        } else {
                            db.similar_reps(r - 1, tau).into_iter().map(|id| id + 1).collect()
                        }
                    })
                    .collect();
                let sources = StepSources::from_lists(lists.into_iter());
                Hypothesis::build(self.data, raw, Some(&sources), self.config.nis)
            }
        }
    }

    /// Phase 2: the non-deterministic EQ over every episode.
    pub fn equivalence(&self, hyp: &Hypothesis) -> Option<EqFailure> {
        equivalence_query(self.data, hyp, &self.config)
    }

    /// Every failing episode, shortest failing prefix first.
    pub fn equivalence_failures(&self, hyp: &Hypothesis) -> Vec<EqFailure> {
        equivalence_failures(self.data, hyp, &self.config)
    }

    /// Adds the histories h(τ\[:j\]), j = 1 … step + 1, of a counterexample to 𝒰: those not already
    /// represented by an identical direction ([`CexRows::New`]) or those with cosine < τ_sim to
    /// every representative ([`CexRows::Dissimilar`]), in order. Returns how many were added.
    pub fn add_counterexample(&mut self, cex: &EqFailure) -> usize {
        let start = self.data.episode_range(cex.episode).start;
        let mut added = 0;
        for r in start..=start + cex.step {
            let new = match self.config.cex_rows {
                CexRows::New => !self.db.is_duplicate(r),
                CexRows::Dissimilar => self.db.best_similarity_now(r) < self.config.tau_sim,
            };
            if new {
                self.db.add_representative(r);
                added += 1;
            }
        }
        added
    }

    /// Runs Algorithm 1 to the end (closedness, hypothesis, EQ, counterexamples; then pruning).
    pub fn run(mut self) -> (Hypothesis, LearnStats, Vec<IterationSnapshot>) {
        let mut stats =
            LearnStats { episodes: self.data.num_episodes(), steps: self.data.num_steps(), ..Default::default() };
        let mut snapshots = Vec::new();
        let hyp = loop {
            stats.rounds += 1;
            let t = Instant::now();
            self.close();
            stats.closure_seconds += t.elapsed().as_secs_f64();
            let reps_closed = self.db.representatives().len();
            let t = Instant::now();
            let hyp = self.hypothesis();
            stats.hypothesis_seconds += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let failures = equivalence_failures(self.data, &hyp, &self.config);
            stats.eq_seconds += t.elapsed().as_secs_f64();
            // The shortest failing prefix that teaches something: a counterexample whose histories
            // are all represented already (an identical direction is in 𝒰) cannot change the
            // hypothesis, so the next failing episode is tried.
            let mut info = None;
            let mut stop = true;
            stats.hypotheses.push(hyp.num_nodes());
            if let Some(first) = failures.first() {
                let chosen = failures.iter().find_map(|f| {
                    let added = self.add_counterexample(f);
                    (added > 0).then_some((f, added))
                });
                let (f, added) = chosen.unwrap_or((first, 0));
                let syms = self.data.symbols().expect("checked");
                let start = self.data.episode_range(f.episode).start;
                let prefix: Vec<String> =
                    (start..=start + f.step).map(|r| self.data.inputs().symbol(syms[r]).clone()).collect();
                stats.counterexamples.push(prefix.clone());
                info = Some(CounterexampleInfo {
                    episode: f.episode,
                    episode_id: self.data.episode_ids()[f.episode].clone(),
                    step: f.step,
                    prefix,
                    added,
                });
                stats.stalled = added == 0;
                stop = added == 0 || stats.rounds >= self.config.max_rounds;
            } else {
                stats.eq_passed = true;
            }
            if self.config.record_iterations {
                snapshots.push(IterationSnapshot {
                    round: stats.rounds,
                    representatives: reps_closed,
                    pmm: hyp.to_pmm(self.data),
                    counterexample: info,
                });
            }
            if stop {
                break hyp;
            }
        };
        stats.representatives = self.db.representatives().len();
        stats.states_before_pruning = hyp.num_nodes();
        // Pruning works on the hypothesis alone: the database (embeddings and per-row matches,
        // the largest tables of the run) goes first.
        let Self { data, db, config } = self;
        drop(db);
        let t = Instant::now();
        let hyp = if config.prune { prune(data, hyp, config.prune_rule) } else { hyp };
        stats.prune_seconds = t.elapsed().as_secs_f64();
        stats.merged_by_pruning = stats.states_before_pruning - hyp.num_nodes();
        stats.states = hyp.num_nodes();
        stats.transitions = hyp.edges().len();
        (hyp, stats, snapshots)
    }
}

/// Phase 3, stable-phase pruning: when node q has a self-loop on c and an edge q –c→ q′ (q′ ≠ q),
/// q′ is a continuation of the same stable phase and is merged into q — with
/// [`PruneRule::NisOnly`] only when both edges have next-input set exactly {c}. Merges are applied
/// to the steps (the node each reaches and, with Eq. 2 support, the nodes each leaves) and the
/// hypothesis rebuilt (which recomputes every distribution, drops edges no step takes and nodes no
/// step reaches), until no merge applies.
pub fn prune(data: &Dataset, mut hyp: Hypothesis, rule: PruneRule) -> Hypothesis {
    loop {
        let mut parent: Vec<u32> = (0..hyp.num_nodes() as u32).collect();
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        let mut merged = false;
        let only = |e: &HypothesisEdge| rule == PruneRule::SelfLoop || (e.nis.len() == 1 && e.nis[0] == e.input);
        let mut i = 0;
        let edges = hyp.edges();
        while i < edges.len() {
            let mut j = i;
            while j < edges.len() && edges[j].from == edges[i].from && edges[j].input == edges[i].input {
                j += 1;
            }
            let group = &edges[i..j];
            let q = group[0].from;
            if group.iter().any(|e| e.to == q && only(e)) {
                for e in group.iter().filter(|e| e.to != q && only(e)) {
                    let (a, b) = (find(&mut parent, q), find(&mut parent, e.to));
                    if a != b && b != 0 {
                        parent[b as usize] = a;
                        merged = true;
                    }
                }
            }
            i = j;
        }
        if !merged {
            return hyp;
        }
        let map: Vec<u32> = (0..hyp.num_nodes() as u32).map(|q| find(&mut parent, q)).collect();
        hyp = hyp.remap(data, |q| map[q as usize]);
    }
}

/// Runs the whole algorithm on precomputed embeddings.
pub fn learn_from_embeddings(
    data: &Dataset,
    embeddings: HistoryEmbeddings,
    encoder_name: &str,
    config: &ExtendedConfig,
) -> Result<LearnedPmm, ExtendedError> {
    let t0 = Instant::now();
    let learner = ExtendedLStar::new(data, embeddings, config.clone())?;
    let setup = t0.elapsed().as_secs_f64();
    let (hypothesis, mut stats, iterations) = learner.run();
    stats.encoder = encoder_name.to_string();
    stats.closure_seconds += setup;
    let t = Instant::now();
    let pmm = hypothesis.to_pmm(data);
    stats.prune_seconds += t.elapsed().as_secs_f64();
    stats.learn_seconds = t0.elapsed().as_secs_f64();
    Ok(LearnedPmm { pmm, hypothesis, stats, iterations })
}
