//! The ENAP paper's six structural metrics of a learned PMM (SR, SRN, APF, LVR, CSS, ASD) and
//! structure recovery against a task's ground-truth phase automaton.
//!
//! Use [`structural_metrics`] with a PMM and the demonstrations it was learned from (symbolized:
//! each step's input symbol, its features for CSS), and optionally a closed-loop success rate;
//! use [`phase_skeleton`] / [`structure`] to ask whether the PMM's states are the task's phases.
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

/// One labelled run for [`phase_skeleton`]: the PMM state each step was taken from, the
/// ground-truth phase of each step (an index into the phase names), and whether it succeeded.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelledRun {
    /// PMM state per step.
    pub states: Vec<StateId>,
    /// Phase per step.
    pub phases: Vec<usize>,
    /// Whether the episode achieved the task.
    pub success: bool,
}

/// The phase skeleton of a PMM: a DFA over the phase names with one state per PMM state plus
/// `start`. Reading step t's phase moves to the PMM state step t was taken from; when the runs
/// take a (state, phase) pair to several PMM states the most frequent one wins (ties: the lower
/// id). The states where successful runs end accept. Compare it, minimised, with
/// [`crate::robot::sim::Task::automaton`]: the same language means the minimal DFAs are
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

/// Structure recovery: the PMM's state count, the truth automaton's, the minimised skeleton's,
/// and whether the skeleton and the truth have isomorphic minimal DFAs.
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
}

fn minimal_complete(d: &Dfa<String>) -> Dfa<String> {
    minimize(&complete_dfa(d, Completion::Sink(false)))
}

/// Compares a skeleton with the truth automaton (both over the same phase names).
pub fn structure(pmm_states: usize, skeleton: &Dfa<String>, truth: &Dfa<String>) -> Structure {
    let (s, t) = (minimal_complete(skeleton), minimal_complete(truth));
    let live = |m: &Dfa<String>| {
        // The completed minimal DFA has one rejecting sink (when any word is rejected).
        m.num_states() - 1
    };
    Structure {
        states: pmm_states,
        truth_states: truth.num_states(),
        skeleton_states: live(&s),
        isomorphic: s.num_states() == t.num_states() && equivalent(&s, &t).unwrap_or(false),
    }
}

/// Structure recovery on recorded demonstrations that carry ground-truth phases: each episode
/// is replayed through the PMM, its steps labelled with their recorded phases (an episode
/// counts as successful when it ends in the task's final phase). `Ok(None)` when the dataset
/// has no phases.
pub fn data_structure(
    pmm: &Pmm,
    data: &Dataset,
    task: crate::robot::sim::Task,
) -> Result<Option<Structure>, MetricsError> {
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
    let replay = replay_states(pmm, data)?;
    let mut runs = Vec::new();
    for (ep, states) in data.episodes().zip(&replay) {
        let mut run = LabelledRun { states: Vec::new(), phases: Vec::new(), success: false };
        let mut last = pmm.initial();
        for (r, s) in ep.rows().zip(states) {
            last = s.map_or(last, |(q, _)| q);
            run.states.push(last);
            run.phases.push(index[phases[r].index()]);
        }
        run.success = run.phases.last() == Some(&task.final_phase());
        runs.push(run);
    }
    let skeleton = phase_skeleton(pmm.num_states(), task.phases(), &runs);
    Ok(Some(structure(pmm.num_states(), &skeleton, &task.automaton())))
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

    #[test]
    fn a_pmm_whose_states_are_the_phases_has_an_isomorphic_skeleton() {
        let task = Task::PegInsert;
        let phases = task.phases();
        // States 0..4 = approach, descend, search, insert; runs with and without a retry.
        let run = |ps: &[usize]| LabelledRun {
            states: ps.iter().map(|&p| StateId(p as u32)).collect(),
            phases: ps.to_vec(),
            success: true,
        };
        let runs = vec![run(&[0, 0, 1, 1, 3, 3]), run(&[0, 1, 2, 2, 1, 3]), run(&[0, 1, 2, 1, 2, 1, 3])];
        let sk = phase_skeleton(4, phases, &runs);
        let s = structure(4, &sk, &task.automaton());
        assert_eq!(s, Structure { states: 4, truth_states: 5, skeleton_states: 5, isomorphic: true });
        // Without any retry in the runs the search loop is missing: not isomorphic.
        let sk = phase_skeleton(4, phases, &runs[..1]);
        assert!(!structure(4, &sk, &task.automaton()).isomorphic);
        // A run through a second "descend" state q4 is outvoted: (q0, descend) goes to q1 in
        // three runs and to q4 in one, so q4 is unreachable in the skeleton.
        let split = LabelledRun {
            states: [0, 4, 2, 1, 3].iter().map(|&p| StateId(p)).collect(),
            phases: vec![0, 1, 2, 1, 3],
            success: true,
        };
        let mut runs2 = runs.clone();
        runs2.push(split);
        let s = structure(5, &phase_skeleton(5, phases, &runs2), &task.automaton());
        assert_eq!(s, Structure { states: 5, truth_states: 5, skeleton_states: 5, isomorphic: true });
        // A PMM with one state for everything is not the task's structure.
        let one = runs
            .iter()
            .map(|r| LabelledRun { states: vec![StateId(0); r.states.len()], ..r.clone() })
            .collect::<Vec<_>>();
        let s = structure(1, &phase_skeleton(1, phases, &one), &task.automaton());
        assert!(!s.isomorphic && s.skeleton_states < 5, "{s:?}");
    }
}
