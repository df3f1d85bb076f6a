//! Systems under learning and membership oracles built from them.
//!
//! - [`MachineSul`] turns any [`DetMachine`] (a `Dfa`, `Mealy` or `Moore` you already have)
//!   into a [`Sul`], symbol by symbol, exactly as a real black box would be driven.
//! - [`SulOracle`] turns any [`Sul`] plus its input [`Alphabet`] into a [`MembershipOracle`]
//!   over input indices: reset, step each symbol, collect the outputs.
//! - [`MachineOracle`] answers queries straight from a [`DetMachine`]'s tables, without going
//!   through symbols; use it for benchmarks and the perfect oracle's white-box runs.
//!
//! Use `MachineSul` + `SulOracle` when you want to exercise the black-box path (or wrap your
//! own `Sul`); use `MachineOracle` when only speed matters.

use crate::automata::{Alphabet, DetMachine, StateId, Symbol, SymbolIdx};

use super::traits::{MembershipOracle, OracleError, Sul, SulError};

/// A deterministic machine driven as a black box: `pre` resets to the initial state, `step`
/// follows one transition and returns what a user of the system would observe.
///
/// For a Mealy machine `step` returns the transition's output; for a Moore machine or DFA the
/// output of the state entered (`true`/`false` for a DFA), and `initial_output` the initial
/// state's. A missing transition or an unknown symbol is a [`SulError`].
///
/// # Example
/// ```
/// use enap::automata::MealyBuilder;
/// use enap::learn::{MachineSul, Sul};
/// let mut b = MealyBuilder::<String, String>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "y", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// let mut sul = MachineSul::new(&m);
/// sul.pre();
/// assert_eq!(sul.step(&"a".to_string()).unwrap(), "x");
/// assert_eq!(sul.step(&"a".to_string()).unwrap(), "y");
/// ```
#[derive(Debug)]
pub struct MachineSul<'m, M: DetMachine> {
    machine: &'m M,
    state: StateId,
}

impl<'m, M: DetMachine> MachineSul<'m, M> {
    /// A system that behaves like `machine`.
    pub fn new(machine: &'m M) -> Self {
        Self { machine, state: machine.initial() }
    }

    /// The machine behind the system.
    pub fn machine(&self) -> &'m M {
        self.machine
    }
}

impl<M: DetMachine> Sul for MachineSul<'_, M> {
    type Input = M::Input;
    type Output = M::Output;

    fn pre(&mut self) {
        self.state = self.machine.initial();
    }

    fn step(&mut self, input: &M::Input) -> Result<M::Output, SulError> {
        let m = self.machine;
        let i = m.inputs().index_of(input).ok_or_else(|| SulError::new(format!("unknown input {input:?}")))?;
        let undefined =
            || SulError::new(format!("state {} has no transition on input {input:?}", m.state_name(self.state)));
        let out = m.step_output(self.state, i).ok_or_else(undefined)?;
        self.state = m.successor(self.state, i).ok_or_else(undefined)?;
        Ok(m.outputs().symbol(out).clone())
    }

    fn initial_output(&mut self) -> Result<Option<M::Output>, SulError> {
        let m = self.machine;
        Ok(m.state_output(m.initial()).map(|o| m.outputs().symbol(o).clone()))
    }
}

/// A membership oracle that asks a [`Sul`]: for each word, `pre`, one `step` per symbol, `post`.
///
/// Input words are indices into `inputs`; each index is turned into its symbol for the system.
#[derive(Debug)]
pub struct SulOracle<S: Sul> {
    sul: S,
    inputs: Alphabet<S::Input>,
}

impl<S: Sul> SulOracle<S> {
    /// An oracle that drives `sul` with the symbols of `inputs`.
    pub fn new(sul: S, inputs: Alphabet<S::Input>) -> Self {
        Self { sul, inputs }
    }

    /// The input alphabet.
    pub fn inputs(&self) -> &Alphabet<S::Input> {
        &self.inputs
    }

    /// The system.
    pub fn sul_mut(&mut self) -> &mut S {
        &mut self.sul
    }

    /// Gives the system back.
    pub fn into_inner(self) -> S {
        self.sul
    }
}

impl<S: Sul> MembershipOracle for SulOracle<S> {
    type Output = S::Output;

    fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<S::Output>>, OracleError> {
        let mut answers = Vec::with_capacity(words.len());
        for word in words {
            self.sul.pre();
            let mut out = Vec::with_capacity(word.len());
            for &i in *word {
                let symbol = self.inputs.get(i).ok_or_else(|| OracleError::InputOutsideAlphabet {
                    word: vec![i.0],
                    alphabet: self.inputs.len(),
                })?;
                match self.sul.step(symbol) {
                    Ok(o) => out.push(o),
                    Err(e) => {
                        self.sul.post();
                        return Err(e.into());
                    }
                }
            }
            self.sul.post();
            answers.push(out);
        }
        Ok(answers)
    }

    fn initial_output(&mut self) -> Result<Option<S::Output>, OracleError> {
        self.sul.pre();
        let o = self.sul.initial_output();
        self.sul.post();
        Ok(o?)
    }

    /// Runs the whole adaptive session after one reset.
    fn answer_adaptive(
        &mut self,
        prefix: &[SymbolIdx],
        next: &mut dyn FnMut(&[S::Output]) -> Option<SymbolIdx>,
    ) -> Result<(Vec<SymbolIdx>, Vec<S::Output>), OracleError> {
        self.sul.pre();
        let mut word = prefix.to_vec();
        let mut out = Vec::with_capacity(word.len());
        let mut pos = 0;
        loop {
            let i = if pos < word.len() {
                word[pos]
            } else {
                match next(&out) {
                    Some(i) => {
                        word.push(i);
                        i
                    }
                    None => break,
                }
            };
            pos += 1;
            let Some(symbol) = self.inputs.get(i) else {
                self.sul.post();
                return Err(OracleError::InputOutsideAlphabet { word: vec![i.0], alphabet: self.inputs.len() });
            };
            match self.sul.step(symbol) {
                Ok(o) => out.push(o),
                Err(e) => {
                    self.sul.post();
                    return Err(e.into());
                }
            }
        }
        self.sul.post();
        Ok((word, out))
    }
}

/// A membership oracle that runs a [`DetMachine`]'s tables directly (no symbol lookups).
///
/// Its outputs are `O`, one value per output index of the machine, fixed at construction:
/// [`MachineOracle::indices`] answers with the machine's [`SymbolIdx`] outputs (the fastest,
/// nothing is cloned), [`MachineOracle::symbols`] with the output symbols themselves.
#[derive(Debug)]
pub struct MachineOracle<'m, M: DetMachine, O> {
    machine: &'m M,
    outputs: Vec<O>,
    /// `steps[s * k + i]`: the successor and the observed output's index (`NONE` successor:
    /// undefined), so that each step is one lookup.
    steps: Vec<(u32, u32)>,
}

const NO_STEP: u32 = u32::MAX;

/// The dense step table of `machine` (see [`MachineOracle`]).
fn step_table<M: DetMachine>(machine: &M) -> Vec<(u32, u32)> {
    let k = machine.inputs().len();
    let mut steps = vec![(NO_STEP, 0); machine.num_states() * k];
    for s in machine.states() {
        for i in machine.inputs().indices() {
            if let (Some(t), Some(o)) = (machine.successor(s, i), machine.step_output(s, i)) {
                steps[s.index() * k + i.index()] = (t.0, o.0);
            }
        }
    }
    steps
}

impl<'m, M: DetMachine> MachineOracle<'m, M, SymbolIdx> {
    /// Answers with output indices of `machine`'s output alphabet.
    pub fn indices(machine: &'m M) -> Self {
        let outputs = machine.outputs().indices().collect();
        Self { machine, outputs, steps: step_table(machine) }
    }
}

impl<'m, M: DetMachine> MachineOracle<'m, M, M::Output> {
    /// Answers with `machine`'s output symbols.
    pub fn symbols(machine: &'m M) -> Self {
        let outputs = machine.outputs().symbols().to_vec();
        Self { machine, outputs, steps: step_table(machine) }
    }
}

impl<M: DetMachine, O: Symbol> MachineOracle<'_, M, O> {
    /// Runs `word` from the initial state, appending its outputs to `out`.
    fn run_into(&self, word: &[SymbolIdx], out: &mut Vec<O>) -> Result<(), OracleError> {
        let k = self.machine.inputs().len();
        let mut s = self.machine.initial().0;
        for &i in word {
            let step = if i.index() < k { self.steps[s as usize * k + i.index()] } else { (NO_STEP, 0) };
            if step.0 == NO_STEP {
                return Err(self.undefined(StateId(s), i));
            }
            out.push(self.outputs[step.1 as usize].clone());
            s = step.0;
        }
        Ok(())
    }

    fn undefined(&self, state: StateId, input: SymbolIdx) -> OracleError {
        let m = self.machine;
        let name = m.inputs().get(input).map_or_else(|| format!("#{}", input.0), |s| format!("{s:?}"));
        OracleError::Sul(SulError::new(format!("state {} has no transition on input {name}", m.state_name(state))))
    }
}

impl<M: DetMachine, O: Symbol> MembershipOracle for MachineOracle<'_, M, O> {
    type Output = O;

    fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<O>>, OracleError> {
        let mut answers = Vec::with_capacity(words.len());
        for word in words {
            let mut out = Vec::with_capacity(word.len());
            self.run_into(word, &mut out)?;
            answers.push(out);
        }
        Ok(answers)
    }

    fn answer_flat(&mut self, words: &[&[SymbolIdx]], out: &mut Vec<O>) -> Result<(), OracleError> {
        out.reserve(words.iter().map(|w| w.len()).sum());
        for word in words {
            self.run_into(word, out)?;
        }
        Ok(())
    }

    fn initial_output(&mut self) -> Result<Option<O>, OracleError> {
        let m = self.machine;
        Ok(m.state_output(m.initial()).map(|o| self.outputs[o.index()].clone()))
    }

    /// Runs the whole adaptive session on the tables.
    fn answer_adaptive(
        &mut self,
        prefix: &[SymbolIdx],
        next: &mut dyn FnMut(&[O]) -> Option<SymbolIdx>,
    ) -> Result<(Vec<SymbolIdx>, Vec<O>), OracleError> {
        let m = self.machine;
        let mut word = prefix.to_vec();
        let mut out = Vec::with_capacity(word.len());
        let mut s = m.initial();
        let mut pos = 0;
        loop {
            let i = if pos < word.len() {
                word[pos]
            } else {
                match next(&out) {
                    Some(i) => {
                        word.push(i);
                        i
                    }
                    None => break,
                }
            };
            pos += 1;
            let (Some(o), Some(t)) = (m.step_output(s, i), m.successor(s, i)) else {
                return Err(self.undefined(s, i));
            };
            out.push(self.outputs[o.index()].clone());
            s = t;
        }
        Ok((word, out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{MealyBuilder, MooreBuilder};

    fn toggle() -> crate::automata::Moore<String, String> {
        let mut b = MooreBuilder::new();
        b.set_output("even", "E");
        b.set_output("odd", "O");
        b.add_transition("even", "a", "odd").unwrap();
        b.add_transition("odd", "a", "even").unwrap();
        b.add_transition("even", "b", "even").unwrap();
        b.add_transition("odd", "b", "odd").unwrap();
        b.build("even").unwrap()
    }

    #[test]
    fn sul_oracle_and_machine_oracle_agree() {
        let m = toggle();
        let mut via_sul = SulOracle::new(MachineSul::new(&m), m.inputs().clone());
        let mut direct = MachineOracle::symbols(&m);
        let words: Vec<Vec<SymbolIdx>> =
            vec![vec![], vec![SymbolIdx(0)], vec![SymbolIdx(0), SymbolIdx(1), SymbolIdx(0)]];
        let refs: Vec<&[SymbolIdx]> = words.iter().map(|w| w.as_slice()).collect();
        let a = via_sul.answer(&refs).unwrap();
        assert_eq!(a, direct.answer(&refs).unwrap());
        assert_eq!(a[2], vec!["O".to_string(), "O".to_string(), "E".to_string()]);
        assert_eq!(via_sul.initial_output().unwrap(), Some("E".to_string()));
        assert_eq!(MachineOracle::indices(&m).answer_one(&[SymbolIdx(0)]).unwrap(), vec![SymbolIdx(1)]);
    }

    #[test]
    fn missing_transition_is_a_sul_error() {
        let mut b = MealyBuilder::<String, String>::new();
        b.add_transition("s0", "a", "x", "s1").unwrap();
        b.add_transition("s1", "b", "y", "s0").unwrap();
        let m = b.build("s0").unwrap();
        let mut o = SulOracle::new(MachineSul::new(&m), m.inputs().clone());
        let e = o.answer_one(&[SymbolIdx(0), SymbolIdx(0)]).unwrap_err();
        assert!(e.to_string().contains("state s1 has no transition on input \"a\""), "{e}");
        let e = MachineOracle::indices(&m).answer_one(&[SymbolIdx(1)]).unwrap_err();
        assert!(e.to_string().contains("state s0 has no transition on input \"b\""), "{e}");
    }
}
