//! The ENAP extended L*: a probabilistic Mealy machine (PMM) from recorded trajectories.
//!
//! Use this when you have demonstrations (episodes of input symbol + continuous action) and
//! want the task automaton behind them: states are task phases, edges carry δ(q'|q,c), the action
//! statistics λ (count, mean a_base, variance), the next-input set NIS and the provenance of
//! every step. For discrete traces and a passive state-merging baseline see Alergia instead.
//!
//! ```text
//! let data = Dataset::read("demos.jsonl")?;
//! let learned = learn_pmm(&data, &ExtendedConfig::default())?;   // window:1 encoder by default
//! println!("{} states", learned.pmm.num_states());
//! ```
//!
//! # How the paper's Algorithm 1 is read here
//!
//! By default ([`Rules::Enap`]) as listed below. Each reading switch of [`ExtendedConfig`]
//! (closedness, support, EQ order, action check, counterexample rows, NIS scope, pruning rule)
//! gives the paper's reading instead; [`ExtendedConfig::paper`] sets those under which the
//! appendix's FrozenLake walkthrough happens round by round, [`ExtendedConfig::algorithm1`] the
//! text taken literally. The book's page "Departures from the paper" lists every difference.
//!
//! - **Database ℋ.** A [`HistoryEncoder`] maps the history through every step to an embedding
//!   (row `r` = the state after step `r`); the empty history is node 0 (`q0`), shared by all
//!   episodes. Representatives 𝒰 are rows; node `i + 1` is representative `i`.
//! - **Generalised MQ_D(u)** ([`EmbeddingDatabase::similar_rows`]): the steps whose history is
//!   τ_sim-cosine-similar to u. By default a step is *assigned* to its nearest representative
//!   (ties: the earlier one), so nodes partition the steps; [`Support::Similar`] uses Eq. 2
//!   itself ([`EmbeddingDatabase::similar_reps`]): a step leaves every node it is similar to.
//! - **Closedness** ([`ExtendedLStar::close`]): a reachable next-step embedding that has cosine
//!   < τ_sim with every representative joins 𝒰 (the authors' rule). Rows are visited in dataset
//!   order, so every history is checked after its source; one pass closes 𝒰
//!   ([`Closedness::Initial`]: only the first step of each episode is examined).
//! - **Hypothesis** ([`Hypothesis::from_assignment`]): edge (q, c, q′) for every step whose source
//!   history is in q, whose symbol is c and whose history lands in q′; δ by normalised frequency,
//!   Welford mean/variance of the actions (a_base(q, c) is the count-weighted mean over q′), NIS =
//!   the symbols seen right after the edge ([`NisScope::Node`]: the inputs q′ accepts).
//! - **Non-deterministic EQ** ([`equivalence_query`]): every episode is tracked along *all* paths
//!   consistent with its symbols; an edge admits a step if the action is within `action_tol` (L2)
//!   of an action stored on the edge ([`ActionCheck::Nearest`], the authors' code) or of the edge
//!   mean ([`ActionCheck::Mean`], the paper's text). The shortest failing prefix over all episodes
//!   ([`EqOrder::FirstEpisode`]: the first failing episode) is the counterexample (the next one if
//!   it teaches nothing); all its histories h(τ\[:j\]), j ≤ t + 1, join 𝒰 (unless an identical
//!   direction is already there; [`CexRows::Dissimilar`]: unless one with cosine ≥ τ_sim is).
//!   Under full closedness and nearest support, with `Nearest` a hypothesis built from the same episodes always
//!   passes, so the loop ends after one round; `Mean` splits edges whose actions disagree.
//!   A counterexample that adds nothing stops the loop (reported as `stalled`).
//! - **Stable-phase pruning** ([`prune`]): a self-loop q –c→ q and an edge q –c→ q′ whose
//!   next-input sets are both exactly {c} ([`PruneRule::SelfLoop`]: whatever their NIS) merge q′
//!   into q; then the episodes are replayed, which drops empty edges and unreachable nodes.
//!
//! Everything is deterministic: the same dataset, encoder, seed and configuration give the same
//! PMM, byte for byte.

mod database;
mod encoder;
mod learner;
pub mod pipeline;

use std::fmt::Write as _;

pub use database::{EmbeddingDatabase, RepId, NO_REP};
pub use encoder::{
    dot_product, DatasetEmbeddings, EncoderSpec, ExactEncoder, HistoryEmbeddings, HistoryEncoder, RandomRnnConfig,
    RandomRnnEncoder, WindowEncoder,
};
pub use learner::{
    equivalence_failures, equivalence_query, held_out_failures, learn_from_embeddings, prune, track_episode,
    CounterexampleInfo, EqFailure, ExtendedLStar, Hypothesis, HypothesisEdge, IterationSnapshot, LearnStats,
    LearnedPmm,
};
pub use pipeline::{HeldOutReport, PipelineError, PmmPipeline, Prepared};

use crate::automata::Pmm;
use crate::data::Dataset;

/// How the EQ compares a step's action with an edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ActionCheck {
    /// Within tolerance of *some* action stored on the edge (the authors' released code).
    #[default]
    Nearest,
    /// Within tolerance of the edge's mean action a_base (the paper's text).
    Mean,
}

/// Which next-step histories the closedness loop (Algorithm 1, lines 7–14) examines.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Closedness {
    /// Every history reachable from 𝒰 through the database, until none is left dissimilar to
    /// all of 𝒰 (Algorithm 1 as written; enap's default). With every history reachable, a closed
    /// 𝒰 covers every step, so the training episodes always have a path.
    #[default]
    All,
    /// Only the successors of the empty history (the first step of every episode); every other
    /// representative comes from a counterexample. The reading under which the paper's FrozenLake
    /// walkthrough can happen (its first counterexample is impossible under [`Closedness::All`]).
    Initial,
}

/// Which steps build the hypothesis (Algorithm 1, line 15: "from ℋ supported by 𝒰").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Support {
    /// Every step, leaving the node its previous history is nearest to (ties: the earlier
    /// representative): the nodes partition the steps (enap's default).
    #[default]
    Nearest,
    /// MQ_D of Eq. 2: a step leaves node u when its previous history has cosine ≥ τ_sim with u,
    /// so a step may leave several nodes, and a step similar to no representative builds no edge.
    /// Its destination is the nearest representative of its own history.
    Similar,
}

/// Which failing episode the EQ turns into the counterexample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EqOrder {
    /// The shortest failing prefix over all episodes; ties: the lower episode (enap's default).
    #[default]
    Shortest,
    /// The first failing episode in dataset order (Algorithm 1, lines 17–22: `break` at the first).
    FirstEpisode,
}

/// Which histories of a counterexample join 𝒰 (Algorithm 1, line 20).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CexRows {
    /// Every history h(τ\[:j\]) not already in 𝒰 as an identical direction (𝒰 is a set; enap's
    /// default, Algorithm 1 as written).
    #[default]
    New,
    /// Only those with cosine < τ_sim to every representative (the authors' released code: "a
    /// prefix becomes a new state only if its representative embedding has cosine < τ_sim with
    /// every existing one").
    Dissimilar,
}

/// What the next-input set of an edge q –c→ q′ holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum NisScope {
    /// The inputs seen right after the steps of this edge (enap's default).
    #[default]
    Edge,
    /// NIS(q′): the inputs node q′ accepts, i.e. those of its outgoing edges (the paper's
    /// definition, "all the valid input symbols accepted by node q").
    Node,
}

/// When stable-phase pruning merges q′ into q (q has a self-loop on c and an edge q –c→ q′).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PruneRule {
    /// Only when both edges have next-input set exactly {c} (the authors' released code; enap's
    /// default).
    #[default]
    NisOnly,
    /// Always (the paper's text).
    SelfLoop,
}

/// Named sets of the reading switches of [`ExtendedConfig`] (`--rules` on the command line).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Rules {
    /// enap's defaults: full closedness, nearest support, shortest counterexample, nearest action,
    /// per-edge NIS, the released code's pruning condition.
    #[default]
    Enap,
    /// The reading that reproduces the paper's FrozenLake walkthrough round by round: initial-row
    /// closedness, Eq. 2 support, first failing episode, nearest action, dissimilar counterexample
    /// histories only, per-node NIS, pruning on a self-loop.
    Paper,
    /// Algorithm 1 and the text taken literally: full closedness, Eq. 2 support, first failing
    /// episode, *mean* action, every new counterexample history, per-node NIS, pruning on a
    /// self-loop.
    Algorithm1,
}

named_choices!("action check", ActionCheck { Nearest => "nearest", Mean => "mean" });
named_choices!("closedness", Closedness { All => "all", Initial => "initial" });
named_choices!("support", Support { Nearest => "nearest", Similar => "similar" });
named_choices!("counterexample order", EqOrder { Shortest => "shortest", FirstEpisode => "first-episode" });
named_choices!("counterexample rows", CexRows { New => "new", Dissimilar => "dissimilar" });
named_choices!("NIS scope", NisScope { Edge => "edge", Node => "node" });
named_choices!("prune rule", PruneRule { NisOnly => "nis", SelfLoop => "self-loop" });
named_choices!("rules", Rules { Enap => "enap", Paper => "paper", Algorithm1 => "algorithm1" });

/// Thresholds and switches of the extended L*. Defaults are the authors' (see the book's *Design and architecture* chapter) and
/// enap's reading of Algorithm 1 ([`Rules::Enap`]); the book's "Departures" page lists every switch.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ExtendedConfig {
    /// Cosine threshold τ_sim for "the same history" (default 0.6).
    pub tau_sim: f32,
    /// EQ action tolerance, L2 in raw action space (default 0.3).
    pub action_tol: f64,
    /// Which actions of an edge the EQ compares with (default [`ActionCheck::Nearest`]).
    pub action_check: ActionCheck,
    /// Which histories closedness examines (default [`Closedness::All`]).
    pub closedness: Closedness,
    /// Which steps build the hypothesis (default [`Support::Nearest`]).
    pub support: Support,
    /// Which failing episode becomes the counterexample (default [`EqOrder::Shortest`]).
    pub eq_order: EqOrder,
    /// Which counterexample histories join 𝒰 (default [`CexRows::New`]).
    pub cex_rows: CexRows,
    /// What an edge's next-input set holds (default [`NisScope::Edge`]).
    pub nis: NisScope,
    /// When pruning merges (default [`PruneRule::NisOnly`]).
    pub prune_rule: PruneRule,
    /// Upper bound on main-loop rounds (default 100).
    pub max_rounds: usize,
    /// Apply stable-phase pruning (default true).
    pub prune: bool,
    /// Keep the hypothesis of every round in [`LearnedPmm::iterations`] (default false).
    pub record_iterations: bool,
    /// History encoder (default `window:1`).
    pub encoder: EncoderSpec,
    /// Seed of random encoders (default 0).
    pub seed: u64,
}

impl Default for ExtendedConfig {
    fn default() -> Self {
        Self {
            tau_sim: 0.6,
            action_tol: 0.3,
            action_check: ActionCheck::Nearest,
            closedness: Closedness::All,
            support: Support::Nearest,
            eq_order: EqOrder::Shortest,
            cex_rows: CexRows::New,
            nis: NisScope::Edge,
            prune_rule: PruneRule::NisOnly,
            max_rounds: 100,
            prune: true,
            record_iterations: false,
            encoder: EncoderSpec::Window(1),
            seed: 0,
        }
    }
}

impl ExtendedConfig {
    /// The default configuration with the reading switches of `rules`.
    pub fn with_rules(rules: Rules) -> Self {
        Self::default().rules(rules)
    }

    /// [`Rules::Paper`]: the reading that reproduces the paper's FrozenLake walkthrough.
    pub fn paper() -> Self {
        Self::with_rules(Rules::Paper)
    }

    /// [`Rules::Algorithm1`]: Algorithm 1 and the paper's text taken literally.
    pub fn algorithm1() -> Self {
        Self::with_rules(Rules::Algorithm1)
    }

    /// The reading switches as (name, value) pairs, spelled as on the command line
    /// (`closedness`, `support`, `eq_order`, `action_check`, `cex_rows`, `nis`, `prune_rule`).
    pub fn reading(&self) -> [(&'static str, &'static str); 7] {
        [
            ("closedness", self.closedness.name()),
            ("support", self.support.name()),
            ("eq_order", self.eq_order.name()),
            ("action_check", self.action_check.name()),
            ("cex_rows", self.cex_rows.name()),
            ("nis", self.nis.name()),
            ("prune_rule", self.prune_rule.name()),
        ]
    }

    /// Sets every reading switch (action check, closedness, support, EQ order, counterexample
    /// histories, NIS, pruning rule) to those of `rules`; thresholds, encoder and seed stay.
    pub fn rules(mut self, rules: Rules) -> Self {
        let (action_check, closedness, support, eq_order, cex_rows, nis, prune_rule) = match rules {
            Rules::Enap => (
                ActionCheck::Nearest,
                Closedness::All,
                Support::Nearest,
                EqOrder::Shortest,
                CexRows::New,
                NisScope::Edge,
                PruneRule::NisOnly,
            ),
            Rules::Paper => (
                ActionCheck::Nearest,
                Closedness::Initial,
                Support::Similar,
                EqOrder::FirstEpisode,
                CexRows::Dissimilar,
                NisScope::Node,
                PruneRule::SelfLoop,
            ),
            Rules::Algorithm1 => (
                ActionCheck::Mean,
                Closedness::All,
                Support::Similar,
                EqOrder::FirstEpisode,
                CexRows::New,
                NisScope::Node,
                PruneRule::SelfLoop,
            ),
        };
        self.action_check = action_check;
        self.closedness = closedness;
        self.support = support;
        self.eq_order = eq_order;
        self.cex_rows = cex_rows;
        self.nis = nis;
        self.prune_rule = prune_rule;
        self
    }
}

/// Why the extended L* could not run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExtendedError {
    /// The dataset carries only features.
    #[error(
        "{file}: the dataset has no input symbols (only features); symbolize it first (enap::robot::symbolize_dataset)"
    )]
    NoSymbols {
        /// Dataset file.
        file: String,
    },
    /// The `embeddings` encoder was chosen but the dataset has no `embedding` column.
    #[error(
        "{file}: encoder `embeddings` needs an `embedding` on every step (JSON Lines) or an `embeddings` array (.npz)"
    )]
    NoEmbeddings {
        /// Dataset file.
        file: String,
    },
    /// An encoder returned the wrong number of rows.
    #[error("the encoder returned {rows} embeddings for {steps} steps")]
    EmbeddingRows {
        /// Rows returned.
        rows: usize,
        /// Steps in the dataset.
        steps: usize,
    },
    /// A threshold is out of range.
    #[error("{0}")]
    BadConfig(String),
}

/// Learns a PMM from `data` with the encoder and thresholds of `config`.
pub fn learn_pmm(data: &Dataset, config: &ExtendedConfig) -> Result<LearnedPmm, ExtendedError> {
    learn_pmm_with(data, config.encoder.build(config.seed).as_ref(), config)
}

/// Learns a PMM from `data` with a given encoder (e.g. your trained RNN); `config.encoder` is ignored.
pub fn learn_pmm_with(
    data: &Dataset,
    encoder: &dyn HistoryEncoder,
    config: &ExtendedConfig,
) -> Result<LearnedPmm, ExtendedError> {
    let t0 = std::time::Instant::now();
    let emb = encoder.encode(data)?;
    let encode_seconds = t0.elapsed().as_secs_f64();
    let mut learned = learn_from_embeddings(data, emb, &encoder.name(), config)?;
    learned.stats.encode_seconds = encode_seconds;
    Ok(learned)
}

/// A learned PMM as a text table, one line per edge: from, input, to, probability, count, mean
/// action, next-input set. Stable (same model, same text).
pub fn pmm_table(pmm: &Pmm) -> String {
    let mut out = String::from("from  input  to    prob    count  a_mean                  NIS\n");
    for q in pmm.state_ids() {
        for c in pmm.inputs().indices() {
            for b in pmm.distribution(q, c) {
                let (count, mean, nis) = match &b.stats {
                    Some(s) => (
                        s.count.to_string(),
                        format!("[{}]", s.action_mean.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", ")),
                        format!(
                            "{{{}}}",
                            s.nis.iter().map(|&i| pmm.inputs().symbol(i).as_str()).collect::<Vec<_>>().join(", ")
                        ),
                    ),
                    None => ("-".into(), "-".into(), "-".into()),
                };
                let _ = writeln!(
                    out,
                    "{:<5} {:<6} {:<5} {:<7.4} {:<6} {:<23} {}",
                    pmm.state(q).label,
                    pmm.inputs().symbol(c),
                    pmm.state(b.to).label,
                    b.prob,
                    count,
                    mean,
                    nis
                );
            }
        }
    }
    out
}
