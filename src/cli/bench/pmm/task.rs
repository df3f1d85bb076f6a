//! Random task PMMs for the recovery benchmark, and episodes sampled from them.
//!
//! A *task PMM* is what ENAP's extended L* is meant to recover: phases (states) entered on an
//! observed symbol, dwelt in for a geometric number of steps (a self-loop on the phase's own
//! symbol), left on the symbol of the next phase; every edge carries a Gaussian action. The
//! environment picks the next symbol from a per-state distribution (that is what a learner
//! sees as `P(σ | q)`), δ(q' | q, σ) picks the successor.
//!
//! Shape, drawn from [`TaskConfig`] with a seeded `ChaCha8Rng`:
//! - `n` states, uniform in `min_states..=max_states`; state 0 is the start (no self-loop, no
//!   incoming edges: the empty history), state `n − 1` the goal (entering it ends the episode).
//! - Every other state `q` has a phase symbol `s_q`: a fresh one, or with probability
//!   `share_symbol` one already used (so a symbol alone need not tell the state).
//! - Edges: a random spanning chain (each state `q ≥ 1` entered from a random earlier non-goal
//!   state), every non-goal state gets a forward edge, each non-goal state gets an extra
//!   forward edge with probability `extra_edge` and a back edge to a random earlier phase
//!   (`≥ 1`) with probability `back_edge`. An edge into `q` is labelled `s_q`; two edges of one
//!   state with the same label make δ stochastic (weights uniform in [0.3, 1], normalised).
//! - Each phase other than start and goal has, with probability `self_loop`, a self-loop on its
//!   symbol with probability `stay` ∈ `stay_range` (dwell time geometric with mean 1/(1−stay));
//!   the rest of the environment's mass goes to the outgoing symbols, weights uniform in [0.3, 1].
//! - Each edge's action mean is uniform in [−1, 1]^`action_dim`.
//!
//! [`TaskClass::LastTwo`] keeps drawing until the state after every step is a function of the
//! last two observed symbols (the last one after the first step), which also makes δ
//! deterministic; [`TaskClass::General`] takes the first draw.

use std::collections::{BTreeMap, BTreeSet};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::automata::{Alphabet, EdgeStats, Pmm, PmmBranch, PmmState, StateId, SymbolIdx};

/// Which random task PMMs to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum TaskClass {
    /// The state is determined by the last two observed symbols (δ deterministic).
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
        }
    }
}

/// A random task PMM: the truth a learner is scored against.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskPmm {
    /// The PMM in ENAP form: inputs are the symbols, outputs empty, δ on the branches, the
    /// action mean of each edge in its stats (variance 0: noise is added when sampling).
    pub pmm: Pmm,
    /// Per state, the environment's distribution over the next symbol (empty for the goal).
    pub input_dist: Vec<Vec<(SymbolIdx, f64)>>,
    /// The goal state.
    pub goal: StateId,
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
}

struct Draft {
    n: usize,
    symbol: Vec<usize>,
    /// Out-edges (target) per state, self-loops excluded.
    succ: Vec<BTreeSet<usize>>,
    stay: Vec<Option<f64>>,
}

fn draw_draft(cfg: &TaskConfig, rng: &mut ChaCha8Rng) -> Draft {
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
        // Entered from an earlier non-goal state (the goal is last, so any earlier one).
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
    let stay = (0..n)
        .map(|q| {
            (q != 0 && q != goal && rng.random_bool(cfg.self_loop))
                .then(|| rng.random_range(cfg.stay_range.0..=cfg.stay_range.1))
        })
        .collect();
    Draft { n, symbol, succ, stay }
}

impl Draft {
    /// Per state and symbol, the targets (self-loop included).
    fn moves(&self) -> Vec<BTreeMap<usize, Vec<usize>>> {
        (0..self.n)
            .map(|p| {
                let mut m: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
                if self.stay[p].is_some() {
                    m.entry(self.symbol[p]).or_default().push(p);
                }
                for &q in &self.succ[p] {
                    m.entry(self.symbol[q]).or_default().push(q);
                }
                m
            })
            .collect()
    }

    /// Whether the state after each step is a function of the last two symbols.
    fn state_follows_last_two(&self) -> bool {
        let moves = self.moves();
        // (previous symbol or none, current symbol) -> state; explored over (previous, state).
        let mut seen: BTreeMap<(Option<usize>, usize), usize> = BTreeMap::new();
        let mut visited: BTreeSet<(Option<usize>, usize)> = BTreeSet::new();
        let mut stack = vec![(None, 0usize)];
        while let Some((prev, p)) = stack.pop() {
            if !visited.insert((prev, p)) {
                continue;
            }
            for (&c, targets) in &moves[p] {
                for &q in targets {
                    if *seen.entry((prev, c)).or_insert(q) != q {
                        return false;
                    }
                    stack.push((Some(c), q));
                }
            }
        }
        true
    }
}

/// Draws a random task PMM (see the module docs). Deterministic in `seed`.
pub fn random_task(cfg: &TaskConfig, seed: u64) -> TaskPmm {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draft = draw_draft(cfg, &mut rng);
    if cfg.class == TaskClass::LastTwo {
        // Rejection sampling; the class is common (distinct symbols always qualify), and after
        // many failures symbols are made distinct so the draw always ends.
        let mut tries = 1;
        while !draft.state_follows_last_two() {
            draft = draw_draft(cfg, &mut rng);
            tries += 1;
            if tries == 1000 {
                for (q, s) in draft.symbol.iter_mut().enumerate() {
                    *s = q.saturating_sub(1);
                }
            }
        }
    }
    build(&draft, cfg, &mut rng)
}

fn build(d: &Draft, cfg: &TaskConfig, rng: &mut ChaCha8Rng) -> TaskPmm {
    let used: BTreeSet<usize> = d.symbol.iter().skip(1).copied().collect();
    // Symbols are named c0, c1, ... in index order (learners match them by name).
    let names: Vec<String> = used.iter().map(|s| format!("c{s}")).collect();
    let inputs = Alphabet::new(names);
    let idx = |s: usize| SymbolIdx(used.iter().position(|&u| u == s).expect("used symbol") as u32);
    let k = inputs.len();
    let moves = d.moves();
    let mut dist = vec![Vec::new(); d.n * k];
    let mut input_dist = vec![Vec::new(); d.n];
    for p in 0..d.n {
        if moves[p].is_empty() {
            continue;
        }
        let stay = d.stay[p];
        let leaving: Vec<usize> = moves[p].keys().copied().filter(|&c| Some(c) != stay.map(|_| d.symbol[p])).collect();
        let weights: Vec<f64> = leaving.iter().map(|_| rng.random_range(0.3..=1.0)).collect();
        let total: f64 = weights.iter().sum();
        let rest = 1.0 - stay.unwrap_or(0.0);
        let mut env: Vec<(SymbolIdx, f64)> =
            leaving.iter().zip(&weights).map(|(&c, w)| (idx(c), rest * w / total)).collect();
        if let Some(s) = stay {
            if leaving.is_empty() {
                env.push((idx(d.symbol[p]), 1.0));
            } else {
                env.push((idx(d.symbol[p]), s));
            }
        }
        env.sort_by_key(|&(c, _)| c);
        input_dist[p] = env;
        for (&c, targets) in &moves[p] {
            let w: Vec<f64> = targets.iter().map(|_| rng.random_range(0.3..=1.0)).collect();
            let wt: f64 = w.iter().sum();
            for (&q, wq) in targets.iter().zip(&w) {
                let mean: Vec<f64> = (0..cfg.action_dim).map(|_| rng.random_range(-1.0..=1.0)).collect();
                dist[p * k + idx(c).index()].push(PmmBranch {
                    output: None,
                    to: StateId(q as u32),
                    prob: if targets.len() == 1 { 1.0 } else { wq / wt },
                    stats: Some(EdgeStats {
                        count: 0,
                        action_var: vec![0.0; cfg.action_dim],
                        action_mean: mean,
                        ..EdgeStats::default()
                    }),
                });
            }
        }
    }
    let goal = d.n - 1;
    let states = (0..d.n)
        .map(|q| PmmState {
            label: format!("q{q}"),
            props: match q {
                0 => vec!["start".to_string()],
                q if q == goal => vec!["goal".to_string()],
                _ => vec![],
            },
        })
        .collect();
    let pmm = Pmm::from_parts(inputs, Alphabet::default(), StateId(0), states, dist).expect("task PMM is valid");
    TaskPmm { pmm, input_dist, goal: StateId(goal as u32) }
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
    /// Samples episodes from the start state until the goal (or `max_len` steps).
    pub fn sample(&self, cfg: &SampleConfig, seed: u64) -> Vec<SampledEpisode> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let k = self.pmm.inputs().len() as u32;
        let noise = (cfg.action_noise > 0.0).then(|| Normal::new(0.0, cfg.action_noise).expect("noise >= 0"));
        (0..cfg.episodes)
            .map(|_| {
                let mut q = self.pmm.initial();
                let mut ep = SampledEpisode { symbols: Vec::new(), actions: Vec::new() };
                while q != self.goal && ep.symbols.len() < cfg.max_len {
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
                assert!(q == t.goal.index() || (s - 1.0).abs() < 1e-9, "seed {seed} state {q}: {s}");
            }
            // Noise-free episodes replay on the truth and end in the goal.
            let cfg = SampleConfig { episodes: 20, action_noise: 0.0, flip_rate: 0.0, max_len: 10_000 };
            for e in t.sample(&cfg, seed) {
                let mut q = t.pmm.initial();
                for (&c, a) in e.symbols.iter().zip(&e.actions) {
                    let b = &t.pmm.distribution(q, c)[0];
                    assert_eq!(&b.stats.as_ref().unwrap().action_mean, a);
                    q = b.to;
                }
                assert_eq!(q, t.goal, "seed {seed}");
            }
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
