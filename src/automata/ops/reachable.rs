//! Reachable states, and the restriction of a machine to them.

use super::Quotient;
use crate::automata::{DetMachine, StateId};

/// The states reachable from the initial state, in breadth-first order.
///
/// The search tries inputs in index order, so the order is fixed by the machine alone.
///
/// # Arguments
/// * `m`: any deterministic machine (partial machines are fine).
///
/// # Returns
/// The reachable states; the first is the initial state.
///
/// # Complexity
/// Time O(|Q| · |Σ|), auxiliary space O(|Q|), for |Q| states and |Σ| inputs.
///
/// # Example
/// ```
/// use enap::automata::{ops::reachable_states, MealyBuilder, StateId};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "x", "s0").unwrap();
/// b.add_transition("lost", "a", "x", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// assert_eq!(reachable_states(&m), vec![StateId(0), StateId(1)]);
/// ```
pub fn reachable_states<M: DetMachine>(m: &M) -> Vec<StateId> {
    let mut seen = vec![false; m.num_states()];
    let mut order = vec![m.initial()];
    seen[m.initial().index()] = true;
    let mut head = 0;
    while head < order.len() {
        let s = order[head];
        head += 1;
        for i in m.inputs().indices() {
            if let Some(t) = m.successor(s, i) {
                if !seen[t.index()] {
                    seen[t.index()] = true;
                    order.push(t);
                }
            }
        }
    }
    order
}

/// The machine restricted to its reachable states.
///
/// States keep their names; they are renumbered in breadth-first order from the initial state
/// (see [`reachable_states`]), so the initial state becomes state 0.
///
/// # Complexity
/// Time O(|Q| · |Σ|), auxiliary space O(|Q|).
///
/// # Example
/// ```
/// use enap::automata::{ops::reachable, DetMachine, MealyBuilder};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("lost", "a", "x", "s0").unwrap();
/// b.add_transition("s0", "a", "y", "s0").unwrap();
/// let r = reachable(&b.build("s0").unwrap());
/// assert_eq!(r.num_states(), 1);
/// assert_eq!(r.state_name(r.initial()), "s0");
/// ```
pub fn reachable<M: Quotient>(m: &M) -> M {
    let order = reachable_states(m);
    let mut new_of_old = vec![None; m.num_states()];
    for (j, &s) in order.iter().enumerate() {
        new_of_old[s.index()] = Some(StateId(j as u32));
    }
    let names = order.iter().map(|&s| m.state_name(s).to_string()).collect();
    m.quotient(&order, &new_of_old, names)
}
