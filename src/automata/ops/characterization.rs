//! Characterization sets (W) and harmonised separating families (for the Wp method).

use std::collections::{BTreeSet, HashMap, HashSet};

use super::equivalence::distinguishing_word;
use super::minimize::equivalence_classes;
use crate::automata::{DetMachine, StateId, SymbolIdx};

const UNDEF: u32 = u32::MAX;

/// The last observation of `w` from `s`: the output of the last step (or the state output for
/// the empty word), ⊥ once the run leaves the defined part.
fn last_output<M: DetMachine>(m: &M, s: StateId, w: &[SymbolIdx]) -> u32 {
    let Some((&last, init)) = w.split_last() else {
        return m.state_output(s).map_or(UNDEF, |o| o.0);
    };
    m.walk(s, init).and_then(|t| m.step_output(t, last)).map_or(UNDEF, |o| o.0)
}

/// Builds W and the family together: every new word refines the partition of all states by
/// their last outputs; the states whose block it splits get the word in their family.
fn build<M: DetMachine>(m: &M) -> (Vec<Vec<SymbolIdx>>, Vec<BTreeSet<Vec<SymbolIdx>>>) {
    let n = m.num_states();
    let class = equivalence_classes(m);
    let mut block = vec![0u32; n];
    let mut words = Vec::new();
    let mut family = vec![BTreeSet::new(); n];
    loop {
        // First block (by its first state) that still holds two inequivalent states.
        let mut first: HashMap<u32, usize> = HashMap::new();
        let mut pair = None;
        for s in 0..n {
            let f = *first.entry(block[s]).or_insert(s);
            if class[f] != class[s] {
                pair = Some((f, s));
                break;
            }
        }
        let Some((p, q)) = pair else { break };
        let w = distinguishing_word(m, StateId(p as u32), StateId(q as u32))
            .expect("inequivalent states have a separating word");
        let response: Vec<u32> = m.states().map(|s| last_output(m, s, &w)).collect();
        let mut new_ids: HashMap<(u32, u32), u32> = HashMap::new();
        let mut first_part: HashMap<u32, u32> = HashMap::new();
        let mut split: HashSet<u32> = HashSet::new();
        let new_block: Vec<u32> = (0..n)
            .map(|s| {
                let next = new_ids.len() as u32;
                let id = *new_ids.entry((block[s], response[s])).or_insert(next);
                if *first_part.entry(block[s]).or_insert(id) != id {
                    split.insert(block[s]);
                }
                id
            })
            .collect();
        for s in 0..n {
            if split.contains(&block[s]) {
                family[s].insert(w.clone());
            }
        }
        block = new_block;
        words.push(w);
    }
    (words, family)
}

fn shortlex(x: &Vec<SymbolIdx>, y: &Vec<SymbolIdx>) -> std::cmp::Ordering {
    x.len().cmp(&y.len()).then_with(|| x.cmp(y))
}

/// A characterization set W: every two inequivalent states of `m` differ on the **last**
/// output of some word in W.
///
/// (Differing on the last output is the strongest form: they then also differ on the whole
/// output word, which is what the W method compares.) Built by splitting: while some block of
/// states agreeing on all of W holds two inequivalent states, add a shortest word separating
/// two of them and refine every block by it. Each word splits at least one block, so
/// |W| < |Q|; in practice W is far smaller. For DFA and Moore machines W contains the empty
/// word when states differ in their own output; for Mealy machines it never does.
///
/// # Arguments
/// * `m`: any deterministic machine; unreachable and equivalent states are allowed (equivalent
///   states are simply not separated).
///
/// # Returns
/// W in shortlex order (by length, then index order).
///
/// # Complexity
/// Time O(|W| · (|Q| · d + B)), where d is the longest word in W and B the cost of one
/// shortest-separating-word search (at worst O(|Σ| · |Q|²), usually small); space O(|Q| + |W| · d).
///
/// # Example
/// ```
/// use enap::automata::{ops::characterization_set, MealyBuilder, SymbolIdx};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "x", "s2").unwrap();
/// b.add_transition("s2", "a", "y", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// let a = SymbolIdx(0);
/// // s2 shows y at once; s1 after one more a; s0 after two.
/// assert_eq!(characterization_set(&m), vec![vec![a], vec![a, a]]);
/// ```
///
/// # Reference
/// T. S. Chow, "Testing software design modeled by finite-state machines", 1978 (the W method).
pub fn characterization_set<M: DetMachine>(m: &M) -> Vec<Vec<SymbolIdx>> {
    let (mut w, _) = build(m);
    w.sort_by(shortlex);
    w.dedup();
    w
}

/// A harmonised separating family: per state `s` a set H_s of words such that any two
/// inequivalent states `s`, `t` differ on the last output of some word in H_s ∩ H_t.
///
/// This is the family of state identifiers that the Wp method tests with. Each H_s is a subset
/// of [`characterization_set`]: the words that split the block of `s` while W was built, so for
/// two states the word that first told them apart is in both sets.
///
/// # Returns
/// H_s for every state `s` (indexed by state), each in shortlex order.
///
/// # Complexity
/// As [`characterization_set`], plus O(|Q| · |W| · d) for the sets.
///
/// # Example
/// ```
/// use enap::automata::{ops::separating_family, MealyBuilder, SymbolIdx};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "x", "s2").unwrap();
/// b.add_transition("s2", "a", "y", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// let a = SymbolIdx(0);
/// let h = separating_family(&m);
/// // a·a splits all three states; a then tells s0 from s2, so s1 does not need it
/// assert_eq!(h[0], vec![vec![a], vec![a, a]]);
/// assert_eq!(h[1], vec![vec![a, a]]);
/// assert_eq!(h[2], vec![vec![a], vec![a, a]]);
/// ```
///
/// # Reference
/// S. Fujiwara et al., "Test selection based on finite state models", 1991 (the Wp method).
pub fn separating_family<M: DetMachine>(m: &M) -> Vec<Vec<Vec<SymbolIdx>>> {
    let (_, family) = build(m);
    family
        .into_iter()
        .map(|h| {
            let mut v: Vec<_> = h.into_iter().collect();
            v.sort_by(shortlex);
            v
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{Alphabet, Moore};

    /// Checks the defining properties on any machine.
    fn check<M: DetMachine>(m: &M) {
        let class = equivalence_classes(m);
        let w = characterization_set(m);
        let h = separating_family(m);
        for p in 0..m.num_states() {
            for q in 0..m.num_states() {
                let (sp, sq) = (StateId(p as u32), StateId(q as u32));
                let differs = |x: &Vec<SymbolIdx>| last_output(m, sp, x) != last_output(m, sq, x);
                if class[p] != class[q] {
                    assert!(w.iter().any(differs), "W misses {p} {q}");
                    assert!(h[p].iter().filter(|x| h[q].contains(x)).any(differs), "H misses {p} {q}");
                }
            }
            assert!(h[p].iter().all(|x| w.contains(x)));
        }
    }

    #[test]
    fn moore_family_on_random_machines() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..50 {
            let n = rng.random_range(1..25usize);
            let k = rng.random_range(1..4usize);
            let outs: Vec<SymbolIdx> = (0..n).map(|_| SymbolIdx(rng.random_range(0..2))).collect();
            let tr: Vec<Option<StateId>> =
                (0..n * k).map(|_| rng.random_bool(0.9).then(|| StateId(rng.random_range(0..n as u32)))).collect();
            let m = Moore::from_parts(
                Alphabet::new((0..k).map(|i| i as u8)),
                Alphabet::new([0u8, 1]),
                StateId(0),
                outs,
                tr,
                vec![],
            )
            .unwrap();
            check(&m);
            assert!(characterization_set(&m).len() < n.max(2));
        }
    }
}
