//! What learners build, and how hypotheses are compared with the system's answers.
//!
//! [`LearnedMachine`] lets a learner write its hypothesis construction once: it fills dense
//! tables (successors, state or transition outputs) and the trait assembles a `Dfa`, `Mealy`
//! or `Moore`. [`first_difference`] finds where a hypothesis and an observed trace part, which
//! is how counterexamples are trimmed.

use crate::automata::{Alphabet, DetMachine, Dfa, MachineKind, Mealy, Moore, StateId, Symbol, SymbolIdx};
use crate::learn::interner::Interner;

/// A machine type a learner can produce: `Dfa<I>` (outputs `bool`), `Mealy<I, O>`, `Moore<I, O>`.
pub trait LearnedMachine: DetMachine + Sized {
    /// The kind of machine.
    const KIND: MachineKind;

    /// Whether outputs sit on states (DFA, Moore) rather than transitions (Mealy).
    fn outputs_on_states() -> bool {
        Self::KIND != MachineKind::Mealy
    }

    /// Builds the machine with states `0..n` (initial state 0) from dense tables:
    /// `successors[s * k + i]` (`k = inputs.len()`), and either `state_outputs[s]` (DFA,
    /// Moore) or `transition_outputs[s * k + i]` (Mealy); the other slice is ignored.
    /// Output symbols are numbered in order of first appearance. A successor
    /// [`NO_TRANSITION`] leaves the transition undefined (its output is ignored).
    fn assemble(
        inputs: &Alphabet<Self::Input>,
        successors: &[u32],
        state_outputs: &[Self::Output],
        transition_outputs: &[Self::Output],
    ) -> Self;

    /// [`LearnedMachine::assemble`] with outputs given as numbers into `symbols` (as learners
    /// that number outputs keep them), so that no output has to be hashed or cloned per
    /// transition; `order` carries the output alphabet from one round's hypothesis to the
    /// next. The result is the same machine `assemble` builds from the symbols.
    fn assemble_numbered(
        inputs: &Alphabet<Self::Input>,
        successors: &[u32],
        order: &mut OutputOrder<Self::Output>,
        symbols: &[Self::Output],
        state_outputs: &[u32],
        transition_outputs: &[u32],
    ) -> Self {
        let _ = order;
        let symbol = |o: &u32| symbols[*o as usize].clone();
        let states: Vec<Self::Output> = state_outputs.iter().map(symbol).collect();
        let transitions: Vec<Self::Output> = transition_outputs.iter().map(symbol).collect();
        Self::assemble(inputs, successors, &states, &transitions)
    }
}

/// The output alphabet of a learner's successive hypotheses: outputs in order of first
/// appearance in the hypothesis tables (the order [`LearnedMachine::assemble`] gives), kept
/// between rounds so that a round whose tables only grow extends it instead of rebuilding it.
#[derive(Clone, Debug)]
pub struct OutputOrder<O: Symbol> {
    /// Output numbers (the learner's) in alphabet order.
    order: Vec<u32>,
    alphabet: Alphabet<O>,
    /// Per output number, its position in `order` (`u32::MAX`: not used).
    position: Vec<u32>,
}

impl<O: Symbol> Default for OutputOrder<O> {
    fn default() -> Self {
        Self { order: Vec::new(), alphabet: Alphabet::default(), position: Vec::new() }
    }
}

impl<O: Symbol> OutputOrder<O> {
    /// Numbers `numbers` (into `symbols`) densely in order of first appearance; returns
    /// `f(position, index into OutputOrder::alphabet)` for each, so that callers build their
    /// table in the same pass.
    fn number<T>(&mut self, symbols: &[O], numbers: &[u32], mut f: impl FnMut(usize, SymbolIdx) -> T) -> Vec<T> {
        for &o in &self.order {
            self.position[o as usize] = u32::MAX;
        }
        self.position.resize(symbols.len(), u32::MAX);
        let before = std::mem::take(&mut self.order);
        let idx = numbers
            .iter()
            .enumerate()
            .map(|(at, &o)| {
                let p = &mut self.position[o as usize];
                if *p == u32::MAX {
                    *p = self.order.len() as u32;
                    self.order.push(o);
                }
                f(at, SymbolIdx(*p))
            })
            .collect();
        if self.order.starts_with(&before) && self.alphabet.len() == before.len() {
            for &o in &self.order[before.len()..] {
                self.alphabet.insert(symbols[o as usize].clone());
            }
        } else {
            self.alphabet = Alphabet::new(self.order.iter().map(|&o| symbols[o as usize].clone()));
        }
        idx
    }

    /// The output alphabet of the last hypothesis numbered.
    pub fn alphabet(&self) -> &Alphabet<O> {
        &self.alphabet
    }
}

/// The successor that marks a missing transition in [`LearnedMachine::assemble`].
pub const NO_TRANSITION: u32 = u32::MAX;

/// Numbers output symbols in order of first appearance: (alphabet, index of each value).
fn intern<O: Symbol>(values: &[O]) -> (Alphabet<O>, Vec<SymbolIdx>) {
    let mut numbers = Interner::default();
    let idx = values.iter().map(|o| SymbolIdx(numbers.id(o))).collect();
    (Alphabet::new(numbers.into_symbols()), idx)
}

/// The default state names `s0, s1, …` of `n` states (written digit by
/// digit: hypotheses are built every round, and formatting was a visible share of it).
fn state_names(n: usize) -> Vec<String> {
    let mut digits = Vec::with_capacity(10);
    (0..n)
        .map(|mut i| {
            digits.clear();
            loop {
                digits.push(b'0' + (i % 10) as u8);
                i /= 10;
                if i == 0 {
                    break;
                }
            }
            let mut name = String::with_capacity(1 + digits.len());
            name.push('s');
            name.extend(digits.iter().rev().map(|&d| d as char));
            name
        })
        .collect()
}

fn targets(successors: &[u32]) -> impl Iterator<Item = Option<StateId>> + '_ {
    successors.iter().map(|&t| (t != NO_TRANSITION).then_some(StateId(t)))
}

impl<I: Symbol> LearnedMachine for Dfa<I> {
    const KIND: MachineKind = MachineKind::Dfa;

    fn assemble(inputs: &Alphabet<I>, successors: &[u32], state_outputs: &[bool], _: &[bool]) -> Self {
        Dfa::from_parts(
            inputs.clone(),
            StateId(0),
            state_outputs.to_vec(),
            targets(successors).collect(),
            state_names(state_outputs.len()),
        )
        .expect("learned tables are well formed")
    }
}

impl<I: Symbol, O: Symbol> LearnedMachine for Moore<I, O> {
    const KIND: MachineKind = MachineKind::Moore;

    fn assemble(inputs: &Alphabet<I>, successors: &[u32], state_outputs: &[O], _: &[O]) -> Self {
        let n = state_outputs.len();
        let (outputs, outs) = intern(state_outputs);
        Moore::from_parts(inputs.clone(), outputs, StateId(0), outs, targets(successors).collect(), state_names(n))
            .expect("learned tables are well formed")
    }

    fn assemble_numbered(
        inputs: &Alphabet<I>,
        successors: &[u32],
        order: &mut OutputOrder<O>,
        symbols: &[O],
        state_outputs: &[u32],
        _: &[u32],
    ) -> Self {
        let n = state_outputs.len();
        let outs = order.number(symbols, state_outputs, |_, o| o);
        let outputs = order.alphabet().clone();
        Moore::from_parts(inputs.clone(), outputs, StateId(0), outs, targets(successors).collect(), state_names(n))
            .expect("learned tables are well formed")
    }
}

impl<I: Symbol, O: Symbol> LearnedMachine for Mealy<I, O> {
    const KIND: MachineKind = MachineKind::Mealy;

    fn assemble(inputs: &Alphabet<I>, successors: &[u32], _: &[O], transition_outputs: &[O]) -> Self {
        let n = successors.len().checked_div(inputs.len()).unwrap_or(1);
        let (outputs, outs) = intern(transition_outputs);
        let tr = successors.iter().zip(outs).map(|(&t, o)| (t != NO_TRANSITION).then_some((StateId(t), o))).collect();
        Mealy::from_parts(inputs.clone(), outputs, StateId(0), tr, state_names(n))
            .expect("learned tables are well formed")
    }

    fn assemble_numbered(
        inputs: &Alphabet<I>,
        successors: &[u32],
        order: &mut OutputOrder<O>,
        symbols: &[O],
        _: &[u32],
        transition_outputs: &[u32],
    ) -> Self {
        let n = successors.len().checked_div(inputs.len()).unwrap_or(1);
        let tr = order.number(symbols, transition_outputs, |at, o| {
            let t = successors[at];
            (t != NO_TRANSITION).then_some((StateId(t), o))
        });
        let outputs = order.alphabet().clone();
        Mealy::from_parts(inputs.clone(), outputs, StateId(0), tr, state_names(n))
            .expect("learned tables are well formed")
    }
}

/// `machine` with each output symbol replaced by its index in the machine's output alphabet,
/// states renumbered so that the initial state is 0, and missing transitions kept missing.
///
/// Learning this twin instead of `machine` measures a system that answers with output
/// numbers (as a real adapter would intern them) rather than freshly cloned symbols; it is
/// what `enap bench active` and `cargo bench --bench learn` learn.
///
/// # Example
/// ```
/// use enap::automata::{DetMachine, Mealy, MealyBuilder, SymbolIdx};
/// use enap::learn::hypothesis::with_output_indices;
/// let mut b = MealyBuilder::<String, String>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "y", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// let twin: Mealy<String, SymbolIdx> = with_output_indices(&m);
/// assert_eq!(twin.run(&["a".to_string(), "a".to_string()]).unwrap(), vec![SymbolIdx(0), SymbolIdx(1)]);
/// ```
pub fn with_output_indices<M, T>(machine: &M) -> T
where
    M: DetMachine,
    T: LearnedMachine<Input = M::Input, Output = SymbolIdx>,
{
    let (n, k) = (machine.num_states(), machine.inputs().len());
    let renumber = swap_with_zero(machine.initial().index());
    let mut successors = vec![NO_TRANSITION; n * k];
    let mut transition_outputs = vec![SymbolIdx(0); n * k];
    let mut state_outputs = vec![SymbolIdx(0); n];
    for s in machine.states() {
        let r = renumber(s.index());
        if let Some(o) = machine.state_output(s) {
            state_outputs[r] = o;
        }
        for i in machine.inputs().indices() {
            if let Some(t) = machine.successor(s, i) {
                successors[r * k + i.index()] = renumber(t.index()) as u32;
            }
            if let Some(o) = machine.step_output(s, i) {
                transition_outputs[r * k + i.index()] = o;
            }
        }
    }
    T::assemble(machine.inputs(), &successors, &state_outputs, &transition_outputs)
}

/// State numbers with `init` and 0 swapped: learned machines start in state 0.
fn swap_with_zero(init: usize) -> impl Fn(usize) -> usize {
    move |s| {
        if s == init {
            0
        } else if s == 0 {
            init
        } else {
            s
        }
    }
}

/// A machine learned with numbered outputs (`SymbolIdx`, as an [`InterningOracle`] answers),
/// and the same kind of machine with the symbols `O` those numbers stand for.
///
/// `Mealy<I, SymbolIdx>` and `Moore<I, SymbolIdx>` are numbered machines for any `O`. (A DFA's
/// outputs are `bool`s, already as cheap as numbers: learn `Dfa` directly.)
///
/// [`InterningOracle`]: crate::learn::InterningOracle
pub trait NumberedMachine<O: Symbol>: LearnedMachine<Output = SymbolIdx> {
    /// The machine with symbol outputs.
    type Symbols: LearnedMachine<Input = Self::Input, Output = O>;

    /// This machine with each output number `n` replaced by `symbols[n]`: the same states,
    /// numbered the same, and the same transitions; the output alphabet is the symbols used,
    /// in order of first appearance (as a learner builds it). Panics if a number has no symbol.
    fn with_symbols(&self, symbols: &[O]) -> Self::Symbols;
}

/// The tables of `machine` with outputs mapped through `symbols` (see
/// [`NumberedMachine::with_symbols`]).
fn renamed<M, T>(machine: &M, symbols: &[T::Output]) -> T
where
    M: DetMachine<Output = SymbolIdx>,
    T: LearnedMachine<Input = M::Input>,
{
    let (n, k) = (machine.num_states(), machine.inputs().len());
    let renumber = swap_with_zero(machine.initial().index());
    let symbol = |o: SymbolIdx| symbols[machine.outputs().symbol(o).index()].clone();
    let mut successors = vec![NO_TRANSITION; n * k];
    let mut state_outputs = vec![None; if T::outputs_on_states() { n } else { 0 }];
    let mut transition_outputs = vec![None; if T::outputs_on_states() { 0 } else { n * k }];
    for s in machine.states() {
        let r = renumber(s.index());
        if T::outputs_on_states() {
            state_outputs[r] = machine.state_output(s).map(symbol);
        }
        for i in machine.inputs().indices() {
            if let Some(t) = machine.successor(s, i) {
                successors[r * k + i.index()] = renumber(t.index()) as u32;
            }
            if !T::outputs_on_states() {
                transition_outputs[r * k + i.index()] = machine.step_output(s, i).map(symbol);
            }
        }
    }
    // An undefined transition's output is ignored by `assemble`: any symbol will do.
    let filler = symbols.first().cloned();
    let fill = |v: Vec<Option<T::Output>>| -> Vec<T::Output> {
        v.into_iter().map(|o| o.or_else(|| filler.clone()).expect("an output for every state or transition")).collect()
    };
    T::assemble(machine.inputs(), &successors, &fill(state_outputs), &fill(transition_outputs))
}

impl<I: Symbol, O: Symbol> NumberedMachine<O> for Mealy<I, SymbolIdx> {
    type Symbols = Mealy<I, O>;

    fn with_symbols(&self, symbols: &[O]) -> Mealy<I, O> {
        renamed(self, symbols)
    }
}

impl<I: Symbol, O: Symbol> NumberedMachine<O> for Moore<I, SymbolIdx> {
    type Symbols = Moore<I, O>;

    fn with_symbols(&self, symbols: &[O]) -> Moore<I, O> {
        renamed(self, symbols)
    }
}

/// The first position where `machine`'s outputs on `word` differ from `observed` (the
/// system's output after each symbol), or where the machine has no transition. `None` when
/// they agree on the whole word.
pub fn first_difference<M: DetMachine>(machine: &M, word: &[SymbolIdx], observed: &[M::Output]) -> Option<usize> {
    let mut s = machine.initial();
    for (pos, (&i, o)) in word.iter().zip(observed).enumerate() {
        let (Some(out), Some(t)) = (machine.step_output(s, i), machine.successor(s, i)) else {
            return Some(pos);
        };
        if machine.outputs().symbol(out) != o {
            return Some(pos);
        }
        s = t;
    }
    None
}

/// The initial state's output (DFA, Moore), as a symbol.
pub fn initial_output_of<M: DetMachine>(machine: &M) -> Option<&M::Output> {
    machine.state_output(machine.initial()).map(|o| machine.outputs().symbol(o))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_names_are_the_default_names() {
        assert_eq!(state_names(12), (0..12).map(|i| format!("s{i}")).collect::<Vec<_>>());
        assert_eq!(state_names(1001)[1000], "s1000");
    }

    #[test]
    fn assembled_machines_run_as_tabled() {
        let ab = Alphabet::new(['a', 'b']);
        // Two states; a toggles, b stays.
        let succ = [1, 0, 0, 1];
        let d = Dfa::assemble(&ab, &succ, &[true, false], &[]);
        assert!(d.accepts(&['a', 'a', 'b']).unwrap());
        assert!(!d.accepts(&['b', 'a']).unwrap());
        let m: Mealy<char, &str> = Mealy::assemble(&ab, &succ, &[], &["x", "y", "y", "x"]);
        assert_eq!(m.run(&['a', 'a', 'b']).unwrap(), vec!["x", "y", "y"]);
        let mo: Moore<char, u8> = Moore::assemble(&ab, &succ, &[7, 9], &[]);
        assert_eq!(mo.run(&['a']).unwrap(), vec![7, 9]);
        assert_eq!(first_difference(&m, &[SymbolIdx(0), SymbolIdx(0)], &["x", "x"]), Some(1));
        assert_eq!(first_difference(&m, &[SymbolIdx(0)], &["x"]), None);
        assert_eq!(initial_output_of(&mo), Some(&7));
        // Numbered outputs give the same machines, output alphabets included.
        let symbols = ["unused", "y", "x"];
        let mut order = OutputOrder::default();
        let m2: Mealy<char, &str> = Mealy::assemble_numbered(&ab, &succ, &mut order, &symbols, &[], &[2, 1, 1, 2]);
        assert_eq!(m2.outputs(), m.outputs());
        assert_eq!(m2.run(&['a', 'a', 'b']).unwrap(), vec!["x", "y", "y"]);
        // A grown table extends the order; a reordered one rebuilds it.
        let grown: Mealy<char, &str> =
            Mealy::assemble_numbered(&ab, &[1, 0, 0, 1, 2, 2], &mut order, &symbols, &[], &[2, 1, 1, 2, 0, 2]);
        let fresh: Mealy<char, &str> =
            Mealy::assemble(&ab, &[1, 0, 0, 1, 2, 2], &[], &["x", "y", "y", "x", "unused", "x"]);
        assert_eq!(grown.outputs(), fresh.outputs());
        let back: Mealy<char, &str> = Mealy::assemble_numbered(&ab, &succ, &mut order, &symbols, &[], &[1, 2, 2, 1]);
        assert_eq!(back.outputs().symbols(), &["y", "x"]);
        let mo2: Moore<char, u8> =
            Moore::assemble_numbered(&ab, &succ, &mut OutputOrder::default(), &[9, 7], &[1, 0], &[]);
        assert_eq!(mo2.outputs(), mo.outputs());
        assert_eq!(mo2.run(&['a']).unwrap(), vec![7, 9]);
        let d2 = Dfa::assemble_numbered(&ab, &succ, &mut OutputOrder::default(), &[false, true], &[1, 0], &[]);
        assert!(d2.accepts(&['a', 'a', 'b']).unwrap());
    }
}
