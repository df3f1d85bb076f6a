//! The structure of a hypothesis that conformance tests are built from: access sequences
//! (a state cover) and separating families (per state, words telling it from every other).

use std::collections::VecDeque;

use crate::automata::{DetMachine, StateId, SymbolIdx};

/// The shortest access sequence of each state (BFS in input order), `None` when unreachable.
pub fn access_sequences<M: DetMachine>(machine: &M) -> Vec<Option<Vec<SymbolIdx>>> {
    let n = machine.num_states();
    let mut acc: Vec<Option<Vec<SymbolIdx>>> = vec![None; n];
    let init = machine.initial();
    acc[init.index()] = Some(Vec::new());
    let mut queue = VecDeque::from([init]);
    while let Some(s) = queue.pop_front() {
        for i in machine.inputs().indices() {
            if let Some(t) = machine.successor(s, i) {
                if acc[t.index()].is_none() {
                    let mut w = acc[s.index()].clone().expect("visited");
                    w.push(i);
                    acc[t.index()] = Some(w);
                    queue.push_back(t);
                }
            }
        }
    }
    acc
}

const EPS: u32 = u32::MAX;
const UNSET: u32 = u32::MAX - 1;

/// For each state, the shortest words that separate it from each other state, deduplicated
/// and sorted (shortest first). The union over all states is a characterisation set.
///
/// Words are read with enap's output convention (the output after each symbol), so for DFA
/// and Moore machines the empty word separates states with different outputs. Pairs that no
/// word separates (the machine is not minimal) contribute nothing.
///
/// Runs a backward breadth-first search over pairs of states: `O(n² k)` time, `O(n²)` memory.
pub fn separating_family<M: DetMachine>(machine: &M) -> Vec<Vec<Vec<SymbolIdx>>> {
    let n = machine.num_states();
    let k = machine.inputs().len();
    let pair = |p: usize, q: usize| p * n + q;
    // sep[p*n+q] = (first input or EPS, next pair): the word is `first` followed by the
    // separating word of `next`.
    let mut first = vec![UNSET; n * n];
    let mut next = vec![u32::MAX; n * n];
    let mut queue = VecDeque::new();
    for p in 0..n {
        for q in p + 1..n {
            let (sp, sq) = (StateId(p as u32), StateId(q as u32));
            let base = if machine.state_output(sp) != machine.state_output(sq) {
                Some(EPS)
            } else {
                (0..k as u32).find(|&i| {
                    machine.transition_output(sp, SymbolIdx(i)) != machine.transition_output(sq, SymbolIdx(i))
                })
            };
            if let Some(b) = base {
                first[pair(p, q)] = b;
                queue.push_back((p, q));
            }
        }
    }
    // inverse[i][t]: the states that go to t on input i.
    let mut inverse = vec![vec![Vec::new(); n]; k];
    for s in machine.states() {
        for i in machine.inputs().indices() {
            if let Some(t) = machine.successor(s, i) {
                inverse[i.index()][t.index()].push(s.0 as usize);
            }
        }
    }
    while let Some((p2, q2)) = queue.pop_front() {
        for (i, inv) in inverse.iter().enumerate() {
            for &p in &inv[p2] {
                for &q in &inv[q2] {
                    if p == q {
                        continue;
                    }
                    let (a, b) = if p < q { (p, q) } else { (q, p) };
                    if first[pair(a, b)] == UNSET {
                        first[pair(a, b)] = i as u32;
                        let (c, d) = if p2 < q2 { (p2, q2) } else { (q2, p2) };
                        next[pair(a, b)] = pair(c, d) as u32;
                        queue.push_back((a, b));
                    }
                }
            }
        }
    }
    let word = |mut at: usize| {
        let mut w = Vec::new();
        loop {
            let f = first[at];
            if f == EPS {
                break;
            }
            w.push(SymbolIdx(f));
            if next[at] == u32::MAX {
                break;
            }
            at = next[at] as usize;
        }
        w
    };
    (0..n)
        .map(|p| {
            let mut ws: Vec<Vec<SymbolIdx>> = (0..n)
                .filter(|&q| q != p)
                .map(|q| pair(p.min(q), p.max(q)))
                .filter(|&at| first[at] != UNSET)
                .map(word)
                .collect();
            ws.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
            ws.dedup();
            ws
        })
        .collect()
}

/// The union of a separating family: one characterisation set, shortest words first.
pub(crate) fn characterisation_set(family: &[Vec<Vec<SymbolIdx>>]) -> Vec<Vec<SymbolIdx>> {
    let mut all: Vec<Vec<SymbolIdx>> = family.iter().flatten().cloned().collect();
    all.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
    all.dedup();
    if all.is_empty() {
        all.push(Vec::new());
    }
    all
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{Dfa, Mealy};
    use crate::learn::hypothesis::LearnedMachine;

    #[test]
    fn separating_words_of_a_counter_are_shortest() {
        // Mealy counter mod 3 on `a`, output 1 when wrapping; `b` outputs 0 and stays.
        let ab = crate::automata::Alphabet::new(['a', 'b']);
        let succ = [1, 0, 2, 1, 0, 2];
        let m: Mealy<char, u8> = Mealy::assemble(&ab, &succ, &[], &[0, 0, 0, 0, 1, 0]);
        let fam = separating_family(&m);
        let a = SymbolIdx(0);
        // State 2 is told from 0 and 1 by one `a`; 0 and 1 need `a a`.
        assert_eq!(fam[2], vec![vec![a]]);
        assert_eq!(fam[0], vec![vec![a], vec![a, a]]);
        assert_eq!(characterisation_set(&fam), vec![vec![a], vec![a, a]]);
        assert_eq!(access_sequences(&m), vec![Some(vec![]), Some(vec![a]), Some(vec![a, a])]);
    }

    #[test]
    fn dfa_states_with_different_acceptance_are_separated_by_the_empty_word() {
        let ab = crate::automata::Alphabet::new(['a']);
        let d = Dfa::assemble(&ab, &[1, 0], &[true, false], &[]);
        assert_eq!(separating_family(&d), vec![vec![vec![]], vec![vec![]]]);
    }
}
