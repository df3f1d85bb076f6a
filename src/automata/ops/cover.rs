//! State and transition covers: shortest access sequences to every state.

use crate::automata::{DetMachine, SymbolIdx};

/// The shortest access sequence of every state, indexed by state.
///
/// Breadth-first from the initial state, inputs in index order: each sequence is a shortest
/// word reaching its state and, among the shortest, the least in index order. `None` for
/// unreachable states.
///
/// # Complexity
/// Time O(|Q| · |Σ| + total length of the sequences), auxiliary space O(|Q|).
///
/// # Example
/// ```
/// use enap::automata::{ops::access_sequences, MealyBuilder, SymbolIdx};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s0").unwrap();
/// b.add_transition("s0", "b", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "x", "s0").unwrap();
/// b.add_transition("s1", "b", "x", "s1").unwrap();
/// let m = b.build("s0").unwrap();
/// assert_eq!(access_sequences(&m), vec![Some(vec![]), Some(vec![SymbolIdx(1)])]);
/// ```
pub fn access_sequences<M: DetMachine>(m: &M) -> Vec<Option<Vec<SymbolIdx>>> {
    let mut acc: Vec<Option<Vec<SymbolIdx>>> = vec![None; m.num_states()];
    acc[m.initial().index()] = Some(Vec::new());
    let mut queue = vec![m.initial()];
    let mut head = 0;
    while head < queue.len() {
        let s = queue[head];
        head += 1;
        for i in m.inputs().indices() {
            if let Some(t) = m.successor(s, i) {
                if acc[t.index()].is_none() {
                    let mut w = acc[s.index()].clone().expect("queued states have a sequence");
                    w.push(i);
                    acc[t.index()] = Some(w);
                    queue.push(t);
                }
            }
        }
    }
    acc
}

/// A state cover: one shortest access sequence per reachable state, in breadth-first order
/// of the states (so the first is the empty word).
///
/// # Complexity
/// As [`access_sequences`].
///
/// # Example
/// ```
/// use enap::automata::{ops::state_cover, MealyBuilder, SymbolIdx};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "x", "s2").unwrap();
/// b.add_transition("s2", "a", "x", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// let a = SymbolIdx(0);
/// assert_eq!(state_cover(&m), vec![vec![], vec![a], vec![a, a]]);
/// ```
pub fn state_cover<M: DetMachine>(m: &M) -> Vec<Vec<SymbolIdx>> {
    let mut cover: Vec<Vec<SymbolIdx>> = access_sequences(m).into_iter().flatten().collect();
    // BFS order is shortlex order of the access sequences.
    cover.sort_by(|x, y| x.len().cmp(&y.len()).then_with(|| x.cmp(y)));
    cover
}

/// A transition cover: the empty word and every state-cover word extended by every input.
///
/// Each word appears once; the state cover is contained in it. Undefined transitions are
/// included too (a test suite should check that the system lacks them as well). Order:
/// the empty word, then by state (breadth-first) and input index.
///
/// # Complexity
/// Time and space O(|Q| · |Σ| · d), for d the longest access sequence.
///
/// # Example
/// ```
/// use enap::automata::{ops::transition_cover, MealyBuilder, SymbolIdx};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "x", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// let a = SymbolIdx(0);
/// assert_eq!(transition_cover(&m), vec![vec![], vec![a], vec![a, a]]);
/// ```
pub fn transition_cover<M: DetMachine>(m: &M) -> Vec<Vec<SymbolIdx>> {
    let mut cover = vec![Vec::new()];
    for p in state_cover(m) {
        for i in m.inputs().indices() {
            let mut w = p.clone();
            w.push(i);
            cover.push(w);
        }
    }
    cover
}
