//! Deterministic Moore machines: outputs on states.

use std::collections::HashMap;

use super::alphabet::{Alphabet, Symbol, SymbolIdx};
use super::error::{ModelError, ModelErrorKind, RunError};
use super::ids::{MachineKind, StateId};
use super::machine::{DetMachine, Table};

/// A deterministic, possibly partial Moore machine.
///
/// Running a word of length n gives n + 1 outputs: the initial state's, then one per step.
///
/// # Example
/// ```
/// use enap::automata::MooreBuilder;
/// let mut b = MooreBuilder::<&str, &str>::new();
/// b.set_output("s0", "even");
/// b.set_output("s1", "odd");
/// b.add_transition("s0", "a", "s1").unwrap();
/// b.add_transition("s1", "a", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// assert_eq!(m.run(&["a", "a"]).unwrap(), vec!["even", "odd", "even"]);
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Moore<I: Symbol = String, O: Symbol = String> {
    inputs: Alphabet<I>,
    outputs: Alphabet<O>,
    initial: StateId,
    table: Table,
    state_out: Vec<SymbolIdx>,
    names: Vec<String>,
}

impl<I: Symbol, O: Symbol> Moore<I, O> {
    /// Builds a machine from dense tables: `state_outputs[s]`, `transitions[s * k + i]`.
    /// `names` may be empty (states are then named `s0, s1, ...`).
    pub fn from_parts(
        inputs: Alphabet<I>,
        outputs: Alphabet<O>,
        initial: StateId,
        state_outputs: Vec<SymbolIdx>,
        transitions: Vec<Option<StateId>>,
        names: Vec<String>,
    ) -> Result<Self, ModelError> {
        let (table, names) = Table::checked(&inputs, state_outputs.len(), initial, &transitions, names)?;
        if let Some(o) = state_outputs.iter().find(|o| o.index() >= outputs.len()) {
            return Err(ModelError::new(ModelErrorKind::UnknownSymbol { alphabet: "output", index: o.0 }));
        }
        Ok(Self { inputs, outputs, initial, table, state_out: state_outputs, names })
    }

    /// The output of `state`.
    #[inline]
    pub fn output_of(&self, state: StateId) -> SymbolIdx {
        self.state_out[state.index()]
    }

    /// Runs `word`: the initial output followed by one output per input.
    pub fn run(&self, word: &[I]) -> Result<Vec<O>, RunError> {
        let mut s = self.initial;
        let mut res = Vec::with_capacity(word.len() + 1);
        res.push(self.outputs.symbol(self.output_of(s)).clone());
        for (pos, sym) in word.iter().enumerate() {
            let i = self
                .inputs
                .index_of(sym)
                .ok_or_else(|| RunError::UnknownSymbol { position: pos, symbol: format!("{sym:?}") })?;
            s = self.table.get(s, i).ok_or_else(|| RunError::Undefined {
                position: pos,
                state: self.names[s.index()].clone(),
                symbol: format!("{sym:?}"),
            })?;
            res.push(self.outputs.symbol(self.output_of(s)).clone());
        }
        Ok(res)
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

impl<I: Symbol, O: Symbol> DetMachine for Moore<I, O> {
    type Input = I;
    type Output = O;
    fn kind(&self) -> MachineKind {
        MachineKind::Moore
    }
    fn inputs(&self) -> &Alphabet<I> {
        &self.inputs
    }
    fn outputs(&self) -> &Alphabet<O> {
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
        Some(self.state_out[state.index()])
    }
    fn transition_output(&self, _state: StateId, _input: SymbolIdx) -> Option<SymbolIdx> {
        None
    }
    fn state_name(&self, state: StateId) -> &str {
        &self.names[state.index()]
    }
}

/// Builds a [`Moore`] machine by state name and symbol.
#[derive(Clone, Debug)]
pub struct MooreBuilder<I: Symbol = String, O: Symbol = String> {
    inputs: Alphabet<I>,
    outputs: Alphabet<O>,
    state_index: HashMap<String, StateId>,
    names: Vec<String>,
    state_out: Vec<Option<SymbolIdx>>,
    edges: HashMap<(StateId, SymbolIdx), StateId>,
}

impl<I: Symbol, O: Symbol> Default for MooreBuilder<I, O> {
    fn default() -> Self {
        Self::with_alphabets(Alphabet::default(), Alphabet::default())
    }
}

impl<I: Symbol, O: Symbol> MooreBuilder<I, O> {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// A builder whose alphabets start as given (new symbols are still appended).
    pub fn with_alphabets(inputs: Alphabet<I>, outputs: Alphabet<O>) -> Self {
        Self {
            inputs,
            outputs,
            state_index: HashMap::new(),
            names: Vec::new(),
            state_out: Vec::new(),
            edges: HashMap::new(),
        }
    }

    /// The state called `name`, added if new.
    pub fn add_state(&mut self, name: &str) -> StateId {
        if let Some(&s) = self.state_index.get(name) {
            return s;
        }
        let s = StateId(self.names.len() as u32);
        self.state_index.insert(name.to_string(), s);
        self.names.push(name.to_string());
        self.state_out.push(None);
        s
    }

    /// Sets the output of state `name` (adding the state if new).
    pub fn set_output(&mut self, name: &str, output: impl Into<O>) -> StateId {
        let s = self.add_state(name);
        let o = self.outputs.insert(output.into());
        self.state_out[s.index()] = Some(o);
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

    /// Finishes the machine. Every state must have an output.
    pub fn build(self, initial: &str) -> Result<Moore<I, O>, ModelError> {
        let init = *self.state_index.get(initial).ok_or_else(|| ModelError::new(ModelErrorKind::NoInitial))?;
        let mut outs = Vec::with_capacity(self.names.len());
        for (s, o) in self.state_out.iter().enumerate() {
            outs.push(o.ok_or_else(|| ModelError::other(format!("state {} has no output", self.names[s])))?);
        }
        let (n, k) = (self.names.len(), self.inputs.len());
        let mut tr = vec![None; n * k];
        for ((s, i), t) in self.edges {
            tr[s.index() * k + i.index()] = Some(t);
        }
        Moore::from_parts(self.inputs, self.outputs, init, outs, tr, self.names)
    }
}
