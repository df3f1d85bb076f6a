//! Probabilistic model checking of PMMs: `Pmax=? [ F "goal" ]`, `P<=0.01 [ F<=20 "unsafe" ]`.
//!
//! Use [`evaluate`] with a parsed [`ProbQuery`] ([`query::parse_query`]). A PMM is read as an
//! **MDP** whose inputs an adversary picks (the PMM's per-(state, input) distribution over
//! (output, next state) gives the transition), or, with an [`InputDist`], as the **Markov
//! chain** in which every state draws its input at random. Deterministic machines are checked
//! as Dirac PMMs ([`pmm_from_det`]).
//!
//! How answers are computed, and why they can be trusted:
//! - graph analysis first ([`graph`]): states with probability exactly 0 or 1;
//! - unbounded reachability by **sound interval iteration** ([`interval`]), reporting
//!   `[lower, upper]` at most `precision` wide — never plain value iteration that stops when
//!   updates are small;
//! - optionally **exact rational** values for small models ([`exact`]);
//! - bounded reachability (`F<=k`, `U<=k`) by backward induction over exactly `k` steps;
//! - threshold queries answer holds / violated / unknown (unknown when the interval straddles
//!   the bound);
//! - for PMMs learned from data, **confidence intervals** on every transition ([`confidence`])
//!   and a robust check of the resulting interval MDP: "P(F unsafe) ≤ 0.013 with 95% confidence".
//!
//! Positions: a run `q0 -σ0/γ0-> q1 -σ1/γ1-> ...` has position `i` = (state `q_i`, input `σ_i`,
//! output `γ_i`); `"p"` holds at position `i` when `q_i` carries the proposition `p`,
//! `in = x` when `σ_i = x`, `out = y` when `γ_i = y`. A state with no enabled input stays where
//! it is forever, with neither input nor output (`in = x` and `out = y` are false there).
//! `F<=k φ` asks for `φ` at some position `i <= k`. The proposition `"init"` holds in the
//! initial state unless the model defines it.

// Numeric kernels index several parallel arrays with one loop variable; ranges read better.
#![allow(clippy::needless_range_loop)]

pub mod confidence;
pub mod dist;
pub mod exact;
pub mod graph;
pub mod interval;
pub mod query;
pub mod random;
pub mod sparse;
pub mod witness;

use std::fmt;

use num_rational::BigRational;
use num_traits::{One, ToPrimitive, Zero};

use crate::automata::{DetMachine, MachineKind, Pmm, PmmBranch, PmmState, StateId, SymbolIdx};
use crate::data::IoError;

pub use confidence::{Confidence, IntervalMethod};
pub use dist::InputDist;
pub use interval::{Opt, ReachBounds, ReachValues};
pub use query::{parse_query, PathFormula, ProbQuery, QueryError, StateFormula};
pub use sparse::{SparseMdp, SparseMdpBuilder};
pub use witness::{PathEnd, PathKind, SchedulerKind, ValueCheck, Witness, WitnessPath, WitnessStep, WitnessWhen};

/// How to evaluate a probabilistic query.
#[derive(Clone, Debug)]
pub struct ProbOptions {
    /// `None`: MDP semantics (an adversary picks the inputs). `Some`: the Markov chain induced
    /// by this input distribution.
    pub input_dist: Option<InputDist>,
    /// Width of the reported interval for unbounded properties (default 1e-6).
    pub precision: f64,
    /// Solve exactly with rational arithmetic (policy iteration, Gaussian elimination).
    pub exact: bool,
    /// Largest model (states of the checked MDP) for which `exact` is accepted (default 200).
    pub exact_max_states: usize,
    /// Budget of single-state updates for interval iteration; when it runs out the (still sound)
    /// interval is reported with `converged = false`.
    pub max_sweeps: u64,
    /// Check the interval MDP of confidence intervals around the learned probabilities.
    pub confidence: Option<Confidence>,
    /// When to attach a [`Witness`] (scheduler and most probable path) to the result: by
    /// default to violated threshold queries only.
    pub witness: WitnessWhen,
}

impl Default for ProbOptions {
    fn default() -> Self {
        Self {
            input_dist: None,
            precision: 1e-6,
            exact: false,
            exact_max_states: 200,
            max_sweeps: 20_000_000_000,
            confidence: None,
            witness: WitnessWhen::Violated,
        }
    }
}

/// The answer to a threshold query, or `Value` for `=?` queries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// The property holds (the whole interval satisfies the bound).
    Holds,
    /// The property is violated (the whole interval violates the bound).
    Violated,
    /// The interval straddles the bound.
    Unknown,
    /// A value query (`P=?`, `Pmax=?`, `Pmin=?`): read `lower`/`upper`.
    Value,
}

impl Verdict {
    /// `holds`, `violated`, `unknown` or `value` (as in `check --json`).
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Violated => "violated",
            Verdict::Unknown => "unknown",
            Verdict::Value => "value",
        }
    }
}

/// The result of a probabilistic query.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbResult {
    /// The query, printed back.
    pub query: String,
    /// What was computed, e.g. `Pmax(F "goal")` or `P(F<=20 "goal")`.
    pub quantity: String,
    /// Holds / violated / unknown, or value.
    pub verdict: Verdict,
    /// Sound lower bound on the probability.
    pub lower: f64,
    /// Sound upper bound on the probability.
    pub upper: f64,
    /// The exact value as a fraction (`2/3`), when solved exactly.
    pub exact: Option<String>,
    /// `mdp` or `markov-chain`.
    pub semantics: &'static str,
    /// `graph`, `interval-iteration`, `backward-induction`, `exact` or `interval-mdp`.
    pub method: &'static str,
    /// The confidence level of the bounds when checked with confidence intervals.
    pub confidence: Option<f64>,
    /// Single-state updates performed by iteration.
    pub sweeps: u64,
    /// Whether iteration reached the requested precision.
    pub converged: bool,
    /// The optimal scheduler and the most probable path that explain the answer (see
    /// [`witness`]), when [`ProbOptions::witness`] asked for one.
    pub witness: Option<Witness>,
}

impl fmt::Display for ProbResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let conf = self.confidence.map(|c| format!(" with {}% confidence", c * 100.0)).unwrap_or_default();
        let value = match &self.exact {
            Some(e) => format!("= {e} (≈ {:.9})", self.lower),
            None if self.lower == self.upper => format!("= {}", self.lower),
            None => format!("∈ [{:.9}, {:.9}]", self.lower, self.upper),
        };
        match self.verdict {
            Verdict::Value => write!(f, "{} {value}{conf}", self.quantity),
            v => write!(f, "{}: {} — {} {value}{conf}", self.query, v.name(), self.quantity),
        }
    }
}

/// Why a probabilistic query could not be answered.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProbError {
    /// The query does not parse, or names a proposition / symbol the model lacks.
    #[error("{0}")]
    Query(#[from] QueryError),
    /// The input distribution file is malformed or does not fit the model.
    #[error("{0}")]
    InputDist(#[from] IoError),
    /// The query does not make sense with these semantics or options.
    #[error("{0}")]
    Unsupported(String),
    /// The model lacks what the options need (e.g. counts for confidence intervals).
    #[error("{0}")]
    Model(String),
}

/// The most rounds of exact (rational) bounded reachability: without a fixed point the
/// numerators and denominators grow with every round, so a larger bound is refused.
pub const EXACT_BOUNDED_ROUNDS: u64 = 1_000;

/// A state formula compiled against a PMM: evaluates a position (state, input, output).
struct Compiled {
    f: StateFormula,
    /// Proposition names resolved to per-state truth tables.
    props: Vec<(String, Vec<bool>)>,
    inputs: Vec<(String, SymbolIdx)>,
    outputs: Vec<(String, SymbolIdx)>,
}

impl Compiled {
    fn new(f: &StateFormula, pmm: &Pmm, text: &str) -> Result<Self, QueryError> {
        let mut c = Compiled { f: f.clone(), props: Vec::new(), inputs: Vec::new(), outputs: Vec::new() };
        c.resolve(f, pmm, text)?;
        Ok(c)
    }

    fn resolve(&mut self, f: &StateFormula, pmm: &Pmm, text: &str) -> Result<(), QueryError> {
        match f {
            StateFormula::True | StateFormula::False => {}
            StateFormula::Prop { name, column } => {
                if self.props.iter().any(|(n, _)| n == name) {
                    return Ok(());
                }
                let mut table: Vec<bool> = pmm.states().iter().map(|s| s.props.iter().any(|p| p == name)).collect();
                let defined = table.iter().any(|&b| b);
                if !defined && name == "init" {
                    table[pmm.initial().index()] = true;
                } else if !defined {
                    let mut all: Vec<&str> =
                        pmm.states().iter().flat_map(|s| s.props.iter().map(String::as_str)).collect();
                    all.sort_unstable();
                    all.dedup();
                    let known = if all.is_empty() {
                        "the model's states carry no propositions".to_string()
                    } else {
                        format!("known propositions: {}", all.join(", "))
                    };
                    return Err(QueryError::new(text, *column, format!("unknown proposition {name:?} ({known})")));
                }
                self.props.push((name.clone(), table));
            }
            StateFormula::Input { name, column, .. } => {
                let i = pmm.inputs().index_of(name).ok_or_else(|| {
                    QueryError::new(
                        text,
                        *column,
                        format!("unknown input `{name}` (inputs: {})", pmm.inputs().symbols().join(", ")),
                    )
                })?;
                self.inputs.push((name.clone(), i));
            }
            StateFormula::Output { name, column, .. } => {
                let o = pmm.outputs().index_of(name).ok_or_else(|| {
                    let known = if pmm.outputs().is_empty() {
                        "the model has no symbolic outputs".to_string()
                    } else {
                        format!("outputs: {}", pmm.outputs().symbols().join(", "))
                    };
                    QueryError::new(text, *column, format!("unknown output `{name}` ({known})"))
                })?;
                self.outputs.push((name.clone(), o));
            }
            StateFormula::Not(a) => self.resolve(a, pmm, text)?,
            StateFormula::And(a, b) | StateFormula::Or(a, b) | StateFormula::Implies(a, b) => {
                self.resolve(a, pmm, text)?;
                self.resolve(b, pmm, text)?;
            }
        }
        Ok(())
    }

    fn eval(&self, s: StateId, input: Option<SymbolIdx>, output: Option<SymbolIdx>) -> bool {
        self.eval_f(&self.f, s, input, output)
    }

    fn eval_f(&self, f: &StateFormula, s: StateId, i: Option<SymbolIdx>, o: Option<SymbolIdx>) -> bool {
        match f {
            StateFormula::True => true,
            StateFormula::False => false,
            StateFormula::Prop { name, .. } => {
                self.props.iter().find(|(n, _)| n == name).is_some_and(|(_, t)| t[s.index()])
            }
            StateFormula::Input { name, negated, .. } => {
                let want = self.inputs.iter().find(|(n, _)| n == name).map(|x| x.1);
                (i.is_some() && i == want) != *negated
            }
            StateFormula::Output { name, negated, .. } => {
                let want = self.outputs.iter().find(|(n, _)| n == name).map(|x| x.1);
                (o.is_some() && o == want) != *negated
            }
            StateFormula::Not(a) => !self.eval_f(a, s, i, o),
            StateFormula::And(a, b) => self.eval_f(a, s, i, o) && self.eval_f(b, s, i, o),
            StateFormula::Or(a, b) => self.eval_f(a, s, i, o) || self.eval_f(b, s, i, o),
            StateFormula::Implies(a, b) => !self.eval_f(a, s, i, o) || self.eval_f(b, s, i, o),
        }
    }
}

/// The reachability problem a path formula reduces to: the PMM's states plus `HIT` (the goal
/// position was reached) and `DEAD` (the hold formula failed first), both absorbing.
pub(crate) struct Reduced {
    pub(crate) mdp: SparseMdp,
    pub(crate) target: Vec<bool>,
    /// Per choice of `mdp` that came from a (state, input): that input (MDP semantics only).
    pub(crate) chain_weights: Option<Vec<Vec<(SymbolIdx, f64)>>>,
}

/// Where the position (`s`, input `i`, output `o`) of a run leads in the reduced problem of
/// `hold U goal` on a PMM with `n` states: `HIT` (= `n`) when the goal holds there, `DEAD`
/// (= `n + 1`) when the hold formula fails first, otherwise on to `to`.
fn classify(
    hold: &Compiled,
    goal: &Compiled,
    n: u32,
    s: StateId,
    i: Option<SymbolIdx>,
    o: Option<SymbolIdx>,
    to: u32,
) -> u32 {
    if goal.eval(s, i, o) {
        n
    } else if !hold.eval(s, i, o) {
        n + 1
    } else {
        to
    }
}

/// Builds the MDP (inputs as choices) in which reaching `HIT` means `hold U goal` holds.
fn reduce(pmm: &Pmm, hold: &Compiled, goal: &Compiled, with_counts: bool) -> SparseMdp {
    let n = pmm.num_states() as u32;
    let (hit, dead) = (n, n + 1);
    let classify =
        |s: StateId, i: Option<SymbolIdx>, o: Option<SymbolIdx>, to: u32| classify(hold, goal, n, s, i, o, to);
    let mut b = SparseMdpBuilder::new(with_counts);
    for s in pmm.state_ids() {
        let mut any = false;
        for i in pmm.enabled(s) {
            any = true;
            b.choice(i.0);
            for br in pmm.distribution(s, i) {
                let count = br.stats.as_ref().map_or(0, |st| st.count);
                b.branch(classify(s, Some(i), br.output, br.to.0), br.prob, count);
            }
        }
        if !any {
            b.choice(sparse::NO_LABEL);
            b.branch(classify(s, None, None, s.0), 1.0, 0);
        }
        b.end_state();
    }
    for t in [hit, dead] {
        b.choice(sparse::NO_LABEL);
        b.branch(t, 1.0, 0);
        b.end_state();
    }
    b.finish(pmm.initial().0)
}

/// Flattens an MDP built by [`reduce`] into the Markov chain of an input distribution.
pub(crate) fn flatten_chain(mdp: &SparseMdp, weights: &[Vec<(SymbolIdx, f64)>]) -> SparseMdp {
    let mut b = SparseMdpBuilder::new(false);
    for s in 0..mdp.num_states() as u32 {
        b.choice(sparse::NO_LABEL);
        let w = weights.get(s as usize);
        for c in mdp.choices(s) {
            let label = mdp.choice_label[c];
            let weight = if label == sparse::NO_LABEL {
                1.0
            } else {
                w.and_then(|w| w.iter().find(|x| x.0 .0 == label)).map_or(0.0, |x| x.1)
            };
            if weight > 0.0 {
                for br in mdp.branches(c) {
                    b.branch(mdp.succ[br], mdp.prob[br] * weight, 0);
                }
            }
        }
        b.end_state();
    }
    b.finish(mdp.initial)
}

fn threshold_verdict(cmp: query::Comparison, bound: &query::Bound, lower: f64, upper: f64) -> Verdict {
    use query::Comparison::*;
    let b = bound.value;
    let (holds, violated) = match cmp {
        Le => (upper <= b, lower > b),
        Lt => (upper < b, lower >= b),
        Ge => (lower >= b, upper < b),
        Gt => (lower > b, upper <= b),
    };
    if holds {
        Verdict::Holds
    } else if violated {
        Verdict::Violated
    } else {
        Verdict::Unknown
    }
}

fn exact_verdict(cmp: query::Comparison, bound: &query::Bound, v: &BigRational) -> Verdict {
    use query::Comparison::*;
    let b = &bound.exact;
    let holds = match cmp {
        Le => v <= b,
        Lt => v < b,
        Ge => v >= b,
        Gt => v > b,
    };
    if holds {
        Verdict::Holds
    } else {
        Verdict::Violated
    }
}

/// Rounds a rational to the nearest `f64`.
pub(crate) fn rational_to_f64(r: &BigRational) -> f64 {
    r.to_f64().unwrap_or(f64::NAN)
}

/// Evaluates a probabilistic query on a PMM.
///
/// # Errors
/// [`ProbError::Query`] for unknown propositions or symbols (with the column),
/// [`ProbError::InputDist`] when the input distribution does not fit the model,
/// [`ProbError::Unsupported`] for `P=?` without an input distribution on a model with choices,
/// or `exact` on a model above `exact_max_states`, [`ProbError::Model`] when confidence
/// intervals are asked of a model without counts.
///
/// # Example
/// ```
/// use enap::automata::{Alphabet, Pmm, PmmBranch, PmmState, StateId, SymbolIdx};
/// use enap::check::prob::{evaluate, parse_query, ProbOptions, Verdict};
/// // q0 --a--> q1 ("goal") w.p. 1/2, back to q0 w.p. 1/2.
/// let br = |to, prob| PmmBranch { output: None, to: StateId(to), prob, stats: None };
/// let pmm = Pmm::from_parts(
///     Alphabet::new(["a".to_string()]), Alphabet::default(), StateId(0),
///     vec![PmmState { label: "q0".into(), props: vec![] },
///          PmmState { label: "q1".into(), props: vec!["goal".into()] }],
///     vec![vec![br(1, 0.5), br(0, 0.5)], vec![br(1, 1.0)]],
/// ).unwrap();
/// let q = parse_query("P>=0.99 [ F \"goal\" ]").unwrap();
/// let r = evaluate(&pmm, &q, &ProbOptions::default()).unwrap();
/// assert_eq!(r.verdict, Verdict::Holds);
/// assert_eq!((r.lower, r.upper), (1.0, 1.0));
/// ```
pub fn evaluate(pmm: &Pmm, query: &ProbQuery, options: &ProbOptions) -> Result<ProbResult, ProbError> {
    let p = prepare(pmm, query, options)?;
    let (text, steps, negate, opt, reach_opt) = (p.text.clone(), p.steps, p.negate, p.opt, p.reach_opt);
    let mdp = reduce(pmm, &p.hold, &p.goal, options.confidence.is_some());
    let mut target = vec![false; mdp.num_states()];
    target[pmm.num_states()] = true;
    let semantics = if p.chain { "markov-chain" } else { "mdp" };
    let q_name = match (p.chain || p.single_choice, opt) {
        (true, _) => "P",
        (false, Opt::Max) => "Pmax",
        (false, Opt::Min) => "Pmin",
    };
    let quantity = format!("{q_name}({})", query.path);
    // Position i <= k of the goal means reaching HIT within k + 1 steps (the parser keeps
    // k below u64::MAX).
    let bounded_steps = steps.map(|k| k.saturating_add(1));
    let wants_witness = options.witness != WitnessWhen::Never;
    // Per-state bounds of the reduced MDP, kept for the witness when they were computed anyway.
    let mut state_values: Option<ReachValues> = None;

    let reduced = Reduced { mdp, target, chain_weights: p.weights.clone() };
    let (mut lower, mut upper, mut exact, method, sweeps, converged, conf) = if let Some(c) = &options.confidence {
        let r = confidence::check(&reduced, c, reach_opt, bounded_steps, options.precision, options.max_sweeps);
        (r.lower, r.upper, None, "interval-mdp", r.sweeps, r.converged, Some(c.level))
    } else {
        let flat;
        let model = match &reduced.chain_weights {
            Some(w) => {
                flat = flatten_chain(&reduced.mdp, w);
                &flat
            }
            None => &reduced.mdp,
        };
        if options.exact {
            let v = match bounded_steps {
                Some(k) => {
                    exact::reach_bounded_exact_capped(model, &reduced.target, reach_opt, k, EXACT_BOUNDED_ROUNDS)
                        .ok_or_else(|| {
                            ProbError::Unsupported(format!(
                                "{text}: exact bounded reachability still changes after {EXACT_BOUNDED_ROUNDS} steps \
                             and the bound asks for {k}; the exact numbers would keep growing (drop --exact for \
                             sound floating-point bounds)"
                            ))
                        })?
                }
                None => exact::reach_exact(model, &reduced.target, reach_opt),
            };
            let f = rational_to_f64(&v);
            (f, f, Some(v), "exact", 0, true, None)
        } else if let Some(k) = bounded_steps {
            let n = (model.num_states() as u64).max(1);
            let r = interval::reach_bounded_capped(model, &reduced.target, reach_opt, k, options.max_sweeps / n);
            if r.settled {
                (r.value, r.value, None, "backward-induction", r.rounds.saturating_mul(n), true, None)
            } else {
                // Out of sweeps before the bound and before a fixed point: the k-step value lies
                // between the value after the rounds done and the unbounded value.
                let u =
                    interval::reach_interval(model, &reduced.target, reach_opt, options.precision, options.max_sweeps);
                let sweeps = r.rounds.saturating_mul(n).saturating_add(u.sweeps);
                (r.value, u.upper.max(r.value), None, "backward-induction", sweeps, false, None)
            }
        } else if wants_witness && !p.chain {
            let r = interval::reach_interval_values(
                model,
                &reduced.target,
                reach_opt,
                options.precision,
                options.max_sweeps,
            );
            let b = r.bounds.clone();
            state_values = Some(r);
            let method = if b.sweeps == 0 { "graph" } else { "interval-iteration" };
            (b.lower, b.upper, None, method, b.sweeps, b.converged, None)
        } else {
            let r = interval::reach_interval(model, &reduced.target, reach_opt, options.precision, options.max_sweeps);
            let method = if r.sweeps == 0 { "graph" } else { "interval-iteration" };
            (r.lower, r.upper, None, method, r.sweeps, r.converged, None)
        }
    };
    // The reachability answer (before negating a `G` query), for the witness's value check.
    let reach_answer = ([lower, upper], exact.clone());
    if negate {
        (lower, upper) = (1.0 - upper, 1.0 - lower);
        exact = exact.map(|v| BigRational::one() - v);
    }
    let verdict = match &query.kind {
        query::QueryKind::Value => Verdict::Value,
        query::QueryKind::Threshold { cmp, bound } => match &exact {
            Some(v) => exact_verdict(*cmp, bound, v),
            None => threshold_verdict(*cmp, bound, lower, upper),
        },
    };
    let witness = match options.witness {
        WitnessWhen::Always => true,
        WitnessWhen::Violated => verdict == Verdict::Violated,
        WitnessWhen::Never => false,
    }
    .then(|| {
        let problem = witness::Problem {
            pmm,
            hold: &p.hold,
            goal: &p.goal,
            mdp: &reduced.mdp,
            target: &reduced.target,
            weights: reduced.chain_weights.as_deref(),
            reach_opt,
            negate,
            steps: bounded_steps,
            kind: witness::path_kind(query),
            formula: query.path.to_string(),
        };
        // With confidence intervals the answer is robust; the witness lives on the learned
        // probabilities, so its optimum is recomputed there.
        let optimum = if options.confidence.is_some() { None } else { Some(reach_answer) };
        witness::derive(&problem, options, state_values, optimum)
    });
    let exact = exact.map(|v| if v.is_zero() { "0".to_string() } else { v.to_string() });
    Ok(ProbResult {
        query: text,
        quantity,
        verdict,
        lower,
        upper,
        exact,
        semantics,
        method,
        confidence: conf,
        sweeps,
        converged,
        witness,
    })
}

/// A query compiled against a model, with every input error already reported.
struct Prepared {
    text: String,
    hold: Compiled,
    goal: Compiled,
    /// `F<=k`: the bound `k`.
    steps: Option<u64>,
    /// A `G` query, checked as `1 - P(F !inv)`.
    negate: bool,
    /// The adversary of the query as written, and of the reachability problem it reduces to.
    opt: Opt,
    reach_opt: Opt,
    chain: bool,
    single_choice: bool,
    weights: Option<Vec<Vec<(SymbolIdx, f64)>>>,
}

/// Compiles `query` against `pmm` and checks everything that can be checked without
/// computing: propositions and symbols, `P=?` on a model with choices, the input
/// distribution, the size limit of exact solving.
fn prepare(pmm: &Pmm, query: &ProbQuery, options: &ProbOptions) -> Result<Prepared, ProbError> {
    let text = query.to_string();
    let (hold_f, goal_f, steps, negate) = match &query.path {
        PathFormula::Until { hold, goal, steps } => (hold.clone(), goal.clone(), *steps, false),
        PathFormula::Globally { inv, steps } => {
            (StateFormula::True, StateFormula::Not(Box::new(inv.clone())), *steps, true)
        }
    };
    let hold = Compiled::new(&hold_f, pmm, &text)?;
    let goal = Compiled::new(&goal_f, pmm, &text)?;
    if let Some(c) = &options.confidence {
        confidence::validate(pmm, c)?;
    }
    let chain = options.input_dist.is_some();
    let single_choice = pmm.state_ids().all(|s| pmm.enabled(s).count() <= 1);
    // The adversary the query is about (for the path formula as written).
    let opt = match (query.quantifier, &query.kind) {
        (query::Quantifier::Max, _) => Opt::Max,
        (query::Quantifier::Min, _) => Opt::Min,
        (query::Quantifier::Any, query::QueryKind::Threshold { cmp, .. }) => {
            if cmp.is_upper() {
                Opt::Max
            } else {
                Opt::Min
            }
        }
        (query::Quantifier::Any, query::QueryKind::Value) => {
            if !chain && !single_choice {
                return Err(ProbError::Unsupported(format!(
                    "{text}: `P=?` asks for one probability, but without an input distribution the adversary \
                     picks the inputs; ask `Pmax=?` or `Pmin=?`, or give an input distribution (--input-dist)"
                )));
            }
            Opt::Max
        }
    };
    // G φ = ¬F ¬φ: the adversary maximising P(G φ) minimises P(F ¬φ).
    let reach_opt = if negate { opt.dual() } else { opt };
    let weights = match &options.input_dist {
        Some(d) => Some(d.resolve(pmm)?),
        None => None,
    };
    // The reduced model has the PMM's states plus HIT and DEAD.
    let model_states = pmm.num_states() + 2;
    if options.exact && options.confidence.is_none() && model_states > options.exact_max_states {
        return Err(ProbError::Unsupported(format!(
            "exact solving is limited to {} states and this model has {} (raise the limit or drop --exact)",
            options.exact_max_states, model_states
        )));
    }
    Ok(Prepared { text, hold, goal, steps, negate, opt, reach_opt, chain, single_choice, weights })
}

/// Checks that `query` can be evaluated on `pmm` with `options` — every proposition and symbol
/// exists, the query makes sense with these semantics, the input distribution fits — without
/// computing anything. Callers checking several queries validate them all first, so bad input
/// is reported before any answer.
///
/// # Errors
/// As [`evaluate`], except [`ProbError::Model`] (missing counts for confidence intervals),
/// which is only found while checking.
pub fn validate(pmm: &Pmm, query: &ProbQuery, options: &ProbOptions) -> Result<(), ProbError> {
    prepare(pmm, query, options).map(|_| ())
}

/// Parses `query` and evaluates it (convenience for callers holding text).
pub fn evaluate_str(pmm: &Pmm, query: &str, options: &ProbOptions) -> Result<ProbResult, ProbError> {
    evaluate(pmm, &parse_query(query)?, options)
}

/// A deterministic machine as a Dirac PMM: every transition has probability 1.
///
/// Mealy outputs become PMM outputs. DFA and Moore state outputs become the output of the
/// transitions entering the state and also a proposition of the state: `accepting` for a DFA's
/// accepting states, the output's name for a Moore state, so `F "accepting"` works.
pub fn pmm_from_det<M>(m: &M) -> Pmm
where
    M: DetMachine<Input = String>,
    M::Output: fmt::Display,
{
    let kind = m.kind();
    let outputs: crate::automata::Alphabet<String> = m.outputs().symbols().iter().map(|o| o.to_string()).collect();
    let states = m
        .states()
        .map(|s| {
            let mut props = Vec::new();
            if let Some(o) = m.state_output(s) {
                match kind {
                    MachineKind::Dfa => {
                        if m.outputs().symbol(o).to_string() == "true" {
                            props.push("accepting".to_string());
                        }
                    }
                    _ => props.push(m.outputs().symbol(o).to_string()),
                }
            }
            PmmState { label: m.state_name(s).to_string(), props }
        })
        .collect();
    let mut dist = Vec::with_capacity(m.num_states() * m.inputs().len());
    for s in m.states() {
        for i in m.inputs().indices() {
            dist.push(match m.successor(s, i) {
                Some(t) => vec![PmmBranch { output: m.step_output(s, i), to: t, prob: 1.0, stats: None }],
                None => Vec::new(),
            });
        }
    }
    Pmm::from_parts(m.inputs().clone(), outputs, m.initial(), states, dist)
        .expect("a deterministic machine is a valid Dirac PMM")
}
