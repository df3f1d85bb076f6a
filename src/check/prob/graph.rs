//! Qualitative precomputation on the graph of a sparse MDP: which states reach the target with
//! probability 0 or 1 (for the best and the worst adversary), strongly connected components and
//! maximal end components.
//!
//! These sets are exact (no numbers involved) and fix the values that numeric iteration must not
//! touch; removing them is also what makes the upper bound of interval iteration converge.
//! Algorithms follow Baier & Katoen, *Principles of Model Checking*, §10.6 (Prob0A, Prob0E,
//! Prob1A, Prob1E) and de Alfaro's MEC decomposition. All run in O(branches) per round.

use super::sparse::{Predecessors, SparseMdp};

/// States that can reach `target` under some adversary (`Pmax > 0`); complement: Prob0A.
pub fn reach_some(mdp: &SparseMdp, pred: &Predecessors, target: &[bool]) -> Vec<bool> {
    let mut seen = target.to_vec();
    let mut queue: Vec<u32> = (0..mdp.num_states() as u32).filter(|&s| target[s as usize]).collect();
    while let Some(t) = queue.pop() {
        for &c in pred.of(t) {
            let s = pred.owner[c as usize];
            if !seen[s as usize] {
                seen[s as usize] = true;
                queue.push(s);
            }
        }
    }
    seen
}

/// States that reach `target` with positive probability under every adversary (`Pmin > 0`);
/// complement: Prob0E.
pub fn reach_all(mdp: &SparseMdp, pred: &Predecessors, target: &[bool]) -> Vec<bool> {
    let n = mdp.num_states();
    let mut in_set = target.to_vec();
    let mut missing: Vec<u32> = (0..n as u32).map(|s| mdp.choices(s).len() as u32).collect();
    let mut choice_hit = vec![false; mdp.num_choices()];
    let mut queue: Vec<u32> = (0..n as u32).filter(|&s| target[s as usize]).collect();
    while let Some(t) = queue.pop() {
        for &c in pred.of(t) {
            if choice_hit[c as usize] {
                continue;
            }
            choice_hit[c as usize] = true;
            let s = pred.owner[c as usize];
            missing[s as usize] -= 1;
            if missing[s as usize] == 0 && !in_set[s as usize] {
                in_set[s as usize] = true;
                queue.push(s);
            }
        }
    }
    in_set
}

/// States with `Pmax = 1` (Prob1E): the greatest fixed point of "some choice stays inside and
/// may reach the target".
pub fn prob1_max(mdp: &SparseMdp, pred: &Predecessors, target: &[bool]) -> Vec<bool> {
    prob1_max_within(mdp, pred, target, &reach_some(mdp, pred, target))
}

/// [`prob1_max`] given [`reach_some`]'s result `pmax_pos` (the first round of the fixed point).
///
/// Each round keeps the states that reach the target through choices whose branches all stay in
/// the current set. Choices are marked as leaving the set when one of their successors is
/// removed, through the predecessor lists, so a round costs its search plus the removed states'
/// predecessors; when no removal touches a choice of a kept state the next round would find the
/// same set, and it is not run.
pub fn prob1_max_within(mdp: &SparseMdp, pred: &Predecessors, target: &[bool], pmax_pos: &[bool]) -> Vec<bool> {
    let n = mdp.num_states();
    let mut u = pmax_pos.to_vec();
    let mut stays: Vec<bool> =
        (0..mdp.num_choices()).map(|c| mdp.branches(c).all(|b| u[mdp.succ[b] as usize])).collect();
    let mut queue = Vec::new();
    loop {
        let mut r = target.to_vec();
        queue.extend((0..n as u32).filter(|&s| target[s as usize]));
        while let Some(t) = queue.pop() {
            for &c in pred.of(t) {
                let s = pred.owner[c as usize];
                if !r[s as usize] && u[s as usize] && stays[c as usize] {
                    r[s as usize] = true;
                    queue.push(s);
                }
            }
        }
        let mut kept_choice_lost = false;
        for s in 0..n {
            if u[s] && !r[s] {
                u[s] = false;
                for &c in pred.of(s as u32) {
                    if stays[c as usize] {
                        stays[c as usize] = false;
                        kept_choice_lost |= r[pred.owner[c as usize] as usize];
                    }
                }
            }
        }
        if !kept_choice_lost {
            return r;
        }
    }
}

/// States with `Pmin = 1` (Prob1A): those that cannot reach, through non-target states, a state
/// where some adversary avoids the target forever. `pmin_pos` is [`reach_all`]'s result.
pub fn prob1_min(mdp: &SparseMdp, pred: &Predecessors, target: &[bool], pmin_pos: &[bool]) -> Vec<bool> {
    let n = mdp.num_states();
    let mut bad: Vec<bool> = (0..n).map(|s| !pmin_pos[s]).collect();
    let mut queue: Vec<u32> = (0..n as u32).filter(|&s| bad[s as usize]).collect();
    while let Some(t) = queue.pop() {
        for &c in pred.of(t) {
            let s = pred.owner[c as usize];
            if !bad[s as usize] && !target[s as usize] {
                bad[s as usize] = true;
                queue.push(s);
            }
        }
    }
    let _ = mdp;
    bad.iter().map(|&b| !b).collect()
}

/// Strongly connected components of a graph in CSR form (`adj[start[v]..start[v + 1]]` are
/// the successors of `v`), by an iterative Tarjan. Components are numbered in the order they
/// are completed, so every edge goes from a component to one with a smaller or equal number
/// (successors first). Returns `(component of each node, number of components)`.
pub fn scc(start: &[u32], adj: &[u32]) -> (Vec<u32>, u32) {
    let (comp, ncomp, _) = scc_postorder(start, adj);
    (comp, ncomp)
}

/// [`scc`], plus every node's rank in the depth-first finishing order (post-order). Sorting
/// each component's nodes by that rank puts most edges from a node to one before it (all but
/// the edges that close cycles), which is the order in which Gauss–Seidel sweeps propagate
/// values fastest.
pub fn scc_postorder(start: &[u32], adj: &[u32]) -> (Vec<u32>, u32, Vec<u32>) {
    tarjan(start, adj, 0..(start.len() - 1) as u32)
}

/// [`scc_postorder`] restricted to the nodes reachable from `root`: every other node gets
/// component and rank `u32::MAX`, and the ranks of the reached nodes are `0..reached`.
pub fn scc_postorder_from(start: &[u32], adj: &[u32], root: u32) -> (Vec<u32>, u32, Vec<u32>) {
    tarjan(start, adj, std::iter::once(root))
}

/// Iterative Tarjan from each of `roots` not yet seen, in that order.
fn tarjan(start: &[u32], adj: &[u32], roots: impl Iterator<Item = u32>) -> (Vec<u32>, u32, Vec<u32>) {
    const UNSEEN: u32 = u32::MAX;
    let n = start.len() - 1;
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0u32; n];
    let mut comp = vec![UNSEEN; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut call: Vec<(u32, u32)> = Vec::new();
    let mut next_index = 0u32;
    let mut ncomp = 0u32;
    let mut post = vec![UNSEEN; n];
    let mut finished = 0u32;
    for root in roots {
        if index[root as usize] != UNSEEN {
            continue;
        }
        index[root as usize] = next_index;
        low[root as usize] = next_index;
        next_index += 1;
        stack.push(root);
        call.push((root, start[root as usize]));
        while let Some(&mut (v, ref mut pos)) = call.last_mut() {
            let end = start[v as usize + 1];
            if *pos < end {
                let w = adj[*pos as usize];
                *pos += 1;
                if index[w as usize] == UNSEEN {
                    index[w as usize] = next_index;
                    low[w as usize] = next_index;
                    next_index += 1;
                    stack.push(w);
                    call.push((w, start[w as usize]));
                } else if comp[w as usize] == UNSEEN {
                    low[v as usize] = low[v as usize].min(index[w as usize]);
                }
            } else {
                call.pop();
                post[v as usize] = finished;
                finished += 1;
                if let Some(&(parent, _)) = call.last() {
                    low[parent as usize] = low[parent as usize].min(low[v as usize]);
                }
                if low[v as usize] == index[v as usize] {
                    loop {
                        let w = stack.pop().expect("tarjan stack");
                        comp[w as usize] = ncomp;
                        if w == v {
                            break;
                        }
                    }
                    ncomp += 1;
                }
            }
        }
    }
    (comp, ncomp, post)
}

/// Maximal end components inside `within` (a set of states): returns, per state, the MEC it
/// belongs to (`u32::MAX` for none), the number of MECs, and per choice whether it stays inside
/// its state's MEC (an *internal* choice).
pub fn mecs(mdp: &SparseMdp, within: &[bool]) -> (Vec<u32>, u32, Vec<bool>) {
    const NONE: u32 = u32::MAX;
    let n = mdp.num_states();
    let mut cand: Vec<bool> = within.to_vec();
    let mut allowed: Vec<bool> = vec![false; mdp.num_choices()];
    for s in 0..n as u32 {
        if cand[s as usize] {
            for c in mdp.choices(s) {
                allowed[c] = mdp.branches(c).all(|b| within[mdp.succ[b] as usize]);
            }
        }
    }
    let mut local = vec![NONE; n];
    loop {
        for s in 0..n as u32 {
            if cand[s as usize] && !mdp.choices(s).any(|c| allowed[c]) {
                cand[s as usize] = false;
            }
        }
        // Compact graph of candidate states over allowed choices.
        let states: Vec<u32> = (0..n as u32).filter(|&s| cand[s as usize]).collect();
        for (i, &s) in states.iter().enumerate() {
            local[s as usize] = i as u32;
        }
        let mut start = Vec::with_capacity(states.len() + 1);
        let mut adj = Vec::new();
        start.push(0u32);
        for &s in &states {
            for c in mdp.choices(s) {
                if allowed[c] {
                    for b in mdp.branches(c) {
                        let t = mdp.succ[b] as usize;
                        if cand[t] {
                            adj.push(local[t]);
                        }
                    }
                }
            }
            start.push(adj.len() as u32);
        }
        let (comp, _) = scc(&start, &adj);
        let mut changed = false;
        for &s in &states {
            let cs = comp[local[s as usize] as usize];
            for c in mdp.choices(s) {
                if allowed[c]
                    && mdp.branches(c).any(|b| {
                        let t = mdp.succ[b] as usize;
                        !cand[t] || comp[local[t] as usize] != cs
                    })
                {
                    allowed[c] = false;
                    changed = true;
                }
            }
        }
        if !changed {
            // Every remaining candidate has an allowed choice staying in its SCC: the SCCs are MECs.
            let mut mec = vec![NONE; n];
            let mut renumber = std::collections::HashMap::new();
            for &s in &states {
                let cs = comp[local[s as usize] as usize];
                let next = renumber.len() as u32;
                mec[s as usize] = *renumber.entry(cs).or_insert(next);
            }
            let count = renumber.len() as u32;
            let mut internal = vec![false; mdp.num_choices()];
            for &s in &states {
                for c in mdp.choices(s) {
                    internal[c] = allowed[c];
                }
            }
            return (mec, count, internal);
        }
        for &s in &states {
            local[s as usize] = NONE;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::sparse::SparseMdpBuilder;
    use super::*;

    /// s0 -a-> {s1: 1/2, s2: 1/2}; s0 -b-> s0; s1 -a-> s0; s1 -b-> s3 (target); s2 -> s2 (sink);
    /// s3 target.
    fn model() -> SparseMdp {
        let mut b = SparseMdpBuilder::new(false);
        b.choice(0);
        b.branch(1, 0.5, 0);
        b.branch(2, 0.5, 0);
        b.choice(1);
        b.branch(0, 1.0, 0);
        b.end_state();
        b.choice(0);
        b.branch(0, 1.0, 0);
        b.choice(1);
        b.branch(3, 1.0, 0);
        b.end_state();
        b.choice(0);
        b.branch(2, 1.0, 0);
        b.end_state();
        b.choice(0);
        b.branch(3, 1.0, 0);
        b.end_state();
        b.finish(0)
    }

    #[test]
    fn qualitative_sets() {
        let m = model();
        let p = m.predecessors();
        let target = vec![false, false, false, true];
        assert_eq!(reach_some(&m, &p, &target), vec![true, true, false, true]);
        // Every adversary: s0 can loop on b forever, s1 can go back to s0 and loop.
        assert_eq!(reach_all(&m, &p, &target), vec![false, false, false, true]);
        // Pmax = 1 only at s1 and s3: from s0 the only way out risks s2.
        assert_eq!(prob1_max(&m, &p, &target), vec![false, true, false, true]);
        let pos = reach_all(&m, &p, &target);
        assert_eq!(prob1_min(&m, &p, &target, &pos), vec![false, false, false, true]);
    }

    #[test]
    fn scc_and_mec() {
        let start = [0u32, 1, 2, 3, 3];
        let adj = [1u32, 0, 3];
        let (comp, n) = scc(&start, &adj);
        assert_eq!(n, 3);
        assert_eq!(comp[0], comp[1]);
        assert!(comp[3] < comp[2], "successors complete first");
        let m = model();
        let (mec, count, internal) = mecs(&m, &[true, true, false, false]);
        // s1 reaches s0 but not back without risking s2: the only end component is s0 with b.
        assert_eq!(count, 1);
        assert_eq!(mec, vec![0, u32::MAX, u32::MAX, u32::MAX]);
        assert_eq!(internal, vec![false, true, false, false, false, false]);
    }

    /// Prob1E as the textbook nested fixed point, recomputing everything each round.
    fn prob1_max_reference(m: &SparseMdp, target: &[bool]) -> Vec<bool> {
        let n = m.num_states();
        let mut u = vec![true; n];
        loop {
            let mut r = target.to_vec();
            loop {
                let grown: Vec<bool> = (0..n as u32)
                    .map(|s| {
                        r[s as usize]
                            || (u[s as usize]
                                && m.choices(s).any(|c| {
                                    m.branches(c).all(|b| u[m.succ[b] as usize])
                                        && m.branches(c).any(|b| r[m.succ[b] as usize])
                                }))
                    })
                    .collect();
                if grown == r {
                    break;
                }
                r = grown;
            }
            if r == u {
                return u;
            }
            u = r;
        }
    }

    #[test]
    fn prob1_max_matches_the_nested_fixed_point() {
        use super::super::random::random_tangled_mdp;
        let mut nontrivial = 0;
        for seed in 0..400 {
            let (m, target) = random_tangled_mdp(seed);
            let p = m.predecessors();
            let expected = prob1_max_reference(&m, &target);
            assert_eq!(prob1_max(&m, &p, &target), expected, "seed {seed}");
            nontrivial += (expected != target) as u32;
        }
        assert!(nontrivial > 100, "only {nontrivial} models with Prob1E states beyond the target");
    }

    #[test]
    fn rooted_tarjan_reaches_what_the_root_reaches() {
        // 0 -> 1 -> 0, 1 -> 2; 3 -> 0 (not reachable from 0), 4 alone.
        let start = [0u32, 1, 3, 3, 4, 4];
        let adj = [1u32, 0, 2, 0];
        let (comp, n, post) = scc_postorder_from(&start, &adj, 0);
        assert_eq!(n, 2);
        assert_eq!(comp[0], comp[1]);
        assert_eq!(comp[2], 0, "the successor component completes first");
        assert_eq!((comp[3], comp[4]), (u32::MAX, u32::MAX));
        assert_eq!(post, vec![2, 1, 0, u32::MAX, u32::MAX]);
    }
}
