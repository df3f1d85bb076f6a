//! Systems under learning and membership oracles built from them.
//!
//! - [`MachineSul`] turns any [`DetMachine`] (a `Dfa`, `Mealy` or `Moore` you already have)
//!   into a [`Sul`], symbol by symbol, exactly as a real black box would be driven.
//! - [`SulOracle`] turns any [`Sul`] plus its input [`Alphabet`] into a [`MembershipOracle`]
//!   over input indices: reset, step each symbol, collect the outputs.
//! - [`MachineOracle`] answers queries straight from a [`DetMachine`]'s tables, without going
//!   through symbols; use it for benchmarks and the perfect oracle's white-box runs.
//!
//! - [`InterningOracle`] is a `SulOracle` that numbers the system's outputs as they come in
//!   (interned once, at the system boundary), so that the learner, the cache and the
//!   equivalence oracle work on [`SymbolIdx`] outputs; [`Experiment::run_sul`] learns any
//!   Mealy or Moore `Sul` through it and gives the machine back with the system's symbols.
//!
//! Use `InterningOracle` (through `run_sul`) for your own Mealy or Moore system whatever its
//! symbol types; `SulOracle` when you want the learner on the symbols themselves (a DFA's
//! `bool` outputs, or to print tables with `ShowTable`); `MachineOracle` for a machine you
//! already have (what `enap learn active` and `enap bench active` learn).
//!
//! [`Experiment::run_sul`]: crate::learn::Experiment::run_sul

use crate::automata::{Alphabet, DetMachine, StateId, Symbol, SymbolIdx};

use super::hypothesis::NumberedMachine;
use super::interner::Interner;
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
            let mut out = Vec::with_capacity(word.len());
            run_word(&mut self.sul, &self.inputs, word, |o| out.push(o))?;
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
        let (inputs, sul) = (&self.inputs, &mut self.sul);
        let session = adaptive_session(prefix, next, |i| Ok(sul.step(input_symbol(inputs, i)?)?));
        self.sul.post();
        session
    }
}

/// A membership oracle that asks a [`Sul`] and answers with output *numbers*: each output
/// symbol is numbered the first time the system gives it (or in the order of a known output
/// alphabet, [`InterningOracle::with_outputs`]), so that everything above the system — the
/// learner, the cache, the equivalence oracle — compares, hashes and stores `SymbolIdx`
/// values, whatever the system's symbol types. Input numbers are turned into the system's
/// input symbols by indexing the alphabet; nothing is allocated per step.
///
/// A learned machine with numbered outputs becomes one with the system's symbols through
/// [`InterningOracle::decode`]; [`Experiment::run_sul`] does both steps.
///
/// # Example
/// ```
/// use enap::automata::{Alphabet, DetMachine, Mealy, SymbolIdx};
/// use enap::learn::{Experiment, InterningOracle, LSharp, LSharpConfig, Sul, SulError, WpMethodOracle};
/// /// Answers `even`/`odd`: the parity of the number of `tick`s so far.
/// struct Parity(bool);
/// impl Sul for Parity {
///     type Input = &'static str;
///     type Output = &'static str;
///     fn pre(&mut self) {
///         self.0 = false;
///     }
///     fn step(&mut self, input: &&'static str) -> Result<&'static str, SulError> {
///         self.0 ^= *input == "tick";
///         Ok(if self.0 { "odd" } else { "even" })
///     }
/// }
/// let inputs = Alphabet::new(["tick", "wait"]);
/// let learner = LSharp::<Mealy<&str, SymbolIdx>>::new(inputs.clone(), LSharpConfig::default());
/// let mut system = InterningOracle::new(Parity(false), inputs);
/// let outcome = Experiment::builder(learner, WpMethodOracle::new(1)).run(&mut system).unwrap();
/// let model: Mealy<&str, &str> = system.decode(&outcome.hypothesis);
/// assert_eq!(model.num_states(), 2);
/// assert_eq!(model.run(&["tick", "wait", "tick"]).unwrap(), vec!["odd", "odd", "even"]);
/// ```
///
/// [`Experiment::run_sul`]: crate::learn::Experiment::run_sul
#[derive(Debug)]
pub struct InterningOracle<S: Sul> {
    sul: S,
    inputs: Alphabet<S::Input>,
    outputs: Interner<S::Output>,
}

impl<S: Sul> InterningOracle<S> {
    /// An oracle that drives `sul` with the symbols of `inputs`, numbering outputs in the order
    /// the system first gives them.
    pub fn new(sul: S, inputs: Alphabet<S::Input>) -> Self {
        Self { sul, inputs, outputs: Interner::default() }
    }

    /// Like [`InterningOracle::new`], with the outputs of `outputs` numbered first, in its
    /// order (output `i` of the alphabet is `SymbolIdx(i)`); outputs outside it are numbered
    /// after them as they come. Use it when the answers are compared with a machine whose
    /// outputs are numbered that way (a perfect oracle over
    /// [`with_output_indices`](crate::learn::hypothesis::with_output_indices)).
    pub fn with_outputs(sul: S, inputs: Alphabet<S::Input>, outputs: &Alphabet<S::Output>) -> Self {
        let mut numbers = Interner::default();
        for o in outputs.symbols() {
            numbers.id(o);
        }
        Self { sul, inputs, outputs: numbers }
    }

    /// The input alphabet.
    pub fn inputs(&self) -> &Alphabet<S::Input> {
        &self.inputs
    }

    /// The output symbols seen so far, by number (`outputs()[i]` is `SymbolIdx(i)`).
    pub fn outputs(&self) -> &[S::Output] {
        self.outputs.symbols()
    }

    /// The system.
    pub fn sul_mut(&mut self) -> &mut S {
        &mut self.sul
    }

    /// Gives the system back.
    pub fn into_inner(self) -> S {
        self.sul
    }

    /// `machine` (learned through this oracle) with each output number replaced by the
    /// symbol it stands for.
    pub fn decode<H: NumberedMachine<S::Output>>(&self, machine: &H) -> H::Symbols {
        machine.with_symbols(self.outputs.symbols())
    }

    /// `error` with output numbers replaced by the symbols they stand for (what
    /// [`OracleError::NonDeterministic`] shows), so that a report names the system's outputs.
    pub fn name_outputs(&self, error: OracleError) -> OracleError {
        match error {
            OracleError::NonDeterministic { input, first, second } => {
                let name = |texts: Vec<String>| -> Vec<String> {
                    texts.into_iter().map(|t| self.output_name(&t).unwrap_or(t)).collect()
                };
                OracleError::NonDeterministic { input, first: name(first), second: name(second) }
            }
            other => other,
        }
    }

    /// The symbol a number printed as [`symbol_text`](crate::learn::symbol_text) stands for.
    fn output_name(&self, text: &str) -> Option<String> {
        let n: usize = text.strip_prefix("SymbolIdx(")?.strip_suffix(')')?.parse().ok()?;
        self.outputs.symbols().get(n).map(crate::learn::symbol_text)
    }

    /// One step on input number `i`, the output numbered.
    fn step(&mut self, i: SymbolIdx) -> Result<SymbolIdx, OracleError> {
        let o = self.sul.step(input_symbol(&self.inputs, i)?)?;
        Ok(SymbolIdx(self.outputs.id(&o)))
    }

    /// Runs one word after a reset, appending its output numbers to `out`.
    fn run_into(&mut self, word: &[SymbolIdx], out: &mut Vec<SymbolIdx>) -> Result<(), OracleError> {
        let outputs = &mut self.outputs;
        run_word(&mut self.sul, &self.inputs, word, |o| out.push(SymbolIdx(outputs.id(&o))))
    }
}

/// The symbol that input number `i` stands for.
fn input_symbol<I: Symbol>(inputs: &Alphabet<I>, i: SymbolIdx) -> Result<&I, OracleError> {
    inputs.get(i).ok_or(OracleError::InputOutsideAlphabet { word: vec![i.0], alphabet: inputs.len() })
}

/// Runs `word` (input numbers) on `sul` after a reset and hands each output to `emit`. The
/// system gets its `post` whatever happens, also when an input number is outside the alphabet
/// or a step fails, so that a failed query never leaves it unfinished.
fn run_word<S: Sul>(
    sul: &mut S,
    inputs: &Alphabet<S::Input>,
    word: &[SymbolIdx],
    mut emit: impl FnMut(S::Output),
) -> Result<(), OracleError> {
    sul.pre();
    let run = word.iter().try_for_each(|&i| {
        emit(sul.step(input_symbol(inputs, i)?)?);
        Ok(())
    });
    sul.post();
    run
}

impl<S: Sul> MembershipOracle for InterningOracle<S> {
    type Output = SymbolIdx;

    fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<SymbolIdx>>, OracleError> {
        let mut answers = Vec::with_capacity(words.len());
        for word in words {
            let mut out = Vec::with_capacity(word.len());
            self.run_into(word, &mut out)?;
            answers.push(out);
        }
        Ok(answers)
    }

    fn answer_flat(&mut self, words: &[&[SymbolIdx]], out: &mut Vec<SymbolIdx>) -> Result<(), OracleError> {
        out.reserve(words.iter().map(|w| w.len()).sum());
        let start = out.len();
        for word in words {
            if let Err(e) = self.run_into(word, out) {
                out.truncate(start);
                return Err(e);
            }
        }
        Ok(())
    }

    fn initial_output(&mut self) -> Result<Option<SymbolIdx>, OracleError> {
        self.sul.pre();
        let o = self.sul.initial_output();
        self.sul.post();
        Ok(o?.map(|o| SymbolIdx(self.outputs.id(&o))))
    }

    /// Runs the whole adaptive session after one reset.
    fn answer_adaptive(
        &mut self,
        prefix: &[SymbolIdx],
        next: &mut dyn FnMut(&[SymbolIdx]) -> Option<SymbolIdx>,
    ) -> Result<(Vec<SymbolIdx>, Vec<SymbolIdx>), OracleError> {
        self.sul.pre();
        let session = adaptive_session(prefix, next, |i| self.step(i));
        self.sul.post();
        session
    }
}

/// One adaptive query (see [`MembershipOracle::answer_adaptive`]): the inputs of `prefix`, then
/// those `next` picks from the outputs so far, each answered by `step`, until `next` says stop.
/// The first error of `step` ends the session. Resets are the caller's.
pub(crate) fn adaptive_session<O>(
    prefix: &[SymbolIdx],
    next: &mut dyn FnMut(&[O]) -> Option<SymbolIdx>,
    mut step: impl FnMut(SymbolIdx) -> Result<O, OracleError>,
) -> Result<(Vec<SymbolIdx>, Vec<O>), OracleError> {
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
        out.push(step(i)?);
    }
    Ok((word, out))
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
        let mut s = m.initial();
        adaptive_session(prefix, next, |i| {
            let (Some(o), Some(t)) = (m.step_output(s, i), m.successor(s, i)) else {
                return Err(self.undefined(s, i));
            };
            s = t;
            Ok(self.outputs[o.index()].clone())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{Mealy, MealyBuilder, Moore, MooreBuilder};
    use crate::learn::{Experiment, LearnedMachine, Outcome};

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

    /// Learns `m` through `SulOracle` on its symbols and through `run_sul` on numbers.
    fn both_ways<H, N>(m: &H, algorithm: crate::learn::Algorithm) -> (Outcome<H>, Outcome<H>)
    where
        H: LearnedMachine + Clone + 'static,
        N: NumberedMachine<H::Output, Input = H::Input, Symbols = H> + Clone + 'static,
    {
        let config = crate::learn::LearnerConfig::default();
        let oracle = || crate::learn::WpMethodOracle::new(1);
        let direct = Experiment::builder(algorithm.learner::<H>(m.inputs().clone(), &config), oracle())
            .run(SulOracle::new(MachineSul::new(m), m.inputs().clone()))
            .unwrap();
        let numbered = Experiment::builder(algorithm.learner::<N>(m.inputs().clone(), &config), oracle())
            .run_sul(MachineSul::new(m))
            .unwrap();
        (direct, numbered)
    }

    #[test]
    fn numbered_learning_asks_the_same_queries_and_learns_the_same_machine() {
        use crate::learn::testkit::{random_mealy, random_moore};
        use crate::learn::Algorithm;
        let mealy = random_mealy(12, 3, 4, 5);
        let moore = random_moore(10, 2, 3, 8);
        for algorithm in [Algorithm::LStar, Algorithm::Kv, Algorithm::LSharp] {
            let (direct, numbered) = both_ways::<_, Mealy<u32, SymbolIdx>>(&mealy, algorithm);
            let (d, n) = (&direct.stats, &numbered.stats);
            assert_eq!((d.membership_queries, d.membership_symbols), (n.membership_queries, n.membership_symbols));
            assert_eq!((d.eq_oracle_queries, d.eq_oracle_symbols), (n.eq_oracle_queries, n.eq_oracle_symbols));
            assert_eq!(direct.rounds, numbered.rounds, "{algorithm}");
            // The same machine, states and output alphabet included.
            assert_eq!(direct.hypothesis, numbered.hypothesis, "{algorithm}");
            assert!(crate::automata::ops::equivalent(&numbered.hypothesis, &mealy).unwrap());
            let (direct, numbered) = both_ways::<_, Moore<u32, SymbolIdx>>(&moore, algorithm);
            assert_eq!(direct.stats.membership_queries, numbered.stats.membership_queries, "{algorithm}");
            assert_eq!(direct.hypothesis, numbered.hypothesis, "{algorithm}");
        }
    }

    /// Counts resets and finishes; answers `x` to everything.
    #[derive(Default)]
    struct Sessions {
        open: i32,
        pre: u32,
        post: u32,
    }

    impl Sul for Sessions {
        type Input = char;
        type Output = char;
        fn pre(&mut self) {
            self.open += 1;
            self.pre += 1;
        }
        fn post(&mut self) {
            self.open -= 1;
            self.post += 1;
        }
        fn step(&mut self, _: &char) -> Result<char, SulError> {
            Ok('x')
        }
    }

    #[test]
    fn a_word_with_an_input_outside_the_alphabet_still_finishes_its_session() {
        let inputs = Alphabet::new(['a']);
        let bad: &[SymbolIdx] = &[SymbolIdx(0), SymbolIdx(5)];
        let mut plain = SulOracle::new(Sessions::default(), inputs.clone());
        let e = plain.answer(&[bad]).unwrap_err();
        assert!(matches!(e, OracleError::InputOutsideAlphabet { ref word, alphabet: 1 } if word == &[5]), "{e}");
        let s = plain.into_inner();
        assert_eq!((s.open, s.pre, s.post), (0, 1, 1));
        let mut interning = InterningOracle::new(Sessions::default(), inputs);
        assert!(interning.answer(&[bad]).is_err());
        let mut flat = Vec::new();
        assert!(interning.answer_flat(&[&[SymbolIdx(0)], bad], &mut flat).is_err());
        assert!(flat.is_empty());
        let s = &interning.sul;
        assert_eq!((s.open, s.pre, s.post), (0, 3, 3));
    }

    #[test]
    fn interning_numbers_outputs_by_first_appearance_or_a_given_alphabet() {
        let m = toggle();
        let words: Vec<Vec<SymbolIdx>> = vec![vec![SymbolIdx(1)], vec![SymbolIdx(0), SymbolIdx(0), SymbolIdx(0)]];
        let refs: Vec<&[SymbolIdx]> = words.iter().map(|w| w.as_slice()).collect();
        let mut o = InterningOracle::new(MachineSul::new(&m), m.inputs().clone());
        // b stays in E (number 0), a goes to O (number 1).
        let ids = |v: &[u32]| v.iter().map(|&i| SymbolIdx(i)).collect::<Vec<_>>();
        assert_eq!(o.answer(&refs).unwrap(), vec![ids(&[0]), ids(&[1, 0, 1])]);
        assert_eq!(o.outputs(), &["E".to_string(), "O".to_string()]);
        let mut flat = vec![SymbolIdx(9)];
        o.answer_flat(&refs, &mut flat).unwrap();
        assert_eq!(flat, ids(&[9, 0, 1, 0, 1]));
        assert_eq!(o.initial_output().unwrap(), Some(SymbolIdx(0)));
        let seeded = Alphabet::new(["O".to_string(), "E".to_string()]);
        let mut o = InterningOracle::with_outputs(MachineSul::new(&m), m.inputs().clone(), &seeded);
        assert_eq!(o.answer_one(&[SymbolIdx(1)]).unwrap(), ids(&[1]));
        // An adaptive session continues from the outputs seen: stop after the first O.
        let (word, out) = o
            .answer_adaptive(&[SymbolIdx(1)], &mut |out| (out.last() != Some(&SymbolIdx(0))).then_some(SymbolIdx(0)))
            .unwrap();
        assert_eq!((word, out), (ids(&[1, 0]), ids(&[1, 0])));
        let e = o.answer_one(&[SymbolIdx(5)]).unwrap_err();
        assert!(matches!(e, OracleError::InputOutsideAlphabet { alphabet: 2, .. }), "{e}");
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
