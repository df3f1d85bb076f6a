//! The ENAP paper's six structural metrics of a learned PMM (SR, SRN, APF, LVR, CSS, ASD) and
//! structure recovery against a task's ground-truth phase automaton.
//!
//! Use [`structural_metrics`] with a PMM and the demonstrations it was learned from (symbolized:
//! each step's input symbol, its features for CSS), and optionally a closed-loop success rate;
//! use [`run_structure`] / [`data_structure`] to ask whether the PMM's states are the task's phases.
//!
//! Readings chosen where the paper leaves room (the book's "Tasks and closed-loop evaluation"
//! chapter states them):
//!
//! - **SR** is the closed-loop success rate (`None` without rollouts); **SRN** = SR / |Q|.
//! - **APF**: the mean, over every demonstration step and action coordinate, of
//!   (a_base(q_t, c_t) − a_t)², with q_t from replaying the episode through the PMM controller.
//! - **LVR**: self-loop edges / all edges, an edge being a (state, input, next state) triple.
//! - **CSS** (no CLIP here): the clusters are the PMM's states; a step belongs to the state it
//!   is taken from in the replay; features are z-scored over the dataset; a state's
//!   representative is its member closest to the state's mean; similarity is s = (1 + cos) / 2.
//!   CSS = (mean over states of the mean s between each member and its representative) /
//!   (mean s over pairs of representatives). `None` with fewer than two populated states.
//! - **ASD**: the mean L2 distance between the `action_mean` of every pair of distinct edges
//!   that carry statistics (`None` with fewer than two).

use serde::{Deserialize, Serialize};

use crate::automata::ops::{complete_dfa, equivalent, minimize, Completion};
use crate::automata::{Alphabet, DetMachine, Dfa, DfaBuilder, Pmm, StateId, SymbolIdx};
use crate::io::dataset::Dataset;
use crate::robot::PmmController;

/// The six metrics (a metric that cannot be computed is `None`, printed as `null`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct StructuralMetrics {
    /// Success rate in closed loop.
    pub SR: Option<f64>,
    /// SR / number of states.
    pub SRN: Option<f64>,
    /// Action prior fidelity: MSE of a_base against the demonstrated actions.
    pub APF: Option<f64>,
    /// Loop-transition ratio: self-loops / edges.
    pub LVR: Option<f64>,
    /// Cluster semantic separability (see the module docs for the reading).
    pub CSS: Option<f64>,
    /// Action separation distance: mean distance between edges' mean actions.
    pub ASD: Option<f64>,
}

/// Why the metrics of a PMM on a dataset cannot be computed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum MetricsError {
    /// The dataset has features but no input symbols.
    NoSymbols,
    /// The PMM's `action_mean`s and the dataset's actions have different widths.
    ActionWidth {
        /// Coordinates of the PMM's actions.
        pmm: usize,
        /// Coordinates of the dataset's actions.
        data: usize,
    },
    /// A recorded phase is not one of the task's.
    UnknownPhase {
        /// The phase name in the dataset.
        phase: String,
        /// The task's name.
        task: String,
    },
}

impl std::fmt::Display for MetricsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MetricsError::NoSymbols => f.write_str("the dataset has no input symbols (symbolize its features first)"),
            MetricsError::ActionWidth { pmm, data } => {
                write!(f, "the PMM's actions have {pmm} coordinates, the dataset's {data}")
            }
            MetricsError::UnknownPhase { phase, task } => write!(f, "phase `{phase}` is not a phase of {task}"),
        }
    }
}

impl std::error::Error for MetricsError {}

/// One replayed episode: per step, the PMM state it is taken from and its input (`None` for a
/// symbol the PMM never saw).
pub type Replay = Vec<Option<(StateId, SymbolIdx)>>;

/// The PMM state each step of every episode is taken from, replaying the dataset's symbols
/// through the controller (the next symbol chooses the successor, as in `run pmm`). Symbols are
/// matched to the PMM's inputs by name; a step whose symbol the PMM never saw keeps the
/// previous state and gets `None`.
pub fn replay_states(pmm: &Pmm, data: &Dataset) -> Result<Vec<Replay>, MetricsError> {
    let symbols = data.symbols().ok_or(MetricsError::NoSymbols)?;
    let map: Vec<Option<SymbolIdx>> = data.inputs().symbols().iter().map(|s| pmm.inputs().index_of(s)).collect();
    let mut out = Vec::with_capacity(data.num_episodes());
    for ep in data.episodes() {
        let mut ctl = PmmController::new(pmm);
        let rows: Vec<usize> = ep.rows().collect();
        let mut states = Vec::with_capacity(rows.len());
        for (i, &r) in rows.iter().enumerate() {
            let c = map[symbols[r].index()];
            let next = rows.get(i + 1).and_then(|&n| map[symbols[n].index()]);
            match c.map(|c| ctl.step(c, next)) {
                Some(Ok(s)) => states.push(Some((s.state, c.expect("mapped")))),
                _ => states.push(None),
            }
        }
        out.push(states);
    }
    Ok(out)
}

/// Computes the six metrics of `pmm` on `data` (see the module docs for each reading);
/// `success_rate` is the closed-loop SR when rollouts were made.
pub fn structural_metrics(
    pmm: &Pmm,
    data: &Dataset,
    success_rate: Option<f64>,
) -> Result<StructuralMetrics, MetricsError> {
    let replay = replay_states(pmm, data)?;
    let q = pmm.num_states() as f64;
    // APF
    let ctl = PmmController::new(pmm);
    let (mut se, mut cnt) = (0.0, 0usize);
    for (ep, states) in data.episodes().zip(&replay) {
        for (r, s) in ep.rows().zip(states) {
            let Some((state, c)) = s else { continue };
            let Some(a_base) = ctl.action_prior_at(*state, *c) else { continue };
            let a = data.action(r);
            if a.len() != a_base.len() {
                return Err(MetricsError::ActionWidth { pmm: a_base.len(), data: a.len() });
            }
            se += a.iter().zip(&a_base).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
            cnt += a.len();
        }
    }
    // LVR and ASD over edges (state, input, next state).
    let (mut edges, mut loops) = (0usize, 0usize);
    let mut means: Vec<&[f64]> = Vec::new();
    for s in pmm.state_ids() {
        for c in pmm.inputs().indices() {
            for b in pmm.distribution(s, c) {
                edges += 1;
                loops += (b.to == s) as usize;
                if let Some(st) = &b.stats {
                    means.push(&st.action_mean);
                }
            }
        }
    }
    let mut dsum = 0.0;
    let mut pairs = 0usize;
    for i in 0..means.len() {
        for j in i + 1..means.len() {
            dsum += means[i].iter().zip(means[j]).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
            pairs += 1;
        }
    }
    Ok(StructuralMetrics {
        SR: success_rate,
        SRN: success_rate.map(|sr| sr / q),
        APF: (cnt > 0).then(|| se / cnt as f64),
        LVR: (edges > 0).then(|| loops as f64 / edges as f64),
        CSS: css(data, &replay, pmm.num_states()),
        ASD: (pairs > 0).then(|| dsum / pairs as f64),
    })
}

fn similarity(a: &[f64], b: &[f64]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let na = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    let nb = b.iter().map(|x| x * x).sum::<f64>().sqrt();
    let cos = if na == 0.0 || nb == 0.0 { 0.0 } else { dot / (na * nb) };
    (1.0 + cos) / 2.0
}

/// CSS over the replayed states (module docs); `None` without features or with fewer than two
/// populated states.
pub fn css(data: &Dataset, replay: &[Replay], num_states: usize) -> Option<f64> {
    let f = data.features()?;
    let n = data.num_steps();
    let d = f.dim;
    // z-score each coordinate over the dataset (a constant coordinate becomes 0).
    let mut mean = vec![0.0; d];
    let mut var = vec![0.0; d];
    for r in 0..n {
        for (m, x) in mean.iter_mut().zip(f.row(r)) {
            *m += x / n as f64;
        }
    }
    for r in 0..n {
        for ((v, m), x) in var.iter_mut().zip(&mean).zip(f.row(r)) {
            *v += (x - m).powi(2) / n as f64;
        }
    }
    let z = |r: usize| -> Vec<f64> {
        f.row(r)
            .iter()
            .zip(&mean)
            .zip(&var)
            .map(|((x, m), v)| if *v > 0.0 { (x - m) / v.sqrt() } else { 0.0 })
            .collect()
    };
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); num_states];
    for (ep, states) in data.episodes().zip(replay) {
        for (r, s) in ep.rows().zip(states) {
            if let Some((q, _)) = s {
                members[q.index()].push(r);
            }
        }
    }
    let mut reps = Vec::new();
    let mut intra = Vec::new();
    for m in members.iter().filter(|m| !m.is_empty()) {
        let zs: Vec<Vec<f64>> = m.iter().map(|&r| z(r)).collect();
        let mut centre = vec![0.0; d];
        for v in &zs {
            for (c, x) in centre.iter_mut().zip(v) {
                *c += x / zs.len() as f64;
            }
        }
        let dist = |v: &Vec<f64>| v.iter().zip(&centre).map(|(x, c)| (x - c).powi(2)).sum::<f64>();
        let rep = zs.iter().min_by(|a, b| dist(a).total_cmp(&dist(b))).expect("non-empty").clone();
        intra.push(zs.iter().map(|v| similarity(v, &rep)).sum::<f64>() / zs.len() as f64);
        reps.push(rep);
    }
    if reps.len() < 2 {
        return None;
    }
    let (mut inter, mut pairs) = (0.0, 0usize);
    for i in 0..reps.len() {
        for j in i + 1..reps.len() {
            inter += similarity(&reps[i], &reps[j]);
            pairs += 1;
        }
    }
    let inter = inter / pairs as f64;
    let intra = intra.iter().sum::<f64>() / intra.len() as f64;
    (inter > 0.0).then(|| intra / inter)
}

/// One labelled run for [`phase_skeleton`]: per step, the PMM state the step leads to and the
/// ground-truth phase of the step (an index into the phase names), and whether it succeeded.
///
/// `states[t]` is the state *after* step t: the state the controller takes step t + 1 from (after
/// any re-localisation), and for the last step the controller's state once the run is over. It
/// is the state whose history includes step t, as the truth automaton's state after reading
/// phase t is that phase's (see [`after_states`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LabelledRun {
    /// PMM state after each step.
    pub states: Vec<StateId>,
    /// Phase per step.
    pub phases: Vec<usize>,
    /// Whether the episode achieved the task.
    pub success: bool,
}

/// The states after each step of a run from the states its steps were *taken from* (`taken[t]`,
/// what a controller acts from at step t) and the controller's state once the run is over:
/// `taken[1..]` followed by `end`. A PMM's step t leads from q_t to q_{t+1}; reading phase t must
/// move the skeleton to q_{t+1}, the state that has seen step t, not to q_t, which has only seen
/// the steps before it (with a PMM whose states were exactly the phases, q_t is the phase of step
/// t − 1, and the skeleton would lag the truth by one step).
pub fn after_states(taken: &[StateId], end: StateId) -> Vec<StateId> {
    taken.iter().skip(1).copied().chain((!taken.is_empty()).then_some(end)).collect()
}

/// The phase skeleton of a PMM: a DFA over the phase names with one state per PMM state plus
/// `start`. Reading step t's phase moves to the PMM state step t leads to ([`LabelledRun`]);
/// when the runs take a (state, phase) pair to several PMM states the most frequent one wins
/// (ties: the lower id). The states where successful runs end accept. Compare it, minimised,
/// with [`crate::robot::sim::Task::automaton`]: the same language means the minimal DFAs are
/// isomorphic, i.e. the PMM's structure is the task's phase structure.
pub fn phase_skeleton(num_states: usize, phases: &[&str], runs: &[LabelledRun]) -> Dfa<String> {
    use std::collections::BTreeMap;
    let mut counts: BTreeMap<(usize, usize), BTreeMap<usize, usize>> = BTreeMap::new();
    let mut accepting = vec![false; num_states + 1];
    let start = num_states;
    for run in runs {
        let mut prev = start;
        for (q, &p) in run.states.iter().zip(&run.phases) {
            *counts.entry((prev, p)).or_default().entry(q.index()).or_default() += 1;
            prev = q.index();
        }
        if run.success && prev != start {
            accepting[prev] = true;
        }
    }
    let name = |s: usize| if s == start { "start".to_string() } else { format!("q{s}") };
    let mut b = DfaBuilder::with_alphabet(Alphabet::new(phases.iter().map(|s| s.to_string())));
    b.add_state("start");
    for (s, &acc) in accepting.iter().enumerate().take(num_states) {
        b.set_accepting(&name(s), acc);
    }
    for ((from, p), to) in counts {
        let best = to.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0))).map(|(t, _)| *t).expect("non-empty");
        b.add_transition(&name(from), phases[p].to_string(), &name(best)).expect("one target per pair");
    }
    b.build("start").expect("start exists")
}

/// The phase each PMM state stands for: the phase most of the steps leading to it carry (ties:
/// the phase first in the task's order); `None` for a state no step of `runs` leads to.
pub fn state_phases(num_states: usize, num_phases: usize, runs: &[LabelledRun]) -> Vec<Option<usize>> {
    let mut counts = vec![vec![0usize; num_phases]; num_states];
    for run in runs {
        for (q, &p) in run.states.iter().zip(&run.phases) {
            counts[q.index()][p] += 1;
        }
    }
    counts.iter().map(|c| (0..num_phases).rev().max_by_key(|&p| c[p]).filter(|&p| c[p] > 0)).collect()
}

/// The phase quotient of a PMM: every state is replaced by the phase it stands for
/// ([`state_phases`]), and the DFA is built from the runs' sequences of those phases, in the
/// truth automaton's form (`start`, one state per phase; reading a phase moves to its state;
/// the phases where successful runs end accept; every phase visited loops). It is the task
/// automaton exactly when the PMM's states, read as the phases they stand for, move through the
/// task's phases in the task's order: splitting a phase over several states (an entry or exit
/// step, sub-motions) and phase boundaries a step early or late do not change it; a state that
/// mixes phases does, as soon as the mixture takes the runs through a phase change the task
/// does not have (or leaves a phase no state stands for).
pub fn phase_quotient(num_states: usize, phases: &[&str], runs: &[LabelledRun]) -> Dfa<String> {
    let label = state_phases(num_states, phases.len(), runs);
    let words: Vec<(Vec<usize>, bool)> = runs
        .iter()
        .map(|r| (r.states.iter().map(|q| label[q.index()].expect("a state a step leads to")).collect(), r.success))
        .collect();
    phase_word_automaton(phases, &words)
}

/// The DFA in the truth automaton's form that reads the given phase words: `start`, one state
/// per phase, reading a phase moves to its state, the phases successful words end in accept.
/// Every phase a word visits gets its self-loop whether or not a word stays in it for two
/// steps: the order of the phases is the structure, not how long each lasts (the task
/// automaton loops on every phase).
fn phase_word_automaton(phases: &[&str], words: &[(Vec<usize>, bool)]) -> Dfa<String> {
    // Reading every phase twice gives each visited phase its loop and changes no other edge.
    let runs: Vec<LabelledRun> = words
        .iter()
        .map(|(w, success)| {
            let ps: Vec<usize> = w.iter().flat_map(|&p| [p, p]).collect();
            LabelledRun { states: ps.iter().map(|&p| StateId(p as u32)).collect(), phases: ps, success: *success }
        })
        .collect();
    phase_skeleton(phases.len(), phases, &runs)
}

/// The phase automaton the runs themselves show, in the truth automaton's form: the phase
/// changes (and first phases, and final phases of successful runs) the runs take. The task
/// automaton restricted to what the demonstrations teach, plus any phase change they take that
/// the task automaton lacks: the best any learner can recover from these runs.
pub fn demonstrated_automaton(phases: &[&str], runs: &[LabelledRun]) -> Dfa<String> {
    let words: Vec<(Vec<usize>, bool)> = runs.iter().map(|r| (r.phases.clone(), r.success)).collect();
    phase_word_automaton(phases, &words)
}

/// Structure recovery: the PMM's state count, the truth automaton's, the minimised skeleton's,
/// whether the skeleton and the truth have isomorphic minimal DFAs, and the same question for
/// the phase quotient (against the task automaton and against the phase automaton the runs
/// show).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Structure {
    /// States of the learned PMM.
    pub states: usize,
    /// States of the ground-truth phase automaton (its phases plus `start`).
    pub truth_states: usize,
    /// States of the minimised phase skeleton (without the rejecting sink).
    pub skeleton_states: usize,
    /// Whether the minimised skeleton is isomorphic to the minimised truth.
    pub isomorphic: bool,
    /// Whether the phase quotient ([`phase_quotient`]) is isomorphic to the minimised truth
    /// (false when read from a file written before it existed).
    #[serde(default)]
    pub quotient_isomorphic: bool,
    /// Whether the phase quotient is isomorphic to the phase automaton of the same runs
    /// ([`demonstrated_automaton`]): the structure the runs show, whether or not it is all of
    /// the task automaton (demonstrations that never take a phase change cannot teach it).
    /// False when no run succeeded (and when read from a file written before it existed).
    #[serde(default)]
    pub quotient_demonstrated: bool,
}

fn minimal_complete(d: &Dfa<String>) -> Dfa<String> {
    minimize(&complete_dfa(d, Completion::Sink(false)))
}

fn same_language(a: &Dfa<String>, b: &Dfa<String>) -> bool {
    let (a, b) = (minimal_complete(a), minimal_complete(b));
    a.num_states() == b.num_states() && equivalent(&a, &b).unwrap_or(false)
}

/// Structure recovery of a PMM with `num_states` states from labelled runs, against `task`'s
/// automaton: the phase skeleton ([`phase_skeleton`]) and the phase quotient ([`phase_quotient`]).
pub fn run_structure(num_states: usize, task: crate::robot::sim::Task, runs: &[LabelledRun]) -> Structure {
    let phases = task.phases();
    let truth = task.automaton();
    let skeleton = phase_skeleton(num_states, phases, runs);
    let quotient = phase_quotient(num_states, phases, runs);
    // The completed minimal DFA has one rejecting sink (when any word is rejected).
    let live = minimal_complete(&skeleton).num_states() - 1;
    Structure {
        states: num_states,
        truth_states: truth.num_states(),
        skeleton_states: live,
        isomorphic: same_language(&skeleton, &truth),
        quotient_isomorphic: same_language(&quotient, &truth),
        // Without a successful run both languages are empty: nothing was shown to recover.
        quotient_demonstrated: runs.iter().any(|r| r.success)
            && same_language(&quotient, &demonstrated_automaton(phases, runs)),
    }
}

/// The labelled runs of recorded demonstrations that carry ground-truth phases: each episode is
/// replayed through the PMM controller ([`replay_states`]; a step whose symbol the PMM never saw
/// leaves the state as it is), and its steps are labelled with their recorded phases (an episode
/// counts as successful when it ends in the task's final phase). `Ok(None)` when the dataset has
/// no phases.
pub fn data_runs(
    pmm: &Pmm,
    data: &Dataset,
    task: crate::robot::sim::Task,
) -> Result<Option<Vec<LabelledRun>>, MetricsError> {
    let Some((names, phases)) = data.phases() else { return Ok(None) };
    let index: Vec<usize> = names
        .symbols()
        .iter()
        .map(|n| {
            task.phases()
                .iter()
                .position(|p| p == n)
                .ok_or_else(|| MetricsError::UnknownPhase { phase: n.clone(), task: task.name().to_string() })
        })
        .collect::<Result<_, _>>()?;
    let symbols = data.symbols().ok_or(MetricsError::NoSymbols)?;
    let map: Vec<Option<SymbolIdx>> = data.inputs().symbols().iter().map(|s| pmm.inputs().index_of(s)).collect();
    let mut runs = Vec::with_capacity(data.num_episodes());
    for ep in data.episodes() {
        let mut ctl = PmmController::new(pmm);
        let rows: Vec<usize> = ep.rows().collect();
        let mut taken = Vec::with_capacity(rows.len());
        for (i, &r) in rows.iter().enumerate() {
            let next = rows.get(i + 1).and_then(|&n| map[symbols[n].index()]);
            let here = ctl.state();
            let q = match map[symbols[r].index()].map(|c| ctl.step(c, next)) {
                Some(Ok(s)) => s.state,
                _ => here,
            };
            taken.push(q);
        }
        let phases: Vec<usize> = rows.iter().map(|&r| index[phases[r].index()]).collect();
        let success = phases.last() == Some(&task.final_phase());
        runs.push(LabelledRun { states: after_states(&taken, ctl.state()), phases, success });
    }
    Ok(Some(runs))
}

/// Structure recovery on recorded demonstrations that carry ground-truth phases
/// ([`data_runs`], [`run_structure`]). `Ok(None)` when the dataset has no phases.
pub fn data_structure(
    pmm: &Pmm,
    data: &Dataset,
    task: crate::robot::sim::Task,
) -> Result<Option<Structure>, MetricsError> {
    Ok(data_runs(pmm, data, task)?.map(|runs| run_structure(pmm.num_states(), task, &runs)))
}

/// The result of [`label_phases`]: the labelled PMM and each state's purity.
pub type PhaseLabels = (Pmm, Vec<Option<f64>>);

/// Prefix of the proposition [`label_phases`] gives a PMM state (`phase_descend`).
pub const PHASE_PROP_PREFIX: &str = "phase_";

/// The phase labelling of a learned PMM, so that safety properties over the task's phases can
/// be checked on it with `enap check` (its own atoms are cluster symbols): every demonstration
/// step is replayed through the PMM ([`replay_states`]) and each state gets the proposition
/// `phase_<name>` of the ground-truth phase most of the steps taken from it carry (ties: the
/// phase first in the task's order; a state no step is taken from gets none); a phase that is
/// no state's majority is given, in addition, to the state holding most of its steps, so every
/// phase the demonstrations visit names at least one state. Other propositions are kept. Returns the labelled PMM and, per state, the share of
/// its steps that carry the winning phase (its purity; `None` without steps).
///
/// # Errors
/// [`MetricsError::NoSymbols`] when `data` is not symbolized; [`MetricsError::UnknownPhase`]
/// when it carries a phase `phases` does not name. `Ok(None)` when `data` has no phases.
pub fn label_phases(pmm: &Pmm, data: &Dataset, phases: &[&str]) -> Result<Option<PhaseLabels>, MetricsError> {
    let Some((names, truth)) = data.phases() else { return Ok(None) };
    let index: Vec<usize> = names
        .symbols()
        .iter()
        .map(|n| {
            phases
                .iter()
                .position(|p| p == n)
                .ok_or_else(|| MetricsError::UnknownPhase { phase: n.clone(), task: phases.join("/") })
        })
        .collect::<Result<_, _>>()?;
    let replay = replay_states(pmm, data)?;
    let mut counts = vec![vec![0usize; phases.len()]; pmm.num_states()];
    for (ep, states) in data.episodes().zip(&replay) {
        for (r, s) in ep.rows().zip(states) {
            if let Some((q, _)) = s {
                counts[q.index()][index[truth[r].index()]] += 1;
            }
        }
    }
    let ids = pmm.episode_ids().to_vec();
    let (inputs, outputs, initial, mut states, branches) = pmm.clone().into_parts();
    let mut purity = Vec::with_capacity(counts.len());
    let mut labels: Vec<Vec<usize>> = vec![Vec::new(); counts.len()];
    for (q, c) in counts.iter().enumerate() {
        let total: usize = c.iter().sum();
        // The first phase among the most frequent ones.
        let best = (0..phases.len()).rev().max_by_key(|&p| c[p]).filter(|_| total > 0);
        purity.push(best.map(|p| c[p] as f64 / total as f64));
        labels[q].extend(best);
    }
    // A phase that is no state's majority names the state holding most of its steps (the
    // lower id on a tie), so that every phase the demonstrations visit is a proposition.
    for p in 0..phases.len() {
        if labels.iter().any(|l| l.contains(&p)) {
            continue;
        }
        let q = (0..counts.len()).rev().max_by_key(|&q| counts[q][p]).filter(|&q| counts[q][p] > 0);
        if let Some(q) = q {
            labels[q].push(p);
        }
    }
    for (state, l) in states.iter_mut().zip(&mut labels) {
        l.sort_unstable();
        state.props.extend(l.iter().map(|&p| format!("{PHASE_PROP_PREFIX}{}", phases[p])));
    }
    let labelled = Pmm::from_parts(inputs, outputs, initial, states, branches)
        .expect("the parts of a valid PMM")
        .with_episode_ids(ids);
    Ok(Some((labelled, purity)))
}

/// The adjusted Rand index (Hubert & Arabie 1985) between two labellings of the same items:
/// 1 for the same partition (whatever the label names), about 0 for independent ones, negative
/// for less agreement than chance. Two trivial partitions (one group each, or one item each)
/// count as the same (1), as scikit-learn's `adjusted_rand_score` does.
///
/// # Panics
/// If the labellings have different lengths.
pub fn adjusted_rand_index(a: &[usize], b: &[usize]) -> f64 {
    use std::collections::HashMap;
    assert_eq!(a.len(), b.len(), "two labellings of the same items");
    let pairs = |n: u64| (n * n.saturating_sub(1) / 2) as f64;
    let mut cells: HashMap<(usize, usize), u64> = HashMap::new();
    let (mut rows, mut cols): (HashMap<usize, u64>, HashMap<usize, u64>) = (HashMap::new(), HashMap::new());
    for (&x, &y) in a.iter().zip(b) {
        *cells.entry((x, y)).or_default() += 1;
        *rows.entry(x).or_default() += 1;
        *cols.entry(y).or_default() += 1;
    }
    // Integer pair counts, so the sums do not depend on the hash order.
    let sum = |m: &mut dyn Iterator<Item = u64>| m.map(|n| n * n.saturating_sub(1) / 2).sum::<u64>() as f64;
    let index = sum(&mut cells.values().copied());
    let (ra, cb) = (sum(&mut rows.values().copied()), sum(&mut cols.values().copied()));
    let total = pairs(a.len() as u64);
    if total == 0.0 {
        return 1.0;
    }
    let expected = ra * cb / total;
    let max = 0.5 * (ra + cb);
    if max == expected {
        return 1.0;
    }
    (index - expected) / (max - expected)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{EdgeStats, PmmBranch, PmmState};
    use crate::io::dataset::{Episode, Step};
    use crate::robot::sim::Task;

    /// Two states: q0 -a-> q1 (mean [0, 0]) and q1 -b-> q1 (a self-loop, mean [3, 4]).
    fn tiny() -> Pmm {
        let edge = |to: u32, count: u64, mean: Vec<f64>, nis: &[u32]| PmmBranch {
            output: None,
            to: StateId(to),
            prob: 1.0,
            stats: Some(Box::new(EdgeStats {
                count,
                action_mean: mean,
                action_var: vec![0.0, 0.0],
                nis: nis.iter().map(|&i| SymbolIdx(i)).collect(),
                provenance: Vec::new(),
            })),
        };
        let states = vec![PmmState::default(), PmmState::default()];
        let branches =
            vec![vec![edge(1, 2, vec![0.0, 0.0], &[1])], vec![], vec![], vec![edge(1, 2, vec![3.0, 4.0], &[1])]];
        Pmm::from_parts(
            Alphabet::new(["a".to_string(), "b".to_string()]),
            Alphabet::default(),
            StateId(0),
            states,
            branches,
        )
        .unwrap()
    }

    #[test]
    fn the_adjusted_rand_index_on_hand_computed_examples() {
        // Contingency [[2, 1, 0], [0, 1, 2]]: index = 1 + 1 = 2; rows C(3,2) · 2 = 6; columns
        // C(2,2) · 3 = 3; expected 6 · 3 / C(6,2) = 1.2; max (6 + 3) / 2 = 4.5; (2 − 1.2) / 3.3.
        let ari = adjusted_rand_index(&[0, 0, 0, 1, 1, 1], &[0, 0, 1, 1, 2, 2]);
        assert!((ari - 0.8 / 3.3).abs() < 1e-12, "{ari}");
        // Renaming labels changes nothing; the same partition scores 1.
        assert_eq!(adjusted_rand_index(&[0, 0, 1, 1], &[7, 7, 3, 3]), 1.0);
        // Every item alone against two pairs: index 0, rows 0, columns 2 → expected 0, max 1:
        // (0 − 0) / (1 − 0) = 0.
        assert_eq!(adjusted_rand_index(&[0, 1, 2, 3], &[0, 0, 1, 1]), 0.0);
        // [[1, 1], [1, 1]]: index 0, rows 2, columns 2, expected 2 · 2 / 6; max 2 → −1/2.
        let ari = adjusted_rand_index(&[0, 0, 1, 1], &[0, 1, 0, 1]);
        assert!((ari + 0.5).abs() < 1e-12, "{ari}");
        assert_eq!(adjusted_rand_index(&[0, 0, 0], &[1, 1, 1]), 1.0);
        assert_eq!(adjusted_rand_index(&[], &[]), 1.0);
    }

    #[test]
    fn the_six_metrics_on_a_hand_computed_example() {
        // Episode: a (action [0, 2], features [1, 0]), b ([3, 4], [0, 1]), b ([3, 2], [0, 1]).
        let step = |i: &str, a: [f64; 2], f: [f64; 2]| Step {
            input: Some(i.into()),
            action: a.to_vec(),
            features: Some(f.to_vec()),
            ..Step::default()
        };
        let ep = Episode {
            id: "e".into(),
            steps: vec![
                step("a", [0.0, 2.0], [1.0, 0.0]),
                step("b", [3.0, 4.0], [0.0, 1.0]),
                step("b", [3.0, 2.0], [0.0, 1.0]),
            ],
        };
        let data = Dataset::from_episodes(vec![ep], "t.jsonl").unwrap();
        let m = structural_metrics(&tiny(), &data, Some(0.5)).unwrap();
        assert_eq!(m.SR, Some(0.5));
        assert_eq!(m.SRN, Some(0.25));
        // Squared errors: (0-0)²+(2-0)² = 4, 0, (2-4)² = 4; over 6 coordinates.
        assert_eq!(m.APF, Some(8.0 / 6.0));
        assert_eq!(m.LVR, Some(0.5));
        // One pair of edges: |[0,0] - [3,4]| = 5.
        assert_eq!(m.ASD, Some(5.0));
        // CSS has a test of its own.
    }

    #[test]
    fn css_is_intra_over_inter_similarity() {
        let step = |i: &str, f: [f64; 2]| Step {
            input: Some(i.into()),
            action: vec![0.0, 0.0],
            features: Some(f.to_vec()),
            ..Step::default()
        };
        let ep = Episode {
            id: "e".into(),
            steps: vec![step("a", [0.0, 0.0]), step("b", [2.0, 0.0]), step("b", [0.0, 2.0])],
        };
        let data = Dataset::from_episodes(vec![ep], "t.jsonl").unwrap();
        // Replay: step 0 in q0, steps 1 and 2 in q1. Features z-scored (mean 2/3, the same
        // variance on both axes): z0 ∝ [-1, -1], z1 ∝ [2, -1], z2 ∝ [-1, 2]. q1's members are
        // equally far from its mean, so the first, z1, represents it: intra(q1) =
        // (1 + (1 + cos(z1, z2)) / 2) / 2 with cos = -4/5, = 0.55; intra(q0) = 1; mean 0.775.
        // inter = s(z0, z1) = (1 + cos) / 2 with cos([-1, -1], [2, -1]) = -1/√10.
        let got = structural_metrics(&tiny(), &data, None).unwrap().CSS.unwrap();
        let want = 0.775 / ((1.0 - 1.0 / 10f64.sqrt()) / 2.0);
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }

    fn labelled(states: &[u32], phases: &[usize]) -> LabelledRun {
        LabelledRun { states: states.iter().map(|&q| StateId(q)).collect(), phases: phases.to_vec(), success: true }
    }

    #[test]
    fn a_pmm_whose_states_are_the_phases_has_an_isomorphic_skeleton() {
        let task = Task::PegInsert;
        // States 0..4 = approach, descend, search, insert; runs with and without a retry.
        let run = |ps: &[usize]| labelled(&ps.iter().map(|&p| p as u32).collect::<Vec<_>>(), ps);
        let runs = vec![run(&[0, 0, 1, 1, 3, 3]), run(&[0, 1, 2, 2, 1, 3]), run(&[0, 1, 2, 1, 2, 1, 3])];
        let all = Structure {
            states: 4,
            truth_states: 5,
            skeleton_states: 5,
            isomorphic: true,
            quotient_isomorphic: true,
            quotient_demonstrated: true,
        };
        assert_eq!(run_structure(4, task, &runs), all);
        // Without any retry in the runs the search loop is missing: not isomorphic, but it is
        // all these runs show.
        let s = run_structure(4, task, &runs[..1]);
        assert!(!s.isomorphic && !s.quotient_isomorphic && s.quotient_demonstrated, "{s:?}");
        // A run through a second "descend" state q4 is outvoted: (q0, descend) goes to q1 in
        // three runs and to q4 in one, so q4 is unreachable in the skeleton.
        let mut runs2 = runs.clone();
        runs2.push(labelled(&[0, 4, 2, 1, 3], &[0, 1, 2, 1, 3]));
        assert_eq!(run_structure(5, task, &runs2), Structure { states: 5, ..all });
        // A PMM with one state for everything is not the task's structure: it stands for
        // `descend` (6 of the 16 steps), the quotient never leaves it.
        let one = runs
            .iter()
            .map(|r| LabelledRun { states: vec![StateId(0); r.states.len()], ..r.clone() })
            .collect::<Vec<_>>();
        assert_eq!(state_phases(1, 4, &one), vec![Some(1)]);
        let s = run_structure(1, task, &one);
        assert!(!s.isomorphic && s.skeleton_states < 5 && !s.quotient_isomorphic && !s.quotient_demonstrated, "{s:?}");
    }

    /// Drawer-sequence phases 0..5; every run o o p p l l b b c c (two steps a phase).
    const LINEAR: [usize; 10] = [0, 0, 1, 1, 2, 2, 3, 3, 4, 4];

    #[test]
    fn a_phase_split_over_entry_and_body_states_is_the_task_in_the_quotient_only() {
        // One state per phase, but every phase entered through an entry state of its own
        // (q0, q2, …: the first step of a phase is a different motion), then its body (q1, q3, …).
        let states: Vec<u32> = (0..10).collect();
        let s = run_structure(10, Task::DrawerSequence, &[labelled(&states, &LINEAR)]);
        // The skeleton needs two steps in every phase: not the truth's language (one is enough
        // there), and no loop. The quotient reads o o p p … as the phases they stand for.
        assert!(!s.isomorphic, "{s:?}");
        assert!(s.quotient_isomorphic && s.quotient_demonstrated, "{s:?}");
        // With a body that loops (q1 -o-> q1 …) and runs of other lengths, the same.
        let runs = [
            labelled(&[0, 1, 1, 2, 3, 4, 5, 6, 7, 8, 9], &[0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4]),
            labelled(&states, &LINEAR),
        ];
        let s = run_structure(10, Task::DrawerSequence, &runs);
        assert!(!s.isomorphic && s.quotient_isomorphic, "{s:?}");
    }

    #[test]
    fn boundaries_a_step_late_keep_the_quotient_and_a_mixing_state_breaks_it() {
        // States 0..5 are the phases, but the PMM moves one step after the phase changes (the
        // first step of every phase still leads to the previous phase's state).
        let late = labelled(&[0, 0, 0, 1, 1, 2, 2, 3, 3, 4], &LINEAR);
        let exact = labelled(&[0, 0, 1, 1, 2, 2, 3, 3, 4, 4], &LINEAR);
        let task = Task::DrawerSequence;
        let s = run_structure(5, task, &[late.clone(), late]);
        // The skeleton's (q0, pick) goes to q0 (the late step) as often as to q1: the tie keeps
        // the run in q0, and the rest of the task is lost.
        assert!(!s.isomorphic && s.quotient_isomorphic, "{s:?}");
        assert!(run_structure(5, task, std::slice::from_ref(&exact)).isomorphic);
        // q0 also serves `place` (phase 2): the quotient goes open-drawer → pick → open-drawer.
        let mixed = labelled(&[0, 0, 1, 1, 0, 0, 3, 3, 4, 4], &LINEAR);
        let s = run_structure(5, task, &[mixed, exact]);
        assert_eq!(state_phases(5, 5, &[labelled(&[0, 0, 1, 1, 0, 0, 3, 3, 4, 4], &LINEAR)])[0], Some(0));
        assert!(!s.isomorphic && !s.quotient_isomorphic && !s.quotient_demonstrated, "{s:?}");
    }

    #[test]
    fn the_skeleton_reads_each_phase_into_the_state_after_its_step() {
        // A PMM whose states are the phases of drawer-sequence as the extended L* learns them
        // from phase symbols: q0 is the empty history, q1..q5 "the last step was phase i − 1".
        let names: Vec<String> = Task::DrawerSequence.phases().iter().map(|s| s.to_string()).collect();
        let edge = |to: u32| PmmBranch {
            output: None,
            to: StateId(to),
            prob: 1.0,
            stats: Some(Box::new(EdgeStats {
                count: 1,
                action_mean: vec![0.0],
                action_var: vec![0.0],
                nis: Vec::new(),
                provenance: Vec::new(),
            })),
        };
        let k = names.len();
        let mut branches = vec![Vec::new(); 6 * k];
        branches[0] = vec![edge(1)];
        for q in 1..=5usize {
            branches[q * k + q - 1] = vec![edge(q as u32)];
            if q < 5 {
                branches[q * k + q] = vec![edge(q as u32 + 1)];
            }
        }
        let pmm = Pmm::from_parts(
            Alphabet::new(names.clone()),
            Alphabet::default(),
            StateId(0),
            vec![PmmState::default(); 6],
            branches,
        )
        .unwrap();
        let steps = LINEAR
            .iter()
            .map(|&p| Step {
                input: Some(names[p].clone()),
                action: vec![0.0],
                phase: Some(names[p].clone()),
                ..Step::default()
            })
            .collect();
        let data = Dataset::from_episodes(vec![Episode { id: "e".into(), steps }], "t.jsonl").unwrap();
        let runs = data_runs(&pmm, &data, Task::DrawerSequence).unwrap().unwrap();
        assert_eq!(runs[0].states, [1, 1, 2, 2, 3, 3, 4, 4, 5, 5].map(StateId));
        let s = data_structure(&pmm, &data, Task::DrawerSequence).unwrap().unwrap();
        assert_eq!(
            s,
            Structure {
                states: 6,
                truth_states: 6,
                skeleton_states: 6,
                isomorphic: true,
                quotient_isomorphic: true,
                quotient_demonstrated: true
            }
        );
        // The states the steps were taken from lag by one (q0 q1 q1 q2 …): that skeleton is not
        // the truth (it was the reading before; it failed on this PMM).
        let taken = labelled(&[0, 1, 1, 2, 2, 3, 3, 4, 4, 5], &LINEAR);
        assert!(!run_structure(6, Task::DrawerSequence, &[taken]).isomorphic);
        assert_eq!(after_states(&[StateId(0), StateId(1)], StateId(2)), vec![StateId(1), StateId(2)]);
    }
}
