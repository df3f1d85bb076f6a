//! Sound interval iteration for unbounded reachability in MDPs, and backward induction for
//! bounded reachability.
//!
//! Plain value iteration stops when successive iterates differ by less than ε — which says
//! nothing about the distance to the true value (see the golden test where it stops at 0.476
//! on a model whose value is 1/2). Interval iteration (Haddad & Monmege 2014; Baier, Klein,
//! Leuschner, Parker, Wunderlich, CAV 2017) iterates a lower bound from 0 and an upper bound
//! from 1 at the same time; both are sound at every step, so stopping when they are close is
//! safe. The upper bound only converges when the MDP has no end components outside the target
//! and the probability-0 states, so we first
//!
//! 1. fix the states with probability 0 and 1 by graph analysis ([`super::graph`]),
//! 2. for `Pmax`, collapse every maximal end component of the remaining states into one state
//!    whose choices are the component's exits (for `Pmin` no end component is left),
//! 3. fold self-loops into the choice (`x = (c + Σ p x') / (1 - p_self)`, exact for one state),
//! 4. order the quotient by strongly connected components, successors first, and iterate each
//!    component Gauss–Seidel style until its bounds are as close as its exits allow plus a
//!    share `ε / D` of the precision (`D` = most non-trivial components on a path), so the
//!    widths add up to at most `ε` at the initial state.
//!
//! Floating-point rounding (about 1e-16 per operation) is not accounted for, as in Storm's and
//! PRISM's sound modes.

use super::graph;
use super::sparse::SparseMdp;

/// Which adversary: the one that maximises or the one that minimises the probability.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Opt {
    /// Supremum over adversaries.
    Max,
    /// Infimum over adversaries.
    Min,
}

impl Opt {
    /// The other one.
    pub fn dual(self) -> Opt {
        match self {
            Opt::Max => Opt::Min,
            Opt::Min => Opt::Max,
        }
    }
}

/// Sound bounds on a reachability probability at the initial state.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachBounds {
    /// A lower bound on the probability.
    pub lower: f64,
    /// An upper bound on the probability.
    pub upper: f64,
    /// Gauss–Seidel sweeps over states, summed over components (0 when graph analysis decided).
    pub sweeps: u64,
    /// Whether the requested precision was reached (false only when `max_sweeps` ran out).
    pub converged: bool,
    /// States whose value was left for numeric iteration (after graph analysis and collapsing).
    pub numeric_states: usize,
}

/// The qualitative split of the states for a reachability query.
#[derive(Clone, Debug)]
pub struct Qualitative {
    /// States with probability 1 under the chosen adversary (contains the target).
    pub one: Vec<bool>,
    /// States with probability strictly between 0 and 1 (everything else has probability 0).
    pub maybe: Vec<bool>,
}

/// Computes the states with probability 0 and 1 (Prob0A/Prob1E for max, Prob0E/Prob1A for min).
pub fn qualitative(mdp: &SparseMdp, target: &[bool], opt: Opt) -> Qualitative {
    let pred = mdp.predecessors();
    let (pos, one) = match opt {
        Opt::Max => {
            let pos = graph::reach_some(mdp, &pred, target);
            let one = graph::prob1_max(mdp, &pred, target);
            (pos, one)
        }
        Opt::Min => {
            let pos = graph::reach_all(mdp, &pred, target);
            let one = graph::prob1_min(mdp, &pred, target, &pos);
            (pos, one)
        }
    };
    let maybe = pos.iter().zip(&one).map(|(&p, &o)| p && !o).collect();
    Qualitative { one, maybe }
}

/// The states reachable from `from` through `region` (including `from` if it is in `region`).
pub(crate) fn forward_region(mdp: &SparseMdp, from: u32, region: &[bool]) -> Vec<bool> {
    let mut seen = vec![false; mdp.num_states()];
    if !region[from as usize] {
        return seen;
    }
    seen[from as usize] = true;
    let mut stack = vec![from];
    while let Some(s) = stack.pop() {
        for c in mdp.choices(s) {
            for b in mdp.branches(c) {
                let t = mdp.succ[b];
                if region[t as usize] && !seen[t as usize] {
                    seen[t as usize] = true;
                    stack.push(t);
                }
            }
        }
    }
    seen
}

/// The quotient MDP over the numeric states, with constants for branches into probability-1
/// states, self-loops folded, nodes ordered by SCC (successors first).
struct Quotient {
    node_start: Vec<u32>,
    choice_const: Vec<f64>,
    choice_start: Vec<u32>,
    succ: Vec<u32>,
    prob: Vec<f64>,
    /// `comp_start[k]..comp_start[k + 1]` are the nodes of component `k`.
    comp_start: Vec<u32>,
    /// Quotient node of the initial state.
    initial: u32,
    /// Quotient node of every state of the MDP (`u32::MAX` for states outside the numeric region).
    node_of_state: Vec<u32>,
}

fn build_quotient(mdp: &SparseMdp, q: &Qualitative, opt: Opt) -> Quotient {
    const NONE: u32 = u32::MAX;
    let n = mdp.num_states();
    let region = forward_region(mdp, mdp.initial, &q.maybe);
    // Nodes: one per MEC (max) or per state.
    let (mec, _, internal) = match opt {
        Opt::Max => graph::mecs(mdp, &region),
        Opt::Min => (vec![NONE; n], 0, vec![false; mdp.num_choices()]),
    };
    let mut node_of = vec![NONE; n];
    let mut members: Vec<Vec<u32>> = Vec::new();
    let mut mec_node: std::collections::HashMap<u32, u32> = Default::default();
    for s in 0..n as u32 {
        if !region[s as usize] {
            continue;
        }
        let m = mec[s as usize];
        let node = if m == NONE {
            members.push(Vec::new());
            members.len() as u32 - 1
        } else {
            *mec_node.entry(m).or_insert_with(|| {
                members.push(Vec::new());
                members.len() as u32 - 1
            })
        };
        node_of[s as usize] = node;
        members[node as usize].push(s);
    }
    let nodes = members.len();
    // Unordered quotient.
    let mut node_start = vec![0u32];
    let mut choice_const = Vec::new();
    let mut choice_start = vec![0u32];
    let mut succ = Vec::new();
    let mut prob = Vec::new();
    for (v, mem) in members.iter().enumerate() {
        for &s in mem {
            for c in mdp.choices(s) {
                if internal[c] {
                    continue;
                }
                let (mut k, mut self_p, mut leave) = (0.0, 0.0, 0.0);
                let first = succ.len();
                for b in mdp.branches(c) {
                    let t = mdp.succ[b] as usize;
                    let p = mdp.prob[b];
                    if node_of[t] == v as u32 {
                        self_p += p;
                        continue;
                    }
                    leave += p;
                    if q.one[t] {
                        k += p;
                    } else if node_of[t] != NONE {
                        succ.push(node_of[t]);
                        prob.push(p);
                    }
                }
                let _ = self_p;
                if leave <= 0.0 {
                    succ.truncate(first);
                    prob.truncate(first);
                    continue;
                }
                let scale = 1.0 / leave;
                for p in &mut prob[first..] {
                    *p *= scale;
                }
                choice_const.push(k * scale);
                choice_start.push(succ.len() as u32);
            }
        }
        node_start.push(choice_const.len() as u32);
    }
    // SCC order of the quotient graph.
    let mut gstart = vec![0u32; nodes + 1];
    for v in 0..nodes {
        let (c0, c1) = (node_start[v] as usize, node_start[v + 1] as usize);
        gstart[v + 1] = gstart[v] + (choice_start[c1] - choice_start[c0]);
    }
    let (comp, ncomp) = graph::scc(&gstart, &succ);
    // Relabel nodes so components are contiguous, in completion order.
    let mut comp_start = vec![0u32; ncomp as usize + 1];
    for &k in &comp {
        comp_start[k as usize + 1] += 1;
    }
    for k in 0..ncomp as usize {
        comp_start[k + 1] += comp_start[k];
    }
    let mut fill = comp_start.clone();
    let mut new_id = vec![0u32; nodes];
    let mut order = vec![0u32; nodes];
    for v in 0..nodes {
        let k = comp[v] as usize;
        new_id[v] = fill[k];
        order[fill[k] as usize] = v as u32;
        fill[k] += 1;
    }
    let mut q2 = Quotient {
        node_start: Vec::with_capacity(nodes + 1),
        choice_const: Vec::with_capacity(choice_const.len()),
        choice_start: Vec::with_capacity(choice_start.len()),
        succ: Vec::with_capacity(succ.len()),
        prob: Vec::with_capacity(prob.len()),
        comp_start,
        initial: new_id[node_of[mdp.initial as usize] as usize],
        node_of_state: node_of.iter().map(|&v| if v == NONE { NONE } else { new_id[v as usize] }).collect(),
    };
    q2.node_start.push(0);
    q2.choice_start.push(0);
    for &v in &order {
        for c in node_start[v as usize] as usize..node_start[v as usize + 1] as usize {
            for b in choice_start[c] as usize..choice_start[c + 1] as usize {
                q2.succ.push(new_id[succ[b] as usize]);
                q2.prob.push(prob[b]);
            }
            q2.choice_const.push(choice_const[c]);
            q2.choice_start.push(q2.succ.len() as u32);
        }
        q2.node_start.push(q2.choice_const.len() as u32);
    }
    q2
}

impl Quotient {
    #[inline]
    fn update(&self, v: usize, x: &[[f64; 2]], opt: Opt) -> [f64; 2] {
        match opt {
            Opt::Max => self.update_opt::<true>(v, x),
            Opt::Min => self.update_opt::<false>(v, x),
        }
    }

    #[inline(always)]
    fn update_opt<const MAX: bool>(&self, v: usize, x: &[[f64; 2]]) -> [f64; 2] {
        let (c0, c1) = (self.node_start[v] as usize, self.node_start[v + 1] as usize);
        let old = x[v];
        if c0 == c1 {
            // Graph analysis leaves no numeric state without an exit; keep the sound bounds.
            return old;
        }
        let mut best = if MAX { [0.0f64, 0.0f64] } else { [f64::INFINITY, f64::INFINITY] };
        for c in c0..c1 {
            let k = self.choice_const[c];
            let (mut lo, mut hi) = (k, k);
            for b in self.choice_start[c] as usize..self.choice_start[c + 1] as usize {
                let p = self.prob[b];
                let t = x[self.succ[b] as usize];
                lo += p * t[0];
                hi += p * t[1];
            }
            if MAX {
                best = [best[0].max(lo), best[1].max(hi)];
            } else {
                best = [best[0].min(lo), best[1].min(hi)];
            }
        }
        [old[0].max(best[0]).min(1.0), old[1].min(best[1]).max(0.0)]
    }

    /// One Gauss–Seidel sweep over nodes `a..b`; returns the largest width. Successor values
    /// are prefetched a few dozen branches ahead: the sweep is bound by the latency of those
    /// scattered reads.
    fn sweep(&self, a: usize, b: usize, x: &mut [[f64; 2]], opt: Opt) -> f64 {
        match opt {
            Opt::Max => self.sweep_opt::<true>(a, b, x),
            Opt::Min => self.sweep_opt::<false>(a, b, x),
        }
    }

    fn sweep_opt<const MAX: bool>(&self, a: usize, b: usize, x: &mut [[f64; 2]]) -> f64 {
        const AHEAD: usize = 64;
        let mut width = 0.0f64;
        let nb = self.succ.len();
        for v in a..b {
            #[cfg(target_arch = "x86_64")]
            {
                let (c0, c1) = (self.node_start[v] as usize, self.node_start[v + 1] as usize);
                let (b0, b1) = (self.choice_start[c0] as usize + AHEAD, self.choice_start[c1] as usize + AHEAD);
                for j in b0.min(nb)..b1.min(nb) {
                    let t = self.succ[j] as usize;
                    // SAFETY: `t` is a node index (< x.len()); prefetching has no side effects.
                    unsafe {
                        std::arch::x86_64::_mm_prefetch(x.as_ptr().add(t) as *const i8, std::arch::x86_64::_MM_HINT_T0);
                    }
                }
            }
            let nv = self.update_opt::<MAX>(v, x);
            x[v] = nv;
            width = width.max(nv[1] - nv[0]);
        }
        width
    }
}

/// Sound bounds on `Pmax`/`Pmin` of reaching `target` from the initial state, at most
/// `precision` apart unless `max_sweeps` (sweeps over single states, summed) runs out first.
///
/// Complexity: graph analysis O(branches · rounds); each sweep O(branches of the component).
pub fn reach_interval(mdp: &SparseMdp, target: &[bool], opt: Opt, precision: f64, max_sweeps: u64) -> ReachBounds {
    reach_interval_values(mdp, target, opt, precision, max_sweeps).bounds
}

/// Sound per-state bounds, as computed by [`reach_interval_values`].
#[derive(Clone, Debug, PartialEq)]
pub struct ReachValues {
    /// The bounds at the initial state, and how they were obtained.
    pub bounds: ReachBounds,
    /// Per state: a sound lower bound on its probability.
    pub lower: Vec<f64>,
    /// Per state: a sound upper bound on its probability.
    pub upper: Vec<f64>,
}

/// Like [`reach_interval`], but also returns sound bounds for every state. Only the initial
/// state's bounds are guaranteed `precision` wide: states the initial state cannot reach keep
/// the trivial bounds `[0, 1]` unless graph analysis decided them, and other states are as tight
/// as iteration left them. Use it to derive schedulers and witnesses.
pub fn reach_interval_values(
    mdp: &SparseMdp,
    target: &[bool],
    opt: Opt,
    precision: f64,
    max_sweeps: u64,
) -> ReachValues {
    let q = qualitative(mdp, target, opt);
    let n = mdp.num_states();
    let decided = |lo: &mut Vec<f64>, hi: &mut Vec<f64>| {
        for s in 0..n {
            if q.one[s] {
                (lo[s], hi[s]) = (1.0, 1.0);
            } else if !q.maybe[s] {
                (lo[s], hi[s]) = (0.0, 0.0);
            }
        }
    };
    let (mut lower, mut upper) = (vec![0.0; n], vec![1.0; n]);
    decided(&mut lower, &mut upper);
    let s0 = mdp.initial as usize;
    if !q.maybe[s0] {
        let v = lower[s0];
        let bounds = ReachBounds { lower: v, upper: v, sweeps: 0, converged: true, numeric_states: 0 };
        return ReachValues { bounds, lower, upper };
    }
    let quot = build_quotient(mdp, &q, opt);
    let (bounds, x) = iterate_quotient(&quot, opt, precision, max_sweeps);
    for (s, &v) in quot.node_of_state.iter().enumerate() {
        if v != u32::MAX {
            [lower[s], upper[s]] = x[v as usize];
        }
    }
    ReachValues { bounds, lower, upper }
}

fn iterate_quotient(quot: &Quotient, opt: Opt, precision: f64, max_sweeps: u64) -> (ReachBounds, Vec<[f64; 2]>) {
    let nodes = quot.node_start.len() - 1;
    let ncomp = quot.comp_start.len() - 1;
    let comp_of = |v: usize, comp_start: &[u32]| comp_start.partition_point(|&s| s as usize <= v) - 1;
    // Depth in non-trivial components, successors first.
    let mut nontrivial = vec![false; ncomp];
    let mut depth = vec![0u32; ncomp];
    let mut node_comp = vec![0u32; nodes];
    for k in 0..ncomp {
        for v in quot.comp_start[k]..quot.comp_start[k + 1] {
            node_comp[v as usize] = k as u32;
        }
    }
    for k in 0..ncomp {
        let (a, b) = (quot.comp_start[k] as usize, quot.comp_start[k + 1] as usize);
        nontrivial[k] = b - a > 1;
        let mut d = 0;
        for v in a..b {
            for c in quot.node_start[v] as usize..quot.node_start[v + 1] as usize {
                for br in quot.choice_start[c] as usize..quot.choice_start[c + 1] as usize {
                    let kt = node_comp[quot.succ[br] as usize] as usize;
                    if kt != k {
                        d = d.max(depth[kt]);
                    }
                }
            }
        }
        depth[k] = d + nontrivial[k] as u32;
    }
    debug_assert_eq!(comp_of(quot.initial as usize, &quot.comp_start), node_comp[quot.initial as usize] as usize);
    let max_depth = depth.iter().copied().max().unwrap_or(0).max(1);
    // Leave a little room for rounding in the final comparison against `precision`.
    let share = precision * 0.999 / max_depth as f64;
    let mut x = vec![[0.0f64, 1.0f64]; nodes];
    let mut sweeps = 0u64;
    let mut converged = true;
    let init_comp = node_comp[quot.initial as usize] as usize;
    for k in 0..=init_comp {
        let (a, b) = (quot.comp_start[k] as usize, quot.comp_start[k + 1] as usize);
        if !nontrivial[k] {
            x[a] = quot.update(a, &x, opt);
            sweeps += 1;
            continue;
        }
        let mut exit_width = 0.0f64;
        for v in a..b {
            for c in quot.node_start[v] as usize..quot.node_start[v + 1] as usize {
                for br in quot.choice_start[c] as usize..quot.choice_start[c + 1] as usize {
                    let t = quot.succ[br] as usize;
                    if t < a {
                        exit_width = exit_width.max(x[t][1] - x[t][0]);
                    }
                }
            }
        }
        let goal = exit_width + share;
        let init = quot.initial as usize;
        let last = k == init_comp;
        loop {
            let width = quot.sweep(a, b, &mut x, opt);
            sweeps += (b - a) as u64;
            // Upstream components need every state of this one tight; the initial state's own
            // component only needs the initial state (all bounds are sound at every sweep).
            if width <= goal || (last && x[init][1] - x[init][0] <= precision * 0.999) {
                break;
            }
            if sweeps >= max_sweeps {
                converged = false;
                break;
            }
        }
        if !converged {
            break;
        }
    }
    let r = x[quot.initial as usize];
    (ReachBounds { lower: r[0], upper: r[1], sweeps, converged, numeric_states: nodes }, x)
}

/// `Pmax`/`Pmin` of reaching `target` within `steps` steps, by backward induction (exactly
/// `steps` rounds). Returns the value at the initial state.
pub fn reach_bounded(mdp: &SparseMdp, target: &[bool], opt: Opt, steps: u64) -> f64 {
    let n = mdp.num_states();
    let mut cur: Vec<f64> = target.iter().map(|&t| if t { 1.0 } else { 0.0 }).collect();
    let mut next = cur.clone();
    for _ in 0..steps {
        for s in 0..n {
            if target[s] {
                continue;
            }
            let mut best = match opt {
                Opt::Max => 0.0f64,
                Opt::Min => f64::INFINITY,
            };
            let cs = mdp.choices(s as u32);
            if cs.is_empty() {
                best = 0.0;
            }
            for c in cs {
                let mut v = 0.0;
                for b in mdp.branches(c) {
                    v += mdp.prob[b] * cur[mdp.succ[b] as usize];
                }
                best = match opt {
                    Opt::Max => best.max(v),
                    Opt::Min => best.min(v),
                };
            }
            next[s] = best.min(1.0);
        }
        std::mem::swap(&mut cur, &mut next);
    }
    cur[mdp.initial as usize]
}

/// Plain value iteration that stops when no value changes by more than `epsilon` between two
/// sweeps — **unsound**, kept only to demonstrate (in tests and the book) why enap does not use
/// it. Returns the value at the initial state and the number of sweeps.
pub fn naive_value_iteration(mdp: &SparseMdp, target: &[bool], opt: Opt, epsilon: f64) -> (f64, u64) {
    let n = mdp.num_states();
    let mut x: Vec<f64> = target.iter().map(|&t| if t { 1.0 } else { 0.0 }).collect();
    let mut sweeps = 0;
    loop {
        let mut next = x.clone();
        let mut diff = 0.0f64;
        for s in 0..n {
            if target[s] {
                continue;
            }
            let mut best: Option<f64> = None;
            for c in mdp.choices(s as u32) {
                let v: f64 = mdp.branches(c).map(|b| mdp.prob[b] * x[mdp.succ[b] as usize]).sum();
                best = Some(match (best, opt) {
                    (None, _) => v,
                    (Some(a), Opt::Max) => a.max(v),
                    (Some(a), Opt::Min) => a.min(v),
                });
            }
            next[s] = best.unwrap_or(0.0);
            diff = diff.max((next[s] - x[s]).abs());
        }
        x = next;
        sweeps += 1;
        if diff < epsilon {
            return (x[mdp.initial as usize], sweeps);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::sparse::SparseMdpBuilder;
    use super::*;

    /// A gambler: from state i (1..=9) bet: +1 w.p. 0.4, -1 w.p. 0.6; or stop (go to 0).
    /// Pmax(reach 10 from 5) = 0.4^... solved in closed form below.
    fn gambler() -> SparseMdp {
        let mut b = SparseMdpBuilder::new(false);
        for s in 0..=10u32 {
            if s == 0 || s == 10 {
                b.choice(0);
                b.branch(s, 1.0, 0);
            } else {
                b.choice(0);
                b.branch(s + 1, 0.4, 0);
                b.branch(s - 1, 0.6, 0);
                b.choice(1);
                b.branch(0, 1.0, 0);
            }
            b.end_state();
        }
        b.finish(5)
    }

    #[test]
    fn interval_iteration_brackets_the_gambler_value() {
        let m = gambler();
        let mut target = vec![false; 11];
        target[10] = true;
        // Ruin probability formula: P(reach N from i) = (1 - r^i) / (1 - r^N), r = q/p = 1.5.
        let r: f64 = 1.5;
        let exact = (1.0 - r.powi(5)) / (1.0 - r.powi(10));
        let res = reach_interval(&m, &target, Opt::Max, 1e-6, u64::MAX);
        assert!(res.converged);
        assert!(res.lower <= exact && exact <= res.upper, "{res:?} vs {exact}");
        assert!(res.upper - res.lower <= 1e-6);
        let min = reach_interval(&m, &target, Opt::Min, 1e-6, u64::MAX);
        assert_eq!((min.lower, min.upper), (0.0, 0.0));
        // Bounded: at least 5 steps are needed.
        assert_eq!(reach_bounded(&m, &target, Opt::Max, 4), 0.0);
        assert!((reach_bounded(&m, &target, Opt::Max, 5) - 0.4f64.powi(5)).abs() < 1e-15);
    }

    #[test]
    fn end_components_are_collapsed_for_max() {
        // s0 <-> s1 (choice a), s0 -b-> goal w.p. 0.3 / fail 0.7, s1 -b-> goal 0.6 / fail 0.4.
        let mut b = SparseMdpBuilder::new(false);
        b.choice(0);
        b.branch(1, 1.0, 0);
        b.choice(1);
        b.branch(2, 0.3, 0);
        b.branch(3, 0.7, 0);
        b.end_state();
        b.choice(0);
        b.branch(0, 1.0, 0);
        b.choice(1);
        b.branch(2, 0.6, 0);
        b.branch(3, 0.4, 0);
        b.end_state();
        for s in [2, 3] {
            b.choice(0);
            b.branch(s, 1.0, 0);
            b.end_state();
        }
        let m = b.finish(0);
        let target = vec![false, false, true, false];
        let r = reach_interval(&m, &target, Opt::Max, 1e-9, u64::MAX);
        assert!((r.lower - 0.6).abs() < 1e-12 && (r.upper - 0.6).abs() < 1e-12, "{r:?}");
        assert_eq!(r.numeric_states, 1, "the end component is one node");
        let r = reach_interval(&m, &target, Opt::Min, 1e-9, u64::MAX);
        assert_eq!((r.lower, r.upper), (0.0, 0.0), "looping forever avoids the goal");
    }

    #[test]
    fn per_state_values_bracket_every_gambler_state() {
        let m = gambler();
        let mut target = vec![false; 11];
        target[10] = true;
        let v = reach_interval_values(&m, &target, Opt::Max, 1e-9, u64::MAX);
        let r: f64 = 1.5;
        for i in 0..=10 {
            let exact = (1.0 - r.powi(i)) / (1.0 - r.powi(10));
            assert!(v.lower[i as usize] <= exact + 1e-12 && exact <= v.upper[i as usize] + 1e-12, "state {i}: {v:?}");
        }
        assert_eq!((v.lower[0], v.upper[0], v.lower[10], v.upper[10]), (0.0, 0.0, 1.0, 1.0));
        assert!(v.upper[5] - v.lower[5] <= 1e-9);
        assert_eq!(v.bounds, reach_interval(&m, &target, Opt::Max, 1e-9, u64::MAX));
    }
}
