//! Algorithms on deterministic machines: minimisation, equivalence with a shortest separating
//! word, covers, characterization sets, completion and seeded random machines.
//!
//! Use this module whenever you transform or compare [`Dfa`], [`Mealy`] or [`Moore`] machines,
//! or need the test-suite ingredients (state cover, transition cover, W set, separating
//! families) that conformance-testing equivalence oracles build on.
//!
//! Every algorithm is written once, as a free function over the [`DetMachine`] trait, in the
//! manner of petgraph's `algo` module. Functions that must build a new machine of the same type
//! ([`minimize`], [`reachable`]) are bounded on [`Quotient`], which all three deterministic
//! types implement; completion and random generation have one function per type because what
//! they add (a sink's output, an output alphabet) depends on the type.
//!
//! # Semantics of partial machines
//!
//! A missing transition is observable: a word that leaves the defined part of a machine
//! produces the distinct output "undefined" (⊥) at that step and at every later step. Two
//! states are equivalent when they agree on every word under this rule, so a partial machine is
//! never equivalent to its completion. (A DFA run with [`Dfa::accepts`] treats a missing
//! transition as rejection; to compare partial DFAs by language, complete both with a
//! rejecting sink first, see [`complete_dfa`].)
//!
//! Words are over input indices ([`SymbolIdx`]) unless a function compares two machines with
//! different alphabets ([`find_separating_word`]), which maps inputs and outputs by symbol.
//!
//! [`Dfa::accepts`]: crate::automata::Dfa::accepts

mod characterization;
mod completion;
mod cover;
mod equivalence;
mod minimize;
mod partition;
mod random;
mod reachable;

pub use characterization::{characterization_set, separating_family};
pub use completion::{complete_dfa, complete_mealy, complete_moore, Completion, MealyCompletion};
pub use cover::{access_sequences, state_cover, transition_cover};
pub use equivalence::{
    distinguishing_word, equivalent, find_separating_word, shortest_difference, IncomparableError, Separation,
};
pub use minimize::{equivalence_classes, is_minimal, minimize};
pub use random::{random_dfa, random_mealy, random_moore, random_pmm, RandomError, RandomPmmConfig};
pub use reachable::{reachable, reachable_states};

use super::{DetMachine, Dfa, Mealy, Moore, StateId, Symbol, SymbolIdx};

/// Deterministic machines that can be rebuilt from a selection of their own states.
///
/// This is the one constructor the generic algorithms need: [`reachable`] keeps a subset of
/// the states, [`minimize`] keeps one representative per equivalence class. Implemented for
/// [`Dfa`], [`Mealy`] and [`Moore`].
pub trait Quotient: DetMachine + Sized {
    /// A machine of the same kind and alphabets with `reps.len()` states, where new state `j`
    /// has the outputs of old state `reps[j]`, and each old transition `reps[j] --i--> t`
    /// becomes `j --i--> new_of_old[t]` (undefined when `new_of_old[t]` is `None`).
    ///
    /// `reps` must not be empty; `reps[0]` becomes the initial state. `names` gives the new
    /// state names (empty: `s0, s1, ...`).
    fn quotient(&self, reps: &[StateId], new_of_old: &[Option<StateId>], names: Vec<String>) -> Self;
}

fn mapped_successor<M: DetMachine>(
    m: &M,
    rep: StateId,
    i: SymbolIdx,
    new_of_old: &[Option<StateId>],
) -> Option<StateId> {
    m.successor(rep, i).and_then(|t| new_of_old[t.index()])
}

impl<I: Symbol> Quotient for Dfa<I> {
    fn quotient(&self, reps: &[StateId], new_of_old: &[Option<StateId>], names: Vec<String>) -> Self {
        let accepting = reps.iter().map(|&r| self.is_accepting(r)).collect();
        let transitions = reps
            .iter()
            .flat_map(|&r| self.inputs().indices().map(move |i| mapped_successor(self, r, i, new_of_old)))
            .collect();
        Dfa::from_parts(self.inputs().clone(), StateId(0), accepting, transitions, names)
            .expect("a quotient of a valid DFA is valid")
    }
}

impl<I: Symbol, O: Symbol> Quotient for Moore<I, O> {
    fn quotient(&self, reps: &[StateId], new_of_old: &[Option<StateId>], names: Vec<String>) -> Self {
        let outputs = reps.iter().map(|&r| self.output_of(r)).collect();
        let transitions = reps
            .iter()
            .flat_map(|&r| self.inputs().indices().map(move |i| mapped_successor(self, r, i, new_of_old)))
            .collect();
        Moore::from_parts(self.inputs().clone(), self.outputs().clone(), StateId(0), outputs, transitions, names)
            .expect("a quotient of a valid Moore machine is valid")
    }
}

impl<I: Symbol, O: Symbol> Quotient for Mealy<I, O> {
    fn quotient(&self, reps: &[StateId], new_of_old: &[Option<StateId>], names: Vec<String>) -> Self {
        let names = if names.is_empty() { (0..reps.len()).map(|j| format!("s{j}")).collect() } else { names };
        let transitions = reps
            .iter()
            .flat_map(|&r| {
                self.inputs().indices().map(move |i| {
                    let (t, o) = self.transition(r, i)?;
                    Some((new_of_old[t.index()]?, o))
                })
            })
            .collect();
        Mealy::from_parts(self.inputs().clone(), self.outputs().clone(), StateId(0), transitions, names)
            .expect("a quotient of a valid Mealy machine is valid")
    }
}
