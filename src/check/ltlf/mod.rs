//! LTLf: linear temporal logic on finite runs (episodes), with strong next `X` and weak
//! next `WX`/`N`.
//!
//! [`LtlfAutomaton`] is the formula's DFA, built lazily by *progression*: a DFA state is a set
//! of alternatives (DNF), each a set of obligations "`X ψ`" or "`WX ψ`" for the next position;
//! reading a letter expands every obligation's formula at that position. Obligations range over
//! the formula's subformulas, so there are finitely many states; transitions are memoised. A
//! run may end in a state that has an alternative with only weak obligations.
//!
//! Finite runs of a model: a run of *n* steps q0 -σ0/γ0-> … -σ(n-1)/γ(n-1)-> qn has *n + 1*
//! positions: positions 0..n-1 as in LTL (state props of q_i, `in = σ_i`, `out = γ_i`), and a
//! last position that holds only the propositions of qn (no `in`/`out` holds there). So
//! `F "goal"` holds on an episode that ends in a goal state, and `G (in = a -> X out = b)`
//! fails on a run whose last step reads `a` (write `WX` for "if there is a next step").
//!
//! [`check_ltlf`] decides whether every finite run (from the initial state, optionally only
//! those that end in a deadlock or in a state with a given proposition, see [`RunEnd`]) satisfies
//! the formula, by reachability in the product; [`traces`] monitors recorded traces.

pub mod traces;

use std::collections::{HashMap, VecDeque};

use super::nnf::{Nnf, NnfArena};
use super::semantics::eval_positions;
use super::spec::{Atom, Formula, ParsedFormula, SpecError};
use super::system::{Labeller, TransitionSystem};
use super::{Run, RunStep};
use crate::automata::StateId;

/// An obligation on the next position: formula id times 2, plus 1 when strong.
type Obligation = u32;
/// Alternatives, each a sorted set of obligations; `[]` is false, `[[]]` is true.
type Dnf = Vec<Vec<Obligation>>;

/// The DFA of an LTLf formula over letters (bit sets of atoms), built on demand.
#[derive(Clone, Debug)]
pub struct LtlfAutomaton {
    arena: NnfArena,
    states: Vec<Dnf>,
    index: HashMap<Dnf, u32>,
    delta: HashMap<(u32, u64), u32>,
    expand_memo: HashMap<(u32, u64), Dnf>,
}

impl LtlfAutomaton {
    /// The automaton of `formula`; `bit_of` gives each atom's bit in the letters.
    pub fn new(formula: &Formula, bit_of: &dyn Fn(&Atom) -> u32) -> Self {
        let mut arena = NnfArena::default();
        let root = arena.build(formula, false, true, bit_of);
        let mut a = LtlfAutomaton {
            arena,
            states: Vec::new(),
            index: HashMap::new(),
            delta: HashMap::new(),
            expand_memo: HashMap::new(),
        };
        // The trace is not empty: the formula is a strong obligation on the first position.
        let init = a.intern(vec![vec![root * 2 + 1]]);
        debug_assert_eq!(init, 0);
        a
    }

    /// The initial state (always 0).
    pub fn initial(&self) -> u32 {
        0
    }

    /// Number of states built so far.
    pub fn num_states(&self) -> usize {
        self.states.len()
    }

    /// Whether a run may end after reaching `state` (every obligation left is weak).
    pub fn accepts_here(&self, state: u32) -> bool {
        self.states[state as usize].iter().any(|cube| cube.iter().all(|o| o & 1 == 0))
    }

    /// Whether no continuation can make `state` accept (the false state).
    pub fn is_dead(&self, state: u32) -> bool {
        self.states[state as usize].is_empty()
    }

    /// The state after reading `letter` in `state`.
    pub fn step(&mut self, state: u32, letter: u64) -> u32 {
        if let Some(&t) = self.delta.get(&(state, letter)) {
            return t;
        }
        let cubes = self.states[state as usize].clone();
        let mut acc: Dnf = Vec::new();
        for cube in cubes {
            let mut c: Dnf = vec![Vec::new()];
            for o in cube {
                let e = self.expand(o >> 1, letter);
                c = and(&c, &e);
                if c.is_empty() {
                    break;
                }
            }
            acc = or(acc, c);
        }
        let t = self.intern(acc);
        self.delta.insert((state, letter), t);
        t
    }

    /// Whether the automaton accepts the (non-empty) word of letters.
    pub fn accepts(&mut self, letters: &[u64]) -> bool {
        let mut s = self.initial();
        for &l in letters {
            s = self.step(s, l);
        }
        !letters.is_empty() && self.accepts_here(s)
    }

    fn intern(&mut self, mut d: Dnf) -> u32 {
        normalise(&mut d);
        if let Some(&i) = self.index.get(&d) {
            return i;
        }
        let i = self.states.len() as u32;
        self.states.push(d.clone());
        self.index.insert(d, i);
        i
    }

    /// The obligations for the next position left by formula `f` holding at a position with
    /// `letter`.
    fn expand(&mut self, f: u32, letter: u64) -> Dnf {
        if let Some(d) = self.expand_memo.get(&(f, letter)) {
            return d.clone();
        }
        let d = match self.arena.get(f) {
            Nnf::True => vec![vec![]],
            Nnf::False => vec![],
            Nnf::Lit(a, pos) => {
                if (letter >> a & 1 == 1) == pos {
                    vec![vec![]]
                } else {
                    vec![]
                }
            }
            Nnf::And(l, r) => {
                let x = self.expand(l, letter);
                let y = self.expand(r, letter);
                and(&x, &y)
            }
            Nnf::Or(l, r) => {
                let x = self.expand(l, letter);
                let y = self.expand(r, letter);
                or(x, y)
            }
            Nnf::Next(c) => vec![vec![c * 2 + 1]],
            Nnf::WeakNext(c) => vec![vec![c * 2]],
            Nnf::Until(l, r) => {
                let now = self.expand(r, letter);
                let keep = self.expand(l, letter);
                or(now, and(&keep, &vec![vec![f * 2 + 1]]))
            }
            Nnf::Release(l, r) => {
                let hold = self.expand(r, letter);
                let stop = self.expand(l, letter);
                and(&hold, &or(stop, vec![vec![f * 2]]))
            }
        };
        let mut d = d;
        normalise(&mut d);
        self.expand_memo.insert((f, letter), d.clone());
        d
    }
}

fn and(x: &Dnf, y: &Dnf) -> Dnf {
    let mut out = Vec::with_capacity(x.len() * y.len());
    for a in x {
        for b in y {
            let mut c: Vec<u32> = a.iter().chain(b).copied().collect();
            c.sort_unstable();
            c.dedup();
            out.push(c);
        }
    }
    normalise(&mut out);
    out
}

fn or(mut x: Dnf, y: Dnf) -> Dnf {
    x.extend(y);
    normalise(&mut x);
    x
}

/// Canonical form: in each cube a weak obligation is dropped when the strong one is there;
/// cubes sorted, duplicates and supersets of other cubes removed.
fn normalise(d: &mut Dnf) {
    for c in d.iter_mut() {
        c.sort_unstable();
        c.dedup();
        let strong: Vec<u32> = c.iter().filter(|o| *o & 1 == 1).map(|o| o >> 1).collect();
        c.retain(|o| o & 1 == 1 || !strong.contains(&(o >> 1)));
    }
    d.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
    d.dedup();
    let mut kept: Vec<Vec<u32>> = Vec::with_capacity(d.len());
    for c in d.drain(..) {
        if !kept.iter().any(|k| is_subset(k, &c)) {
            kept.push(c);
        }
    }
    kept.sort();
    *d = kept;
}

fn is_subset(small: &[u32], big: &[u32]) -> bool {
    small.iter().all(|x| big.binary_search(x).is_ok())
}

/// Which finite runs [`check_ltlf`] considers.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub enum RunEnd {
    /// Every finite run from the initial state, including the one with no step.
    #[default]
    Any,
    /// Runs that end in a state where no input is enabled (maximal finite runs).
    Deadlock,
    /// Runs that end in a state with this proposition (e.g. episodes that end in `"done"`).
    Prop(String),
}

/// The verdict of an LTLf check on a model.
#[derive(Clone, Debug)]
pub struct LtlfOutcome {
    /// Whether every considered finite run satisfies the formula.
    pub holds: bool,
    /// A shortest violating finite run.
    pub counterexample: Option<Run>,
    /// DFA states built.
    pub dfa_states: usize,
    /// Product states explored.
    pub product_states: usize,
}

/// Checks `formula` on the finite runs of `system` selected by `end`; a shortest violating run
/// is returned as counterexample (breadth-first search of the product with the formula's DFA).
pub fn check_ltlf(system: &TransitionSystem, formula: &ParsedFormula, end: &RunEnd) -> Result<LtlfOutcome, SpecError> {
    check_ltlf_labelled(system, formula, end, &Labeller::new(system, formula)?)
}

/// [`check_ltlf`] with atoms already resolved (e.g. by [`Labeller::with_extra`]).
pub fn check_ltlf_labelled(
    system: &TransitionSystem,
    formula: &ParsedFormula,
    end: &RunEnd,
    labeller: &Labeller,
) -> Result<LtlfOutcome, SpecError> {
    let end_mask: Option<Vec<bool>> = match end {
        RunEnd::Any => None,
        RunEnd::Deadlock => Some(system.state_ids().map(|s| system.steps(s).is_empty()).collect()),
        RunEnd::Prop(p) => {
            if !system.prop_names().iter().any(|x| x == p) {
                return Err(SpecError::at(p, 0, p.len(), format!("unknown proposition `{p}` for the end of runs"))
                    .with_origin("--ends-in"));
            }
            Some(system.state_ids().map(|s| system.props_of(s).any(|x| x == p)).collect())
        }
    };
    let bit_of = |a: &Atom| labeller.bit_of(a).expect("every atom is resolved");
    let mut aut = LtlfAutomaton::new(&formula.formula, &bit_of);
    // Product states (system state, DFA state before reading the position of that state).
    let mut index: HashMap<(StateId, u32), u32> = HashMap::new();
    let mut nodes: Vec<(StateId, u32)> = Vec::new();
    let mut parent: Vec<Option<(u32, usize)>> = Vec::new();
    let start = (system.initial(), aut.initial());
    index.insert(start, 0);
    nodes.push(start);
    parent.push(None);
    let mut queue = VecDeque::from([0u32]);
    while let Some(v) = queue.pop_front() {
        let (q, d) = nodes[v as usize];
        let may_end = end_mask.as_ref().is_none_or(|m| m[q.index()]);
        if may_end {
            let last = aut.step(d, labeller.final_letter(q));
            if !aut.accepts_here(last) {
                let run = finite_run(system, &parent, &nodes, v);
                return Ok(LtlfOutcome {
                    holds: false,
                    counterexample: Some(run),
                    dfa_states: aut.num_states(),
                    product_states: nodes.len(),
                });
            }
        }
        for id in system.step_range(q) {
            let st = *system.step(id);
            let d2 = aut.step(d, labeller.letter(q, &st));
            let key = (st.to, d2);
            if let std::collections::hash_map::Entry::Vacant(e) = index.entry(key) {
                let w = nodes.len() as u32;
                e.insert(w);
                nodes.push(key);
                parent.push(Some((v, id)));
                queue.push_back(w);
            }
        }
    }
    Ok(LtlfOutcome { holds: true, counterexample: None, dfa_states: aut.num_states(), product_states: nodes.len() })
}

fn finite_run(system: &TransitionSystem, parent: &[Option<(u32, usize)>], nodes: &[(StateId, u32)], v: u32) -> Run {
    let mut steps = Vec::new();
    let mut cur = v;
    while let Some((p, id)) = parent[cur as usize] {
        steps.push(RunStep { from: nodes[p as usize].0, step: id });
        cur = p;
    }
    steps.reverse();
    Run::finite(system, steps)
}

/// Evaluates `formula` on a non-empty finite word of letters directly from the LTLf
/// semantics (no automaton). Used to re-check counterexamples and in tests.
pub fn eval_on_trace(formula: &Formula, bit_of: &dyn Fn(&Atom) -> u32, letters: &[u64]) -> bool {
    assert!(!letters.is_empty(), "LTLf traces are not empty");
    let next = |i: usize| (i + 1 < letters.len()).then_some(i + 1);
    eval_positions(formula, bit_of, letters, &next)[0]
}

/// The letters of a finite run (its steps, then the last position), for re-checking.
pub fn run_letters(system: &TransitionSystem, labeller: &Labeller, run: &Run) -> Vec<u64> {
    let mut v: Vec<u64> = run.prefix.iter().map(|s| labeller.letter(s.from, system.step(s.step))).collect();
    v.push(labeller.final_letter(run.end));
    v
}

/// Re-checks a finite counterexample against the semantics: whether the run really violates
/// `formula`.
pub fn run_violates(system: &TransitionSystem, formula: &ParsedFormula, run: &Run) -> Result<bool, SpecError> {
    let labeller = Labeller::new(system, formula)?;
    let bit_of = |a: &Atom| labeller.bit_of(a).expect("resolved");
    Ok(!eval_on_trace(&formula.formula, &bit_of, &run_letters(system, &labeller, run)))
}
