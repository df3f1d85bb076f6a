//! Emptiness of the product of a transition system with a generalised Büchi automaton:
//! iterative Tarjan over the product built on the fly, stopping at the first reachable
//! non-trivial SCC that meets every acceptance set; then a shortest prefix into it (BFS) and a
//! cycle through it that visits every acceptance set.

use std::collections::{HashMap, HashSet, VecDeque};

use super::buchi::Buchi;
use crate::automata::StateId;
use crate::check::system::{Labeller, TransitionSystem};

/// A product path: the system step ids, with the system state each starts in.
pub(crate) type StepPath = Vec<(StateId, usize)>;

const UNSEEN: u32 = u32::MAX;
const DONE: u32 = u32::MAX - 1;

/// Product states explored and the accepting lasso, if any.
pub(crate) struct Emptiness {
    pub(crate) explored: usize,
    pub(crate) lasso: Option<(StepPath, StepPath)>,
}

struct Product<'a> {
    sys: &'a TransitionSystem,
    lab: &'a Labeller,
    aut: &'a Buchi,
    nb: usize,
}

impl Product<'_> {
    /// Calls `f(step_id, successor)` for every product successor of `v`.
    fn for_each_succ(&self, v: u32, mut f: impl FnMut(usize, u32) -> bool) -> bool {
        let (q, b) = (StateId((v as usize / self.nb) as u32), (v as usize % self.nb) as u32);
        for id in self.sys.step_range(q) {
            let st = self.sys.step(id);
            if !self.aut.reads(b, self.lab.letter(q, st)) {
                continue;
            }
            for &b2 in &self.aut.succ[b as usize] {
                if f(id, st.to.0 * self.nb as u32 + b2) {
                    return true;
                }
            }
        }
        false
    }
}

struct Frame {
    v: u32,
    step: usize,
    step_end: usize,
    bsucc: usize,
}

/// Searches for an accepting lasso in the product.
pub(crate) fn find_accepting_lasso(sys: &TransitionSystem, lab: &Labeller, aut: &Buchi) -> Emptiness {
    let nb = aut.len();
    if nb == 0 {
        return Emptiness { explored: 0, lasso: None };
    }
    let p = Product { sys, lab, aut, nb };
    let total = sys.num_states() * nb;
    let mut index = vec![UNSEEN; total];
    let mut low = vec![0u32; total];
    let mut tarjan: Vec<u32> = Vec::new();
    let mut calls: Vec<Frame> = Vec::new();
    let mut counter = 0u32;
    let all = aut.all_sets();
    let frame = |v: u32| {
        let r = sys.step_range(StateId((v as usize / nb) as u32));
        Frame { v, step: r.start, step_end: r.end, bsucc: 0 }
    };
    for &b0 in &aut.initial {
        let root = sys.initial().0 * nb as u32 + b0;
        if index[root as usize] != UNSEEN {
            continue;
        }
        index[root as usize] = counter;
        low[root as usize] = counter;
        counter += 1;
        tarjan.push(root);
        calls.push(frame(root));
        while let Some(top) = calls.last_mut() {
            let v = top.v;
            let b = v as usize % nb;
            let q = StateId((v as usize / nb) as u32);
            // Advance to the next successor of v.
            let mut next = None;
            while top.step < top.step_end {
                let st = sys.step(top.step);
                if top.bsucc == 0 && !aut.reads(b as u32, lab.letter(q, st)) {
                    top.step += 1;
                    continue;
                }
                if top.bsucc < aut.succ[b].len() {
                    let w = st.to.0 * nb as u32 + aut.succ[b][top.bsucc];
                    top.bsucc += 1;
                    next = Some(w);
                    break;
                }
                top.bsucc = 0;
                top.step += 1;
            }
            match next {
                Some(w) => {
                    let wi = index[w as usize];
                    if wi == UNSEEN {
                        index[w as usize] = counter;
                        low[w as usize] = counter;
                        counter += 1;
                        tarjan.push(w);
                        calls.push(frame(w));
                    } else if wi != DONE {
                        // w is on the Tarjan stack (finished SCC members are DONE).
                        low[v as usize] = low[v as usize].min(wi);
                    }
                }
                None => {
                    calls.pop();
                    if let Some(parent) = calls.last() {
                        let pv = parent.v as usize;
                        low[pv] = low[pv].min(low[v as usize]);
                    }
                    if low[v as usize] == index[v as usize] {
                        let mut members = Vec::new();
                        loop {
                            let w = tarjan.pop().expect("v is on the stack");
                            index[w as usize] = DONE;
                            members.push(w);
                            if w == v {
                                break;
                            }
                        }
                        let acc = members.iter().fold(0u64, |m, &w| m | aut.accepting[w as usize % nb]);
                        let nontrivial = members.len() > 1 || p.for_each_succ(v, |_, w| w == v);
                        if nontrivial && acc & all == all {
                            let explored = counter as usize;
                            let lasso = build_lasso(&p, &members);
                            return Emptiness { explored, lasso: Some(lasso) };
                        }
                    }
                }
            }
        }
    }
    Emptiness { explored: counter as usize, lasso: None }
}

fn build_lasso(p: &Product<'_>, members: &[u32]) -> (StepPath, StepPath) {
    let nb = p.nb;
    let in_scc: HashSet<u32> = members.iter().copied().collect();
    // Shortest prefix from an initial product state into the SCC.
    let mut parent: HashMap<u32, (u32, usize)> = HashMap::new();
    let mut queue = VecDeque::new();
    let mut seen = HashSet::new();
    let mut entry = None;
    for &b0 in &p.aut.initial {
        let root = p.sys.initial().0 * nb as u32 + b0;
        if seen.insert(root) {
            queue.push_back(root);
        }
    }
    while let Some(v) = queue.pop_front() {
        if in_scc.contains(&v) {
            entry = Some(v);
            break;
        }
        p.for_each_succ(v, |id, w| {
            if seen.insert(w) {
                parent.insert(w, (v, id));
                queue.push_back(w);
            }
            false
        });
    }
    let entry = entry.expect("the SCC is reachable");
    let prefix = unwind(&parent, entry, nb, |v| !parent.contains_key(&v));
    // Cycle through every acceptance set, inside the SCC.
    let all = p.aut.all_sets();
    let mut remaining = all & !p.aut.accepting[entry as usize % nb];
    let mut cycle = Vec::new();
    let mut cur = entry;
    while remaining != 0 {
        let (path, reached) = bfs_in(p, &in_scc, cur, |w| p.aut.accepting[w as usize % nb] & remaining != 0);
        cycle.extend(path);
        remaining &= !p.aut.accepting[reached as usize % nb];
        cur = reached;
    }
    let (path, _) = bfs_in(p, &in_scc, cur, |w| w == entry);
    cycle.extend(path);
    (prefix, cycle)
}

/// Shortest non-empty path from `from` to a node satisfying `goal`, inside `scc`.
fn bfs_in(p: &Product<'_>, scc: &HashSet<u32>, from: u32, goal: impl Fn(u32) -> bool) -> (StepPath, u32) {
    let mut parent: HashMap<u32, (u32, usize)> = HashMap::new();
    let mut queue = VecDeque::from([from]);
    let mut found = None;
    'outer: while let Some(v) = queue.pop_front() {
        let mut hit = None;
        p.for_each_succ(v, |id, w| {
            if !scc.contains(&w) || parent.contains_key(&w) {
                return false;
            }
            parent.insert(w, (v, id));
            if goal(w) {
                hit = Some(w);
                return true;
            }
            queue.push_back(w);
            false
        });
        if let Some(w) = hit {
            found = Some(w);
            break 'outer;
        }
    }
    let target = found.expect("the SCC is strongly connected and meets the goal");
    let mut path = Vec::new();
    let mut cur = target;
    loop {
        let (prev, id) = parent[&cur];
        path.push((StateId((prev as usize / p.nb) as u32), id));
        cur = prev;
        if cur == from {
            break;
        }
    }
    path.reverse();
    (path, target)
}

fn unwind(parent: &HashMap<u32, (u32, usize)>, to: u32, nb: usize, is_root: impl Fn(u32) -> bool) -> StepPath {
    let mut path = Vec::new();
    let mut cur = to;
    while !is_root(cur) {
        let (prev, id) = parent[&cur];
        path.push((StateId((prev as usize / nb) as u32), id));
        cur = prev;
    }
    path.reverse();
    path
}
