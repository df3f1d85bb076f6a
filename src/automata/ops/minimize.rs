//! Minimisation of DFA, Mealy and Moore machines (Hopcroft's partition refinement).

use super::partition::coarsest_partition;
use super::reachable::reachable_states;
use super::Quotient;
use crate::automata::{DetMachine, StateId};

/// The minimal machine equivalent to `m`.
///
/// Unreachable states are removed first, then equivalent states are merged by Hopcroft's
/// partition refinement. Partial machines are minimised under the rule that "undefined" is an
/// output of its own (see the [module docs](super)), so the result is partial exactly where
/// `m` is.
///
/// The result is canonical: its states are numbered in breadth-first order from the initial
/// state, trying inputs in index order, and named `s0, s1, ...` in that order. Two equivalent
/// machines with the same alphabets therefore minimise to equal values.
///
/// # Arguments
/// * `m`: a [`Dfa`](crate::automata::Dfa), [`Mealy`](crate::automata::Mealy) or
///   [`Moore`](crate::automata::Moore) machine, complete or partial.
///
/// # Returns
/// A machine of the same type with the same alphabets and the fewest states.
///
/// # Complexity
/// Time O(|Σ| · |Q| log |Q|) (plus O(|Σ| · |Q|) to group the initial partition), auxiliary
/// space O(|Σ| · |Q|), for |Q| states and |Σ| inputs.
///
/// # Example
/// ```
/// use enap::automata::{ops::minimize, DetMachine, MooreBuilder};
/// // a three-state cycle where s1 and s2 both show "odd" and behave alike
/// let mut b = MooreBuilder::<&str, &str>::new();
/// b.set_output("s0", "even");
/// b.set_output("s1", "odd");
/// b.set_output("s2", "odd");
/// b.add_transition("s0", "a", "s1").unwrap();
/// b.add_transition("s1", "a", "s2").unwrap();
/// b.add_transition("s2", "a", "s2").unwrap();
/// let m = minimize(&b.build("s0").unwrap());
/// assert_eq!(m.num_states(), 2);
/// ```
///
/// # Reference
/// J. Hopcroft, "An n log n algorithm for minimizing states in a finite automaton", 1971.
pub fn minimize<M: Quotient>(m: &M) -> M {
    let reach = reachable_states(m);
    let local_class = coarsest_partition(m, &reach);
    let mut class = vec![u32::MAX; m.num_states()];
    for (j, &s) in reach.iter().enumerate() {
        class[s.index()] = local_class[j];
    }
    let num_classes = local_class.iter().max().map_or(0, |&c| c as usize + 1);
    let mut new_of_class: Vec<Option<StateId>> = vec![None; num_classes];
    let mut reps = vec![m.initial()];
    new_of_class[class[m.initial().index()] as usize] = Some(StateId(0));
    let mut head = 0;
    while head < reps.len() {
        let r = reps[head];
        head += 1;
        for i in m.inputs().indices() {
            if let Some(t) = m.successor(r, i) {
                let c = class[t.index()] as usize;
                if new_of_class[c].is_none() {
                    new_of_class[c] = Some(StateId(reps.len() as u32));
                    reps.push(t);
                }
            }
        }
    }
    let new_of_old: Vec<Option<StateId>> =
        class.iter().map(|&c| if c == u32::MAX { None } else { new_of_class[c as usize] }).collect();
    let names = (0..reps.len()).map(|j| format!("s{j}")).collect();
    m.quotient(&reps, &new_of_old, names)
}

/// Whether `m` is minimal: every state is reachable and no two states are equivalent.
///
/// # Complexity
/// As [`minimize`], without building a machine.
///
/// # Example
/// ```
/// use enap::automata::{ops::is_minimal, MealyBuilder};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "x", "s0").unwrap();
/// assert!(!is_minimal(&b.build("s0").unwrap())); // s0 and s1 both answer x forever
/// ```
pub fn is_minimal<M: DetMachine>(m: &M) -> bool {
    let reach = reachable_states(m);
    if reach.len() != m.num_states() {
        return false;
    }
    let class = coarsest_partition(m, &reach);
    class.iter().max().map_or(0, |&c| c as usize + 1) == m.num_states()
}

/// The equivalence class of every state of `m` (reachable or not).
///
/// Entry `s` is the class of state `s`; classes are numbered `0..` in order of their first
/// state. Two states are in the same class exactly when no word separates them.
///
/// # Complexity
/// Time O(|Σ| · |Q| log |Q|), auxiliary space O(|Σ| · |Q|).
///
/// # Example
/// ```
/// use enap::automata::{ops::equivalence_classes, MealyBuilder};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "y", "s2").unwrap();
/// b.add_transition("s2", "a", "y", "s2").unwrap();
/// assert_eq!(equivalence_classes(&b.build("s0").unwrap()), vec![0, 1, 1]);
/// ```
pub fn equivalence_classes<M: DetMachine>(m: &M) -> Vec<u32> {
    let all: Vec<StateId> = m.states().collect();
    coarsest_partition(m, &all)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{DfaBuilder, Mealy, MealyBuilder, Moore, MooreBuilder, SymbolIdx};

    fn mealy(edges: &[(&str, &str, &str, &str)], init: &str) -> Mealy<String, String> {
        let mut b = MealyBuilder::new();
        for &(f, i, o, t) in edges {
            b.add_transition(f, i, o, t).unwrap();
        }
        b.build(init).unwrap()
    }

    /// A Moore machine from (state, output) pairs and (from, input, to) edges; the first state
    /// is initial.
    fn moore(outputs: &[(&str, u8)], edges: &[(&str, char, &str)]) -> Moore<char, u8> {
        let mut b = MooreBuilder::new();
        for &(s, o) in outputs {
            b.set_output(s, o);
        }
        for &(f, i, t) in edges {
            b.add_transition(f, i, t).unwrap();
        }
        b.build(outputs[0].0).unwrap()
    }

    #[test]
    fn mealy_merges_equivalent_states_and_numbers_bfs() {
        // s0 -a/x-> s1, s0 -b/x-> s2; s1 and s2 equivalent (both loop a/y, b/y).
        let m = mealy(
            &[
                ("s0", "a", "x", "s1"),
                ("s0", "b", "x", "s2"),
                ("s1", "a", "y", "s1"),
                ("s1", "b", "y", "s2"),
                ("s2", "a", "y", "s2"),
                ("s2", "b", "y", "s1"),
                ("u", "a", "z", "s0"),
                ("u", "b", "z", "u"),
            ],
            "s0",
        );
        let min = minimize(&m);
        assert_eq!(min.num_states(), 2);
        let (a, b) = (SymbolIdx(0), SymbolIdx(1));
        let (x, y) = (SymbolIdx(0), SymbolIdx(1));
        assert_eq!(min.transition(StateId(0), a), Some((StateId(1), x)));
        assert_eq!(min.transition(StateId(0), b), Some((StateId(1), x)));
        assert_eq!(min.transition(StateId(1), a), Some((StateId(1), y)));
        assert_eq!(min.transition(StateId(1), b), Some((StateId(1), y)));
        assert_eq!(min.names(), &["s0".to_string(), "s1".to_string()]);
        assert!(is_minimal(&min));
        assert!(!is_minimal(&m));
        assert_eq!(minimize(&min), min);
    }

    #[test]
    fn partial_mealy_keeps_undefined_distinct() {
        // s1 has no transition on b, s2 has b/y: not equivalent even though a-behaviour agrees.
        let m = mealy(
            &[
                ("s0", "a", "x", "s1"),
                ("s0", "b", "x", "s2"),
                ("s1", "a", "y", "s1"),
                ("s2", "a", "y", "s2"),
                ("s2", "b", "y", "s2"),
            ],
            "s0",
        );
        assert_eq!(minimize(&m).num_states(), 3);
        assert!(is_minimal(&m));
        // Two states with no transitions at all are equivalent.
        let d = mealy(&[("s0", "a", "x", "d1"), ("s0", "b", "x", "d2")], "s0");
        let min = minimize(&d);
        assert_eq!(min.num_states(), 2);
        assert!(!min.is_complete());
    }

    #[test]
    fn dfa_even_a_parity_minimises_to_two_states() {
        let mut b = DfaBuilder::<char>::new();
        b.set_accepting("e0", true);
        b.set_accepting("e1", true);
        b.add_transition("e0", 'a', "o0").unwrap();
        b.add_transition("o0", 'a', "e1").unwrap();
        b.add_transition("e1", 'a', "o1").unwrap();
        b.add_transition("o1", 'a', "e0").unwrap();
        let d = b.build("e0").unwrap();
        let min = minimize(&d);
        assert_eq!(min.num_states(), 2);
        assert!(min.is_accepting(StateId(0)));
        assert!(!min.is_accepting(StateId(1)));
        assert_eq!(equivalence_classes(&d), vec![0, 0, 1, 1]); // states e0, e1, o0, o1
    }

    #[test]
    fn moore_partial_states_differ_from_complete_ones() {
        let outputs = [("p", 0), ("q", 1), ("r", 1)];
        // q is complete, r has no transition on b: they differ.
        let m = moore(&outputs, &[("p", 'a', "q"), ("p", 'b', "r"), ("q", 'a', "q"), ("q", 'b', "q"), ("r", 'a', "r")]);
        assert!(is_minimal(&m));
        // Both q and r lack b and show 1 forever on a: they merge.
        let m = moore(&outputs, &[("p", 'a', "q"), ("p", 'b', "r"), ("q", 'a', "r"), ("r", 'a', "q")]);
        assert_eq!(minimize(&m).num_states(), 2);
    }
}
