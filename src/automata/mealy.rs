//! Deterministic Mealy machines: outputs on transitions.

use std::collections::HashMap;

use super::alphabet::{Alphabet, Symbol, SymbolIdx};
use super::error::{ModelError, ModelErrorKind, RunError};
use super::ids::{MachineKind, StateId};
use super::machine::{DetMachine, Table, NONE};

/// A deterministic, possibly partial Mealy machine.
///
/// Build one with [`MealyBuilder`] (by symbol and state name) or [`Mealy::from_parts`] (dense
/// tables). Both validate: every target exists, every output index is in range.
///
/// # Example
/// ```
/// use enap::automata::MealyBuilder;
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "y", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// assert_eq!(m.run(&["a", "a", "a"]).unwrap(), vec!["x", "y", "x"]);
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mealy<I: Symbol = String, O: Symbol = String> {
    inputs: Alphabet<I>,
    outputs: Alphabet<O>,
    initial: StateId,
    table: Table,
    /// Output index per (state, input); meaningful only where `table` is defined.
    out: Vec<u32>,
    names: Vec<String>,
}

impl<I: Symbol, O: Symbol> Mealy<I, O> {
    /// Builds a machine from dense tables.
    ///
    /// `transitions[s * inputs.len() + i]` is `Some((target, output))` or `None` (undefined).
    /// `names` may be empty (states are then named `s0, s1, ...`).
    pub fn from_parts(
        inputs: Alphabet<I>,
        outputs: Alphabet<O>,
        initial: StateId,
        transitions: Vec<Option<(StateId, SymbolIdx)>>,
        names: Vec<String>,
    ) -> Result<Self, ModelError> {
        let k = inputs.len();
        let n = transitions.len().checked_div(k).unwrap_or(names.len().max(1));
        let successors: Vec<Option<StateId>> = transitions.iter().map(|t| t.map(|(to, _)| to)).collect();
        let (table, names) = Table::checked(&inputs, n, initial, &successors, names)?;
        if let Some(o) = transitions.iter().flatten().map(|&(_, o)| o).find(|o| o.index() >= outputs.len()) {
            return Err(ModelError::new(ModelErrorKind::UnknownSymbol { alphabet: "output", index: o.0 }));
        }
        let out = transitions.iter().map(|t| t.map_or(0, |(_, o)| o.0)).collect();
        Ok(Self { inputs, outputs, initial, table, out, names })
    }

    /// The transition of `state` on `input`: `(target, output)`.
    #[inline]
    pub fn transition(&self, state: StateId, input: SymbolIdx) -> Option<(StateId, SymbolIdx)> {
        let idx = state.index() * self.table.k + input.index();
        let t = self.table.succ[idx];
        (t != NONE).then(|| (StateId(t), SymbolIdx(self.out[idx])))
    }

    /// Runs `word` from the initial state and returns the output word.
    pub fn run(&self, word: &[I]) -> Result<Vec<O>, RunError> {
        let mut s = self.initial;
        let mut res = Vec::with_capacity(word.len());
        for (pos, sym) in word.iter().enumerate() {
            let i = self
                .inputs
                .index_of(sym)
                .ok_or_else(|| RunError::UnknownSymbol { position: pos, symbol: format!("{sym:?}") })?;
            let (t, o) = self.transition(s, i).ok_or_else(|| RunError::Undefined {
                position: pos,
                state: self.names[s.index()].clone(),
                symbol: format!("{sym:?}"),
            })?;
            res.push(self.outputs.symbol(o).clone());
            s = t;
        }
        Ok(res)
    }

    /// Runs a word of input indices; `None` if a transition is missing.
    pub fn run_indices(&self, word: &[SymbolIdx]) -> Option<Vec<SymbolIdx>> {
        let mut s = self.initial;
        word.iter()
            .map(|&i| {
                let (t, o) = self.transition(s, i)?;
                s = t;
                Some(o)
            })
            .collect()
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

impl<I: Symbol, O: Symbol> DetMachine for Mealy<I, O> {
    type Input = I;
    type Output = O;
    fn kind(&self) -> MachineKind {
        MachineKind::Mealy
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
    fn state_output(&self, _state: StateId) -> Option<SymbolIdx> {
        None
    }
    #[inline]
    fn transition_output(&self, state: StateId, input: SymbolIdx) -> Option<SymbolIdx> {
        self.transition(state, input).map(|(_, o)| o)
    }
    fn state_name(&self, state: StateId) -> &str {
        &self.names[state.index()]
    }
}

/// Builds a [`Mealy`] machine edge by edge, by state name and symbol.
///
/// States are numbered in order of first mention; inputs and outputs likewise, unless the
/// alphabets are fixed up front with [`MealyBuilder::with_alphabets`].
#[derive(Clone, Debug)]
pub struct MealyBuilder<I: Symbol = String, O: Symbol = String> {
    inputs: Alphabet<I>,
    outputs: Alphabet<O>,
    state_index: HashMap<String, StateId>,
    names: Vec<String>,
    edges: HashMap<(StateId, SymbolIdx), (StateId, SymbolIdx)>,
}

impl<I: Symbol, O: Symbol> Default for MealyBuilder<I, O> {
    fn default() -> Self {
        Self::with_alphabets(Alphabet::default(), Alphabet::default())
    }
}

impl<I: Symbol, O: Symbol> MealyBuilder<I, O> {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// A builder whose alphabets start as given (new symbols are still appended).
    pub fn with_alphabets(inputs: Alphabet<I>, outputs: Alphabet<O>) -> Self {
        Self { inputs, outputs, state_index: HashMap::new(), names: Vec::new(), edges: HashMap::new() }
    }

    /// The state called `name`, added if new.
    pub fn add_state(&mut self, name: &str) -> StateId {
        if let Some(&s) = self.state_index.get(name) {
            return s;
        }
        let s = StateId(self.names.len() as u32);
        self.state_index.insert(name.to_string(), s);
        self.names.push(name.to_string());
        s
    }

    /// Adds `from --input/output--> to`. A second, different edge for `(from, input)` is an
    /// error; repeating the same edge is allowed.
    pub fn add_transition(
        &mut self,
        from: &str,
        input: impl Into<I>,
        output: impl Into<O>,
        to: &str,
    ) -> Result<(), ModelError> {
        let f = self.add_state(from);
        let t = self.add_state(to);
        let input = input.into();
        let i = self.inputs.insert(input.clone());
        let o = self.outputs.insert(output.into());
        match self.edges.insert((f, i), (t, o)) {
            Some(prev) if prev != (t, o) => Err(ModelError::new(ModelErrorKind::NonDeterministic {
                state: from.to_string(),
                input: format!("{input:?}"),
            })),
            _ => Ok(()),
        }
    }

    /// Finishes the machine with `initial` as start state.
    pub fn build(mut self, initial: &str) -> Result<Mealy<I, O>, ModelError> {
        let init = *self.state_index.get(initial).ok_or_else(|| ModelError::new(ModelErrorKind::NoInitial))?;
        let _ = &mut self;
        let (n, k) = (self.names.len(), self.inputs.len());
        let mut tr = vec![None; n * k];
        for ((s, i), v) in self.edges {
            tr[s.index() * k + i.index()] = Some(v);
        }
        Mealy::from_parts(self.inputs, self.outputs, init, tr, self.names)
    }
}
