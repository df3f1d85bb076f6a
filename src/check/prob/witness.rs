//! Witnesses for probabilistic queries: the optimal scheduler behind an answer and the most
//! probable path that illustrates it, so a person can read *why* `Pmax(F "unsafe") = 0.3`.
//!
//! [`super::evaluate`] attaches a [`Witness`] to violated threshold queries, and to every query
//! when [`super::ProbOptions::witness`] is [`WitnessWhen::Always`] (`enap check --witness`).
//!
//! **Scheduler** (MDP semantics, unbounded queries): memoryless and derived from the sound
//! per-state bounds of interval iteration ([`interval::reach_interval_values`]).
//! - Maximising reachability, a choice attaining the maximum of the *lower* bounds is not
//!   enough: inside an end component, a choice that stays in the component forever ties with
//!   the way out (both carry the component's value) but reaches nothing. So choices are picked
//!   by an attractor: a backward breadth-first search from the target that gives a state the
//!   first (best-valued) choice which moves, with positive probability, to a state already
//!   attracted — first among choices within 1e-12 of the state's best value, then within the
//!   precision, then among all choices. In the probability-1 set only choices that stay in it
//!   count. Under the resulting scheduler every attracted state reaches the target with
//!   positive probability, so its value is at least the lower bounds.
//! - Minimising, any choice attaining the minimum of the *upper* bounds is optimal (the upper
//!   bounds are a super-fixed point, so the scheduler's value is at most them).
//! - The scheduler is **verified**: the Markov chain it induces is solved on its own (interval
//!   iteration, and exactly with `exact`) and its probability compared with the optimum
//!   ([`ValueCheck`]).
//!
//! Bounded queries (`F<=k`) have no optimal memoryless scheduler in general; the witness uses
//! the step-dependent optimal choice of backward induction (the input at step `j` optimises the
//! value with `k + 1 - j` steps left), checked by pushing the initial distribution forward
//! through `k + 1` steps. Under an input distribution (`--input-dist`) there is no scheduler:
//! the witness is the most probable path of the Markov chain.
//!
//! **Path**: the most probable finite path (Dijkstra on −log p over the induced chain, every
//! PMM branch its own edge, so outputs are kept) of one of two kinds ([`PathKind`]):
//! - [`PathKind::Satisfies`]: a path on which the query's path formula holds — for `F φ` / `ψ U
//!   φ` it ends where `φ` first holds; for `G φ` it ends where `φ` can no longer fail;
//! - [`PathKind::Violates`]: a path on which it fails.
//!
//! Which one is shown: an upper bound (`P<=b`, `P<b`) is violated because the formula holds too
//! often, so the path where it holds; a lower bound (`P>=b`, `P>b`) because it fails too often,
//! so the path where it fails. Value queries show the event their scheduler drives at: `Pmax=?`
//! and `P=?` a path where the formula holds, `Pmin=?` one where it fails. "Fails" for `F φ`
//! means: reaches a state from which `φ` has probability 0 under the scheduler (or, bounded,
//! uses up the bound).

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap, VecDeque};

use num_rational::BigRational;
use num_traits::One;

use super::interval::{self, Opt, ReachValues};
use super::sparse::{SparseMdp, SparseMdpBuilder, NO_LABEL};
use super::{classify, exact, flatten_chain, graph, query, rational_to_f64, Compiled, ProbOptions, ProbQuery};
use crate::automata::{Pmm, StateId, SymbolIdx};

/// Largest `(k + 2) · states` for which a bounded query gets a step-dependent witness (the
/// values of every step are kept: 8 bytes each).
const BOUNDED_WITNESS_LIMIT: u64 = 4_000_000;

/// Choices within this much of a state's best value count as optimal (rounding only).
const TIE: f64 = 1e-12;

/// When [`super::evaluate`] attaches a witness.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum WitnessWhen {
    /// To violated threshold queries only (the default).
    #[default]
    Violated,
    /// To every query, value queries included.
    Always,
    /// Never (benchmarks).
    Never,
}

/// What kind of scheduler the witness follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SchedulerKind {
    /// One input per state (unbounded queries, MDP semantics).
    Memoryless,
    /// One input per state and step (bounded queries): only its choices along the path are shown.
    StepDependent,
    /// No scheduler: the inputs are drawn from the input distribution (Markov chain).
    InputDistribution,
}

impl SchedulerKind {
    /// `memoryless`, `step-dependent` or `input-distribution` (as in `check --json`).
    pub fn name(self) -> &'static str {
        match self {
            SchedulerKind::Memoryless => "memoryless",
            SchedulerKind::StepDependent => "step-dependent",
            SchedulerKind::InputDistribution => "input-distribution",
        }
    }
}

/// Which path the witness shows (see the module documentation for the rule).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PathKind {
    /// A path on which the query's path formula holds.
    Satisfies,
    /// A path on which the query's path formula fails.
    Violates,
}

impl PathKind {
    /// `satisfies` or `violates` (as in `check --json`).
    pub fn name(self) -> &'static str {
        match self {
            PathKind::Satisfies => "satisfies",
            PathKind::Violates => "violates",
        }
    }
}

/// One step of a witness path: a branch of the PMM.
#[derive(Clone, Debug, PartialEq)]
pub struct WitnessStep {
    /// The state the step starts in.
    pub from: StateId,
    /// The input chosen by the scheduler (or drawn from the input distribution).
    pub input: SymbolIdx,
    /// Index of the branch in the PMM's distribution of (`from`, `input`).
    pub branch: usize,
    /// The next state.
    pub to: StateId,
    /// Probability of the step (the branch's, times the input's under an input distribution).
    pub prob: f64,
    /// Probability of the path up to and including this step.
    pub cumulative: f64,
    /// How many branches of (`from`, `input`) the step stands for: more than 1 for a last step
    /// at which the goal holds (or the hold formula fails) whatever the outcome; `branch` is
    /// the most probable of them and `prob` their total.
    pub outcomes: usize,
}

/// How a witness path ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathEnd {
    /// The goal of `F`/`U` holds in this state (for `G φ`: `φ` fails in it).
    GoalState(StateId),
    /// The goal holds at the last step (it speaks about the step's input or output).
    GoalStep,
    /// From this state the goal has probability 0 under the scheduler (for `G φ`: `φ` holds
    /// forever with probability 1).
    NoReturn(StateId),
    /// The hold formula of `U` fails at the last step, before the goal.
    HoldFailsStep,
    /// Bounded query: the last position within the bound passed without the goal.
    BoundPassed,
}

impl PathEnd {
    /// `goal-state`, `goal-step`, `no-return`, `hold-fails` or `bound` (as in `check --json`).
    pub fn name(self) -> &'static str {
        match self {
            PathEnd::GoalState(_) => "goal-state",
            PathEnd::GoalStep => "goal-step",
            PathEnd::NoReturn(_) => "no-return",
            PathEnd::HoldFailsStep => "hold-fails",
            PathEnd::BoundPassed => "bound",
        }
    }
}

/// The most probable path of a witness.
#[derive(Clone, Debug, PartialEq)]
pub struct WitnessPath {
    /// The steps from the initial state (possibly none).
    pub steps: Vec<WitnessStep>,
    /// Why the path stops there.
    pub end: PathEnd,
    /// The path's probability (the product of its steps').
    pub probability: f64,
}

impl WitnessPath {
    /// The state the path ends in.
    pub fn last_state(&self, initial: StateId) -> StateId {
        self.steps.last().map_or(initial, |s| s.to)
    }
}

/// The scheduler's own probability, computed on the Markov chain it induces, next to the
/// optimum it should attain. Both in the query's terms (for `G φ`: the probability of `G φ`).
#[derive(Clone, Debug, PartialEq)]
pub struct ValueCheck {
    /// Bounds on the scheduler's probability.
    pub scheduler: [f64; 2],
    /// The scheduler's probability as a fraction, when solved exactly.
    pub scheduler_exact: Option<String>,
    /// Bounds on the optimum (the query's answer on the learned probabilities).
    pub optimum: [f64; 2],
    /// How the scheduler's probability was computed.
    pub method: &'static str,
    /// The largest difference accepted.
    pub tolerance: f64,
    /// Whether the scheduler attains the optimum within `tolerance` (exactly, when both are exact).
    pub agrees: bool,
}

/// A scheduler and a most probable path that explain a probabilistic answer.
#[derive(Clone, Debug, PartialEq)]
pub struct Witness {
    /// The kind of scheduler.
    pub kind: SchedulerKind,
    /// Whether the scheduler maximises or minimises the probability of the query's path formula.
    pub optimizes: Opt,
    /// Memoryless schedulers: the input chosen in every state the scheduler can visit from the
    /// initial state before the path formula is decided (sorted by state).
    pub scheduler: Vec<(StateId, SymbolIdx)>,
    /// Which path is shown.
    pub path_kind: PathKind,
    /// The path; `None` when no such path has positive probability.
    pub path: Option<WitnessPath>,
    /// The scheduler's value check (`None` under an input distribution).
    pub value_check: Option<ValueCheck>,
    /// The query's path formula, as text (`F "goal"`, `G "safe"`).
    pub formula: String,
    /// The goal of the reachability problem, as text (for `G φ`: `!φ`).
    pub goal: String,
    /// The hold formula of `U` (`true` for `F` and `G`).
    pub hold: String,
    /// Whether the goal speaks about a step's input or output (not only about states).
    pub goal_mentions_step: bool,
    /// Whether the query is a `G` query (reaching the goal violates it).
    pub negated: bool,
    /// The bound `k` of `F<=k`.
    pub bound: Option<u64>,
    /// Why part of the witness is missing, if it is.
    pub note: Option<String>,
}

impl Witness {
    /// A sentence saying where the path ends, with state names from `name`.
    pub fn end_note(&self, name: &dyn Fn(StateId) -> String) -> String {
        let under =
            if self.kind == SchedulerKind::InputDistribution { "in this chain" } else { "under this scheduler" };
        let Some(path) = &self.path else {
            if let Some(note) = &self.note {
                return note.clone();
            }
            return match self.path_kind {
                PathKind::Satisfies => format!("no path satisfies {}: its probability is 0 {under}", self.formula),
                PathKind::Violates => format!("no path violates {}: its probability is 1 {under}", self.formula),
            };
        };
        let inv = || match self.goal.strip_prefix('!') {
            Some(rest) => rest.to_string(),
            None => format!("!({})", self.goal),
        };
        let outcomes = match path.steps.last() {
            Some(last) if last.outcomes > 1 && matches!(path.end, PathEnd::GoalStep | PathEnd::HoldFailsStep) => {
                format!(", whatever its outcome ({} outcomes; the most probable is shown)", last.outcomes)
            }
            _ => String::new(),
        };
        let sentence = match (path.end, self.negated) {
            (PathEnd::GoalState(s), false) if self.goal_mentions_step => {
                format!("the path reaches {}, where every step satisfies {}", name(s), self.goal)
            }
            (PathEnd::GoalState(s), false) => format!("the path reaches {}, where {} holds", name(s), self.goal),
            (PathEnd::GoalState(s), true) if self.goal_mentions_step => {
                format!("the path reaches {}, where every step violates {}", name(s), inv())
            }
            (PathEnd::GoalState(s), true) => format!("the path reaches {}, where {} fails", name(s), inv()),
            (PathEnd::GoalStep, false) => format!("{} holds at the last step", self.goal),
            (PathEnd::GoalStep, true) => format!("{} fails at the last step", inv()),
            (PathEnd::NoReturn(s), false) => match self.bound {
                Some(k) => {
                    format!("from {} on, {} cannot hold within the bound of {k} steps {under}", name(s), self.goal)
                }
                None => format!("from {} on, {} has probability 0 {under}", name(s), self.goal),
            },
            (PathEnd::NoReturn(s), true) => match self.bound {
                Some(k) => format!("from {} on, {} holds up to the bound of {k} steps {under}", name(s), inv()),
                None => format!("from {} on, {} holds forever with probability 1 {under}", name(s), inv()),
            },
            (PathEnd::HoldFailsStep, _) => format!("{} fails at the last step, before {}", self.hold, self.goal),
            (PathEnd::BoundPassed, false) => {
                format!("no {} within the bound of {} steps", self.goal, self.bound.unwrap_or(0))
            }
            (PathEnd::BoundPassed, true) => {
                format!("{} held at every position within the bound of {} steps", inv(), self.bound.unwrap_or(0))
            }
        };
        sentence + &outcomes
    }
}

/// Which path a query's witness shows (the rule of the module documentation).
pub(super) fn path_kind(q: &ProbQuery) -> PathKind {
    match (&q.kind, q.quantifier) {
        (query::QueryKind::Threshold { cmp, .. }, _) => {
            if cmp.is_upper() {
                PathKind::Satisfies
            } else {
                PathKind::Violates
            }
        }
        (query::QueryKind::Value, query::Quantifier::Min) => PathKind::Violates,
        (query::QueryKind::Value, _) => PathKind::Satisfies,
    }
}

/// The reduced problem a witness is derived from (see [`super::evaluate`]).
pub(super) struct Problem<'a> {
    pub(super) pmm: &'a Pmm,
    pub(super) hold: &'a Compiled,
    pub(super) goal: &'a Compiled,
    /// The reduced MDP: the PMM's states, then `HIT`, then `DEAD`.
    pub(super) mdp: &'a SparseMdp,
    pub(super) target: &'a [bool],
    /// The input distribution (Markov-chain semantics).
    pub(super) weights: Option<&'a [Vec<(SymbolIdx, f64)>]>,
    /// The adversary of the reachability problem (for `G`: the dual of the query's).
    pub(super) reach_opt: Opt,
    pub(super) negate: bool,
    /// Steps to `HIT` allowed (`k + 1` for `F<=k`).
    pub(super) steps: Option<u64>,
    pub(super) kind: PathKind,
    /// The query's path formula, as text.
    pub(super) formula: String,
}

/// One edge of the induced chain: a PMM branch under the chosen input.
#[derive(Clone, Copy, Debug)]
struct Edge {
    input: u32,
    branch: u32,
    prob: f64,
    /// The branch's next state in the PMM.
    to: u32,
    /// Where it leads in the reduced problem (a state, `HIT` or `DEAD`).
    dest: u32,
    /// Branches merged into this edge (those of one input that all reach `HIT`, or all `DEAD`).
    outcomes: u32,
}

/// What a state is in the reduced problem, whatever the input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Terminal {
    /// Some position of the state leads on.
    No,
    /// Every position of the state satisfies the goal.
    Goal,
    /// Every position of the state fails the hold formula (and not the goal).
    Dead,
}

impl Problem<'_> {
    fn n(&self) -> u32 {
        self.pmm.num_states() as u32
    }

    fn hit(&self) -> u32 {
        self.n()
    }

    fn dead(&self) -> u32 {
        self.n() + 1
    }

    fn terminal(&self) -> Vec<Terminal> {
        let n = self.n();
        self.pmm
            .state_ids()
            .map(|s| {
                let mut dests = Vec::new();
                let mut any = false;
                for i in self.pmm.enabled(s) {
                    any = true;
                    for br in self.pmm.distribution(s, i) {
                        dests.push(classify(self.hold, self.goal, n, s, Some(i), br.output, br.to.0));
                    }
                }
                if !any {
                    dests.push(classify(self.hold, self.goal, n, s, None, None, s.0));
                }
                if dests.iter().all(|&d| d == self.hit()) {
                    Terminal::Goal
                } else if dests.iter().all(|&d| d == self.dead()) {
                    Terminal::Dead
                } else {
                    Terminal::No
                }
            })
            .collect()
    }

    /// The edges of state `s` under each of `inputs` (all enabled inputs, weighted by the input
    /// distribution, when `None`). The branches of one input that satisfy the goal (or fail the
    /// hold formula) at this step are one edge: the event is the step, whatever its outcome; the
    /// most probable of them represents it.
    fn edges(&self, s: u32, inputs: Option<&[u32]>, out: &mut Vec<Edge>) {
        out.clear();
        let sid = StateId(s);
        let (hit, dead) = (self.hit(), self.dead());
        let push = |i: SymbolIdx, w: f64, out: &mut Vec<Edge>| {
            // (merged edge, probability of its representative branch)
            let mut absorbed: [Option<(Edge, f64)>; 2] = [None, None];
            for (b, br) in self.pmm.distribution(sid, i).iter().enumerate() {
                let prob = w * br.prob;
                if prob <= 0.0 {
                    continue;
                }
                let dest = classify(self.hold, self.goal, self.n(), sid, Some(i), br.output, br.to.0);
                let e = Edge { input: i.0, branch: b as u32, prob, to: br.to.0, dest, outcomes: 1 };
                let slot = match dest {
                    d if d == hit => &mut absorbed[0],
                    d if d == dead => &mut absorbed[1],
                    _ => {
                        out.push(e);
                        continue;
                    }
                };
                *slot = Some(match slot.take() {
                    None => (e, prob),
                    Some((m, rep)) => {
                        let (mut merged, rep) = if prob > rep { (e, prob) } else { (m, rep) };
                        merged.prob = m.prob + prob;
                        merged.outcomes = m.outcomes + 1;
                        (merged, rep)
                    }
                });
            }
            out.extend(absorbed.into_iter().flatten().map(|(e, _)| e));
        };
        match inputs {
            Some(list) => {
                for &i in list {
                    if i != NO_LABEL {
                        push(SymbolIdx(i), 1.0, out);
                    }
                }
            }
            None => {
                if let Some(w) = self.weights.and_then(|w| w.get(s as usize)) {
                    for &(i, p) in w {
                        push(i, p, out);
                    }
                }
            }
        }
    }

    fn to_hit(&self) -> bool {
        (self.kind == PathKind::Satisfies) != self.negate
    }

    fn goal_text(&self) -> String {
        self.goal.f.to_string()
    }
}

/// Derives the witness of a reduced problem. `values` are the per-state bounds of the reduced
/// MDP when the caller already computed them; `optimum` the answer (reachability terms, with
/// its exact value if solved exactly) the scheduler is checked against.
pub(super) fn derive(
    p: &Problem<'_>,
    options: &ProbOptions,
    values: Option<ReachValues>,
    optimum: Option<([f64; 2], Option<BigRational>)>,
) -> Witness {
    let query_opt = if p.negate { p.reach_opt.dual() } else { p.reach_opt };
    let mut w = Witness {
        kind: SchedulerKind::Memoryless,
        optimizes: query_opt,
        scheduler: Vec::new(),
        path_kind: p.kind,
        path: None,
        value_check: None,
        formula: p.formula.clone(),
        goal: p.goal_text(),
        hold: p.hold.f.to_string(),
        goal_mentions_step: p.goal.f.mentions_step(),
        negated: p.negate,
        bound: p.steps.map(|k| k - 1),
        note: None,
    };
    let terminal = p.terminal();
    match (p.weights, p.steps) {
        (Some(weights), steps) => {
            w.kind = SchedulerKind::InputDistribution;
            let chain = flatten_chain(p.mdp, weights);
            let dist = distance_to_target(&chain, p.target);
            let initial = p.mdp.initial;
            w.path = match steps {
                None => search(p, &terminal, initial, None, |_, s| dist[s as usize] == u32::MAX, |_, _| None),
                Some(k) => search(
                    p,
                    &terminal,
                    initial,
                    Some(k),
                    |j, s| (dist[s as usize] as u64) > k - j || dist[s as usize] == u32::MAX,
                    |_, _| None,
                ),
            };
        }
        (None, None) => {
            let values = values.unwrap_or_else(|| {
                interval::reach_interval_values(p.mdp, p.target, p.reach_opt, options.precision, options.max_sweeps)
            });
            let chosen = match p.reach_opt {
                Opt::Max => max_scheduler(p.mdp, p.target, &values.lower, options.precision),
                Opt::Min => min_scheduler(p.mdp, &values.upper),
            };
            let labels: Vec<u32> = chosen.iter().map(|&c| p.mdp.choice_label[c]).collect();
            let chain = induced_chain(p.mdp, &chosen);
            let dist = distance_to_target(&chain, p.target);
            w.scheduler = visited_choices(p, &terminal, &labels);
            w.path = search(
                p,
                &terminal,
                p.mdp.initial,
                None,
                |_, s| dist[s as usize] == u32::MAX,
                |_, s| Some(vec![labels[s as usize]]),
            );
            let b = &values.bounds;
            let (opt_bounds, opt_exact) = optimum.unwrap_or(([b.lower, b.upper], None));
            w.value_check = Some(check_chain(p, &chain, options, opt_bounds, opt_exact));
        }
        (None, Some(k)) => {
            w.kind = SchedulerKind::StepDependent;
            let n = p.mdp.num_states() as u64;
            if k.saturating_add(1).saturating_mul(n) > BOUNDED_WITNESS_LIMIT {
                w.note = Some(format!(
                    "witness: none, the step-dependent scheduler of {} steps on {n} states is too large to keep \
                     (at most {BOUNDED_WITNESS_LIMIT} step-states)",
                    k - 1
                ));
                return w;
            }
            let v = bounded_values(p.mdp, p.target, p.reach_opt, k);
            // Every optimal choice at (step j, state s): the path picks among them.
            let optimal = |j: u64, s: u32| -> Vec<usize> {
                let next = &v[(k - j - 1) as usize];
                let vals: Vec<(usize, f64)> = p.mdp.choices(s).map(|c| (c, choice_value(p.mdp, c, next))).collect();
                let best = match p.reach_opt {
                    Opt::Max => vals.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max),
                    Opt::Min => vals.iter().map(|x| x.1).fold(f64::INFINITY, f64::min),
                };
                vals.into_iter().filter(|&(_, x)| (x - best).abs() <= TIE).map(|(c, _)| c).collect()
            };
            w.path = search(
                p,
                &terminal,
                p.mdp.initial,
                Some(k),
                |j, s| v[(k - j) as usize][s as usize] == 0.0,
                |j, s| Some(optimal(j, s).into_iter().map(|c| p.mdp.choice_label[c]).collect()),
            );
            // The scheduler: the path's choices on the path, the first optimal choice elsewhere.
            let on_path: HashMap<(u64, u32), u32> = w
                .path
                .iter()
                .flat_map(|path| path.steps.iter().enumerate())
                .map(|(j, st)| ((j as u64, st.from.0), st.input.0))
                .collect();
            let choose = |j: u64, s: u32| -> usize {
                let opts = optimal(j, s);
                on_path
                    .get(&(j, s))
                    .and_then(|&label| opts.iter().copied().find(|&c| p.mdp.choice_label[c] == label))
                    .unwrap_or(opts[0])
            };
            let forward = forward_value(p.mdp, p.target, k, choose);
            let (opt_bounds, _) = optimum.unwrap_or_else(|| {
                let x = v[k as usize][p.mdp.initial as usize];
                ([x, x], None)
            });
            let tolerance = 1e-9;
            let agrees = forward >= opt_bounds[0] - tolerance && forward <= opt_bounds[1] + tolerance;
            let (scheduler, optimum) = if p.negate {
                ([1.0 - forward, 1.0 - forward], [1.0 - opt_bounds[1], 1.0 - opt_bounds[0]])
            } else {
                ([forward, forward], opt_bounds)
            };
            w.value_check = Some(ValueCheck {
                scheduler,
                scheduler_exact: None,
                optimum,
                method: "forward-propagation",
                tolerance,
                agrees,
            });
        }
    }
    w
}

/// Solves the induced chain and compares it with the optimum.
fn check_chain(
    p: &Problem<'_>,
    chain: &SparseMdp,
    options: &ProbOptions,
    opt_bounds: [f64; 2],
    opt_exact: Option<BigRational>,
) -> ValueCheck {
    let r = interval::reach_interval(chain, p.target, Opt::Max, options.precision, options.max_sweeps);
    let exact_value = (options.exact && chain.num_states() <= options.exact_max_states)
        .then(|| exact::reach_exact(chain, p.target, Opt::Max));
    let tolerance = options.precision;
    let agrees = match (&exact_value, &opt_exact) {
        (Some(a), Some(b)) => a == b,
        _ => r.upper >= opt_bounds[0] - tolerance && r.lower <= opt_bounds[1] + tolerance,
    };
    let (mut sched, mut optimum) = ([r.lower, r.upper], opt_bounds);
    let mut sched_exact = exact_value;
    if let Some(e) = &sched_exact {
        let f = rational_to_f64(e);
        sched = [f, f];
    }
    if p.negate {
        sched = [1.0 - sched[1], 1.0 - sched[0]];
        optimum = [1.0 - optimum[1], 1.0 - optimum[0]];
        sched_exact = sched_exact.map(|e| BigRational::one() - e);
    }
    let method = if sched_exact.is_some() { "exact" } else { "interval-iteration" };
    ValueCheck {
        scheduler: sched,
        scheduler_exact: sched_exact.map(|e| e.to_string()),
        optimum,
        method,
        tolerance,
        agrees,
    }
}

/// `Σ p · x[succ]` over the branches of choice `c`.
fn choice_value(mdp: &SparseMdp, c: usize, x: &[f64]) -> f64 {
    mdp.branches(c).map(|b| mdp.prob[b] * x[mdp.succ[b] as usize]).sum()
}

/// An optimal memoryless scheduler for maximal reachability from per-state lower bounds: per
/// state the chosen choice (a global choice index). See the module documentation.
pub fn max_scheduler(mdp: &SparseMdp, target: &[bool], lower: &[f64], precision: f64) -> Vec<usize> {
    const UNSET: usize = usize::MAX;
    let n = mdp.num_states();
    let pred = mdp.predecessors();
    let one = graph::prob1_max(mdp, &pred, target);
    let values: Vec<f64> = (0..mdp.num_choices()).map(|c| choice_value(mdp, c, lower)).collect();
    let best: Vec<f64> =
        (0..n as u32).map(|s| mdp.choices(s).map(|c| values[c]).fold(f64::NEG_INFINITY, f64::max)).collect();
    // The tier of a choice: 0 optimal, 1 within the precision, 2 any; `None` never.
    let tier = |s: usize, c: usize| -> Option<u8> {
        if one[s] {
            return mdp.branches(c).all(|b| one[mdp.succ[b] as usize]).then_some(0);
        }
        let gap = best[s] - values[c];
        Some(if gap <= TIE {
            0
        } else if gap <= precision {
            1
        } else {
            2
        })
    };
    let mut chosen = vec![UNSET; n];
    let mut dist = vec![u32::MAX; n];
    for s in 0..n {
        if target[s] {
            chosen[s] = mdp.choices(s as u32).start;
            dist[s] = 0;
        }
    }
    for level in 0..=2u8 {
        let mut order: Vec<u32> = (0..n as u32).filter(|&s| chosen[s as usize] != UNSET).collect();
        order.sort_by_key(|&s| dist[s as usize]);
        let mut queue: VecDeque<u32> = order.into();
        while let Some(t) = queue.pop_front() {
            // The best-valued eligible choice of each newly attracted predecessor.
            for &c in pred.of(t) {
                let s = pred.owner[c as usize] as usize;
                if chosen[s] != UNSET || tier(s, c as usize).is_none_or(|x| x > level) {
                    continue;
                }
                let pick = mdp
                    .choices(s as u32)
                    .filter(|&c2| {
                        tier(s, c2).is_some_and(|x| x <= level)
                            && mdp.branches(c2).any(|b| dist[mdp.succ[b] as usize] <= dist[t as usize])
                    })
                    .fold(c as usize, |acc, c2| if values[c2] > values[acc] { c2 } else { acc });
                chosen[s] = pick;
                dist[s] = dist[t as usize] + 1;
                queue.push_back(s as u32);
            }
        }
    }
    for s in 0..n {
        if chosen[s] == UNSET {
            let cs = mdp.choices(s as u32);
            chosen[s] = cs.clone().fold(cs.start, |acc, c| if values[c] > values[acc] { c } else { acc });
        }
    }
    chosen
}

/// An optimal memoryless scheduler for minimal reachability from per-state upper bounds.
pub fn min_scheduler(mdp: &SparseMdp, upper: &[f64]) -> Vec<usize> {
    (0..mdp.num_states() as u32)
        .map(|s| {
            let cs = mdp.choices(s);
            let mut best = (cs.start, f64::INFINITY);
            for c in cs {
                let v = choice_value(mdp, c, upper);
                if v < best.1 - TIE {
                    best = (c, v);
                }
            }
            best.0
        })
        .collect()
}

/// The Markov chain a memoryless scheduler induces (one choice per state, its label kept).
pub fn induced_chain(mdp: &SparseMdp, chosen: &[usize]) -> SparseMdp {
    let mut b = SparseMdpBuilder::new(false);
    for &c in chosen {
        b.choice(mdp.choice_label[c]);
        for br in mdp.branches(c) {
            b.branch(mdp.succ[br], mdp.prob[br], 0);
        }
        b.end_state();
    }
    b.finish(mdp.initial)
}

/// Per state of a Markov chain, the fewest steps to the target (`u32::MAX`: never).
fn distance_to_target(chain: &SparseMdp, target: &[bool]) -> Vec<u32> {
    let pred = chain.predecessors();
    let mut dist = vec![u32::MAX; chain.num_states()];
    let mut queue = VecDeque::new();
    for (s, &t) in target.iter().enumerate() {
        if t {
            dist[s] = 0;
            queue.push_back(s as u32);
        }
    }
    while let Some(t) = queue.pop_front() {
        for &c in pred.of(t) {
            let s = pred.owner[c as usize] as usize;
            if dist[s] == u32::MAX {
                dist[s] = dist[t as usize] + 1;
                queue.push_back(s as u32);
            }
        }
    }
    dist
}

/// The scheduler's choices in the states it visits from the initial state before the
/// formula is decided.
fn visited_choices(p: &Problem<'_>, terminal: &[Terminal], labels: &[u32]) -> Vec<(StateId, SymbolIdx)> {
    let n = p.n() as usize;
    let mut seen = vec![false; n];
    let mut stack = vec![p.mdp.initial];
    seen[p.mdp.initial as usize] = true;
    let mut edges = Vec::new();
    while let Some(s) = stack.pop() {
        if terminal[s as usize] != Terminal::No {
            continue;
        }
        p.edges(s, Some(&[labels[s as usize]]), &mut edges);
        for e in &edges {
            let d = e.dest as usize;
            if d < n && !seen[d] {
                seen[d] = true;
                stack.push(e.dest);
            }
        }
    }
    (0..n)
        .filter(|&s| seen[s] && terminal[s] == Terminal::No && labels[s] != NO_LABEL)
        .map(|s| (StateId(s as u32), SymbolIdx(labels[s])))
        .collect()
}

/// Backward induction keeping every step: `v[r][s]` is the optimal probability of reaching the
/// target from `s` within `r` steps, for `r = 0..=k`.
fn bounded_values(mdp: &SparseMdp, target: &[bool], opt: Opt, k: u64) -> Vec<Vec<f64>> {
    let n = mdp.num_states();
    let mut v: Vec<Vec<f64>> = vec![target.iter().map(|&t| if t { 1.0 } else { 0.0 }).collect()];
    for r in 1..=k as usize {
        let prev = &v[r - 1];
        let cur: Vec<f64> = (0..n as u32)
            .map(|s| {
                if target[s as usize] {
                    return 1.0;
                }
                let vals = mdp.choices(s).map(|c| choice_value(mdp, c, prev));
                let best = match opt {
                    Opt::Max => vals.fold(0.0, f64::max),
                    Opt::Min => vals.fold(f64::INFINITY, f64::min),
                };
                if best.is_finite() {
                    best.min(1.0)
                } else {
                    0.0
                }
            })
            .collect();
        v.push(cur);
    }
    v
}

/// The probability of reaching the target within `k` steps under the step-dependent
/// scheduler `choose(step, state)`, by pushing the initial distribution forward.
fn forward_value(mdp: &SparseMdp, target: &[bool], k: u64, choose: impl Fn(u64, u32) -> usize) -> f64 {
    let n = mdp.num_states();
    let mut cur = vec![0.0f64; n];
    cur[mdp.initial as usize] = 1.0;
    let mut reached = 0.0;
    if target[mdp.initial as usize] {
        return 1.0;
    }
    for j in 0..k {
        let mut next = vec![0.0f64; n];
        for s in 0..n {
            let m = cur[s];
            if m == 0.0 {
                continue;
            }
            let c = choose(j, s as u32);
            for b in mdp.branches(c) {
                let t = mdp.succ[b] as usize;
                if target[t] {
                    reached += m * mdp.prob[b];
                } else {
                    next[t] += m * mdp.prob[b];
                }
            }
        }
        cur = next;
    }
    reached
}

/// A Dijkstra queue entry: cost (−log probability), steps, node.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry(f64, u32, u64);

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap and we want the cheapest first.
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1)).then(other.2.cmp(&self.2))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The most probable path from `start` in the chain induced by `input_at(step, state)`
/// (`None`: the input distribution), towards `HIT` or, when the path must avoid it, towards a
/// state where `hopeless(step, state)` says the goal can no longer happen. `bound`: the number
/// of steps to `HIT` allowed (layers of the search); `None` for unbounded queries.
fn search(
    p: &Problem<'_>,
    terminal: &[Terminal],
    start: u32,
    bound: Option<u64>,
    hopeless: impl Fn(u64, u32) -> bool,
    input_at: impl Fn(u64, u32) -> Option<Vec<u32>>,
) -> Option<WitnessPath> {
    let to_hit = p.to_hit();
    // A goal about a step (`in = x`) is shown at the step: a state whose every step satisfies
    // it is passed through, so the path ends with the step itself (stuck states still end it).
    let step_goal = to_hit && p.goal.f.mentions_step();
    let goal_state = |s: u32| (s as usize) < terminal.len() && terminal[s as usize] == Terminal::Goal;
    let steps_from = |s: u32| p.pmm.enabled(StateId(s)).map(|i| i.0).collect::<Vec<u32>>();
    let states = p.mdp.num_states() as u64;
    let node = |j: u64, s: u32| j * states + s as u64;
    let layer = |v: u64| if bound.is_some() { v / states } else { 0 };
    let is_end = |j: u64, s: u32| -> Option<PathEnd> {
        let k = bound.unwrap_or(u64::MAX);
        if to_hit {
            if s == p.hit() {
                Some(PathEnd::GoalStep)
            } else if goal_state(s) && j < k && (!step_goal || steps_from(s).is_empty()) {
                Some(PathEnd::GoalState(StateId(s)))
            } else {
                None
            }
        } else if s == p.dead() {
            Some(PathEnd::HoldFailsStep)
        } else if s == p.hit() {
            None
        } else if bound.is_some() && j >= k {
            Some(PathEnd::BoundPassed)
        } else if hopeless(j, s) {
            Some(PathEnd::NoReturn(StateId(s)))
        } else {
            None
        }
    };
    // node -> (cost, steps, parent node, edge taken)
    let mut best: HashMap<u64, (f64, u32, u64, Option<Edge>)> = HashMap::new();
    let mut heap = BinaryHeap::new();
    let s0 = node(0, start);
    best.insert(s0, (0.0, 0, s0, None));
    heap.push(Entry(0.0, 0, s0));
    let mut edges = Vec::new();
    let mut found = None;
    while let Some(Entry(cost, steps, v)) = heap.pop() {
        let (c, st, _, _) = best[&v];
        if (c, st) != (cost, steps) {
            continue;
        }
        let (j, s) = (layer(v), (v % states) as u32);
        if let Some(end) = is_end(j, s) {
            found = Some((v, end));
            break;
        }
        let through_goal = step_goal && goal_state(s);
        if s >= p.n() || (terminal[s as usize] != Terminal::No && !through_goal) || bound.is_some_and(|k| j >= k) {
            continue;
        }
        // Every input of a goal state is a goal step: the most probable one is shown.
        let inputs = if through_goal { Some(steps_from(s)) } else { input_at(j, s) };
        p.edges(s, inputs.as_deref(), &mut edges);
        for e in &edges {
            if (to_hit && e.dest == p.dead()) || (!to_hit && e.dest == p.hit()) {
                continue;
            }
            let next_j = if bound.is_some() { j + 1 } else { 0 };
            let w = node(next_j, e.dest);
            if w == v {
                continue;
            }
            let nc = cost - e.prob.ln();
            let better = match best.get(&w) {
                None => true,
                Some(&(oc, os, _, _)) => nc < oc || (nc == oc && steps + 1 < os),
            };
            if better {
                best.insert(w, (nc, steps + 1, v, Some(*e)));
                heap.push(Entry(nc, steps + 1, w));
            }
        }
    }
    let (mut v, end) = found?;
    let mut rev = Vec::new();
    while let Some(&(_, _, parent, Some(e))) = best.get(&v) {
        rev.push(((parent % states) as u32, e));
        v = parent;
    }
    rev.reverse();
    let mut cumulative = 1.0;
    let steps = rev
        .into_iter()
        .map(|(from, e)| {
            cumulative *= e.prob;
            WitnessStep {
                from: StateId(from),
                input: SymbolIdx(e.input),
                branch: e.branch as usize,
                to: StateId(e.to),
                prob: e.prob,
                cumulative,
                outcomes: e.outcomes as usize,
            }
        })
        .collect();
    Some(WitnessPath { steps, end, probability: cumulative })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// s0 has `stay` (a self-loop: the end component {s0}) and `go` (to goal w.p. 1/2, fail
    /// w.p. 1/2). Both tie on the lower bound 1/2 inside the collapsed component... only `go`
    /// reaches anything.
    fn trap() -> (SparseMdp, Vec<bool>) {
        let mut b = SparseMdpBuilder::new(false);
        // state 0
        b.choice(0);
        b.branch(0, 1.0, 0);
        b.choice(1);
        b.branch(1, 0.5, 0);
        b.branch(2, 0.5, 0);
        b.end_state();
        // state 1: goal, state 2: fail
        for s in [1, 2] {
            b.choice(NO_LABEL);
            b.branch(s, 1.0, 0);
            b.end_state();
        }
        (b.finish(0), vec![false, true, false])
    }

    #[test]
    fn max_scheduler_leaves_the_end_component() {
        let (mdp, target) = trap();
        // The true values: both choices of s0 give 1/2 against these bounds.
        let lower = [0.5, 1.0, 0.0];
        assert_eq!(choice_value(&mdp, 0, &lower), choice_value(&mdp, 1, &lower));
        let chosen = max_scheduler(&mdp, &target, &lower, 1e-6);
        assert_eq!(mdp.choice_label[chosen[0]], 1, "the self-loop ties but reaches nothing");
        let chain = induced_chain(&mdp, &chosen);
        let r = interval::reach_interval(&chain, &target, Opt::Max, 1e-9, u64::MAX);
        assert!((r.lower - 0.5).abs() < 1e-9 && (r.upper - 0.5).abs() < 1e-9);
    }

    #[test]
    fn min_scheduler_picks_the_smallest_upper_bound() {
        let (mdp, target) = trap();
        let v = interval::reach_interval_values(&mdp, &target, Opt::Min, 1e-9, u64::MAX);
        let chosen = min_scheduler(&mdp, &v.upper);
        assert_eq!(mdp.choice_label[chosen[0]], 0, "staying forever reaches the goal with probability 0");
    }

    #[test]
    fn bounded_values_and_forward_propagation_agree() {
        let (mdp, target) = trap();
        let v = bounded_values(&mdp, &target, Opt::Max, 3);
        assert_eq!(v[0][0], 0.0);
        assert_eq!(v[1][0], 0.5);
        assert_eq!(v[3][0], 0.5);
        let f = forward_value(&mdp, &target, 3, |j, s| {
            let next = &v[(3 - j - 1) as usize];
            mdp.choices(s).max_by(|&a, &b| choice_value(&mdp, a, next).total_cmp(&choice_value(&mdp, b, next))).unwrap()
        });
        assert_eq!(f, 0.5);
    }
}
