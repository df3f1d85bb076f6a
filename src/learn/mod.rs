//! Active learning of deterministic machines, and the learners for probabilistic ones.
//!
//! The pieces, LearnLib-style:
//! - [`Sul`]: the system under learning (reset with `pre`, then `step` inputs).
//! - [`MembershipOracle`]: answers output queries over input *indices*; decorators add a
//!   cache and counters around it.
//! - [`EquivalenceOracle`]: looks for a word on which a hypothesis and the system differ.
//! - [`Learner`]: `start` / `refine(counterexample)` / `hypothesis`. Oracles are passed to
//!   each call rather than owned, so one system and cache serve learner and tester alike.
//!
//! Output convention: the answer to a word `w` is the output observed after each of its
//! symbols (`w.len()` outputs). A Mealy machine emits the transition output; a Moore machine
//! or DFA "emits" the output of the state it enters. The output of the empty word (the
//! initial state's, for Moore/DFA) is [`MembershipOracle::initial_output`].

pub mod alergia;
pub mod compare;
pub mod extended;
mod traits;

pub mod algorithm;
pub mod eq;
pub mod experiment;
mod fxhash;
pub mod hypothesis;
mod interner;
pub mod lstar;
pub mod oracles;
pub mod sul;
#[cfg(test)]
pub(crate) mod testkit;
mod text;

pub use algorithm::{Algorithm, DynLearner, LearnerConfig, OracleSpec};
pub use eq::{
    PerfectOracle, RandomWalkOracle, RandomWordsOracle, RandomWpOracle, StatePrefixOracle, WMethodOracle,
    WpMethodOracle,
};
pub use experiment::{Experiment, LearningStats, Outcome, Round};
pub use hypothesis::{LearnedMachine, NumberedMachine};
pub use lstar::{CexProcessing, ClosingStrategy, InitialSuffixes, LStar, LStarConfig};
pub use oracles::{CachedOracle, CountingOracle, OracleChain, QueryCounts};
pub use sul::{InterningOracle, MachineOracle, MachineSul, SulOracle};
pub use text::symbol_text;
pub use traits::{Counterexample, EquivalenceOracle, Learner, MembershipOracle, OracleError, ShowTable, Sul, SulError};
pub mod kv;
pub mod lsharp;
pub use kv::{Kv, KvConfig};
pub use lsharp::{ExtensionRule, LSharp, LSharpConfig, SeparationRule};
