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
//! - **Database ℋ.** A [`HistoryEncoder`] maps the history through every step to an embedding
//!   (row `r` = the state after step `r`); the empty history is node 0 (`q0`), shared by all
//!   episodes. Representatives 𝒰 are rows; node `i + 1` is representative `i`.
//! - **Generalised MQ_D(u)** ([`EmbeddingDatabase::similar_rows`]): the steps whose history is
//!   τ_sim-cosine-similar to u. A step is *assigned* to its nearest representative (ties: the
//!   earlier one) if that cosine is ≥ τ_sim, so nodes partition the steps.
//! - **Closedness** ([`ExtendedLStar::close`]): a reachable next-step embedding that has cosine
//!   < τ_sim with every representative joins 𝒰 (the authors' rule). Rows are visited in dataset
//!   order, so every history is checked after its source; one pass closes 𝒰.
//! - **Hypothesis** ([`Hypothesis::from_assignment`]): edge (q, c, q′) for every step whose source
//!   history is in q, whose symbol is c and whose history lands in q′; δ by normalised frequency,
//!   Welford mean/variance of the actions (a_base(q, c) is the count-weighted mean over q′), NIS =
//!   the symbols seen right after the edge.
//! - **Non-deterministic EQ** ([`equivalence_query`]): every episode is tracked along *all* paths
//!   consistent with its symbols; an edge admits a step if the action is within `action_tol` (L2)
//!   of an action stored on the edge ([`ActionCheck::Nearest`], the authors' code) or of the edge
//!   mean ([`ActionCheck::Mean`], the paper's text). The shortest failing prefix over all episodes
//!   is the counterexample (the next one if it teaches nothing); all its histories h(τ\[:j\]), j ≤ t + 1, join 𝒰 (unless an identical
//!   direction is already there). With `Nearest` a hypothesis built from the same episodes always
//!   passes, so the loop ends after one round; `Mean` splits edges whose actions disagree.
//!   A counterexample that adds nothing stops the loop (reported as `stalled`).
//! - **Stable-phase pruning** ([`prune`]): a self-loop q –c→ q and an edge q –c→ q′ whose
//!   next-input sets are both exactly {c} merge q′ into q; then the episodes are replayed, which
//!   drops empty edges and unreachable nodes.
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
    dot, DatasetEmbeddings, EncoderSpec, ExactEncoder, HistoryEmbeddings, HistoryEncoder, RandomRnnConfig,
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

/// Thresholds and switches of the extended L*. Defaults are the authors' (see the book's *Design and architecture* chapter).
#[derive(Clone, Debug, PartialEq)]
pub struct ExtendedConfig {
    /// Cosine threshold τ_sim for "the same history" (default 0.6).
    pub tau_sim: f32,
    /// EQ action tolerance, L2 in raw action space (default 0.3).
    pub action_tol: f64,
    /// Which actions of an edge the EQ compares with (default [`ActionCheck::Nearest`]).
    pub action_check: ActionCheck,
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
            max_rounds: 100,
            prune: true,
            record_iterations: false,
            encoder: EncoderSpec::Window(1),
            seed: 0,
        }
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
