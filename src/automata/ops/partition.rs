//! Hopcroft's partition refinement, the engine behind [`minimize`](super::minimize).
//!
//! The machine is first turned into a complete one over a chosen, successor-closed set of
//! states: missing transitions go to an extra sink state whose observations are "undefined"
//! (⊥), so partial machines are handled by the same loop. The initial partition groups
//! states by what they show without moving: the state output (DFA, Moore; ⊥ for the sink) or
//! the row of transition outputs (Mealy; ⊥ where undefined).

use std::collections::HashMap;

use crate::automata::{DetMachine, MachineKind, StateId};

const UNDEFINED: u32 = u32::MAX;

/// The coarsest partition of `states` (which must be closed under successors) into classes of
/// equivalent states. Entry `j` of the result is the class of `states[j]`; classes are
/// numbered `0..` by first appearance in `states`.
pub(crate) fn coarsest_partition<M: DetMachine>(m: &M, states: &[StateId]) -> Vec<u32> {
    let k = m.inputs().len();
    let n_real = states.len();
    let mut local = vec![UNDEFINED; m.num_states()];
    for (j, s) in states.iter().enumerate() {
        local[s.index()] = j as u32;
    }
    let sink = n_real as u32;
    let mut succ = vec![sink; (n_real + 1) * k];
    let mut partial = false;
    for (j, &s) in states.iter().enumerate() {
        for i in m.inputs().indices() {
            match m.successor(s, i) {
                Some(t) => {
                    let lt = local[t.index()];
                    assert!(lt != UNDEFINED, "coarsest_partition: state set not closed under successors");
                    succ[j * k + i.index()] = lt;
                }
                None => partial = true,
            }
        }
    }
    let n = if partial { n_real + 1 } else { n_real };
    succ.truncate(n * k);

    // Initial blocks by observation signature.
    let mealy = m.kind() == MachineKind::Mealy;
    let signature = |j: usize| -> Vec<u32> {
        if j == n_real {
            return if mealy { vec![UNDEFINED; k] } else { vec![UNDEFINED] };
        }
        let s = states[j];
        if mealy {
            m.inputs().indices().map(|i| m.transition_output(s, i).map_or(UNDEFINED, |o| o.0)).collect()
        } else {
            vec![m.state_output(s).map_or(UNDEFINED - 1, |o| o.0)]
        }
    };
    let mut ids: HashMap<Vec<u32>, u32> = HashMap::new();
    let initial: Vec<u32> = (0..n)
        .map(|j| {
            let next = ids.len() as u32;
            *ids.entry(signature(j)).or_insert(next)
        })
        .collect();
    let blocks = refine(n, k, &succ, &initial, ids.len());

    // Renumber classes by first appearance among the real states.
    let mut renum = vec![UNDEFINED; n];
    let mut next = 0;
    blocks[..n_real]
        .iter()
        .map(|&b| {
            if renum[b as usize] == UNDEFINED {
                renum[b as usize] = next;
                next += 1;
            }
            renum[b as usize]
        })
        .collect()
}

/// Hopcroft's algorithm on a complete machine `succ[s * k + i]` with an initial partition
/// `initial[s] in 0..num_initial`. Returns the block of every state.
///
/// Time O(k · n log n): each state enters a splitter at most log n times per input.
fn refine(n: usize, k: usize, succ: &[u32], initial: &[u32], num_initial: usize) -> Vec<u32> {
    if n == 0 {
        return Vec::new();
    }
    // Predecessor lists per input, in compressed rows: preds of t under i are
    // pred[off[i * (n + 1) + t] .. off[i * (n + 1) + t + 1]].
    let mut off = vec![0u32; k * (n + 1)];
    for s in 0..n {
        for i in 0..k {
            off[i * (n + 1) + succ[s * k + i] as usize + 1] += 1;
        }
    }
    for i in 0..k {
        for t in 0..n {
            off[i * (n + 1) + t + 1] += off[i * (n + 1) + t];
        }
    }
    let mut fill = off.clone();
    let mut pred = vec![0u32; n * k];
    for s in 0..n {
        for i in 0..k {
            let slot = &mut fill[i * (n + 1) + succ[s * k + i] as usize];
            pred[(i * n) + *slot as usize] = s as u32;
            *slot += 1;
        }
    }

    // Refinable partition: elements of block b are elems[start[b]..end[b]]; the marked ones
    // are moved to the front of their block.
    let mut start = vec![0u32; num_initial];
    let mut end = vec![0u32; num_initial];
    for &b in initial {
        end[b as usize] += 1;
    }
    let mut acc = 0;
    for b in 0..num_initial {
        start[b] = acc;
        acc += end[b];
        end[b] = start[b];
    }
    let mut elems = vec![0u32; n];
    let mut loc = vec![0u32; n];
    let mut block_of = initial.to_vec();
    for s in 0..n {
        let b = initial[s] as usize;
        elems[end[b] as usize] = s as u32;
        loc[s] = end[b];
        end[b] += 1;
    }
    let mut marked = vec![0u32; num_initial];
    let mut touched: Vec<u32> = Vec::new();

    let mut in_work = vec![false; num_initial * k];
    let mut work: Vec<(u32, u32)> = Vec::new();
    let largest = (0..num_initial).max_by_key(|&b| (end[b] - start[b], std::cmp::Reverse(b))).unwrap_or(0);
    for b in (0..num_initial).rev() {
        if b != largest {
            for i in (0..k).rev() {
                in_work[b * k + i] = true;
                work.push((b as u32, i as u32));
            }
        }
    }

    let mut splitter: Vec<u32> = Vec::new();
    while let Some((a, i)) = work.pop() {
        let (a, i) = (a as usize, i as usize);
        in_work[a * k + i] = false;
        splitter.clear();
        splitter.extend_from_slice(&elems[start[a] as usize..end[a] as usize]);
        for &t in &splitter {
            let row = i * (n + 1) + t as usize;
            for &p in &pred[i * n + off[row] as usize..i * n + off[row + 1] as usize] {
                let p = p as usize;
                let b = block_of[p] as usize;
                let target = start[b] + marked[b];
                let pos = loc[p];
                if pos < target {
                    continue; // already marked
                }
                let other = elems[target as usize];
                elems.swap(pos as usize, target as usize);
                loc[other as usize] = pos;
                loc[p] = target;
                if marked[b] == 0 {
                    touched.push(b as u32);
                }
                marked[b] += 1;
            }
        }
        for &b in &touched {
            let b = b as usize;
            let m = marked[b];
            marked[b] = 0;
            let size = end[b] - start[b];
            if m == size {
                continue;
            }
            // The marked prefix becomes a new block.
            let nb = start.len();
            start.push(start[b]);
            end.push(start[b] + m);
            marked.push(0);
            start[b] += m;
            for &e in &elems[start[nb] as usize..end[nb] as usize] {
                block_of[e as usize] = nb as u32;
            }
            in_work.resize((nb + 1) * k, false);
            for c in 0..k {
                if in_work[b * k + c] {
                    in_work[nb * k + c] = true;
                    work.push((nb as u32, c as u32));
                } else {
                    let smaller = if m <= size - m { nb } else { b };
                    in_work[smaller * k + c] = true;
                    work.push((smaller as u32, c as u32));
                }
            }
        }
        touched.clear();
    }
    block_of
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: Moore-style refinement until stable.
    fn naive(n: usize, k: usize, succ: &[u32], initial: &[u32]) -> Vec<u32> {
        let mut cls = initial.to_vec();
        loop {
            let mut ids: HashMap<Vec<u32>, u32> = HashMap::new();
            let next: Vec<u32> = (0..n)
                .map(|s| {
                    let mut sig = vec![cls[s]];
                    sig.extend((0..k).map(|i| cls[succ[s * k + i] as usize]));
                    let l = ids.len() as u32;
                    *ids.entry(sig).or_insert(l)
                })
                .collect();
            let count = |v: &[u32]| v.iter().collect::<std::collections::HashSet<_>>().len();
            if count(&next) == count(&cls) {
                return next;
            }
            cls = next;
        }
    }

    fn same_partition(a: &[u32], b: &[u32]) -> bool {
        (0..a.len()).all(|x| (0..a.len()).all(|y| (a[x] == a[y]) == (b[x] == b[y])))
    }

    #[test]
    fn hopcroft_agrees_with_naive_refinement() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..300 {
            let n = rng.random_range(1..30);
            let k = rng.random_range(1..4);
            let blocks = rng.random_range(1..4u32);
            let succ: Vec<u32> = (0..n * k).map(|_| rng.random_range(0..n as u32)).collect();
            let mut initial: Vec<u32> = (0..n).map(|_| rng.random_range(0..blocks)).collect();
            // make block ids dense
            let mut ids = HashMap::new();
            for b in initial.iter_mut() {
                let l = ids.len() as u32;
                *b = *ids.entry(*b).or_insert(l);
            }
            let got = refine(n, k, &succ, &initial, ids.len());
            assert!(same_partition(&got, &naive(n, k, &succ, &initial)));
        }
    }
}
