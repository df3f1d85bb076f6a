//! The one trait that deterministic machines share, so algorithms are written once.
//!
//! [`DetMachine`] exposes a DFA, Mealy or Moore machine as dense tables: successor by
//! (state, input index), an optional output per state (DFA: accept/reject, Moore: the state's
//! output) and an optional output per transition (Mealy). Minimisation, equivalence, covers
//! and characterization sets in [`crate::automata::ops`] are free functions over this trait,
//! in the manner of petgraph's algorithms.

use super::alphabet::{Alphabet, Symbol, SymbolIdx};
use super::error::{ModelError, ModelErrorKind};
use super::ids::{MachineKind, StateId};

/// A deterministic (possibly partial) machine over dense state and symbol indices.
///
/// The step semantics: from state `s` on input `i` the machine moves to
/// `successor(s, i)`; a Mealy machine emits `transition_output(s, i)`, a Moore machine or DFA
/// "emits" the `state_output` of the state it enters (and of the initial state for ε).
pub trait DetMachine {
    /// Input symbol type.
    type Input: Symbol;
    /// Output symbol type (`bool` for a DFA: accepting or not).
    type Output: Symbol;

    /// Which kind of machine this is.
    fn kind(&self) -> MachineKind;
    /// The input alphabet.
    fn inputs(&self) -> &Alphabet<Self::Input>;
    /// The output alphabet (`[false, true]` for a DFA).
    fn outputs(&self) -> &Alphabet<Self::Output>;
    /// Number of states.
    fn num_states(&self) -> usize;
    /// The initial state.
    fn initial(&self) -> StateId;
    /// The successor of `state` on `input`, `None` when undefined.
    fn successor(&self, state: StateId, input: SymbolIdx) -> Option<StateId>;
    /// The output attached to `state` (DFA and Moore), `None` for Mealy machines.
    fn state_output(&self, state: StateId) -> Option<SymbolIdx>;
    /// The output of the transition (Mealy), `None` for DFA/Moore or when undefined.
    fn transition_output(&self, state: StateId, input: SymbolIdx) -> Option<SymbolIdx>;
    /// The state's name (from the file it was read from, or `s<i>`).
    fn state_name(&self, state: StateId) -> &str;

    /// The states `0..num_states()`.
    fn states(&self) -> std::iter::Map<std::ops::Range<u32>, fn(u32) -> StateId> {
        (0..self.num_states() as u32).map(StateId as fn(u32) -> StateId)
    }

    /// The output observed when `input` is taken in `state`: the transition output for a Mealy
    /// machine, the entered state's output for DFA/Moore. `None` when undefined.
    fn step_output(&self, state: StateId, input: SymbolIdx) -> Option<SymbolIdx> {
        match self.kind() {
            MachineKind::Mealy => self.transition_output(state, input),
            _ => self.successor(state, input).and_then(|t| self.state_output(t)),
        }
    }

    /// The state reached by `word` (indices) from `from`, `None` if a transition is missing.
    fn walk(&self, from: StateId, word: &[SymbolIdx]) -> Option<StateId> {
        let mut s = from;
        for &i in word {
            s = self.successor(s, i)?;
        }
        Some(s)
    }

    /// Whether every state has a transition on every input.
    fn is_complete(&self) -> bool {
        self.states().all(|s| self.inputs().indices().all(|i| self.successor(s, i).is_some()))
    }

    /// Number of defined transitions.
    fn num_transitions(&self) -> usize {
        self.states().map(|s| self.inputs().indices().filter(|&i| self.successor(s, i).is_some()).count()).sum()
    }
}

/// Transition table shared by [`Dfa`](super::Dfa), [`Mealy`](super::Mealy) and
/// [`Moore`](super::Moore): `succ[s * k + i]`, `u32::MAX` for undefined.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Table {
    pub(crate) k: usize,
    pub(crate) succ: Vec<u32>,
}

pub(crate) const NONE: u32 = u32::MAX;

impl Table {
    pub(crate) fn new(n: usize, k: usize) -> Self {
        Self { k, succ: vec![NONE; n * k] }
    }

    /// The table of a machine with `n` states from `successors[s * k + i]` (`k` inputs), after
    /// checking what the parts of every machine must satisfy: an entry per (state, input), a
    /// name per state (`s0, s1, ...` when `names` is empty), an initial state among the states,
    /// and successors that exist. Returns the table and the names.
    pub(crate) fn checked<I: Symbol>(
        inputs: &Alphabet<I>,
        n: usize,
        initial: StateId,
        successors: &[Option<StateId>],
        names: Vec<String>,
    ) -> Result<(Self, Vec<String>), ModelError> {
        let k = inputs.len();
        if successors.len() != n * k {
            return Err(ModelError::new(ModelErrorKind::SizeMismatch {
                expected: n * k,
                found: successors.len(),
                what: "transition table",
            }));
        }
        let names = if names.is_empty() { default_names(n) } else { names };
        if names.len() != n {
            return Err(ModelError::new(ModelErrorKind::SizeMismatch {
                expected: n,
                found: names.len(),
                what: "state names",
            }));
        }
        if initial.index() >= n {
            return Err(ModelError::new(ModelErrorKind::NoInitial));
        }
        let mut table = Self::new(n, k);
        for (idx, t) in successors.iter().enumerate() {
            if let Some(to) = t {
                if to.index() >= n {
                    return Err(ModelError::new(ModelErrorKind::DanglingState {
                        from: names[idx / k].clone(),
                        input: format!("{:?}", inputs.symbol(SymbolIdx((idx % k) as u32))),
                        to: to.0,
                    }));
                }
                table.succ[idx] = to.0;
            }
        }
        Ok((table, names))
    }
    #[inline]
    pub(crate) fn get(&self, s: StateId, i: SymbolIdx) -> Option<StateId> {
        let t = self.succ[s.index() * self.k + i.index()];
        (t != NONE).then_some(StateId(t))
    }
    #[inline]
    #[allow(dead_code)] // kept for readers that fill tables in place
    pub(crate) fn set(&mut self, s: StateId, i: SymbolIdx, t: Option<StateId>) {
        self.succ[s.index() * self.k + i.index()] = t.map_or(NONE, |t| t.0);
    }
}

/// Default state names `s0, s1, ...`.
pub(crate) fn default_names(n: usize) -> Vec<String> {
    (0..n).map(|i| format!("s{i}")).collect()
}
