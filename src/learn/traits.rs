//! The query and learner traits.

use std::fmt;

use crate::automata::{Alphabet, DetMachine, Symbol, SymbolIdx};

/// The system under learning (`#[doc(alias = "SystemUnderLearning")]`): reset, then step.
///
/// Implement `pre` (reset to the initial state), `step`, and for Moore/DFA systems
/// `initial_output`. `post` is called after each query for cleanup.
#[doc(alias = "SystemUnderLearning")]
pub trait Sul {
    /// Input symbol type.
    type Input: Symbol;
    /// Output symbol type.
    type Output: Symbol;
    /// Resets the system to its initial state.
    fn pre(&mut self);
    /// Cleans up after a query (default: nothing).
    fn post(&mut self) {}
    /// Feeds one input and returns the output observed.
    fn step(&mut self, input: &Self::Input) -> Result<Self::Output, SulError>;
    /// The output of the current state before any input (Moore/DFA); `None` for Mealy systems.
    /// Called right after `pre`.
    fn initial_output(&mut self) -> Result<Option<Self::Output>, SulError> {
        Ok(None)
    }
}

/// The system could not answer a step.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SulError {
    message: String,
}

impl SulError {
    /// An error with a message saying what went wrong.
    pub fn new(message: impl Into<String>) -> Self {
        Self { message: message.into() }
    }
}

impl fmt::Display for SulError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for SulError {}

/// Answers output queries over words of input indices.
///
/// Batch-first: [`MembershipOracle::answer`] takes many words; [`MembershipOracle::answer_one`]
/// is the single-query shortcut. The answer to `w` has `w.len()` outputs (see the module docs).
pub trait MembershipOracle {
    /// Output symbol type.
    type Output: Symbol;
    /// The outputs after each symbol of each word.
    fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<Self::Output>>, OracleError>;
    /// The outputs after each symbol of one word.
    fn answer_one(&mut self, word: &[SymbolIdx]) -> Result<Vec<Self::Output>, OracleError> {
        Ok(self.answer(&[word])?.pop().expect("one answer per query"))
    }
    /// The output of the empty word (Moore/DFA: the initial state's output; Mealy: `None`).
    fn initial_output(&mut self) -> Result<Option<Self::Output>, OracleError>;
    /// Like [`MembershipOracle::answer`], but appends the outputs of all words to `out`, one
    /// word after the other (as many outputs as the words have symbols), so that nothing is
    /// allocated per word. The default asks [`MembershipOracle::answer`]; oracles on the hot
    /// path (caches, counters, simulated systems) override it.
    fn answer_flat(&mut self, words: &[&[SymbolIdx]], out: &mut Vec<Self::Output>) -> Result<(), OracleError> {
        for (w, a) in words.iter().zip(self.answer(words)?) {
            if a.len() != w.len() {
                return Err(OracleError::AnswerLength { inputs: w.len(), outputs: a.len() });
            }
            out.extend(a);
        }
        Ok(())
    }
    /// An adaptive query: runs `prefix`, then asks `next` for each further input, given the
    /// outputs observed so far (one per input sent), until it returns `None`. Returns the whole
    /// input word and its outputs.
    ///
    /// Oracles backed by a live system should override this to run the whole session after a
    /// single reset, so that it counts as one query (as AALpy's `adaptive_query` does); the
    /// default asks one word query per adaptive step (correct, but more queries).
    fn answer_adaptive(
        &mut self,
        prefix: &[SymbolIdx],
        next: &mut dyn FnMut(&[Self::Output]) -> Option<SymbolIdx>,
    ) -> Result<(Vec<SymbolIdx>, Vec<Self::Output>), OracleError> {
        let mut word = prefix.to_vec();
        let mut outputs = if word.is_empty() { Vec::new() } else { self.answer_one(&word)? };
        while let Some(i) = next(&outputs) {
            word.push(i);
            outputs = self.answer_one(&word)?;
        }
        Ok((word, outputs))
    }
    /// The output after the last symbol of each (non-empty) word: what observation tables
    /// store. The default asks [`MembershipOracle::answer`]; caches answer it without
    /// building whole output words.
    fn answer_last(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Self::Output>, OracleError> {
        self.answer(words)?.into_iter().map(|a| a.last().cloned().ok_or(OracleError::EmptyWord)).collect()
    }
}

macro_rules! forward_membership {
    ($($ty:ty),*) => {$(
impl<M: MembershipOracle + ?Sized> MembershipOracle for $ty {
    type Output = M::Output;
    fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<Self::Output>>, OracleError> {
        (**self).answer(words)
    }
    fn answer_one(&mut self, word: &[SymbolIdx]) -> Result<Vec<Self::Output>, OracleError> {
        (**self).answer_one(word)
    }
    fn initial_output(&mut self) -> Result<Option<Self::Output>, OracleError> {
        (**self).initial_output()
    }
    fn answer_flat(&mut self, words: &[&[SymbolIdx]], out: &mut Vec<Self::Output>) -> Result<(), OracleError> {
        (**self).answer_flat(words, out)
    }
    fn answer_adaptive(
        &mut self,
        prefix: &[SymbolIdx],
        next: &mut dyn FnMut(&[Self::Output]) -> Option<SymbolIdx>,
    ) -> Result<(Vec<SymbolIdx>, Vec<Self::Output>), OracleError> {
        (**self).answer_adaptive(prefix, next)
    }
    fn answer_last(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Self::Output>, OracleError> {
        (**self).answer_last(words)
    }
}
    )*};
}
forward_membership!(Box<M>, &mut M);

/// A word on which the hypothesis and the system differ, with the system's outputs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Counterexample<O> {
    /// The input word (indices into the learner's input alphabet).
    pub input: Vec<SymbolIdx>,
    /// The system's output after each input symbol.
    pub output: Vec<O>,
}

/// Searches for a counterexample to a hypothesis.
///
/// CAVEAT (as in LearnLib): `Ok(None)` means this oracle found no counterexample, not that
/// none exists — unless the oracle is exact (the perfect oracle, or W/Wp with a correct bound
/// on the number of states).
pub trait EquivalenceOracle<H> {
    /// Output symbol type of the system.
    type Output: Symbol;
    /// A short name for statistics (`perfect`, `wp:2`, …); the default is the type's name.
    fn name(&self) -> String {
        short_type_name::<Self>()
    }
    /// Looks for a word on which `hypothesis` and the system differ, querying the system
    /// through `system`.
    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        system: &mut dyn MembershipOracle<Output = Self::Output>,
    ) -> Result<Option<Counterexample<Self::Output>>, OracleError>;
}

/// A learning algorithm: start, refine with counterexamples, read the hypothesis.
///
/// The experiment loop lives outside the learner: start, then repeat {hypothesis → find a
/// counterexample → refine} until the equivalence oracle finds none.
pub trait Learner {
    /// The model type learned (`Dfa`, `Mealy` or `Moore`).
    type Hypothesis: DetMachine;
    /// Output symbol type of the system.
    type Output: Symbol;
    /// A short name for statistics (`lstar`, `kv`, `lsharp`); the default is the type's name.
    fn name(&self) -> String {
        short_type_name::<Self>()
    }
    /// The input alphabet the learner's words are numbered over.
    fn inputs(&self) -> &Alphabet<<Self::Hypothesis as DetMachine>::Input>;
    /// Builds the first hypothesis.
    fn start(&mut self, oracle: &mut dyn MembershipOracle<Output = Self::Output>) -> Result<(), OracleError>;
    /// Refines with a counterexample; returns whether the hypothesis changed.
    fn refine(
        &mut self,
        counterexample: &Counterexample<Self::Output>,
        oracle: &mut dyn MembershipOracle<Output = Self::Output>,
    ) -> Result<bool, OracleError>;
    /// The current hypothesis (valid until the next `refine`); `None` before `start`.
    fn hypothesis(&self) -> Option<&Self::Hypothesis>;
}

/// A learner that can also print its data structure (observation table, tree) for people,
/// as `--show-table` does after each round.
pub trait ShowTable {
    /// The learner's current table or tree, as text.
    fn show_table(&self) -> String;
}

/// The last path segment of a type's name, without generic arguments (`LStar`, `MyOracle`).
fn short_type_name<T: ?Sized>() -> String {
    let full = std::any::type_name::<T>();
    let base = full.split('<').next().unwrap_or(full);
    base.rsplit("::").next().unwrap_or(base).to_string()
}

// Boxed and borrowed learners and oracles are learners and oracles: `Algorithm::learner`
// returns a box, `OracleSpec::build` too, and the experiment takes either by value.
macro_rules! forward_learner {
    ($($ty:ty),*) => {$(
        impl<L: Learner + ?Sized> Learner for $ty {
            type Hypothesis = L::Hypothesis;
            type Output = L::Output;
            fn name(&self) -> String {
                (**self).name()
            }
            fn inputs(&self) -> &Alphabet<<Self::Hypothesis as DetMachine>::Input> {
                (**self).inputs()
            }
            fn start(&mut self, oracle: &mut dyn MembershipOracle<Output = Self::Output>) -> Result<(), OracleError> {
                (**self).start(oracle)
            }
            fn refine(
                &mut self,
                counterexample: &Counterexample<Self::Output>,
                oracle: &mut dyn MembershipOracle<Output = Self::Output>,
            ) -> Result<bool, OracleError> {
                (**self).refine(counterexample, oracle)
            }
            fn hypothesis(&self) -> Option<&Self::Hypothesis> {
                (**self).hypothesis()
            }
        }

        impl<L: ShowTable + ?Sized> ShowTable for $ty {
            fn show_table(&self) -> String {
                (**self).show_table()
            }
        }
    )*};
}
forward_learner!(Box<L>, &mut L);

macro_rules! forward_equivalence {
    ($($ty:ty),*) => {$(
        impl<H, E: EquivalenceOracle<H> + ?Sized> EquivalenceOracle<H> for $ty {
            type Output = E::Output;
            fn name(&self) -> String {
                (**self).name()
            }
            fn find_counterexample(
                &mut self,
                hypothesis: &H,
                system: &mut dyn MembershipOracle<Output = Self::Output>,
            ) -> Result<Option<Counterexample<Self::Output>>, OracleError> {
                (**self).find_counterexample(hypothesis, system)
            }
        }
    )*};
}
forward_equivalence!(Box<E>, &mut E);

/// A query could not be answered.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum OracleError {
    /// The system gave two different answers to the same word: it is not deterministic.
    NonDeterministic {
        /// The input word (symbols, debug form).
        input: Vec<String>,
        /// The first answer seen.
        first: Vec<String>,
        /// The conflicting answer.
        second: Vec<String>,
    },
    /// The system failed.
    Sul(SulError),
    /// An oracle answered a word with a different number of outputs than it has inputs.
    AnswerLength {
        /// Inputs of the word.
        inputs: usize,
        /// Outputs answered.
        outputs: usize,
    },
    /// A query used an input index outside the alphabet.
    InputOutsideAlphabet {
        /// The word (input indices).
        word: Vec<u32>,
        /// The alphabet's size.
        alphabet: usize,
    },
    /// The learner needs the output of the empty word (DFA, Moore) and the system gave none.
    NoInitialOutput,
    /// A query that needs a non-empty word got the empty word.
    EmptyWord,
    /// An oracle answered fewer queries than it was asked.
    TooFewAnswers,
    /// The learner could not use a counterexample: the equivalence oracle and the system
    /// disagree, or the system is not deterministic.
    UnusableCounterexample {
        /// The counterexample's input indices.
        input: Vec<u32>,
        /// The learning round.
        round: usize,
    },
    /// The learner built no hypothesis in `start`.
    NoHypothesis,
    /// A property of a property oracle could not be checked on the hypothesis.
    Property {
        /// The property's name.
        name: String,
        /// Why.
        message: String,
    },
}

impl fmt::Display for OracleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OracleError::NonDeterministic { input, first, second } => write!(
                f,
                "the system is not deterministic: input [{}] gave [{}] and later [{}]",
                input.join(", "),
                first.join(", "),
                second.join(", ")
            ),
            OracleError::Sul(e) => write!(f, "the system failed: {e}"),
            OracleError::AnswerLength { inputs, outputs } => {
                write!(f, "the oracle gave {outputs} outputs for a word of {inputs} inputs")
            }
            OracleError::InputOutsideAlphabet { word, alphabet } => {
                write!(f, "query {word:?} uses an input index outside the alphabet of {alphabet}")
            }
            OracleError::NoInitialOutput => {
                f.write_str("the system gave no initial output, which a DFA or Moore machine needs")
            }
            OracleError::EmptyWord => f.write_str("answer_last needs non-empty words"),
            OracleError::TooFewAnswers => f.write_str("the oracle answered too few queries"),
            OracleError::UnusableCounterexample { input, round } => write!(
                f,
                "the learner could not use the counterexample {input:?} (round {round}): the equivalence oracle and \
                 the system disagree, or the system is not deterministic"
            ),
            OracleError::NoHypothesis => f.write_str("the learner built no hypothesis in `start`"),
            OracleError::Property { name, message } => write!(f, "property `{name}`: {message}"),
        }
    }
}

impl std::error::Error for OracleError {}

impl From<SulError> for OracleError {
    fn from(e: SulError) -> Self {
        OracleError::Sul(e)
    }
}
