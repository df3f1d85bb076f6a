//! Deterministic finite automata.

use std::collections::HashMap;

use super::alphabet::{Alphabet, Symbol, SymbolIdx};
use super::error::{ModelError, ModelErrorKind, RunError};
use super::ids::{MachineKind, StateId};
use super::machine::{DetMachine, Table};

/// A deterministic, possibly partial finite automaton.
///
/// As a [`DetMachine`] its output alphabet is `[false, true]` (rejecting, accepting). A word
/// that hits a missing transition is rejected by [`Dfa::accepts`].
///
/// # Example
/// ```
/// use enap::automata::DfaBuilder;
/// let mut b = DfaBuilder::new();
/// b.set_accepting("even", true);
/// b.add_transition("even", 'a', "odd").unwrap();
/// b.add_transition("odd", 'a', "even").unwrap();
/// let d = b.build("even").unwrap();
/// assert!(d.accepts(&['a', 'a']).unwrap());
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Dfa<I: Symbol = String> {
    inputs: Alphabet<I>,
    outputs: Alphabet<bool>,
    initial: StateId,
    table: Table,
    accepting: Vec<bool>,
    names: Vec<String>,
}

impl<I: Symbol> Dfa<I> {
    /// Builds an automaton from dense tables: `accepting[s]`, `transitions[s * k + i]`.
    /// `names` may be empty (states are then named `s0, s1, ...`).
    pub fn from_parts(
        inputs: Alphabet<I>,
        initial: StateId,
        accepting: Vec<bool>,
        transitions: Vec<Option<StateId>>,
        names: Vec<String>,
    ) -> Result<Self, ModelError> {
        let (table, names) = Table::checked(&inputs, accepting.len(), initial, &transitions, names)?;
        Ok(Self { inputs, outputs: Alphabet::new([false, true]), initial, table, accepting, names })
    }

    /// Whether `state` accepts.
    #[inline]
    pub fn is_accepting(&self, state: StateId) -> bool {
        self.accepting[state.index()]
    }

    /// Whether the automaton accepts `word` (a missing transition rejects).
    pub fn accepts(&self, word: &[I]) -> Result<bool, RunError> {
        let mut s = self.initial;
        for (pos, sym) in word.iter().enumerate() {
            let i = self
                .inputs
                .index_of(sym)
                .ok_or_else(|| RunError::UnknownSymbol { position: pos, symbol: format!("{sym:?}") })?;
            match self.table.get(s, i) {
                Some(t) => s = t,
                None => return Ok(false),
            }
        }
        Ok(self.accepting[s.index()])
    }

    /// Renames the states (`names.len()` must equal the number of states).
    pub fn with_names(mut self, names: Vec<String>) -> Self {
        assert_eq!(names.len(), self.names.len(), "one name per state");
        self.names = names;
        self
    }

    /// State names, by index.
    pub fn names(&self) -> &[String] {
        &self.names
    }
}

impl<I: Symbol> DetMachine for Dfa<I> {
    type Input = I;
    type Output = bool;
    fn kind(&self) -> MachineKind {
        MachineKind::Dfa
    }
    fn inputs(&self) -> &Alphabet<I> {
        &self.inputs
    }
    fn outputs(&self) -> &Alphabet<bool> {
        &self.outputs
    }
    fn num_states(&self) -> usize {
        self.names.len()
    }
    fn initial(&self) -> StateId {
        self.initial
    }
    #[inline]
    fn successor(&self, state: StateId, input: SymbolIdx) -> Option<StateId> {
        self.table.get(state, input)
    }
    #[inline]
    fn state_output(&self, state: StateId) -> Option<SymbolIdx> {
        Some(SymbolIdx(self.accepting[state.index()] as u32))
    }
    fn transition_output(&self, _state: StateId, _input: SymbolIdx) -> Option<SymbolIdx> {
        None
    }
    fn state_name(&self, state: StateId) -> &str {
        &self.names[state.index()]
    }
}

/// Builds a [`Dfa`] by state name and symbol.
#[derive(Clone, Debug)]
pub struct DfaBuilder<I: Symbol = String> {
    inputs: Alphabet<I>,
    state_index: HashMap<String, StateId>,
    names: Vec<String>,
    accepting: Vec<bool>,
    edges: HashMap<(StateId, SymbolIdx), StateId>,
}

impl<I: Symbol> Default for DfaBuilder<I> {
    fn default() -> Self {
        Self::with_alphabet(Alphabet::default())
    }
}

impl<I: Symbol> DfaBuilder<I> {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// A builder whose input alphabet starts as given (new symbols are still appended).
    pub fn with_alphabet(inputs: Alphabet<I>) -> Self {
        Self { inputs, state_index: HashMap::new(), names: Vec::new(), accepting: Vec::new(), edges: HashMap::new() }
    }

    /// The state called `name`, added (rejecting) if new.
    pub fn add_state(&mut self, name: &str) -> StateId {
        if let Some(&s) = self.state_index.get(name) {
            return s;
        }
        let s = StateId(self.names.len() as u32);
        self.state_index.insert(name.to_string(), s);
        self.names.push(name.to_string());
        self.accepting.push(false);
        s
    }

    /// Marks state `name` accepting or not (adding it if new).
    pub fn set_accepting(&mut self, name: &str, accepting: bool) -> StateId {
        let s = self.add_state(name);
        self.accepting[s.index()] = accepting;
        s
    }

    /// Adds `from --input--> to`; a second, different edge for `(from, input)` is an error.
    pub fn add_transition(&mut self, from: &str, input: impl Into<I>, to: &str) -> Result<(), ModelError> {
        let f = self.add_state(from);
        let t = self.add_state(to);
        let input = input.into();
        let i = self.inputs.insert(input.clone());
        match self.edges.insert((f, i), t) {
            Some(prev) if prev != t => Err(ModelError::new(ModelErrorKind::NonDeterministic {
                state: from.to_string(),
                input: format!("{input:?}"),
            })),
            _ => Ok(()),
        }
    }

    /// Finishes the automaton with `initial` as start state.
    pub fn build(self, initial: &str) -> Result<Dfa<I>, ModelError> {
        let init = *self.state_index.get(initial).ok_or_else(|| ModelError::new(ModelErrorKind::NoInitial))?;
        let (n, k) = (self.names.len(), self.inputs.len());
        let mut tr = vec![None; n * k];
        for ((s, i), t) in self.edges {
            tr[s.index() * k + i.index()] = Some(t);
        }
        Dfa::from_parts(self.inputs, init, self.accepting, tr, self.names)
    }
}
