//! The ENAP against behaviour cloning experiment: closed-loop success of ENAP, its ablations and
//! BC-MLP / BC-GRU with matched parameter counts against the number of demonstrations, with the
//! six structural metrics and structure recovery of every learned PMM.
//!
//! Use [`run_enap_sweep`] to regenerate the book's tables and plot (`enap bench enap` writes
//! them). For each task the scripted expert records `demos` demonstrations once; for each data
//! share and seed, a seeded random subset of that many episodes (the same subsets as
//! [`crate::robot::bc_sweep`]) trains every [`Variant`] (the seed also seeds the training), and
//! each policy is rolled out `rollouts` times with the same evaluation seed for every
//! configuration (so all policies face the same layouts, none of them a training layout).
//!
//! **EM.** `enap` (and `enap-pmm`, `tau-F`, `no-contrastive`, `no-state-head`) co-train the
//! structure with EM ([`EnapSweepConfig::em`], default [`EmConfig::default`]); `enap-no-em` is
//! the same pipeline without it.
//!
//! **Shared training.** Variants whose training settings are equal are trained once: `enap-pmm`
//! is the PMM controller of the `enap` policy (a_base only); `tau-0.6` is `enap` at the default
//! τ_sim; without EM (`em: None`) `enap-no-em` is `enap`.
//!
//! **Matched parameters.** The BC networks' hidden width is sized so that their trainable
//! parameter count is as close as possible to the ENAP residual's *on the task's own phase
//! structure*: the residual of Eq. 3c with as many PMM states as the task automaton has states
//! ([`residual_parameters`]). The learned PMM's state count varies by run, so the residual's
//! real count differs by `hidden` per extra state; both counts are reported per run.
//!
//! **A run that cannot be built** (e.g. HDBSCAN finds no cluster on a small subset) is kept in
//! the report with its message and counts as zero successes out of `rollouts`: a method that
//! produces no policy solves no episode.
//!
//! Runs are independent and go in parallel; the report does not depend on the number of
//! threads (same configuration, same bytes).
//!
//! **Long experiments.** The book's grid takes CPU-hours. Give [`run_enap_sweep_with`] a
//! [`RunJournal`] (`enap bench enap --journal FILE`): every finished training is kept in the file
//! with the settings it was trained with, and a later call reuses every run whose settings match
//! instead of training it again. An interrupted experiment continues where it stopped, and the
//! shares, seeds or variants of separate commands end up in one report and one plot. Trainings
//! are started seed by seed (seed 0 on every task and share first), so a partial journal covers
//! every cell with its first seeds.

use std::fmt;
use std::str::FromStr;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::automata::DetMachine as _;
use crate::learn::extended::{EncoderSpec, RnnSource};
use crate::robot::bc::{train_bc, BcArch, BcConfig};
use crate::robot::bc_sweep::{distinct, training_subset, ExpertRecord};
use crate::robot::em::EmConfig;
use crate::robot::enap::{train_enap, EnapConfig, EnapError, EnapPolicy, ResidualLoss};
use crate::robot::eval::{evaluate_pmm, evaluate_task, evaluate_tracked, record, wilson, EvalError};
use crate::robot::metrics::{data_structure, structural_metrics, StructuralMetrics, Structure};
use crate::robot::sim::Task;

/// One method of the experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Variant {
    /// ENAP in full: PMM a_base plus the residual (plus EM co-training once it exists).
    Enap,
    /// The PMM controller of the `enap` policy alone (a_base only, no residual).
    EnapPmm,
    /// ENAP without EM co-training.
    EnapNoEm,
    /// Behaviour cloning, MLP, hidden width matched to the residual's parameters.
    BcMlp,
    /// Behaviour cloning, GRU, hidden width matched to the residual's parameters.
    BcGru,
    /// ENAP with this τ_sim instead of the configured one.
    TauSim(f32),
    /// ENAP with the `rnn:train` encoder trained without the contrastive term.
    NoContrastive,
    /// ENAP with the `rnn:train` encoder trained without the state head.
    NoStateHead,
}

impl Variant {
    /// The default variants: the five methods of the comparison.
    pub const MAIN: [Variant; 5] = [Variant::Enap, Variant::EnapPmm, Variant::EnapNoEm, Variant::BcMlp, Variant::BcGru];

    /// The name on the command line and in the report (`enap`, `enap-pmm`, `enap-no-em`,
    /// `bc-mlp`, `bc-gru`, `tau-0.4`, `no-contrastive`, `no-state-head`).
    pub fn name(self) -> String {
        match self {
            Variant::Enap => "enap".into(),
            Variant::EnapPmm => "enap-pmm".into(),
            Variant::EnapNoEm => "enap-no-em".into(),
            Variant::BcMlp => "bc-mlp".into(),
            Variant::BcGru => "bc-gru".into(),
            Variant::TauSim(t) => format!("tau-{t}"),
            Variant::NoContrastive => "no-contrastive".into(),
            Variant::NoStateHead => "no-state-head".into(),
        }
    }

    /// The column heading in the tables and the plot's legend.
    pub fn label(self) -> String {
        match self {
            Variant::Enap => "ENAP".into(),
            Variant::EnapPmm => "ENAP (PMM only)".into(),
            Variant::EnapNoEm => "ENAP w/o EM".into(),
            Variant::BcMlp => "BC-MLP".into(),
            Variant::BcGru => "BC-GRU".into(),
            Variant::TauSim(t) => format!("ENAP τ_sim={t}"),
            Variant::NoContrastive => "ENAP w/o contrastive".into(),
            Variant::NoStateHead => "ENAP w/o state head".into(),
        }
    }

    /// Whether the variant holds a learned PMM (and so has metrics and a structure).
    pub fn has_pmm(self) -> bool {
        !matches!(self, Variant::BcMlp | Variant::BcGru)
    }
}

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl FromStr for Variant {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "enap" => Variant::Enap,
            "enap-pmm" => Variant::EnapPmm,
            "enap-no-em" => Variant::EnapNoEm,
            "bc-mlp" => Variant::BcMlp,
            "bc-gru" => Variant::BcGru,
            "no-contrastive" => Variant::NoContrastive,
            "no-state-head" => Variant::NoStateHead,
            _ => match s.strip_prefix("tau-").map(str::parse::<f32>) {
                Some(Ok(t)) if t > 0.0 && t <= 1.0 => Variant::TauSim(t),
                Some(_) => return Err(format!("`{s}`: τ_sim must be a number in (0, 1], e.g. tau-0.4")),
                None => {
                    return Err(format!(
                        "unknown variant `{s}`: expected enap, enap-pmm, enap-no-em, bc-mlp, bc-gru, tau-F, \
                         no-contrastive or no-state-head"
                    ))
                }
            },
        })
    }
}

/// What to run.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct EnapSweepConfig {
    /// The tasks.
    pub tasks: Vec<Task>,
    /// The methods and ablations.
    pub variants: Vec<Variant>,
    /// Demonstrations recorded per task (the 100% point).
    pub demos: usize,
    /// Shares of `demos` to train on, each in (0, 1].
    pub fractions: Vec<f64>,
    /// Training seeds (each also draws its own subset of demonstrations).
    pub seeds: Vec<u64>,
    /// Closed-loop episodes per trained policy.
    pub rollouts: usize,
    /// Seed of the recorded demonstrations.
    pub record_seed: u64,
    /// Seed of the evaluation episodes (the same for every policy).
    pub eval_seed: u64,
    /// Most epochs of every network (residual and BC), instead of each one's default.
    pub epochs: Option<usize>,
    /// The ENAP settings every ENAP variant starts from (its seed is each run's seed).
    pub enap: EnapConfig,
    /// Size the BC networks to the residual's parameter count (default); `false` keeps BC's
    /// own default widths.
    pub match_parameters: bool,
    /// EM co-training of the full variants (`enap`, `enap-pmm` and the ablations); `None`: they
    /// are ENAP without EM. Default: [`EmConfig::default`].
    pub em: Option<EmConfig>,
}

impl Default for EnapSweepConfig {
    /// The book's experiment: every task, the five methods, 400 demonstrations, 10/25/50/100%,
    /// seeds 0–4, 100 rollouts each, the default training settings.
    fn default() -> Self {
        Self {
            tasks: Task::ALL.to_vec(),
            variants: Variant::MAIN.to_vec(),
            demos: 400,
            fractions: vec![0.1, 0.25, 0.5, 1.0],
            seeds: vec![0, 1, 2, 3, 4],
            rollouts: 100,
            record_seed: 0,
            eval_seed: 1_000_003,
            epochs: None,
            enap: EnapConfig::default(),
            match_parameters: true,
            em: Some(EmConfig::default()),
        }
    }
}

/// Trainable parameters of the ENAP residual (paper inputs) with `states` PMM states:
/// Linear(states + obs + act → hidden) → ReLU → Linear(→ act), plus the learned log-std with the
/// Gaussian NLL loss.
pub fn residual_parameters(states: usize, obs_dim: usize, act_dim: usize, hidden: usize, loss: ResidualLoss) -> usize {
    let input = states + obs_dim + act_dim;
    let log_std = if loss == ResidualLoss::GaussianNll { act_dim } else { 0 };
    input * hidden + hidden + hidden * act_dim + act_dim + log_std
}

/// Trainable parameters of a BC network (as [`train_bc`] builds it): the MLP is
/// obs → hidden (× `layers`) → act; the GRU is a GRU cell (3 gates, two biases) followed by a
/// head of `layers` hidden ReLU layers.
pub fn bc_parameters(arch: BcArch, obs_dim: usize, act_dim: usize, hidden: usize, layers: usize) -> usize {
    let h = hidden;
    let dense = |i: usize, o: usize| i * o + o;
    match arch {
        // obs → h, then layers − 1 more h → h, then h → act.
        BcArch::Mlp => dense(obs_dim, h) + layers.saturating_sub(1) * dense(h, h) + dense(h, act_dim),
        // The cell, then a head of `layers` h → h and h → act.
        BcArch::Gru => 3 * h * obs_dim + 3 * h * h + 6 * h + layers * dense(h, h) + dense(h, act_dim),
    }
}

/// The BC hidden width whose parameter count is closest to `target` (the smaller on a tie).
pub fn matched_hidden(arch: BcArch, obs_dim: usize, act_dim: usize, layers: usize, target: usize) -> usize {
    (1..=4096)
        .min_by_key(|&h| (bc_parameters(arch, obs_dim, act_dim, h, layers) as i64 - target as i64).unsigned_abs())
        .expect("a non-empty range")
}

/// How the BC networks of one task were sized.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterMatch {
    /// Task name.
    pub task: String,
    /// The residual's parameters with as many PMM states as the task automaton has states.
    pub residual_target: usize,
    /// PMM states assumed for the target.
    pub target_states: usize,
    /// BC-MLP hidden width.
    pub mlp_hidden: usize,
    /// BC-MLP parameters.
    pub mlp_parameters: usize,
    /// BC-GRU hidden width.
    pub gru_hidden: usize,
    /// BC-GRU parameters.
    pub gru_parameters: usize,
}

/// One training: an ENAP pipeline or a BC network.
#[derive(Clone, Debug, PartialEq)]
enum Training {
    Enap(Box<EnapConfig>),
    Bc(BcConfig),
}

impl EnapSweepConfig {
    /// Demonstrations a share trains on: `round(fraction · demos)`, at least 1.
    pub fn demos_at(&self, fraction: f64) -> usize {
        crate::robot::bc_sweep::demos_at(self.demos, fraction)
    }

    /// The parameter matching of `task` (BC's default widths when not matching).
    pub fn parameter_match(&self, task: Task) -> ParameterMatch {
        let (obs, act) = (task.observation_dim(), task.action_dim());
        let states = task.automaton().num_states();
        let target = residual_parameters(states, obs, act, self.enap.hidden, self.enap.loss);
        let width = |arch: BcArch| {
            let d = BcConfig::new(arch);
            let h = if self.match_parameters { matched_hidden(arch, obs, act, d.layers, target) } else { d.hidden };
            (h, bc_parameters(arch, obs, act, h, d.layers))
        };
        let ((mlp_hidden, mlp_parameters), (gru_hidden, gru_parameters)) = (width(BcArch::Mlp), width(BcArch::Gru));
        ParameterMatch {
            task: task.name().into(),
            residual_target: target,
            target_states: states,
            mlp_hidden,
            mlp_parameters,
            gru_hidden,
            gru_parameters,
        }
    }

    fn training(&self, task: Task, variant: Variant, seed: u64) -> Training {
        let mut enap = EnapConfig { seed, ..self.enap.clone() };
        if let Some(e) = self.epochs {
            enap.epochs = e;
        }
        let bc = |arch: BcArch| {
            let m = self.parameter_match(task);
            let mut c = BcConfig { seed, ..BcConfig::new(arch) };
            c.hidden = if arch == BcArch::Mlp { m.mlp_hidden } else { m.gru_hidden };
            if let Some(e) = self.epochs {
                c.epochs = e;
            }
            Training::Bc(c)
        };
        // The full method co-trains with EM; ENAP without EM keeps the base settings.
        enap.em = self.em.clone();
        match variant {
            Variant::BcMlp => return bc(BcArch::Mlp),
            Variant::BcGru => return bc(BcArch::Gru),
            Variant::EnapNoEm => enap.em = None,
            Variant::Enap | Variant::EnapPmm => {}
            Variant::TauSim(t) => enap.pmm.tau_sim = t,
            Variant::NoContrastive => enap.rnn.contrastive = false,
            Variant::NoStateHead => enap.rnn.state_head = false,
        }
        Training::Enap(Box::new(enap))
    }

    fn validate(&self) -> Result<(), EnapSweepError> {
        let bad = |m: String| Err(EnapSweepError::Config(m));
        if self.tasks.is_empty() || self.variants.is_empty() || self.fractions.is_empty() || self.seeds.is_empty() {
            return bad("an experiment needs at least one task, variant, fraction and seed".into());
        }
        if self.demos == 0 || self.rollouts == 0 {
            return bad("an experiment needs at least one demonstration and one rollout".into());
        }
        if let Some(f) = self.fractions.iter().find(|f| !(**f > 0.0 && **f <= 1.0)) {
            return bad(format!("a data fraction must be in (0, 1], got {f}"));
        }
        if self.epochs == Some(0) {
            return bad("the number of epochs must be at least 1".into());
        }
        let rnn_train = self.enap.encoder == Some(EncoderSpec::Rnn(RnnSource::Train));
        if let Some(v) = self.variants.iter().find(|v| matches!(v, Variant::NoContrastive | Variant::NoStateHead)) {
            if !rnn_train {
                return bad(format!(
                    "variant {v} ablates a loss term of the trained history encoder: it needs --encoder rnn:train"
                ));
            }
        }
        for (i, v) in self.variants.iter().enumerate() {
            if self.variants[..i].contains(v) {
                return bad(format!("variant {v} is given twice"));
            }
        }
        Ok(())
    }
}

/// One trained and evaluated policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnapSweepRun {
    /// Task name.
    pub task: String,
    /// Variant name.
    pub variant: String,
    /// Share of the demonstrations.
    pub fraction: f64,
    /// EM rounds run (M-steps), when the variant co-trained with EM.
    pub em_rounds: Option<usize>,
    /// Demonstrations trained on (train + held out).
    pub demos: usize,
    /// Training seed.
    pub seed: u64,
    /// Trainable parameters of the network (residual or BC; 0 for the PMM alone).
    pub parameters: usize,
    /// PMM states (variants with a PMM).
    pub states: Option<usize>,
    /// Symbols the symbolizer found (variants with a PMM).
    pub symbols: Option<usize>,
    /// Epochs run.
    pub epochs_run: usize,
    /// The epoch whose weights were kept.
    pub best_epoch: usize,
    /// Successful rollouts.
    pub successes: usize,
    /// Rollouts.
    pub rollouts: usize,
    /// The six metrics of the learned PMM on its training demonstrations, SR from the rollouts.
    pub metrics: Option<StructuralMetrics>,
    /// Structure recovery on the training demonstrations.
    pub structure: Option<Structure>,
    /// Structure recovery on the rollouts (the states the controller visited).
    pub structure_rollouts: Option<Structure>,
    /// Why no policy could be built (then `successes` is 0).
    pub error: Option<String>,
}

/// Means of the metrics over the seeds where each exists.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct MeanMetrics {
    /// Pooled success rate.
    pub SR: f64,
    /// Mean of SR / |Q|.
    pub SRN: Option<f64>,
    /// Mean action prior fidelity.
    pub APF: Option<f64>,
    /// Mean loop-transition ratio.
    pub LVR: Option<f64>,
    /// Mean cluster semantic separability.
    pub CSS: Option<f64>,
    /// Mean action separation distance.
    pub ASD: Option<f64>,
}

/// The runs of one (task, variant, fraction) pooled over seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnapSweepCell {
    /// Task name.
    pub task: String,
    /// Variant name.
    pub variant: String,
    /// Share of the demonstrations.
    pub fraction: f64,
    /// Demonstrations trained on.
    pub demos: usize,
    /// Success rate of each seed, in seed order.
    pub per_seed: Vec<f64>,
    /// Successes over all seeds' rollouts.
    pub successes: usize,
    /// Rollouts over all seeds.
    pub rollouts: usize,
    /// `successes / rollouts`.
    pub rate: f64,
    /// 95% Wilson interval of the pooled rate.
    pub interval: [f64; 2],
    /// Mean trainable parameters.
    pub parameters: f64,
    /// Seeds whose policy could not be built.
    pub failed: usize,
    /// Mean PMM states (variants with a PMM).
    pub states: Option<f64>,
    /// Seeds whose skeleton on the training demonstrations is isomorphic to the task automaton.
    pub recovered: Option<usize>,
    /// The same on the rollouts.
    pub recovered_rollouts: Option<usize>,
    /// Seeds whose phase quotient on the training demonstrations is the demonstrations' own
    /// phase automaton ([`Structure::quotient_demonstrated`]).
    pub quotient_recovered: Option<usize>,
    /// Seeds.
    pub seeds: usize,
    /// The metrics' means (variants with a PMM).
    pub metrics: Option<MeanMetrics>,
}

/// Everything the experiment measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnapSweepReport {
    /// Demonstrations recorded per task.
    pub demos: usize,
    /// Rollouts per trained policy.
    pub rollouts: usize,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// Seed of the recordings.
    pub record_seed: u64,
    /// Seed of the evaluations.
    pub eval_seed: u64,
    /// The epoch cap of every network, when one was set.
    pub epochs: Option<usize>,
    /// The history encoder of the ENAP variants.
    pub encoder: String,
    /// How the BC networks were sized, per task.
    pub parameters: Vec<ParameterMatch>,
    /// The expert's successes among the recorded demonstrations, per task.
    pub expert: Vec<ExpertRecord>,
    /// Pooled per (task, variant, fraction), in task, variant, fraction order.
    pub cells: Vec<EnapSweepCell>,
    /// Every run, in task, fraction, seed, variant order.
    pub runs: Vec<EnapSweepRun>,
}

/// Why the experiment stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnapSweepError {
    /// An option is out of range (checked before any work).
    #[error("{0}")]
    Config(String),
    /// Training failed for a reason other than the data (a bug or a backend failure).
    #[error("{task}: {error}")]
    Train {
        /// The task.
        task: String,
        /// What happened.
        error: String,
    },
    /// The run journal could not be written.
    #[error("{path}: cannot write the run journal: {error}")]
    Journal {
        /// The journal's file.
        path: String,
        /// What happened.
        error: std::io::Error,
    },
    /// Recording or a rollout failed.
    #[error("{task}: {error}")]
    Eval {
        /// The task.
        task: String,
        /// What happened.
        error: EvalError,
    },
}

/// The runs of one training, for the variants that share it.
fn run_group(
    config: &EnapSweepConfig,
    task: Task,
    data: &crate::io::dataset::Dataset,
    (fraction, seed): (f64, u64),
    training: &Training,
    variants: &[Variant],
) -> Result<Vec<EnapSweepRun>, EnapSweepError> {
    let k = config.demos_at(fraction);
    let subset = training_subset(data, config.demos, fraction, seed);
    let eval_err = |error| EnapSweepError::Eval { task: task.name().into(), error };
    let train_err = |error: String| EnapSweepError::Train { task: task.name().into(), error };
    let blank = |v: Variant| EnapSweepRun {
        task: task.name().into(),
        variant: v.name(),
        fraction,
        em_rounds: None,
        demos: k,
        seed,
        parameters: 0,
        states: None,
        symbols: None,
        epochs_run: 0,
        best_epoch: 0,
        successes: 0,
        rollouts: config.rollouts,
        metrics: None,
        structure: None,
        structure_rollouts: None,
        error: None,
    };
    match training {
        Training::Bc(c) => {
            let trained = train_bc(&subset, c, |_| {}).map_err(|e| train_err(e.to_string()))?;
            let mut policy = trained.policy;
            let report =
                evaluate_task(task, &mut policy, config.rollouts, config.eval_seed, |_| {}).map_err(eval_err)?;
            Ok(variants
                .iter()
                .map(|&v| EnapSweepRun {
                    parameters: trained.parameters,
                    epochs_run: trained.history.len(),
                    best_epoch: trained.best_epoch,
                    successes: report.successes,
                    ..blank(v)
                })
                .collect())
        }
        Training::Enap(c) => {
            let trained = match train_enap(&subset, c) {
                Ok(t) => t,
                // No structure on this subset: recorded, zero successes.
                Err(e @ (EnapError::Learn(_) | EnapError::Data(_))) => {
                    return Ok(variants
                        .iter()
                        .map(|&v| EnapSweepRun { error: Some(e.to_string()), ..blank(v) })
                        .collect())
                }
                Err(e) => return Err(train_err(e.to_string())),
            };
            let policy = trained.policy;
            let pmm = policy.base().pmm().clone();
            let symbolized = policy.symbolize(subset.clone()).map_err(|e| train_err(e.to_string()))?;
            let metrics = structural_metrics(&pmm, &symbolized, None).map_err(|e| train_err(e.to_string()))?;
            let structure = data_structure(&pmm, &symbolized, task).map_err(|e| train_err(e.to_string()))?;
            let mut out = Vec::new();
            for &v in variants {
                let ((report, on_rollouts), parameters) = if v == Variant::EnapPmm {
                    let mut p = policy.base().clone();
                    (evaluate_pmm(task, &mut p, config.rollouts, config.eval_seed, |_| {}).map_err(eval_err)?, 0)
                } else {
                    let mut p = policy.clone();
                    let base: fn(&mut EnapPolicy) -> &mut crate::robot::eval::PmmPolicy = EnapPolicy::base_mut;
                    let r = evaluate_tracked(task, &mut p, base, config.rollouts, config.eval_seed, |_| {})
                        .map_err(eval_err)?;
                    (r, trained.parameters)
                };
                let sr = report.success_rate;
                out.push(EnapSweepRun {
                    em_rounds: trained.em.as_ref().map(|e| e.rounds.len().saturating_sub(1)),
                    parameters,
                    states: Some(trained.states),
                    symbols: Some(trained.symbols),
                    epochs_run: if parameters == 0 { 0 } else { trained.epochs_run },
                    best_epoch: if parameters == 0 { 0 } else { trained.best_epoch },
                    successes: report.successes,
                    metrics: Some(StructuralMetrics {
                        SR: Some(sr),
                        SRN: Some(sr / trained.states as f64),
                        ..metrics.clone()
                    }),
                    structure: structure.clone(),
                    structure_rollouts: Some(on_rollouts),
                    ..blank(v)
                });
            }
            Ok(out)
        }
    }
}

fn mean(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Vec<f64> = values.flatten().collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn pool(config: &EnapSweepConfig, task: Task, variant: Variant, fraction: f64, runs: &[EnapSweepRun]) -> EnapSweepCell {
    let name = variant.name();
    let mine: Vec<&EnapSweepRun> =
        runs.iter().filter(|r| r.task == task.name() && r.variant == name && r.fraction == fraction).collect();
    let successes = mine.iter().map(|r| r.successes).sum();
    let rollouts = mine.iter().map(|r| r.rollouts).sum();
    let rate = successes as f64 / rollouts as f64;
    let built: Vec<&&EnapSweepRun> = mine.iter().filter(|r| r.error.is_none()).collect();
    let pmm = variant.has_pmm();
    let metric = |f: fn(&StructuralMetrics) -> Option<f64>| mean(built.iter().map(|r| r.metrics.as_ref().and_then(f)));
    let recovered = |f: fn(&EnapSweepRun) -> &Option<Structure>| {
        pmm.then(|| mine.iter().filter(|r| f(r).as_ref().is_some_and(|s| s.isomorphic)).count())
    };
    EnapSweepCell {
        task: task.name().into(),
        variant: name,
        fraction,
        demos: config.demos_at(fraction),
        per_seed: mine.iter().map(|r| r.successes as f64 / r.rollouts as f64).collect(),
        successes,
        rollouts,
        rate,
        interval: wilson(successes, rollouts),
        parameters: mine.iter().map(|r| r.parameters as f64).sum::<f64>() / mine.len().max(1) as f64,
        failed: mine.len() - built.len(),
        states: if pmm { mean(built.iter().map(|r| r.states.map(|s| s as f64))) } else { None },
        recovered: recovered(|r| &r.structure),
        recovered_rollouts: recovered(|r| &r.structure_rollouts),
        quotient_recovered: pmm
            .then(|| mine.iter().filter(|r| r.structure.as_ref().is_some_and(|s| s.quotient_demonstrated)).count()),
        seeds: mine.len(),
        metrics: pmm.then(|| MeanMetrics {
            SR: rate,
            SRN: metric(|m| m.SRN),
            APF: metric(|m| m.APF),
            LVR: metric(|m| m.LVR),
            CSS: metric(|m| m.CSS),
            ASD: metric(|m| m.ASD),
        }),
    }
}

/// Runs the experiment; `progress(run, done, total)` is called after each evaluated policy
/// (from the worker threads, in completion order).
///
/// # Errors
/// [`EnapSweepError::Config`] for settings out of range (checked before any work), or a
/// failure of recording, training (other than a dataset without structure) or evaluation.
pub fn run_enap_sweep(
    config: &EnapSweepConfig,
    progress: impl Fn(&EnapSweepRun, usize, usize) + Sync,
) -> Result<EnapSweepReport, EnapSweepError> {
    run_enap_sweep_with(config, None, progress)
}

/// [`run_enap_sweep`] that takes the runs `journal` already holds instead of training them
/// again and adds every new run to it as soon as its training is evaluated (the report is the
/// same bytes as without the journal). Reused runs are reported to `progress` first.
///
/// # Errors
/// As [`run_enap_sweep`], and [`EnapSweepError::Journal`] when the journal cannot be written.
pub fn run_enap_sweep_with(
    config: &EnapSweepConfig,
    journal: Option<&RunJournal>,
    progress: impl Fn(&EnapSweepRun, usize, usize) + Sync,
) -> Result<EnapSweepReport, EnapSweepError> {
    config.validate()?;
    let recorded: Vec<_> = config
        .tasks
        .par_iter()
        .map(|&t| {
            record(t, config.demos, config.record_seed, |_| {})
                .map(|r| (t, r))
                .map_err(|error| EnapSweepError::Eval { task: t.name().into(), error })
        })
        .collect::<Result<_, _>>()?;
    // One job per distinct training; the variants that share it ride along. Seed by seed, so
    // that an interrupted journal holds the first seeds of every cell.
    let mut jobs: Vec<(usize, f64, u64, Training, Vec<Variant>)> = Vec::new();
    for &seed in &config.seeds {
        for &fraction in &config.fractions {
            for (ti, (task, _)) in recorded.iter().enumerate() {
                let first = jobs.len();
                for &v in &config.variants {
                    let t = config.training(*task, v, seed);
                    match jobs[first..].iter_mut().find(|j| j.3 == t) {
                        Some(j) => j.4.push(v),
                        None => jobs.push((ti, fraction, seed, t, vec![v])),
                    }
                }
            }
        }
    }
    let total = recorded.len() * config.fractions.len() * config.seeds.len() * config.variants.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let report_done = |runs: &[EnapSweepRun]| {
        for r in runs {
            progress(r, done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1, total);
        }
    };
    let key = |ti: usize, fraction: f64, training: &Training, v: Variant| {
        run_key(config, recorded[ti].0, fraction, training, v)
    };
    let mut groups: Vec<Vec<EnapSweepRun>> = Vec::new();
    let mut todo = Vec::new();
    for (ti, fraction, seed, training, variants) in jobs {
        let cached: Option<Vec<EnapSweepRun>> =
            journal.and_then(|j| variants.iter().map(|&v| j.get(&key(ti, fraction, &training, v))).collect());
        match cached {
            Some(runs) => {
                report_done(&runs);
                groups.push(runs);
            }
            None => todo.push((ti, fraction, seed, training, variants)),
        }
    }
    // `par_bridge` hands the jobs out in order as workers become free.
    let trained: Vec<Vec<EnapSweepRun>> = todo
        .into_iter()
        .par_bridge()
        .map(|(ti, fraction, seed, training, variants)| {
            let (task, (data, _)) = &recorded[ti];
            let runs = run_group(config, *task, data, (fraction, seed), &training, &variants)?;
            if let Some(j) = journal {
                let keyed = variants.iter().zip(&runs).map(|(&v, r)| (key(ti, fraction, &training, v), r.clone()));
                j.add(keyed.collect())?;
            }
            report_done(&runs);
            Ok(runs)
        })
        .collect::<Result<_, EnapSweepError>>()?;
    groups.extend(trained);
    // Task, fraction, seed, then the configured variant order.
    let mut runs: Vec<EnapSweepRun> = groups.into_iter().flatten().collect();
    let rank = |r: &EnapSweepRun| {
        (
            config.tasks.iter().position(|t| t.name() == r.task),
            config.fractions.iter().position(|f| *f == r.fraction),
            config.seeds.iter().position(|s| *s == r.seed),
            config.variants.iter().position(|v| v.name() == r.variant),
        )
    };
    runs.sort_by_key(rank);
    let mut cells = Vec::new();
    for (task, _) in &recorded {
        for &v in &config.variants {
            for &fraction in &config.fractions {
                cells.push(pool(config, *task, v, fraction, &runs));
            }
        }
    }
    Ok(EnapSweepReport {
        demos: config.demos,
        rollouts: config.rollouts,
        seeds: config.seeds.clone(),
        record_seed: config.record_seed,
        eval_seed: config.eval_seed,
        epochs: config.epochs,
        encoder: config.enap.encoder.as_ref().map_or("window:1".to_string(), |e| e.to_string()),
        parameters: config.tasks.iter().map(|&t| config.parameter_match(t)).collect(),
        expert: recorded
            .iter()
            .map(|(t, (_, ok))| ExpertRecord { task: t.name().into(), successes: *ok, episodes: config.demos })
            .collect(),
        cells,
        runs,
    })
}

/// The version of what a run records besides its successes (structure readings, metrics): a
/// journal's runs from another version are trained again. 2: the phase skeleton reads a step's
/// phase into the state it leads to, the quotient readings exist, and EM runs are replayed
/// through their feature encoder.
const MEASURES: u32 = 2;

/// What a run depends on, as text: the task, share, rollouts, seeds, demonstrations, variant and
/// every training setting (the configs' `Debug` forms), plus enap's version.
fn run_key(config: &EnapSweepConfig, task: Task, fraction: f64, training: &Training, variant: Variant) -> String {
    format!(
        "enap {} | measures {MEASURES} | task {} | fraction {fraction} | demos {} | record seed {} | eval seed {} | rollouts {} | variant {} | {training:?}",
        env!("CARGO_PKG_VERSION"),
        task.name(),
        config.demos,
        config.record_seed,
        config.eval_seed,
        config.rollouts,
        variant.name(),
    )
}

/// One line of a journal file.
#[derive(Serialize, Deserialize)]
struct JournalLine {
    settings: String,
    run: EnapSweepRun,
}

/// Why a journal could not be opened.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum JournalError {
    /// The file exists but cannot be read.
    #[error("{path}: cannot read the run journal: {error}")]
    Read {
        /// The file.
        path: String,
        /// What happened.
        error: std::io::Error,
    },
    /// A line is not a journal entry.
    #[error("{path}:{line}: not a run of `enap bench enap` ({error})")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What the JSON reader said.
        error: String,
    },
}

/// The finished runs of an experiment, kept in a JSON Lines file (one run and the settings it
/// was trained with per line) so that [`run_enap_sweep_with`] can resume and merge experiments.
///
/// Runs are matched by their settings text (task, share, seeds, rollouts, every training
/// setting and enap's version), so a journal can hold several experiments' runs and a new
/// command reuses exactly the trainings it shares with them. It does not know the code: after
/// changing enap itself (not its settings), start a new journal. The file is rewritten whole
/// (atomically) after each training, so an interrupted experiment never leaves a torn line.
#[derive(Debug)]
pub struct RunJournal {
    path: std::path::PathBuf,
    lines: std::sync::Mutex<Vec<(String, EnapSweepRun)>>,
}

impl RunJournal {
    /// Opens `path`, reading the runs it holds; a missing file is an empty journal (created at
    /// the first finished run).
    ///
    /// # Errors
    /// The file cannot be read, or a line is not a journal entry (named by line number).
    pub fn open(path: impl Into<std::path::PathBuf>) -> Result<Self, JournalError> {
        let path = path.into();
        let shown = path.display().to_string();
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(error) => return Err(JournalError::Read { path: shown, error }),
        };
        let mut lines = Vec::new();
        for (i, line) in text.trim_start_matches('\u{feff}').lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let entry: JournalLine = serde_json::from_str(line).map_err(|e| JournalError::Parse {
                path: shown.clone(),
                line: i + 1,
                error: e.to_string(),
            })?;
            lines.push((entry.settings, entry.run));
        }
        Ok(Self { path, lines: std::sync::Mutex::new(lines) })
    }

    /// Runs the journal holds.
    pub fn len(&self) -> usize {
        self.lines.lock().expect("journal lock").len()
    }

    /// Whether the journal holds no run.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn get(&self, settings: &str) -> Option<EnapSweepRun> {
        let lines = self.lines.lock().expect("journal lock");
        lines.iter().rev().find(|(k, _)| k == settings).map(|(_, r)| r.clone())
    }

    fn add(&self, runs: Vec<(String, EnapSweepRun)>) -> Result<(), EnapSweepError> {
        let mut lines = self.lines.lock().expect("journal lock");
        lines.extend(runs);
        let mut text = String::new();
        for (settings, run) in lines.iter() {
            let line = JournalLine { settings: settings.clone(), run: run.clone() };
            text.push_str(&serde_json::to_string(&line).expect("a run serialises"));
            text.push('\n');
        }
        crate::io::write_atomic(&self.path, text)
            .map_err(|error| EnapSweepError::Journal { path: self.path.display().to_string(), error })
    }
}

fn label_of(name: &str) -> String {
    name.parse::<Variant>().map_or_else(|_| name.to_string(), Variant::label)
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("–".to_string(), |v| format!("{v:.digits$}"))
}

/// The report as Markdown: the success table (one row per task and demonstration count, one
/// column per variant: pooled `rate [lo, hi]`, and the per-seed rates), the structure table
/// (per PMM variant: mean states, seeds whose skeleton is isomorphic to the task automaton on
/// the demonstrations and on the rollouts, the metrics' means) and the parameter table.
pub fn markdown_table(report: &EnapSweepReport) -> String {
    let variants = distinct(report.cells.iter().map(|c| c.variant.as_str()));
    let mut keys: Vec<(&str, f64, usize)> = Vec::new();
    for c in &report.cells {
        if !keys.iter().any(|k| k.0 == c.task && k.1 == c.fraction) {
            keys.push((&c.task, c.fraction, c.demos));
        }
    }
    let cell = |task: &str, fraction: f64, v: &str| {
        report.cells.iter().find(|c| c.task == task && c.fraction == fraction && c.variant == v)
    };
    let mut out = String::from("| task | demos |");
    for v in &variants {
        out.push_str(&format!(" {} |", label_of(v)));
    }
    out.push_str("\n|---|---:|");
    out.push_str(&"---|".repeat(variants.len()));
    out.push('\n');
    for &(task, fraction, demos) in &keys {
        out.push_str(&format!("| {task} | {demos} ({}%) |", fraction * 100.0));
        for v in &variants {
            match cell(task, fraction, v) {
                Some(c) => {
                    let seeds: Vec<String> = c.per_seed.iter().map(|r| format!("{r:.2}")).collect();
                    let failed = if c.failed > 0 { format!(", {} failed", c.failed) } else { String::new() };
                    out.push_str(&format!(
                        " {:.3} [{:.3}, {:.3}] ({}{failed}) |",
                        c.rate,
                        c.interval[0],
                        c.interval[1],
                        seeds.join("/")
                    ));
                }
                None => out.push_str(" – |"),
            }
        }
        out.push('\n');
    }
    let pmm_variants: Vec<&str> =
        variants.iter().copied().filter(|v| v.parse::<Variant>().is_ok_and(|v| v.has_pmm())).collect();
    if !pmm_variants.is_empty() {
        out.push_str(
            "\n| task | demos | variant | PMM states | isomorphic (demos) | isomorphic (rollouts) | quotient = demonstrated | SR | SRN | APF | LVR | CSS | ASD |\n\
             |---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        for &(task, fraction, demos) in &keys {
            for v in &pmm_variants {
                let Some(c) = cell(task, fraction, v) else { continue };
                let m = c.metrics.as_ref();
                let frac = |n: Option<usize>| n.map_or("–".into(), |n| format!("{n}/{}", c.seeds));
                out.push_str(&format!(
                    "| {task} | {demos} | {} | {} | {} | {} | {} | {:.3} | {} | {} | {} | {} | {} |\n",
                    label_of(v),
                    opt(c.states, 1),
                    frac(c.recovered),
                    frac(c.recovered_rollouts),
                    frac(c.quotient_recovered),
                    c.rate,
                    opt(m.and_then(|m| m.SRN), 4),
                    opt(m.and_then(|m| m.APF), 4),
                    opt(m.and_then(|m| m.LVR), 3),
                    opt(m.and_then(|m| m.CSS), 3),
                    opt(m.and_then(|m| m.ASD), 3),
                ));
            }
        }
    }
    out.push_str(
        "\n| task | residual parameters (target states) | ENAP residual parameters (mean over runs) | BC-MLP hidden / parameters | BC-GRU hidden / parameters |\n\
         |---|---:|---:|---:|---:|\n",
    );
    for p in &report.parameters {
        let runs: Vec<f64> = report
            .runs
            .iter()
            .filter(|r| r.task == p.task && r.variant == "enap" && r.error.is_none())
            .map(|r| r.parameters as f64)
            .collect();
        let actual = (!runs.is_empty()).then(|| runs.iter().sum::<f64>() / runs.len() as f64);
        out.push_str(&format!(
            "| {} | {} ({}) | {} | {} / {} | {} / {} |\n",
            p.task,
            p.residual_target,
            p.target_states,
            opt(actual, 0),
            p.mlp_hidden,
            p.mlp_parameters,
            p.gru_hidden,
            p.gru_parameters
        ));
    }
    out
}

/// The pooled cells as CSV (one line per task, variant and share; a header line first).
pub fn to_csv(report: &EnapSweepReport) -> String {
    let mut out = String::from(
        "task,variant,fraction,demos,seeds,successes,rollouts,rate,lo,hi,failed,parameters,states,\
         recovered,recovered_rollouts,quotient_recovered,SRN,APF,LVR,CSS,ASD\n",
    );
    let o = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.6}"));
    let n = |x: Option<usize>| x.map_or(String::new(), |v| v.to_string());
    for c in &report.cells {
        let m = c.metrics.as_ref();
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{:.6},{:.6},{:.6},{},{:.1},{},{},{},{},{},{},{},{},{}\n",
            c.task,
            c.variant,
            c.fraction,
            c.demos,
            c.seeds,
            c.successes,
            c.rollouts,
            c.rate,
            c.interval[0],
            c.interval[1],
            c.failed,
            c.parameters,
            o(c.states),
            n(c.recovered),
            n(c.recovered_rollouts),
            n(c.quotient_recovered),
            o(m.and_then(|m| m.SRN)),
            o(m.and_then(|m| m.APF)),
            o(m.and_then(|m| m.LVR)),
            o(m.and_then(|m| m.CSS)),
            o(m.and_then(|m| m.ASD)),
        ));
    }
    out
}

/// The report as pretty JSON (with a final newline).
pub fn to_json(report: &EnapSweepReport) -> String {
    let mut s = serde_json::to_string_pretty(report).expect("a sweep report serialises");
    s.push('\n');
    s
}

/// The plot of success against data share: one panel per task, one line per variant, the
/// pooled rate with its 95% Wilson interval as an error bar. An SVG document.
#[cfg(feature = "plot")]
pub fn svg_plot(report: &EnapSweepReport) -> String {
    use crate::robot::bc_sweep::{success_svg, PlotPoint, PlotStyle};
    use plotters::prelude::*;
    let points: Vec<PlotPoint> = report
        .cells
        .iter()
        .map(|c| PlotPoint {
            task: &c.task,
            line: &c.variant,
            fraction: c.fraction,
            rate: c.rate,
            interval: c.interval,
        })
        .collect();
    let style = PlotStyle {
        panel: (460, 320),
        colours: &[
            RGBColor(0x1f, 0x77, 0xb4),
            RGBColor(0xd6, 0x27, 0x28),
            RGBColor(0x2c, 0xa0, 0x2c),
            RGBColor(0xff, 0x7f, 0x0e),
            RGBColor(0x94, 0x67, 0xbd),
            RGBColor(0x8c, 0x56, 0x4b),
            RGBColor(0xe3, 0x77, 0xc2),
            RGBColor(0x7f, 0x7f, 0x7f),
            RGBColor(0xbc, 0xbd, 0x22),
            RGBColor(0x17, 0xbe, 0xcf),
        ],
        spread: 0.008,
        legend: SeriesLabelPosition::UpperLeft,
    };
    success_svg(report.demos, &points, label_of, &style)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> EnapSweepConfig {
        let enap = EnapConfig { hidden: 16, ..EnapConfig::default() };
        EnapSweepConfig {
            tasks: vec![Task::PegInsert],
            variants: vec![Variant::Enap, Variant::EnapPmm, Variant::BcMlp],
            demos: 8,
            fractions: vec![1.0],
            seeds: vec![0, 1],
            rollouts: 3,
            record_seed: 4,
            epochs: Some(2),
            enap,
            em: Some(EmConfig { rounds: 1, hidden: 4, epochs: 1, ..EmConfig::default() }),
            ..EnapSweepConfig::default()
        }
    }

    #[test]
    fn parameter_counts_are_those_of_the_trained_networks() {
        let (data, _) = record(Task::PegInsert, 4, 4, |_| {}).unwrap();
        for (arch, hidden) in [(BcArch::Mlp, 7), (BcArch::Gru, 5)] {
            let c = BcConfig { hidden, epochs: 1, ..BcConfig::new(arch) };
            let trained = train_bc(&data, &c, |_| {}).unwrap();
            assert_eq!(bc_parameters(arch, 9, 4, hidden, c.layers), trained.parameters, "{arch}");
        }
        for loss in [ResidualLoss::Mse, ResidualLoss::GaussianNll] {
            let mut c = EnapConfig { hidden: 6, epochs: 1, ..EnapConfig::default() };
            c.loss = loss;
            let t = train_enap(&data, &c).unwrap();
            assert_eq!(residual_parameters(t.states, 9, 4, 6, loss), t.parameters, "{loss:?}");
        }
        // Peg-insert: 9-d observations, 4-d actions, a 5-state automaton: (5 + 9 + 4)·256 + 256
        // + 256·4 + 4 = 5892; the MLP (two hidden layers) h² + 16h + 4 is closest at h = 70.
        let m = EnapSweepConfig::default().parameter_match(Task::PegInsert);
        assert_eq!((m.residual_target, m.target_states, m.mlp_hidden, m.mlp_parameters), (5892, 5, 70, 5954));
        assert_eq!((m.gru_hidden, m.gru_parameters), (34, bc_parameters(BcArch::Gru, 9, 4, 34, 1)));
        assert!(
            (m.gru_parameters as i64 - 5892).abs() <= (bc_parameters(BcArch::Gru, 9, 4, 35, 1) as i64 - 5892).abs()
        );
    }

    #[test]
    fn a_tiny_experiment_shares_trainings_and_is_the_same_twice_and_on_one_thread() {
        let config = tiny();
        let a = run_enap_sweep(&config, |_, _, _| {}).unwrap();
        assert_eq!(a.runs.len(), 6);
        assert_eq!(
            a.runs.iter().map(|r| (r.seed, r.variant.as_str())).collect::<Vec<_>>(),
            [(0, "enap"), (0, "enap-pmm"), (0, "bc-mlp"), (1, "enap"), (1, "enap-pmm"), (1, "bc-mlp")]
        );
        for pair in a.runs.chunks(3) {
            let (enap, pmm, bc) = (&pair[0], &pair[1], &pair[2]);
            // The PMM controller is the ENAP policy's own: the same PMM and metrics apart from SR.
            assert!(enap.error.is_none(), "{:?}", enap.error);
            assert_eq!((enap.states, enap.structure.clone()), (pmm.states, pmm.structure.clone()));
            assert_eq!(enap.metrics.as_ref().unwrap().APF, pmm.metrics.as_ref().unwrap().APF);
            assert_eq!(pmm.parameters, 0);
            assert_eq!(enap.parameters, residual_parameters(enap.states.unwrap(), 9, 4, 16, ResidualLoss::Mse));
            let sr = enap.successes as f64 / 3.0;
            assert_eq!(enap.metrics.as_ref().unwrap().SR, Some(sr));
            assert_eq!((bc.states, bc.metrics.is_none(), bc.epochs_run), (None, true, 2));
            assert_eq!(bc.parameters, a.parameters[0].mlp_parameters);
        }
        assert_eq!(a.cells.len(), 3);
        for c in &a.cells {
            assert_eq!((c.rollouts, c.seeds, c.demos), (6, 2, 8));
            assert_eq!(c.interval, wilson(c.successes, 6));
        }
        assert_eq!(a.cells[2].recovered, None);
        assert!(a.cells[0].recovered.is_some());
        // The same report again, seed 0 first into a journal, then seed 1 on top of it.
        let dir = std::env::temp_dir().join(format!("enap-journal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("runs.jsonl");
        let journal = RunJournal::open(&path).unwrap();
        assert!(journal.is_empty());
        let first = EnapSweepConfig { seeds: vec![0], ..config.clone() };
        run_enap_sweep_with(&first, Some(&journal), |_, _, _| {}).unwrap();
        assert_eq!(RunJournal::open(&path).unwrap().len(), 3);
        let b = run_enap_sweep_with(&config, Some(&RunJournal::open(&path).unwrap()), |_, _, _| {}).unwrap();
        assert_eq!(to_json(&a), to_json(&b));
        // Runs are reused, not retrained: a marked run in the file comes back as it is.
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 6);
        let marked = text.replacen(r#""successes":"#, r#""successes":77,"was":"#, 1);
        std::fs::write(&path, &marked).unwrap();
        let journal = RunJournal::open(&path).unwrap();
        let reused = run_enap_sweep_with(&config, Some(&journal), |_, _, _| {}).unwrap();
        assert_eq!(reused.runs.iter().filter(|r| r.successes == 77).count(), 1);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), marked, "nothing was trained");
        std::fs::write(&path, "{\"settings\": 1}\n").unwrap();
        let err = RunJournal::open(&path).unwrap_err().to_string();
        assert!(err.ends_with("runs.jsonl:1: not a run of `enap bench enap` (invalid type: integer `1`, expected a string at line 1 column 14)"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let c = one.install(|| run_enap_sweep(&config, |_, _, _| {}).unwrap());
        assert_eq!(to_json(&a), to_json(&c));
        let table = markdown_table(&a);
        assert_eq!(table, markdown_table(&b));
        assert!(
            table.starts_with("| task | demos | ENAP | ENAP (PMM only) | BC-MLP |\n|---|---:|---|---|---|\n"),
            "{table}"
        );
        assert!(table.contains("| peg-insert | 372 (5) |"), "{table}");
        let csv = to_csv(&a);
        assert_eq!(csv.lines().count(), 4);
        assert!(csv.lines().nth(3).unwrap().starts_with("peg-insert,bc-mlp,1,8,2,"), "{csv}");
        #[cfg(feature = "plot")]
        {
            let svg = svg_plot(&a);
            assert_eq!(svg, svg_plot(&b));
            assert!(svg.starts_with("<svg") && svg.contains("BC-MLP"), "{}", &svg[..200.min(svg.len())]);
        }
    }

    #[test]
    fn variants_parse_and_bad_settings_are_refused_before_any_work() {
        for v in [Variant::Enap, Variant::EnapPmm, Variant::BcGru, Variant::TauSim(0.4), Variant::NoStateHead] {
            assert_eq!(v.name().parse::<Variant>(), Ok(v));
        }
        assert!("tau-1.5".parse::<Variant>().unwrap_err().contains("(0, 1]"));
        assert!("gmm".parse::<Variant>().unwrap_err().starts_with("unknown variant `gmm`"));
        let err = |c: EnapSweepConfig| run_enap_sweep(&c, |_, _, _| {}).unwrap_err().to_string();
        assert_eq!(err(EnapSweepConfig { fractions: vec![0.0], ..tiny() }), "a data fraction must be in (0, 1], got 0");
        assert_eq!(
            err(EnapSweepConfig { variants: vec![Variant::NoContrastive], ..tiny() }),
            "variant no-contrastive ablates a loss term of the trained history encoder: it needs --encoder rnn:train"
        );
        assert_eq!(
            err(EnapSweepConfig { variants: vec![Variant::Enap, Variant::Enap], ..tiny() }),
            "variant enap is given twice"
        );
        // τ_sim 0.6 is the default: its training is enap's, so it is trained once.
        let c = EnapSweepConfig { variants: vec![Variant::Enap, Variant::TauSim(0.6), Variant::TauSim(0.8)], ..tiny() };
        assert_eq!(c.training(Task::PegInsert, Variant::Enap, 0), c.training(Task::PegInsert, Variant::TauSim(0.6), 0));
        assert_ne!(c.training(Task::PegInsert, Variant::Enap, 0), c.training(Task::PegInsert, Variant::TauSim(0.8), 0));
    }
}
