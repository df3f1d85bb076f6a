//! The support graph that temporal checking runs on, built from any model.
//!
//! A [`TransitionSystem`] lists, per state, the steps a run can take: input, output and next
//! state (for a PMM: every branch with positive probability). Positions follow the book's *Specifications* chapter
//! ("Positions and atomic propositions"): position *i* of a run holds the propositions of the state q_i the
//! step starts in, `in = σ_i` and `out = γ_i`. A Moore machine's output is a proposition of
//! the state (`out = x` holds where λ(q_i) = x); a DFA's accepting states carry `accepting`.
//! A state where no input is enabled has no steps: runs end there.
//!
//! [`Labeller`] resolves a formula's atoms against the system (unknown inputs, outputs and
//! propositions are errors) and gives each step its *letter*: the bit set of atoms true at that
//! position.

use std::collections::BTreeSet;
use std::fmt::Display;

use crate::automata::AnyModel;
use crate::automata::{DetMachine, MachineKind, Pmm, StateId, Symbol, SymbolIdx};

use super::spec::{Atom, ParsedFormula, SpecError};

/// One step a state can take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Input index.
    pub input: SymbolIdx,
    /// Output index (`None` for a DFA or Moore machine, or a PMM with continuous outputs).
    pub output: Option<SymbolIdx>,
    /// Next state.
    pub to: StateId,
    /// Probability (1 for deterministic machines).
    pub prob: f64,
    /// Index of the branch in the PMM distribution of (state, input); 0 otherwise.
    pub branch: u32,
}

/// A model's support graph with the names needed to resolve atoms and print runs.
#[derive(Clone, Debug)]
pub struct TransitionSystem {
    kind: MachineKind,
    initial: StateId,
    state_names: Vec<String>,
    inputs: Vec<String>,
    outputs: Vec<String>,
    /// All proposition names, sorted.
    props: Vec<String>,
    /// Per state, indices into `props`.
    state_props: Vec<Vec<u32>>,
    /// Moore: output index of each state.
    state_output: Option<Vec<Option<SymbolIdx>>>,
    offsets: Vec<usize>,
    steps: Vec<Step>,
}

impl TransitionSystem {
    /// The support graph of a deterministic machine. For a DFA, accepting states carry the
    /// proposition `accepting`; for a Moore machine, each state's output is its `out`.
    pub fn from_det<M: DetMachine>(m: &M) -> Self
    where
        M::Input: Display,
        M::Output: Display,
    {
        let n = m.num_states();
        let kind = m.kind();
        let mut offsets = Vec::with_capacity(n + 1);
        let mut steps = Vec::with_capacity(m.num_transitions());
        offsets.push(0);
        for s in m.states() {
            for i in m.inputs().indices() {
                if let Some(t) = m.successor(s, i) {
                    let output = match kind {
                        MachineKind::Mealy => m.transition_output(s, i),
                        _ => None,
                    };
                    steps.push(Step { input: i, output, to: t, prob: 1.0, branch: 0 });
                }
            }
            offsets.push(steps.len());
        }
        let (props, state_props, state_output) = match kind {
            MachineKind::Dfa => {
                let accepting = m.outputs().index_of_display("true");
                let sp =
                    m.states()
                        .map(|s| {
                            if m.state_output(s).is_some() && m.state_output(s) == accepting {
                                vec![0]
                            } else {
                                vec![]
                            }
                        })
                        .collect();
                (vec!["accepting".to_string()], sp, None)
            }
            MachineKind::Moore => {
                let so = m.states().map(|s| m.state_output(s)).collect();
                (Vec::new(), vec![Vec::new(); n], Some(so))
            }
            _ => (Vec::new(), vec![Vec::new(); n], None),
        };
        let outputs = if kind == MachineKind::Dfa { Vec::new() } else { names_of(m.outputs().symbols()) };
        TransitionSystem {
            kind,
            initial: m.initial(),
            state_names: m.states().map(|s| m.state_name(s).to_string()).collect(),
            inputs: names_of(m.inputs().symbols()),
            outputs,
            props,
            state_props,
            state_output,
            offsets,
            steps,
        }
    }

    /// The support graph of a PMM: one step per branch (probabilities are kept for display).
    pub fn from_pmm<I: Symbol + Display, O: Symbol + Display>(m: &Pmm<I, O>) -> Self {
        let n = m.num_states();
        let mut offsets = Vec::with_capacity(n + 1);
        let mut steps = Vec::with_capacity(m.num_branches());
        offsets.push(0);
        for s in m.state_ids() {
            for i in m.inputs().indices() {
                for (b, br) in m.distribution(s, i).iter().enumerate() {
                    steps.push(Step { input: i, output: br.output, to: br.to, prob: br.prob, branch: b as u32 });
                }
            }
            offsets.push(steps.len());
        }
        let all: BTreeSet<&str> = m.states().iter().flat_map(|s| s.props.iter().map(String::as_str)).collect();
        let props: Vec<String> = all.into_iter().map(str::to_string).collect();
        let state_props = m
            .states()
            .iter()
            .map(|st| {
                let mut v: Vec<u32> =
                    st.props.iter().map(|p| props.binary_search(p).expect("collected above") as u32).collect();
                v.sort_unstable();
                v.dedup();
                v
            })
            .collect();
        TransitionSystem {
            kind: MachineKind::Pmm,
            initial: m.initial(),
            state_names: m.states().iter().map(|s| s.label.clone()).collect(),
            inputs: names_of(m.inputs().symbols()),
            outputs: names_of(m.outputs().symbols()),
            props,
            state_props,
            state_output: None,
            offsets,
            steps,
        }
    }

    /// The support graph of any model read from a file.
    pub fn from_model(model: &AnyModel) -> Self {
        match model {
            AnyModel::Dfa(m) => Self::from_det(m),
            AnyModel::Mealy(m) => Self::from_det(m),
            AnyModel::Moore(m) => Self::from_det(m),
            AnyModel::Pmm(m) => Self::from_pmm(m),
        }
    }

    /// The kind of model this came from.
    pub fn kind(&self) -> MachineKind {
        self.kind
    }
    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.state_names.len()
    }
    /// Number of steps (transitions, or PMM branches).
    pub fn num_steps(&self) -> usize {
        self.steps.len()
    }
    /// The initial state.
    pub fn initial(&self) -> StateId {
        self.initial
    }
    /// The steps leaving `state`.
    #[inline]
    pub fn steps(&self, state: StateId) -> &[Step] {
        &self.steps[self.step_range(state)]
    }
    /// The index range of the steps leaving `state` (step ids are global indices).
    #[inline]
    pub fn step_range(&self, state: StateId) -> std::ops::Range<usize> {
        self.offsets[state.index()]..self.offsets[state.index() + 1]
    }
    /// The step with global index `id`.
    #[inline]
    pub fn step(&self, id: usize) -> &Step {
        &self.steps[id]
    }
    /// A state's name.
    pub fn state_name(&self, state: StateId) -> &str {
        &self.state_names[state.index()]
    }
    /// The states, in index order.
    pub fn state_ids(&self) -> impl ExactSizeIterator<Item = StateId> + use<> {
        (0..self.state_names.len() as u32).map(StateId)
    }
    /// An input's name.
    pub fn input_name(&self, input: SymbolIdx) -> &str {
        &self.inputs[input.index()]
    }
    /// An output's name.
    pub fn output_name(&self, output: SymbolIdx) -> &str {
        &self.outputs[output.index()]
    }
    /// Input names, by index.
    pub fn input_names(&self) -> &[String] {
        &self.inputs
    }
    /// Output names, by index.
    pub fn output_names(&self) -> &[String] {
        &self.outputs
    }
    /// Proposition names, sorted.
    pub fn prop_names(&self) -> &[String] {
        &self.props
    }
    /// The propositions of `state`.
    pub fn props_of(&self, state: StateId) -> impl Iterator<Item = &str> {
        self.state_props[state.index()].iter().map(|&p| self.props[p as usize].as_str())
    }
    /// Moore: the state's output.
    pub fn state_output(&self, state: StateId) -> Option<&str> {
        self.state_output.as_ref().and_then(|so| so[state.index()]).map(|o| self.output_name(o))
    }
    /// Per state, whether an infinite run starts there: states without steps are removed
    /// until none is left, and what remains can run forever.
    pub fn infinite_run_states(&self) -> Vec<bool> {
        let n = self.num_states();
        let mut out_deg: Vec<usize> = self.state_ids().map(|q| self.steps(q).len()).collect();
        let mut preds: Vec<Vec<StateId>> = vec![Vec::new(); n];
        for q in self.state_ids() {
            for st in self.steps(q) {
                preds[st.to.index()].push(q);
            }
        }
        let mut alive = vec![true; n];
        let mut dead: Vec<StateId> = self.state_ids().filter(|q| out_deg[q.index()] == 0).collect();
        while let Some(q) = dead.pop() {
            if !std::mem::replace(&mut alive[q.index()], false) {
                continue;
            }
            for &p in &preds[q.index()] {
                out_deg[p.index()] -= 1;
                if out_deg[p.index()] == 0 {
                    dead.push(p);
                }
            }
        }
        alive
    }
    /// What a step outputs: its own output (Mealy, PMM) or, for a Moore machine, the output of
    /// the state it enters.
    pub fn step_output(&self, step: &Step) -> Option<&str> {
        step.output.map(|o| self.output_name(o)).or_else(|| self.state_output(step.to))
    }
    /// Looks up an input by name.
    pub fn input_index(&self, name: &str) -> Option<SymbolIdx> {
        self.inputs.iter().position(|x| x == name).map(|i| SymbolIdx(i as u32))
    }
    /// Looks up an output by name.
    pub fn output_index(&self, name: &str) -> Option<SymbolIdx> {
        self.outputs.iter().position(|x| x == name).map(|i| SymbolIdx(i as u32))
    }
}

fn names_of<S: Display>(symbols: &[S]) -> Vec<String> {
    symbols.iter().map(ToString::to_string).collect()
}

trait IndexOfDisplay {
    fn index_of_display(&self, name: &str) -> Option<SymbolIdx>;
}

impl<S: Symbol + Display> IndexOfDisplay for crate::automata::Alphabet<S> {
    fn index_of_display(&self, name: &str) -> Option<SymbolIdx> {
        self.iter().find(|(_, s)| s.to_string() == name).map(|(i, _)| i)
    }
}

/// The most atoms one formula may use (letters are `u64` bit sets).
pub const MAX_ATOMS: usize = 64;

/// A formula's atoms resolved against a [`TransitionSystem`]: computes the letter (bit set of
/// true atoms) of every position.
#[derive(Clone, Debug)]
pub struct Labeller {
    atoms: Vec<Atom>,
    state_mask: Vec<u64>,
    input_mask: Vec<u64>,
    output_mask: Vec<u64>,
}

impl Labeller {
    /// Resolves `formula`'s atoms; an atom the system does not know is an error pointing at its
    /// first occurrence.
    pub fn new(system: &TransitionSystem, formula: &ParsedFormula) -> Result<Self, SpecError> {
        Self::with_extra(system, formula, &BTreeSet::new())
    }

    /// Like [`Labeller::new`], but the atoms in `extra` are accepted even when the system does
    /// not know them; they hold nowhere (trace monitoring sets propositions per step, and a
    /// hypothesis may not have met every output of the system yet).
    pub fn with_extra(
        system: &TransitionSystem,
        formula: &ParsedFormula,
        extra: &BTreeSet<Atom>,
    ) -> Result<Self, SpecError> {
        let atoms = formula.formula.atoms();
        if atoms.len() > MAX_ATOMS {
            return Err(formula.error_at(
                super::spec::Span { start: 0, end: formula.text.len() },
                format!("the formula uses {} atomic propositions; at most {MAX_ATOMS} are supported", atoms.len()),
            ));
        }
        let mut l = Labeller {
            atoms: atoms.clone(),
            state_mask: vec![0; system.num_states()],
            input_mask: vec![0; system.inputs.len()],
            output_mask: vec![0; system.outputs.len()],
        };
        for (bit, atom) in atoms.iter().enumerate() {
            let mask = 1u64 << bit;
            let fail = |what: String| {
                let span = formula.atoms.iter().find(|(a, _)| a == atom).map(|(_, s)| *s).expect("atom occurs");
                formula.error_at(span, what)
            };
            match atom {
                Atom::Input(x) => {
                    let i = system.input_index(x).ok_or_else(|| {
                        fail(format!("unknown input `{x}`; the model's inputs are {}", list(&system.inputs)))
                    })?;
                    l.input_mask[i.index()] |= mask;
                }
                Atom::Output(x) => {
                    if system.kind == MachineKind::Dfa {
                        return Err(fail("a DFA has no outputs; use the proposition `accepting`".into()));
                    }
                    let found = system.output_index(x);
                    if found.is_none() && extra.contains(atom) {
                        continue;
                    }
                    let o = found.ok_or_else(|| {
                        fail(format!("unknown output `{x}`; the model's outputs are {}", list(&system.outputs)))
                    })?;
                    match &system.state_output {
                        Some(so) => {
                            for (s, &out) in so.iter().enumerate() {
                                if out == Some(o) {
                                    l.state_mask[s] |= mask;
                                }
                            }
                        }
                        None => l.output_mask[o.index()] |= mask,
                    }
                }
                Atom::State(x) => {
                    let mut found = false;
                    for (s, name) in system.state_names.iter().enumerate() {
                        if name == x {
                            l.state_mask[s] |= mask;
                            found = true;
                        }
                    }
                    if !found {
                        return Err(fail(format!("unknown state `{x}`")));
                    }
                }
                Atom::Prop(p) => {
                    let found = system.props.binary_search(p);
                    if found.is_err() && extra.contains(atom) {
                        continue;
                    }
                    let Ok(pi) = found else {
                        let known = if system.props.is_empty() {
                            format!("this {} has no state propositions", system.kind)
                        } else {
                            format!("the model's propositions are {}", list(&system.props))
                        };
                        return Err(fail(format!(
                            "unknown proposition `{p}`; {known} (use `in = x` or `out = y` for symbols)"
                        )));
                    };
                    for (s, props) in system.state_props.iter().enumerate() {
                        if props.binary_search(&(pi as u32)).is_ok() {
                            l.state_mask[s] |= mask;
                        }
                    }
                }
            }
        }
        Ok(l)
    }

    /// The atoms, in bit order (bit *j* of a letter is atom *j*).
    pub fn atoms(&self) -> &[Atom] {
        &self.atoms
    }

    /// The bit of `atom`, if the formula uses it.
    pub fn bit_of(&self, atom: &Atom) -> Option<u32> {
        self.atoms.iter().position(|a| a == atom).map(|b| b as u32)
    }

    /// The letter of the position where `step` is taken from `from`.
    #[inline]
    pub fn letter(&self, from: StateId, step: &Step) -> u64 {
        let out = step.output.map_or(0, |o| self.output_mask[o.index()]);
        self.state_mask[from.index()] | self.input_mask[step.input.index()] | out
    }

    /// The letter of the last position of a finite run that ends in `state` (its state
    /// propositions only; no `in`/`out` holds there).
    #[inline]
    pub fn final_letter(&self, state: StateId) -> u64 {
        self.state_mask[state.index()]
    }
}

fn list(names: &[String]) -> String {
    const SHOW: usize = 12;
    let mut s: Vec<String> = names.iter().take(SHOW).map(|n| format!("`{n}`")).collect();
    if names.len() > SHOW {
        s.push(format!("… ({} in all)", names.len()));
    }
    if s.is_empty() {
        "none".into()
    } else {
        s.join(", ")
    }
}
