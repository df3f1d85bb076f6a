//! The data model: alphabets, words, and the machines enap learns and checks.
//!
//! Use this module to build, load (see [`crate::io`]) and transform models. It knows nothing
//! of learning or checking, in the manner of AutomataLib.
//!
//! - [`Alphabet`] interns any [`Symbol`] type to dense [`SymbolIdx`] indices.
//! - [`Dfa`], [`Mealy`], [`Moore`]: deterministic machines, all implementing [`DetMachine`],
//!   so algorithms in [`ops`] are written once for all three.
//! - [`Pmm`]: probabilistic Mealy machines (also MDPs and Markov chains).
//! - [`AnyModel`]: one model of any of these kinds.

mod alphabet;
mod any;
mod dfa;
mod error;
mod ids;
mod machine;
mod mealy;
mod moore;
mod pmm;
mod word;

pub mod graph;
pub mod ops;

pub use alphabet::{Alphabet, Symbol, SymbolIdx};
pub use any::AnyModel;
pub use dfa::{Dfa, DfaBuilder};
pub use error::{ModelError, ModelErrorKind, RunError};
pub use ids::{MachineKind, StateId};
pub use machine::DetMachine;
pub use mealy::{Mealy, MealyBuilder};
pub use moore::{Moore, MooreBuilder};
pub use pmm::{EdgeStats, Pmm, PmmBranch, PmmState, Provenance, PROB_SUM_TOLERANCE};
pub use word::Word;
