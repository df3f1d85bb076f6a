//! enap learns automata and proves things about them.
//!
//! It is a library and a command line (`enap`, see the book's CLI reference) for two jobs:
//! learning a model of a system, actively from a black box or passively from recorded
//! trajectories, and checking properties of the model it learned (or of any model you load).
//!
//! # Which part do I need?
//!
//! | you have | you want | use |
//! |---|---|---|
//! | a black box you can reset and feed inputs ([`learn::Sul`]) | a DFA, Mealy or Moore model | [`learn::Algorithm`] (L*, KV, L#) in a [`learn::Experiment`], with an equivalence oracle from [`learn::eq`] |
//! | demonstration episodes: input symbols and continuous actions | a probabilistic Mealy machine of the task phases | [`learn::extended::learn_pmm`] (the ENAP extended L*) |
//! | demonstrations with continuous `features` instead of symbols | the symbols first | [`robot::symbolize_dataset`] (HDBSCAN), then `learn_pmm` |
//! | discrete traces of a stochastic system | an MDP / Markov chain baseline | [`learn::alergia`] (Alergia, IOAlergia) |
//! | any model | LTL on infinite runs, LTLf on finite ones | [`check::ltl`], [`check::ltlf`] |
//! | a PMM or MDP | `Pmax=? [ F "goal" ]` with a sound bound | [`check::prob::evaluate`] |
//! | a learned PMM | the PMM driving a robot, step by step | [`robot::PmmController`] |
//! | a model file (AALpy DOT, enap JSON) | to read, write, convert it | [`io::load_model`], [`io::save_model`] |
//!
//! The data model ([`automata`]) knows nothing of learning or checking; learners talk to
//! systems only through the oracle traits of [`learn`], and caches and counters are decorators
//! around those. Every random choice takes a seed.
//!
//! # Example: learn your own system
//!
//! Implement [`learn::Sul`] (reset with `pre`, feed one input with `step`), hand it to a
//! learner and an equivalence oracle, and read the machine back. `run_sul` numbers the
//! system's outputs as they come in, so the learner (of `Mealy<_, SymbolIdx>`) works on
//! numbers whatever your symbol types, and gives the machine back with your symbols:
//!
//! ```
//! use enap::automata::{ops::equivalent, Alphabet, DetMachine, Mealy, MealyBuilder, SymbolIdx};
//! use enap::learn::{Experiment, LSharp, LSharpConfig, Sul, SulError, WpMethodOracle};
//!
//! /// Your system: a turnstile. A coin unlocks it, a push locks it again.
//! struct Turnstile { locked: bool }
//!
//! impl Sul for Turnstile {
//!     type Input = &'static str;
//!     type Output = &'static str;
//!     fn pre(&mut self) { self.locked = true; }
//!     fn step(&mut self, input: &&'static str) -> Result<&'static str, SulError> {
//!         let out = match (*input, self.locked) {
//!             ("coin", true) => "unlock",
//!             ("coin", false) => "thanks",
//!             ("push", true) => "blocked",
//!             _ => "lock",
//!         };
//!         self.locked = *input == "push";
//!         Ok(out)
//!     }
//! }
//!
//! let inputs = Alphabet::new(["coin", "push"]);
//! let learner = LSharp::<Mealy<&str, SymbolIdx>>::new(inputs, LSharpConfig::default());
//! let outcome = Experiment::builder(learner, WpMethodOracle::new(1)).run_sul(Turnstile { locked: true });
//! let learned: Mealy<&str, &str> = outcome.unwrap().hypothesis;
//!
//! // Exactly the turnstile's machine: two states.
//! let mut b = MealyBuilder::new();
//! for (from, input, output, to) in [("locked", "coin", "unlock", "open"), ("locked", "push", "blocked", "locked"),
//!                                   ("open", "coin", "thanks", "open"), ("open", "push", "lock", "locked")] {
//!     b.add_transition(from, input, output, to).unwrap();
//! }
//! let expected: Mealy<&str, &str> = b.build("locked").unwrap();
//! assert_eq!(learned.num_states(), 2);
//! assert!(equivalent(&learned, &expected).unwrap());
//! ```
//!
//! # Example: learn a Mealy machine exactly
//!
//! ```
//! use enap::automata::ops::{equivalent, random_mealy};
//! use enap::automata::{DetMachine, Mealy};
//! use enap::learn::{Algorithm, Experiment, LearnerConfig, MachineOracle, PerfectOracle};
//!
//! // The black box: a seeded random 12-state Mealy machine (3 inputs, 2 outputs).
//! let target = random_mealy(12, 3, 2, 7).unwrap();
//! let learner = Algorithm::LSharp.learner::<Mealy>(target.inputs().clone(), &LearnerConfig::default());
//! let outcome = Experiment::builder(learner, PerfectOracle::symbols(&target))
//!     .run(MachineOracle::symbols(&target))
//!     .unwrap();
//! assert!(equivalent(&outcome.hypothesis, &target).unwrap());
//! assert_eq!(outcome.hypothesis.num_states(), 12);
//! ```
#![deny(missing_docs)]

// The README's examples compile and pass as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

/// Gives a fieldless enum of choices one spelling of each choice's name, used everywhere: the
/// command line (`clap::ValueEnum`, with the `cli` feature), the Python options and the reports
/// (`FromStr`, `Display`, `name()`, `NAMES`).
macro_rules! named_choices {
    ($what:literal, $ty:ident { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every choice's name, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// This choice's name, as the command line and the Python options spell it.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl std::str::FromStr for $ty {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                match s {
                    $($name => Ok($ty::$variant),)+
                    _ => Err(format!(concat!("unknown ", $what, " `{}`: expected {}"), s, Self::NAMES.join(", "))),
                }
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        #[cfg(feature = "cli")]
        impl clap::ValueEnum for $ty {
            fn value_variants<'a>() -> &'a [Self] {
                &[$($ty::$variant),+]
            }
            fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
                Some(clap::builder::PossibleValue::new(self.name()))
            }
        }
    };
}

pub mod automata;
pub mod bench;
pub mod check;
#[cfg(feature = "cli")]
pub mod cli;
pub mod data;
pub mod io;
pub mod learn;
// The Python package's native module (`enap._native`); see src/python/enap/ for its Python side.
#[cfg(feature = "python")]
mod python;
pub mod robot;
pub mod special;
