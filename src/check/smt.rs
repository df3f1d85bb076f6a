//! Bounded model checking with Z3 (cargo feature `smt`).
//!
//! The support graph is unrolled `k` steps: an integer state `s_t` and an integer step choice
//! `e_t` (a global step id, see [`TransitionSystem::step`]) per position, with `e_t` among the
//! steps of `s_t` and `s_{t+1}` its target. Atoms at position *t* are disjunctions over the
//! steps (or, at the last position of a finite run, the states) where they hold.
//!
//! - **LTL** ([`bmc_ltl`]): the bounded semantics of Biere, Cimatti, Clarke and Zhu (1999) for
//!   the negated formula: either a lasso (the last step returns to the state of position *l*)
//!   or a loop-free prefix whose every infinite extension violates the formula; the prefix must
//!   end in a state from which an infinite run exists (LTL is about infinite runs). Bounds
//!   grow from 0, so the first counterexample is a shortest one for this encoding.
//! - **LTLf** ([`bmc_ltlf`]): the exact finite-trace semantics on runs of *n* steps,
//!   n = 0..=k, with the same positions as the explicit checker.
//!
//! No counterexample within the bound is *unknown*, not *holds*.

use std::collections::HashMap;

use z3::ast::{Bool, Int};
use z3::{SatResult, Solver};

use super::ltlf::RunEnd;
use super::nnf::{Nnf, NnfArena};
use super::spec::{Atom, ParsedFormula, SpecError};
use super::system::{Labeller, TransitionSystem};
use super::{Run, RunStep};
use crate::automata::StateId;

/// The result of a bounded search.
#[derive(Clone, Debug)]
pub struct BmcOutcome {
    /// A counterexample, if one exists within the bound.
    pub counterexample: Option<Run>,
    /// The bound searched.
    pub bound: usize,
}

struct Unrolling<'a> {
    sys: &'a TransitionSystem,
    lab: &'a Labeller,
    solver: Solver,
    states: Vec<Int>,
    steps: Vec<Int>,
    /// Per atom bit, the steps whose letter has it.
    steps_with: Vec<Vec<u32>>,
}

impl<'a> Unrolling<'a> {
    fn new(sys: &'a TransitionSystem, lab: &'a Labeller) -> Self {
        let solver = Solver::new();
        let s0 = Int::new_const("s_0");
        solver.assert(s0.eq(Int::from_u64(sys.initial().0 as u64)));
        let mut steps_with = vec![Vec::new(); lab.atoms().len()];
        for q in sys.state_ids() {
            for id in sys.step_range(q) {
                let l = lab.letter(q, sys.step(id));
                for (b, list) in steps_with.iter_mut().enumerate() {
                    if l >> b & 1 == 1 {
                        list.push(id as u32);
                    }
                }
            }
        }
        Unrolling { sys, lab, solver, states: vec![s0], steps: Vec::new(), steps_with }
    }

    /// Adds the step at position `t = steps.len()` (and state `t + 1`).
    fn extend(&mut self) {
        let t = self.steps.len();
        let e = Int::new_const(format!("e_{t}"));
        let next = Int::new_const(format!("s_{}", t + 1));
        let s = &self.states[t];
        let mut cons = Vec::new();
        for q in self.sys.state_ids() {
            let r = self.sys.step_range(q);
            let here = s.eq(Int::from_u64(q.0 as u64));
            let ok = if r.is_empty() {
                Bool::from_bool(false)
            } else {
                Bool::and(&[e.ge(Int::from_u64(r.start as u64)), e.lt(Int::from_u64(r.end as u64))])
            };
            cons.push(here.implies(&ok));
            for id in r {
                let to = self.sys.step(id).to;
                cons.push(e.eq(Int::from_u64(id as u64)).implies(next.eq(Int::from_u64(to.0 as u64))));
            }
        }
        self.solver.assert(Bool::and(&cons));
        self.steps.push(e);
        self.states.push(next);
    }

    /// Atom `bit` at step position `t`.
    fn atom(&self, bit: u32, t: usize) -> Bool {
        let e = &self.steps[t];
        let opts: Vec<Bool> = self.steps_with[bit as usize].iter().map(|&id| e.eq(Int::from_u64(id as u64))).collect();
        Bool::or(&opts)
    }

    /// Atom `bit` at the last position of a finite run ending in state `s_t`.
    fn final_atom(&self, bit: u32, t: usize) -> Bool {
        let s = &self.states[t];
        let opts: Vec<Bool> = self
            .sys
            .state_ids()
            .filter(|&q| self.lab.final_letter(q) >> bit & 1 == 1)
            .map(|q| s.eq(Int::from_u64(q.0 as u64)))
            .collect();
        Bool::or(&opts)
    }

    fn state_in(&self, t: usize, set: &[bool]) -> Bool {
        let s = &self.states[t];
        let opts: Vec<Bool> =
            set.iter().enumerate().filter(|(_, &b)| b).map(|(q, _)| s.eq(Int::from_u64(q as u64))).collect();
        Bool::or(&opts)
    }

    /// The run of the model in a satisfying assignment, with `k` steps.
    fn run(&self, k: usize, loop_to: Option<usize>) -> Run {
        let model = self.solver.get_model().expect("sat has a model");
        let val = |x: &Int| model.eval(x, true).and_then(|v| v.as_u64()).expect("integer value") as usize;
        let steps: Vec<RunStep> =
            (0..k).map(|t| RunStep { from: StateId(val(&self.states[t]) as u32), step: val(&self.steps[t]) }).collect();
        match loop_to {
            Some(l) => {
                let (p, c) = steps.split_at(l);
                let end = c[0].from;
                Run { prefix: p.to_vec(), cycle: c.to_vec(), end }
            }
            None => Run::finite(self.sys, steps),
        }
    }
}

/// The bounded semantics encoder for one bound and one loop choice.
struct Encoder<'u, 'a> {
    u: &'u Unrolling<'a>,
    arena: &'u NnfArena,
    /// Positions `0..=last`.
    last: usize,
    /// `Some(l)`: lasso back to position `l`; `None`: no loop.
    loop_to: Option<usize>,
    /// LTLf: position `last` is the final position of a finite run.
    finite: bool,
    memo: HashMap<(u32, usize), Bool>,
}

impl Encoder<'_, '_> {
    fn lit(&self, bit: u32, i: usize) -> Bool {
        if self.finite && i == self.last {
            self.u.final_atom(bit, i)
        } else {
            self.u.atom(bit, i)
        }
    }

    fn enc(&mut self, f: u32, i: usize) -> Bool {
        if let Some(b) = self.memo.get(&(f, i)) {
            return b.clone();
        }
        let k = self.last;
        let b = match self.arena.get(f) {
            Nnf::True => Bool::from_bool(true),
            Nnf::False => Bool::from_bool(false),
            Nnf::Lit(a, pos) => {
                let x = self.lit(a, i);
                if pos {
                    x
                } else {
                    x.not()
                }
            }
            Nnf::And(l, r) => Bool::and(&[self.enc(l, i), self.enc(r, i)]),
            Nnf::Or(l, r) => Bool::or(&[self.enc(l, i), self.enc(r, i)]),
            Nnf::Next(c) | Nnf::WeakNext(c) => {
                let weak = matches!(self.arena.get(f), Nnf::WeakNext(_));
                match (i < k, self.loop_to) {
                    (true, _) => self.enc(c, i + 1),
                    (false, Some(l)) => self.enc(c, l),
                    (false, None) => Bool::from_bool(weak && self.finite),
                }
            }
            Nnf::Until(l, r) => {
                let mut alts = Vec::new();
                for j in i..=k {
                    let mut conj: Vec<Bool> = (i..j).map(|n| self.enc(l, n)).collect();
                    conj.push(self.enc(r, j));
                    alts.push(Bool::and(&conj));
                }
                if let Some(lp) = self.loop_to {
                    for j in lp..i {
                        let mut conj: Vec<Bool> = (i..=k).map(|n| self.enc(l, n)).collect();
                        conj.extend((lp..j).map(|n| self.enc(l, n)));
                        conj.push(self.enc(r, j));
                        alts.push(Bool::and(&conj));
                    }
                }
                Bool::or(&alts)
            }
            Nnf::Release(l, r) => {
                let mut alts = Vec::new();
                for j in i..=k {
                    let mut conj: Vec<Bool> = (i..=j).map(|n| self.enc(r, n)).collect();
                    conj.push(self.enc(l, j));
                    alts.push(Bool::and(&conj));
                }
                match self.loop_to {
                    Some(lp) => {
                        // r forever around the loop
                        let all: Vec<Bool> = (i.min(lp)..=k).map(|n| self.enc(r, n)).collect();
                        alts.push(Bool::and(&all));
                        for j in lp..i {
                            let mut conj: Vec<Bool> = (i..=k).map(|n| self.enc(r, n)).collect();
                            conj.extend((lp..=j).map(|n| self.enc(r, n)));
                            conj.push(self.enc(l, j));
                            alts.push(Bool::and(&conj));
                        }
                    }
                    None if self.finite => {
                        let all: Vec<Bool> = (i..=k).map(|n| self.enc(r, n)).collect();
                        alts.push(Bool::and(&all));
                    }
                    None => {}
                }
                Bool::or(&alts)
            }
        };
        self.memo.insert((f, i), b.clone());
        b
    }
}

/// Searches for an LTL counterexample of at most `bound` steps (lasso or bad prefix).
pub fn bmc_ltl(sys: &TransitionSystem, formula: &ParsedFormula, bound: usize) -> Result<BmcOutcome, SpecError> {
    let lab = Labeller::new(sys, formula)?;
    let mut arena = NnfArena::default();
    let bit_of = |a: &Atom| lab.bit_of(a).expect("resolved");
    let root = arena.build(&formula.formula, true, false, &bit_of);
    let inf = sys.infinite_run_states();
    let mut u = Unrolling::new(sys, &lab);
    for k in 1..=bound.max(1) {
        // Positions 0..k-1 are steps e_0..e_{k-1}; states s_0..s_k.
        u.extend();
        let last = k - 1;
        let mut cases = Vec::new();
        let mut loops = Vec::new();
        for l in 0..k {
            let closes = u.states[k].eq(&u.states[l]);
            let mut enc = Encoder { u: &u, arena: &arena, last, loop_to: Some(l), finite: false, memo: HashMap::new() };
            let body = enc.enc(root, 0);
            cases.push((Some(l), Bool::and(&[closes.clone(), body])));
            loops.push(closes);
        }
        let mut enc = Encoder { u: &u, arena: &arena, last, loop_to: None, finite: false, memo: HashMap::new() };
        let prefix = Bool::and(&[enc.enc(root, 0), u.state_in(k, &inf)]);
        cases.push((None, prefix));
        // Try the loop-free prefix last: lassos are easier to read.
        for (loop_to, case) in &cases {
            u.solver.push();
            u.solver.assert(case);
            let r = u.solver.check();
            if r == SatResult::Sat {
                let run = u.run(k, *loop_to);
                u.solver.pop(1);
                return Ok(BmcOutcome { counterexample: Some(run), bound });
            }
            u.solver.pop(1);
        }
    }
    Ok(BmcOutcome { counterexample: None, bound })
}

/// Searches for a finite run of at most `bound` steps violating an LTLf formula (runs selected
/// by `end` as in [`crate::check::ltlf::check_ltlf`]). Exact up to the bound.
pub fn bmc_ltlf(
    sys: &TransitionSystem,
    formula: &ParsedFormula,
    end: &RunEnd,
    bound: usize,
) -> Result<BmcOutcome, SpecError> {
    let lab = Labeller::new(sys, formula)?;
    let mut arena = NnfArena::default();
    let bit_of = |a: &Atom| lab.bit_of(a).expect("resolved");
    let root = arena.build(&formula.formula, true, true, &bit_of);
    let may_end: Vec<bool> = match end {
        RunEnd::Any => vec![true; sys.num_states()],
        RunEnd::Deadlock => sys.state_ids().map(|q| sys.steps(q).is_empty()).collect(),
        RunEnd::Prop(p) => sys.state_ids().map(|q| sys.props_of(q).any(|x| x == p)).collect(),
    };
    let mut u = Unrolling::new(sys, &lab);
    for n in 0..=bound {
        if n > 0 {
            u.extend();
        }
        let mut enc = Encoder { u: &u, arena: &arena, last: n, loop_to: None, finite: true, memo: HashMap::new() };
        let violated = Bool::and(&[enc.enc(root, 0), u.state_in(n, &may_end)]);
        u.solver.push();
        u.solver.assert(&violated);
        if u.solver.check() == SatResult::Sat {
            let run = u.run(n, None);
            u.solver.pop(1);
            return Ok(BmcOutcome { counterexample: Some(run), bound });
        }
        u.solver.pop(1);
    }
    Ok(BmcOutcome { counterexample: None, bound })
}
