//! Closed-loop evaluation: roll a [`Policy`] out in an [`Env`] for seeded episodes and report
//! the success rate (with a 95% Wilson interval), episode lengths, how far episodes got through
//! the task's phases, retries, and for the colour-branch task the either/matched split.
//!
//! Use [`evaluate`] for any environment and policy, [`evaluate_task`] for a built-in simulator
//! task (it adds the branch split), and [`record`] to turn expert rollouts into a dataset.
//!
//! **Seeds.** Episode `e` of a run with seed `s` resets the environment with
//! [`episode_seed`]`(s, e)` and the policy with `episode_seed(s, e) ^ POLICY_SALT`, so the same
//! seed gives the same episodes whatever the policy, and the expert's noise is independent of
//! the world's.

use std::fmt;

use serde::Serialize;

use crate::automata::{Pmm, StateId, SymbolIdx};
use crate::data::{IoError, Location};
use crate::io::dataset::{Dataset, Episode, Step};
use crate::robot::env::{Env, EnvError, Observation, Policy, PolicyError};
use crate::robot::monitor::MonitorTally;
use crate::robot::sim::{SimEnv, Task};
use crate::robot::{PmmController, Symbolizer};

/// Mixed into the episode seed to seed the policy.
pub const POLICY_SALT: u64 = 0x5DEE_CE66_D1CE_5EED;

/// The seed of episode `episode` of a run seeded with `seed` (SplitMix64 of the pair).
pub fn episode_seed(seed: u64, episode: u64) -> u64 {
    let mut z = seed.wrapping_add(episode.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The 95% Wilson score interval `[lo, hi]` of `successes` out of `n` (z = 1.959964).
///
/// `n = 0` gives `[0, 1]`.
pub fn wilson(successes: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054_f64;
    let (k, n) = (successes as f64, n as f64);
    let p = k / n;
    let den = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / den;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / den;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// Why an evaluation stopped.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum EvalError {
    /// Zero episodes were asked for.
    ZeroEpisodes,
    /// The policy failed to act.
    Policy {
        /// Episode index (0-based).
        episode: usize,
        /// Step index in the episode (0-based).
        step: usize,
        /// What the policy said.
        error: PolicyError,
    },
    /// The environment refused the policy's action (wrong size, NaN or infinite).
    Action {
        /// Episode index (0-based).
        episode: usize,
        /// Step index in the episode (0-based).
        step: usize,
        /// What the environment said.
        error: EnvError,
    },
}

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EvalError::ZeroEpisodes => f.write_str("zero episodes: ask for at least one"),
            EvalError::Policy { episode, step, error } => {
                write!(f, "episode {episode}, step {step}: the policy failed: {error}")
            }
            EvalError::Action { episode, step, error } => {
                write!(f, "episode {episode}, step {step}: the policy's action was refused: {error}")
            }
        }
    }
}

impl std::error::Error for EvalError {}

/// One rolled-out episode.
#[derive(Clone, Debug, PartialEq)]
pub struct Rollout {
    /// Whether the task was achieved.
    pub success: bool,
    /// Steps taken.
    pub length: usize,
    /// Retries the environment counted.
    pub retries: usize,
    /// The observation each step was taken on.
    pub observations: Vec<Vec<f64>>,
    /// The action of each step.
    pub actions: Vec<Vec<f64>>,
    /// The ground-truth phase each step was taken in (when the environment knows it).
    pub phases: Vec<Option<usize>>,
}

/// Runs one episode of `policy` in `env`; `episode` is only used in error messages.
/// With `keep = false` observations and actions are not stored (faster, for evaluation).
pub fn rollout<E: Env + ?Sized, P: Policy + ?Sized>(
    env: &mut E,
    policy: &mut P,
    env_seed: u64,
    policy_seed: u64,
    episode: usize,
    keep: bool,
) -> Result<Rollout, EvalError> {
    let mut obs: Observation = env.reset(env_seed);
    policy.reset(policy_seed);
    let mut r =
        Rollout { success: false, length: 0, retries: 0, observations: vec![], actions: vec![], phases: vec![] };
    loop {
        let step = r.length;
        let phase = env.phase();
        let action = policy.act(&obs).map_err(|error| EvalError::Policy { episode, step, error })?;
        let t = env.step(&action).map_err(|error| EvalError::Action { episode, step, error })?;
        r.phases.push(phase);
        if keep {
            r.observations.push(std::mem::take(&mut obs.features));
            r.actions.push(action);
        }
        r.length += 1;
        r.retries = t.info.retries;
        obs = t.observation;
        if t.done {
            r.success = t.success;
            return Ok(r);
        }
    }
}

/// How often episodes got into one phase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseReach {
    /// The phase's name.
    pub phase: String,
    /// Episodes that spent at least one step in it.
    pub episodes: usize,
    /// `episodes` / all episodes.
    pub rate: f64,
}

/// The colour-branch split of [`Task::PickPlace`], after the paper's "Either" / "Nearest" goal
/// metrics: `either` counts a block put in any bin, `matched` only in the bin of its colour
/// (the success criterion).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchSplit {
    /// Episodes whose block ended in either bin.
    pub either: usize,
    /// `either` / episodes.
    pub either_rate: f64,
    /// Episodes whose block ended in the bin of its colour.
    pub matched: usize,
    /// `matched` / episodes.
    pub matched_rate: f64,
    /// Red-block episodes and their successes.
    pub red: [usize; 2],
    /// Blue-block episodes and their successes.
    pub blue: [usize; 2],
}

/// The summary of an evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalReport {
    /// The environment's name.
    pub task: String,
    /// The policy's name.
    pub policy: String,
    /// Episodes run.
    pub episodes: usize,
    /// Successful episodes.
    pub successes: usize,
    /// `successes / episodes`.
    pub success_rate: f64,
    /// 95% Wilson interval of the success rate.
    pub interval: [f64; 2],
    /// Mean episode length in steps.
    pub mean_length: f64,
    /// Mean length of the successful episodes (`None` without any).
    pub mean_success_length: Option<f64>,
    /// Retries summed over all episodes.
    pub retries: usize,
    /// Episodes with at least one retry.
    pub episodes_with_retries: usize,
    /// Per phase: how many episodes reached it (empty when the environment has no phases).
    pub phases: Vec<PhaseReach>,
    /// The colour-branch split (pick-place only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub branch: Option<BranchSplit>,
}

/// Rolls `policy` out for `episodes` episodes and summarises; `progress` is called after each
/// episode with the number done.
pub fn evaluate<E: Env + ?Sized, P: Policy + ?Sized>(
    env: &mut E,
    policy: &mut P,
    episodes: usize,
    seed: u64,
    progress: impl FnMut(usize),
) -> Result<EvalReport, EvalError> {
    evaluate_with(env, policy, episodes, seed, progress, |_, _| {})
}

fn evaluate_with<E: Env + ?Sized, P: Policy + ?Sized>(
    env: &mut E,
    policy: &mut P,
    episodes: usize,
    seed: u64,
    mut progress: impl FnMut(usize),
    mut after: impl FnMut(&E, &Rollout),
) -> Result<EvalReport, EvalError> {
    if episodes == 0 {
        return Err(EvalError::ZeroEpisodes);
    }
    let phases = env.spec().phases.clone();
    let mut reached = vec![0usize; phases.len()];
    let (mut ok, mut len, mut ok_len, mut retries, mut with_retries) = (0, 0usize, 0usize, 0, 0);
    for e in 0..episodes {
        let s = episode_seed(seed, e as u64);
        let r = rollout(env, policy, s, s ^ POLICY_SALT, e, false)?;
        after(env, &r);
        let mut seen = vec![false; phases.len()];
        for p in r.phases.iter().flatten() {
            if let Some(x) = seen.get_mut(*p) {
                *x = true;
            }
        }
        for (c, s) in reached.iter_mut().zip(&seen) {
            *c += *s as usize;
        }
        ok += r.success as usize;
        len += r.length;
        if r.success {
            ok_len += r.length;
        }
        retries += r.retries;
        with_retries += (r.retries > 0) as usize;
        progress(e + 1);
    }
    let n = episodes as f64;
    Ok(EvalReport {
        task: env.spec().name.clone(),
        policy: policy.name().to_string(),
        episodes,
        successes: ok,
        success_rate: ok as f64 / n,
        interval: wilson(ok, episodes),
        mean_length: len as f64 / n,
        mean_success_length: (ok > 0).then(|| ok_len as f64 / ok as f64),
        retries,
        episodes_with_retries: with_retries,
        phases: phases
            .iter()
            .zip(&reached)
            .map(|(p, &c)| PhaseReach { phase: p.clone(), episodes: c, rate: c as f64 / n })
            .collect(),
        branch: None,
    })
}

/// [`evaluate`] on a built-in task, with the colour-branch split for [`Task::PickPlace`].
pub fn evaluate_task<P: Policy + ?Sized>(
    task: Task,
    policy: &mut P,
    episodes: usize,
    seed: u64,
    progress: impl FnMut(usize),
) -> Result<EvalReport, EvalError> {
    evaluate_task_with(task, policy, episodes, seed, progress, |_| {})
}

fn evaluate_task_with<P: Policy + ?Sized>(
    task: Task,
    policy: &mut P,
    episodes: usize,
    seed: u64,
    progress: impl FnMut(usize),
    mut each: impl FnMut(&Rollout),
) -> Result<EvalReport, EvalError> {
    let mut env = SimEnv::new(task);
    let mut split =
        BranchSplit { either: 0, either_rate: 0.0, matched: 0, matched_rate: 0.0, red: [0, 0], blue: [0, 0] };
    let mut report = evaluate_with(&mut env, policy, episodes, seed, progress, |env, r| {
        each(r);
        if let Some((red, bin)) = env.branch_outcome() {
            let c = if red { &mut split.red } else { &mut split.blue };
            c[0] += 1;
            c[1] += r.success as usize;
            split.either += bin.is_some() as usize;
            split.matched += (bin == Some(true)) as usize;
        }
    })?;
    if task == Task::PickPlace {
        split.either_rate = split.either as f64 / episodes as f64;
        split.matched_rate = split.matched as f64 / episodes as f64;
        report.branch = Some(split);
    }
    Ok(report)
}

/// [`evaluate_task`] for the PMM controller, with structure recovery: the PMM states the
/// rollouts visited, labelled by the ground-truth phases, give the phase skeleton
/// ([`crate::robot::metrics::phase_skeleton`]) that is compared with the task's automaton.
pub fn evaluate_pmm(
    task: Task,
    policy: &mut PmmPolicy,
    episodes: usize,
    seed: u64,
    progress: impl FnMut(usize),
) -> Result<(EvalReport, crate::robot::metrics::Structure), EvalError> {
    evaluate_tracked(task, policy, |p| p, episodes, seed, progress)
}

/// [`evaluate_pmm`] for any policy that acts through a [`PmmPolicy`] (`base` reaches it, e.g.
/// [`crate::robot::enap::EnapPolicy::base_mut`]): the structure is that of its PMM.
pub fn evaluate_tracked<P: Policy + ?Sized>(
    task: Task,
    policy: &mut P,
    base: fn(&mut P) -> &mut PmmPolicy,
    episodes: usize,
    seed: u64,
    progress: impl FnMut(usize),
) -> Result<(EvalReport, crate::robot::metrics::Structure), EvalError> {
    evaluate_tracked_monitored(task, policy, base, episodes, seed, progress, None)
}

/// [`evaluate_task`] with a runtime monitor: every rollout's phase trace is added to `monitor`
/// (see [`crate::robot::monitor`]).
pub fn evaluate_task_monitored<P: Policy + ?Sized>(
    task: Task,
    policy: &mut P,
    episodes: usize,
    seed: u64,
    progress: impl FnMut(usize),
    mut monitor: Option<&mut MonitorTally>,
) -> Result<EvalReport, EvalError> {
    evaluate_task_with(task, policy, episodes, seed, progress, |r| {
        if let Some(m) = monitor.as_deref_mut() {
            m.add(&r.phases, r.success);
        }
    })
}

/// [`evaluate_tracked`] with a runtime monitor (as [`evaluate_task_monitored`]).
pub fn evaluate_tracked_monitored<P: Policy + ?Sized>(
    task: Task,
    policy: &mut P,
    base: fn(&mut P) -> &mut PmmPolicy,
    episodes: usize,
    seed: u64,
    progress: impl FnMut(usize),
    mut monitor: Option<&mut MonitorTally>,
) -> Result<(EvalReport, crate::robot::metrics::Structure), EvalError> {
    use crate::robot::metrics::{run_structure, LabelledRun};
    base(policy).history.clear();
    let mut labels: Vec<(Vec<usize>, bool)> = Vec::new();
    let report = evaluate_task_with(task, policy, episodes, seed, progress, |r| {
        if let Some(m) = monitor.as_deref_mut() {
            m.add(&r.phases, r.success);
        }
        labels.push((r.phases.iter().map(|p| p.unwrap_or(0)).collect(), r.success));
    })?;
    let pmm_policy = base(policy);
    pmm_policy.finish_episode();
    let runs: Vec<LabelledRun> = pmm_policy
        .history
        .iter()
        .zip(labels)
        .map(|(states, (phases, success))| LabelledRun { states: states.clone(), phases, success })
        .collect();
    let n = pmm_policy.pmm.num_states();
    Ok((report, run_structure(n, task, &runs)))
}

/// Where a policy comes from, as `enap eval --policy` names it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PolicySource {
    /// The task's scripted expert (`expert`).
    Expert,
    /// The PMM controller of a PMM file (`pmm:FILE`), with a saved symbolizer.
    Pmm(std::path::PathBuf),
    /// An ENAP policy file (`enap:FILE`): PMM a_base plus the residual network.
    Enap(std::path::PathBuf),
    /// A saved policy file that names its kind in its `"format"` field.
    File(std::path::PathBuf),
}

impl PolicySource {
    /// Parses `expert`, `pmm:FILE`, `enap:FILE` or `FILE`.
    pub fn parse(s: &str) -> Self {
        if s == "expert" {
            PolicySource::Expert
        } else if let Some(f) = s.strip_prefix("pmm:") {
            PolicySource::Pmm(f.into())
        } else if let Some(f) = s.strip_prefix("enap:") {
            PolicySource::Enap(f.into())
        } else {
            PolicySource::File(s.into())
        }
    }
}

/// The `"format"` of a saved behaviour-cloning policy.
pub const BC_POLICY_FORMAT: &str = "enap.policy.bc";
/// The `"format"` of a saved ENAP policy (PMM + residual).
pub const ENAP_POLICY_FORMAT: &str = "enap.policy.enap";

/// Loads a PMM controller policy for `task` from a PMM file and a saved symbolizer file.
///
/// # Errors
/// An [`IoError`] naming the file at fault: unreadable, not a PMM, a symbolizer of another
/// feature width than the task observes, or a pair [`PmmPolicy::new`] refuses.
pub fn load_pmm_policy(task: Task, pmm: &std::path::Path, symbolizer: &std::path::Path) -> Result<PmmPolicy, IoError> {
    let model = crate::io::load_model(pmm)?;
    let crate::io::AnyModel::Pmm(pmm_model) = model else {
        return Err(IoError::new(pmm, Location::File, "not a PMM (a policy of kind pmm: needs a PMM file)"));
    };
    let text = std::fs::read_to_string(symbolizer)
        .map_err(|e| IoError::new(symbolizer, Location::File, format!("cannot read: {e}")))?;
    let sym = Symbolizer::from_json_str(&text).map_err(|e| IoError::new(symbolizer, Location::File, e.to_string()))?;
    if sym.feature_dim() != task.observation_dim() {
        return Err(IoError::new(
            symbolizer,
            Location::File,
            format!(
                "the symbolizer takes {}-d features, task {} observes {}",
                sym.feature_dim(),
                task.name(),
                task.observation_dim()
            ),
        ));
    }
    PmmPolicy::new(pmm_model, sym, task.action_dim()).map_err(|e| IoError::new(pmm, Location::File, e.to_string()))
}

/// The kind a saved policy file declares in its `"format"` field (the file must be JSON).
///
/// # Errors
/// An [`IoError`] when the file cannot be read, is not JSON, or has no `"format"` string.
pub fn policy_file_format(path: &std::path::Path) -> Result<String, IoError> {
    let bad = |message: String| IoError::new(path, Location::File, message);
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a policy file (not JSON: {e})")))?;
    match v.get("format").and_then(|f| f.as_str()) {
        Some(f) => Ok(f.to_string()),
        None => Err(bad("not a policy file: no \"format\" field".into())),
    }
}

/// Why a PMM and a symbolizer do not make a [`PmmPolicy`].
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum PmmPolicyError {
    /// No branch of the PMM carries action statistics, so there is no a_base to act with.
    NoActionStats,
    /// No symbol of the symbolizer is an input of the PMM.
    NoSharedSymbols {
        /// The symbolizer's symbols.
        symbolizer: Vec<String>,
        /// The PMM's inputs.
        pmm: Vec<String>,
    },
}

impl fmt::Display for PmmPolicyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PmmPolicyError::NoActionStats => {
                f.write_str("the PMM has no action statistics (action_mean), so it cannot act")
            }
            PmmPolicyError::NoSharedSymbols { symbolizer, pmm } => write!(
                f,
                "the symbolizer's symbols ({}) are none of the PMM's inputs ({})",
                symbolizer.join(", "),
                pmm.join(", ")
            ),
        }
    }
}

impl std::error::Error for PmmPolicyError {}

/// Records `episodes` expert demonstrations of `task`: features, actions and the ground-truth
/// phase of every step (episode ids `ep0`, `ep1`, ...). Failed expert episodes are kept (a
/// learner sees what the expert did); the count of successes is returned beside the dataset.
pub fn record(
    task: Task,
    episodes: usize,
    seed: u64,
    mut progress: impl FnMut(usize),
) -> Result<(Dataset, usize), EvalError> {
    if episodes == 0 {
        return Err(EvalError::ZeroEpisodes);
    }
    let mut env = SimEnv::new(task);
    let mut expert = crate::robot::sim::Expert::new(task);
    let mut out = Vec::with_capacity(episodes);
    let mut ok = 0;
    for e in 0..episodes {
        let s = episode_seed(seed, e as u64);
        let r = rollout(&mut env, &mut expert, s, s ^ POLICY_SALT, e, true)?;
        ok += r.success as usize;
        let steps = r
            .observations
            .into_iter()
            .zip(r.actions)
            .zip(r.phases)
            .map(|((f, a), p)| Step {
                action: a,
                features: Some(f),
                phase: p.map(|p| task.phases()[p].to_string()),
                ..Step::default()
            })
            .collect();
        out.push(Episode { id: format!("ep{e}"), steps });
        progress(e + 1);
    }
    let data =
        Dataset::from_episodes(out, format!("<sim {}>", task.name())).expect("recorded episodes are well formed");
    Ok((data, ok))
}

/// The PMM controller as a [`Policy`]: each observation's features are symbolized by the
/// saved [`Symbolizer`] (nearest centroid), and the action is a_base of (state, symbol); the
/// state then moves to the most probable successor (the next symbol is not known online).
///
/// A symbol the PMM never saw in any state (e.g. a cluster that only held noise) cannot be
/// acted on: the policy repeats its previous action (zeros on the first step) and counts it in
/// [`PmmPolicy::unseen`]. A PMM without action statistics is refused at construction.
#[derive(Clone, Debug)]
pub struct PmmPolicy {
    pmm: Pmm,
    symbolizer: Symbolizer,
    /// The PMM input index of each symbolizer symbol (`None` when the PMM lacks it).
    map: Vec<Option<SymbolIdx>>,
    state: StateId,
    last: Vec<f64>,
    /// The symbol of the latest step.
    symbol: SymbolIdx,
    unseen: usize,
    visits: Vec<StateId>,
    /// The states after each step ([`crate::robot::metrics::LabelledRun`]) of every finished
    /// episode since the last [`evaluate_pmm`].
    history: Vec<Vec<StateId>>,
}

impl PmmPolicy {
    /// The policy of `pmm` with `symbolizer`; `action_dim` is the environment's.
    ///
    /// # Errors
    /// [`PmmPolicyError`] when the PMM has no action statistics or shares no symbol with the
    /// symbolizer.
    pub fn new(pmm: Pmm, symbolizer: Symbolizer, action_dim: usize) -> Result<Self, PmmPolicyError> {
        let has_stats =
            pmm.state_ids().any(|q| pmm.enabled(q).any(|c| pmm.distribution(q, c).iter().any(|b| b.stats.is_some())));
        if !has_stats {
            return Err(PmmPolicyError::NoActionStats);
        }
        let map: Vec<Option<SymbolIdx>> =
            symbolizer.inputs().symbols().iter().map(|s| pmm.inputs().index_of(s)).collect();
        if map.iter().all(Option::is_none) {
            return Err(PmmPolicyError::NoSharedSymbols {
                symbolizer: symbolizer.inputs().symbols().to_vec(),
                pmm: pmm.inputs().symbols().to_vec(),
            });
        }
        let state = pmm.initial();
        Ok(Self {
            pmm,
            symbolizer,
            map,
            state,
            last: vec![0.0; action_dim],
            symbol: SymbolIdx(0),
            unseen: 0,
            visits: Vec::new(),
            history: Vec::new(),
        })
    }

    /// The PMM.
    pub fn pmm(&self) -> &Pmm {
        &self.pmm
    }

    /// The symbolizer.
    pub fn symbolizer(&self) -> &Symbolizer {
        &self.symbolizer
    }

    /// Steps on which the symbol was unknown to the PMM.
    pub fn unseen(&self) -> usize {
        self.unseen
    }

    /// The symbolizer's symbol of the latest observation.
    pub fn last_symbol(&self) -> SymbolIdx {
        self.symbol
    }

    /// The PMM state each step of the current episode was taken from.
    pub fn visits(&self) -> &[StateId] {
        &self.visits
    }

    fn finish_episode(&mut self) {
        if !self.visits.is_empty() {
            let visits = std::mem::take(&mut self.visits);
            self.history.push(crate::robot::metrics::after_states(&visits, self.state));
        }
    }
}

impl Policy for PmmPolicy {
    fn name(&self) -> &str {
        "pmm"
    }

    fn reset(&mut self, _seed: u64) {
        self.finish_episode();
        self.state = self.pmm.initial();
        self.last.iter_mut().for_each(|x| *x = 0.0);
    }

    fn act(&mut self, observation: &Observation) -> Result<Vec<f64>, PolicyError> {
        let sym = self.symbolizer.assign(&observation.features).map_err(PolicyError::new)?;
        self.symbol = sym;
        let Some(c) = self.map.get(sym.index()).copied().flatten() else {
            self.unseen += 1;
            self.visits.push(self.state);
            return Ok(self.last.clone());
        };
        let mut ctl = PmmController::new(&self.pmm);
        let here = self.state;
        // A fresh controller starts in the initial state; localize from our own state.
        let (q, _) = if self.pmm.distribution(here, c).is_empty() {
            match ctl.localize(c) {
                Ok(x) => x,
                Err(_) => {
                    self.unseen += 1;
                    self.visits.push(here);
                    return Ok(self.last.clone());
                }
            }
        } else {
            (here, false)
        };
        ctl.reset();
        self.visits.push(q);
        let a = ctl.action_prior_at(q, c).ok_or_else(|| PolicyError::new("the PMM edge has no action statistics"))?;
        if a.len() != self.last.len() {
            return Err(PolicyError::new(format!(
                "the PMM's actions have {} coordinates, the environment takes {}",
                a.len(),
                self.last.len()
            )));
        }
        self.state = ctl.successor(q, c, None).unwrap_or(q);
        self.last.clone_from(&a);
        Ok(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::sim::Expert;

    #[test]
    fn wilson_matches_hand_computed_values() {
        // 8 of 10: p = 0.8, z = 1.96: centre (0.8 + 0.19208) / 1.38415, half 0.25323 / 1.38415.
        let [lo, hi] = wilson(8, 10);
        assert!((lo - 0.49016).abs() < 1e-4 && (hi - 0.94332).abs() < 1e-4, "{lo} {hi}");
        assert_eq!(wilson(0, 0), [0.0, 1.0]);
        let [lo, hi] = wilson(100, 100);
        assert!((lo - 0.96301).abs() < 1e-4 && hi == 1.0, "{lo} {hi}");
    }

    #[test]
    fn expert_evaluation_reports_success_phases_and_the_branch_split() {
        let r = evaluate_task(Task::PickPlace, &mut Expert::new(Task::PickPlace), 60, 11, |_| {}).unwrap();
        assert!(r.success_rate >= 0.98, "{r:?}");
        assert_eq!(r.phases.len(), 5);
        assert_eq!(r.phases[0].episodes, 60, "every episode starts in reach");
        let b = r.branch.as_ref().unwrap();
        assert_eq!(b.red[0] + b.blue[0], 60);
        assert_eq!(b.matched, r.successes);
        assert!(b.either >= b.matched);
        // Both branches are taken, each by at least a fifth of the episodes.
        assert!(r.phases[2].episodes >= 12 && r.phases[3].episodes >= 12, "{:?}", r.phases);
        let again = evaluate_task(Task::PickPlace, &mut Expert::new(Task::PickPlace), 60, 11, |_| {}).unwrap();
        assert_eq!(r, again);
    }

    /// A policy that returns NaN on its third step.
    struct Broken(usize);
    impl Policy for Broken {
        fn name(&self) -> &str {
            "broken"
        }
        fn reset(&mut self, _: u64) {
            self.0 = 0;
        }
        fn act(&mut self, _: &Observation) -> Result<Vec<f64>, PolicyError> {
            self.0 += 1;
            Ok(vec![0.0, if self.0 == 3 { f64::NAN } else { 0.0 }, 0.0, 0.0])
        }
    }

    #[test]
    fn a_nan_action_stops_the_evaluation_naming_the_step() {
        let e = evaluate_task(Task::GraspRetry, &mut Broken(0), 5, 1, |_| {}).unwrap_err();
        assert!(matches!(e, EvalError::Action { episode: 0, step: 2, .. }), "{e:?}");
        assert_eq!(
            e.to_string(),
            "episode 0, step 2: the policy's action was refused: action coordinate 1 is NaN (actions must be finite)"
        );
        assert_eq!(evaluate_task(Task::GraspRetry, &mut Broken(0), 0, 1, |_| {}).unwrap_err(), EvalError::ZeroEpisodes);
    }

    #[test]
    fn recording_labels_every_step_with_its_phase() {
        let (data, ok) = record(Task::PegInsert, 8, 3, |_| {}).unwrap();
        assert_eq!((data.num_episodes(), ok), (8, 8));
        let eps = data.to_episodes();
        assert!(eps
            .iter()
            .all(|e| e.steps.iter().all(|s| s.phase.is_some() && s.features.as_ref().unwrap().len() == 9)));
        assert_eq!(eps[0].steps[0].phase.as_deref(), Some("approach"));
        assert_eq!(eps[0].steps.last().unwrap().phase.as_deref(), Some("insert"));
    }
}
