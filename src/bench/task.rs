//! Random task PMMs for the recovery benchmark, and episodes sampled from them.
//!
//! A *task PMM* is what ENAP's extended L* is meant to recover: phases entered on an observed
//! symbol, dwelt in for a geometric number of steps (the symbol repeats), left on another
//! symbol. The environment picks the next symbol from a per-state distribution (what a
//! learner sees as `P(σ | q)`), δ(q' | q, σ) picks the successor, and every edge carries a
//! Gaussian action. Two classes, drawn with a seeded `ChaCha8Rng` from [`TaskConfig`]:
//!
//! - [`TaskClass::LastTwo`]: *the state is the last two symbols*. States are the reachable
//!   keys ε, (c) and (b, c); reading d in (b, c) goes to (c, d). Each key allows one or two
//!   next symbols (a second with probability `extra_edge`); a key ending in phase symbol s
//!   repeats s with probability `self_loop`, with stay probability in `stay_range`, so (s, s)
//!   has a self-loop and dwell times are geometric. Reading the goal symbol ends the episode.
//!   Draws with a state count outside `min_states..=max_states`, or with a state that cannot
//!   reach the goal, are rejected. δ is deterministic.
//! - [`TaskClass::General`]: phases. `n` states; 0 is the start (no self-loop, no incoming
//!   edges), `n − 1` the goal. Every other state `q` has a phase symbol `s_q`, a fresh one or,
//!   with probability `share_symbol`, one already used (so a symbol alone need not tell the
//!   state). Edges: a random spanning chain, a forward edge from every non-goal state, an extra
//!   forward edge with probability `extra_edge`, a back edge with probability `back_edge`; an
//!   edge into `q` is labelled `s_q`, so two edges of one state with the same label make δ
//!   stochastic (weights uniform in [0.3, 1]). A phase has a self-loop with probability
//!   `self_loop`. Entering a phase and dwelling in it are the same state here, so a window
//!   of symbols does not determine the state in general.
//!
//! Actions: each symbol c has a motion primitive μ_c uniform in [−1, 1]^`action_dim`; the mean
//! of edge (q, c, q') is μ_c plus a per-edge offset N(0, `edge_spread`²). (With independent
//! per-edge means, the actions of the previous steps alone would tell apart histories that
//! end in the same state, and every history encoder that reads actions would split states.)
//! Environment weights are uniform in [0.3, 1], normalised.

use std::collections::{BTreeMap, BTreeSet};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::automata::{Alphabet, EdgeStats, Pmm, PmmBranch, PmmState, StateId, SymbolIdx};

/// Which random task PMMs to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum TaskClass {
    /// The state is the last two observed symbols (δ deterministic).
    LastTwo,
    /// No restriction: shared symbols may need a longer past, δ may be stochastic.
    General,
}

impl TaskClass {
    /// Name used in tables (`last-two`, `general`).
    pub fn name(self) -> &'static str {
        match self {
            TaskClass::LastTwo => "last-two",
            TaskClass::General => "general",
        }
    }
}

/// The generator's parameters (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct TaskConfig {
    /// Fewest states, start and goal included.
    pub min_states: usize,
    /// Most states.
    pub max_states: usize,
    /// Which class to draw from.
    pub class: TaskClass,
    /// Probability that a phase reuses an existing symbol.
    pub share_symbol: f64,
    /// Probability that a phase has a self-loop.
    pub self_loop: f64,
    /// Range of the self-loop (stay) probability.
    pub stay_range: (f64, f64),
    /// Probability of an extra forward edge per non-goal state.
    pub extra_edge: f64,
    /// Probability of a back edge per non-goal, non-start state.
    pub back_edge: f64,
    /// Dimension of the actions.
    pub action_dim: usize,
    /// Standard deviation of the per-edge offset of an action mean from its symbol's.
    pub edge_spread: f64,
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self {
            min_states: 3,
            max_states: 8,
            class: TaskClass::LastTwo,
            share_symbol: 0.3,
            self_loop: 0.8,
            stay_range: (0.3, 0.8),
            extra_edge: 0.4,
            back_edge: 0.2,
            action_dim: 2,
            edge_spread: 0.05,
        }
    }
}

/// A random task PMM: the truth a learner is scored against.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskPmm {
    /// The PMM in ENAP form: inputs are the symbols, outputs empty, δ on the branches, the
    /// action mean of each edge in its stats (variance 0: noise is added when sampling).
    pub pmm: Pmm,
    /// Per state, the environment's distribution over the next symbol (empty for goal
    /// states: an episode ends there).
    pub input_dist: Vec<Vec<(SymbolIdx, f64)>>,
}

/// How episodes are sampled from a [`TaskPmm`].
#[derive(Clone, Debug, PartialEq)]
pub struct SampleConfig {
    /// Number of episodes.
    pub episodes: usize,
    /// Standard deviation of the Gaussian noise added to each action.
    pub action_noise: f64,
    /// Probability that an observed symbol is replaced by a uniformly chosen other symbol.
    pub flip_rate: f64,
    /// Episodes that have not reached the goal after this many steps are cut.
    pub max_len: usize,
}

/// One sampled episode: the observed symbols and the actions.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledEpisode {
    /// Observed symbol of each step (after flips).
    pub symbols: Vec<SymbolIdx>,
    /// Action of each step.
    pub actions: Vec<Vec<f64>>,
    /// The true state after each step (what a perfect history encoder would report).
    pub states: Vec<StateId>,
}

/// A drawn structure, before probabilities and actions.
struct Skeleton {
    /// Per state: symbol -> targets.
    moves: Vec<BTreeMap<usize, Vec<usize>>>,
    /// Per state: the symbol it repeats and the stay probability.
    stay: Vec<Option<(usize, f64)>>,
}

/// The general class's phase structure.
fn draw_phases(cfg: &TaskConfig, rng: &mut ChaCha8Rng) -> Skeleton {
    let n = rng.random_range(cfg.min_states..=cfg.max_states);
    let goal = n - 1;
    let mut symbol = vec![0usize; n];
    let mut used = 0usize;
    for s in symbol.iter_mut().skip(1) {
        if used > 0 && rng.random_bool(cfg.share_symbol) {
            *s = rng.random_range(0..used);
        } else {
            *s = used;
            used += 1;
        }
    }
    let mut succ = vec![BTreeSet::new(); n];
    for q in 1..n {
        // Entered from an earlier state (the goal is last, so never from the goal).
        let p = rng.random_range(0..q);
        succ[p].insert(q);
    }
    for (p, out) in succ.iter_mut().enumerate().take(goal) {
        if !out.iter().any(|&q| q > p) {
            out.insert(rng.random_range(p + 1..n));
        }
        if rng.random_bool(cfg.extra_edge) {
            out.insert(rng.random_range(p + 1..n));
        }
        if p >= 2 && rng.random_bool(cfg.back_edge) {
            out.insert(rng.random_range(1..p));
        }
    }
    let stay: Vec<Option<(usize, f64)>> = (0..n)
        .map(|q| {
            (q != 0 && q != goal && rng.random_bool(cfg.self_loop))
                .then(|| (symbol[q], rng.random_range(cfg.stay_range.0..=cfg.stay_range.1)))
        })
        .collect();
    let moves = (0..n)
        .map(|p| {
            let mut m: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
            if stay[p].is_some() {
                m.entry(symbol[p]).or_default().push(p);
            }
            for &q in &succ[p] {
                m.entry(symbol[q]).or_default().push(q);
            }
            m
        })
        .collect();
    Skeleton { moves, stay }
}

/// The last-two class: states are the reachable keys of the last two symbols; `None` when the
/// draw is rejected.
fn draw_last_two(cfg: &TaskConfig, rng: &mut ChaCha8Rng) -> Option<Skeleton> {
    type Key = (Option<usize>, Option<usize>);
    let phases = rng.random_range(2..=3usize);
    let goal = phases;
    let mut keys: Vec<Key> = vec![(None, None)];
    let mut index: BTreeMap<Key, usize> = BTreeMap::from([((None, None), 0)]);
    let (mut moves, mut stay) = (Vec::new(), Vec::new());
    let mut i = 0;
    while i < keys.len() {
        if keys.len() > cfg.max_states {
            return None;
        }
        let last = keys[i].1;
        let mut next: BTreeSet<usize> = BTreeSet::new();
        let mut st = None;
        if last != Some(goal) {
            // Another phase, or (not as the first symbol) the goal.
            let cands: Vec<usize> = (0..=goal).filter(|&c| Some(c) != last && !(last.is_none() && c == goal)).collect();
            next.insert(cands[rng.random_range(0..cands.len())]);
            if rng.random_bool(cfg.extra_edge) {
                next.insert(cands[rng.random_range(0..cands.len())]);
            }
            if let Some(s) = last {
                if rng.random_bool(cfg.self_loop) {
                    next.insert(s);
                    st = Some((s, rng.random_range(cfg.stay_range.0..=cfg.stay_range.1)));
                }
            }
        }
        let mut mv = BTreeMap::new();
        for c in next {
            let key = (last, Some(c));
            let id = *index.entry(key).or_insert_with(|| {
                keys.push(key);
                keys.len() - 1
            });
            mv.insert(c, vec![id]);
        }
        moves.push(mv);
        stay.push(st);
        i += 1;
    }
    if keys.len() < cfg.min_states {
        return None;
    }
    // Every state must reach a goal state (one that ends the episode).
    let mut reaches: Vec<bool> = moves.iter().map(BTreeMap::is_empty).collect();
    loop {
        let mut changed = false;
        for p in 0..keys.len() {
            if !reaches[p] && moves[p].values().flatten().any(|&q| reaches[q]) {
                reaches[p] = true;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    reaches.iter().all(|&r| r).then_some(Skeleton { moves, stay })
}

/// Draws a random task PMM of `cfg.class` (see the module docs). Deterministic in `seed`.
pub fn random_task(cfg: &TaskConfig, seed: u64) -> TaskPmm {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let skeleton = match cfg.class {
        TaskClass::General => draw_phases(cfg, &mut rng),
        // Rejection sampling; about one draw in a few is accepted with the defaults.
        TaskClass::LastTwo => loop {
            if let Some(s) = draw_last_two(cfg, &mut rng) {
                break s;
            }
        },
    };
    build(&skeleton, cfg, &mut rng)
}

fn build(sk: &Skeleton, cfg: &TaskConfig, rng: &mut ChaCha8Rng) -> TaskPmm {
    let n = sk.moves.len();
    let used: BTreeSet<usize> = sk.moves.iter().flat_map(|m| m.keys().copied()).collect();
    // Symbols are named c0, c1, ... in index order (learners match them by name).
    let inputs = Alphabet::new(used.iter().map(|s| format!("c{s}")));
    let idx = |s: usize| SymbolIdx(used.iter().position(|&u| u == s).expect("used symbol") as u32);
    let primitive: BTreeMap<usize, Vec<f64>> =
        used.iter().map(|&c| (c, (0..cfg.action_dim).map(|_| rng.random_range(-1.0..=1.0)).collect())).collect();
    let offset = Normal::new(0.0, cfg.edge_spread.max(0.0)).expect("spread >= 0");
    let k = inputs.len();
    let mut dist = vec![Vec::new(); n * k];
    let mut input_dist = vec![Vec::new(); n];
    for p in 0..n {
        let moves = &sk.moves[p];
        if moves.is_empty() {
            continue;
        }
        let stay = sk.stay[p];
        let leaving: Vec<usize> = moves.keys().copied().filter(|&c| Some(c) != stay.map(|s| s.0)).collect();
        let weights: Vec<f64> = leaving.iter().map(|_| rng.random_range(0.3..=1.0)).collect();
        let total: f64 = weights.iter().sum();
        let rest = if leaving.is_empty() { 0.0 } else { 1.0 - stay.map_or(0.0, |s| s.1) };
        let mut env: Vec<(SymbolIdx, f64)> =
            leaving.iter().zip(&weights).map(|(&c, w)| (idx(c), rest * w / total)).collect();
        if let Some((c, st)) = stay {
            env.push((idx(c), if leaving.is_empty() { 1.0 } else { st }));
        }
        env.sort_by_key(|&(c, _)| c);
        input_dist[p] = env;
        for (&c, targets) in moves {
            let w: Vec<f64> = targets.iter().map(|_| rng.random_range(0.3..=1.0)).collect();
            let wt: f64 = w.iter().sum();
            for (&q, wq) in targets.iter().zip(&w) {
                let mean: Vec<f64> = primitive[&c].iter().map(|m| m + offset.sample(rng)).collect();
                dist[p * k + idx(c).index()].push(PmmBranch {
                    output: None,
                    to: StateId(q as u32),
                    prob: if targets.len() == 1 { 1.0 } else { wq / wt },
                    stats: Some(Box::new(EdgeStats {
                        count: 0,
                        action_var: vec![0.0; cfg.action_dim],
                        action_mean: mean,
                        ..EdgeStats::default()
                    })),
                });
            }
        }
    }
    let states = (0..n)
        .map(|q| PmmState {
            label: format!("q{q}"),
            props: if q == 0 {
                vec!["start".to_string()]
            } else if sk.moves[q].is_empty() {
                vec!["goal".to_string()]
            } else {
                vec![]
            },
        })
        .collect();
    let pmm = Pmm::from_parts(inputs, Alphabet::default(), StateId(0), states, dist).expect("task PMM is valid");
    TaskPmm { pmm, input_dist }
}

fn pick<T: Copy>(items: impl IntoIterator<Item = (T, f64)>, rng: &mut ChaCha8Rng) -> T {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    let mut last = None;
    for (x, p) in items {
        acc += p;
        last = Some(x);
        if u < acc {
            return x;
        }
    }
    last.expect("a non-empty distribution")
}

impl TaskPmm {
    /// Whether `q` ends an episode (no symbol can follow).
    pub fn is_goal(&self, q: StateId) -> bool {
        self.input_dist[q.index()].is_empty()
    }

    /// Samples episodes from the start state until a goal state (or `max_len` steps).
    pub fn sample(&self, cfg: &SampleConfig, seed: u64) -> Vec<SampledEpisode> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let k = self.pmm.inputs().len() as u32;
        let noise = (cfg.action_noise > 0.0).then(|| Normal::new(0.0, cfg.action_noise).expect("noise >= 0"));
        (0..cfg.episodes)
            .map(|_| {
                let mut q = self.pmm.initial();
                let mut ep = SampledEpisode { symbols: Vec::new(), actions: Vec::new(), states: Vec::new() };
                while !self.input_dist[q.index()].is_empty() && ep.symbols.len() < cfg.max_len {
                    let c = pick(self.input_dist[q.index()].iter().copied(), &mut rng);
                    let branches = self.pmm.distribution(q, c);
                    let b = &branches[pick(branches.iter().enumerate().map(|(j, b)| (j, b.prob)), &mut rng)];
                    let mean = &b.stats.as_ref().expect("task edges have stats").action_mean;
                    let action = mean.iter().map(|m| m + noise.map_or(0.0, |n| n.sample(&mut rng))).collect();
                    let observed = if k > 1 && cfg.flip_rate > 0.0 && rng.random_bool(cfg.flip_rate) {
                        let other = rng.random_range(0..k - 1);
                        SymbolIdx(if other >= c.0 { other + 1 } else { other })
                    } else {
                        c
                    };
                    ep.symbols.push(observed);
                    ep.actions.push(action);
                    q = b.to;
                    ep.states.push(q);
                }
                ep
            })
            .collect()
    }

    /// Whether δ is deterministic (one successor per state and symbol).
    pub fn is_deterministic(&self) -> bool {
        self.pmm.is_deterministic()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_two_tasks_are_deterministic_reach_the_goal_and_respect_the_shape() {
        for seed in 0..40 {
            let t = random_task(&TaskConfig::default(), seed);
            let n = t.pmm.num_states();
            assert!((3..=8).contains(&n), "seed {seed}: {n} states");
            assert!(t.is_deterministic(), "seed {seed}");
            for (q, d) in t.input_dist.iter().enumerate() {
                let s: f64 = d.iter().map(|x| x.1).sum();
                assert!(t.is_goal(StateId(q as u32)) || (s - 1.0).abs() < 1e-9, "seed {seed} state {q}: {s}");
            }
            // Noise-free episodes replay on the truth and end in the goal.
            let cfg = SampleConfig { episodes: 20, action_noise: 0.0, flip_rate: 0.0, max_len: 10_000 };
            // ... and the state after each step is the last two symbols: a bijection.
            let mut key_of: BTreeMap<StateId, (Option<SymbolIdx>, SymbolIdx)> = BTreeMap::new();
            for e in t.sample(&cfg, seed) {
                let mut q = t.pmm.initial();
                for (j, (&c, a)) in e.symbols.iter().zip(&e.actions).enumerate() {
                    let b = &t.pmm.distribution(q, c)[0];
                    assert_eq!(&b.stats.as_ref().unwrap().action_mean, a);
                    q = b.to;
                    let key = (j.checked_sub(1).map(|p| e.symbols[p]), c);
                    assert_eq!(*key_of.entry(q).or_insert(key), key, "seed {seed}");
                }
                assert!(t.is_goal(q), "seed {seed}");
            }
            let keys: BTreeSet<_> = key_of.values().collect();
            assert_eq!(keys.len(), key_of.len(), "seed {seed}");
        }
    }

    #[test]
    fn general_tasks_include_stochastic_delta_and_sampling_is_seeded() {
        let cfg = TaskConfig { class: TaskClass::General, share_symbol: 0.5, ..TaskConfig::default() };
        let stochastic = (0..40).filter(|&s| !random_task(&cfg, s).is_deterministic()).count();
        assert!(stochastic > 0);
        let t = random_task(&cfg, 1);
        let sc = SampleConfig { episodes: 5, action_noise: 0.1, flip_rate: 0.1, max_len: 50 };
        assert_eq!(t.sample(&sc, 9), t.sample(&sc, 9));
        assert_ne!(t.sample(&sc, 9), t.sample(&sc, 10));
        assert_eq!(random_task(&cfg, 3), random_task(&cfg, 3));
    }
}
