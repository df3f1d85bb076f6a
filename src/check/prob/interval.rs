//! Sound interval iteration for unbounded reachability in MDPs, and backward induction for
//! bounded reachability.
//!
//! Plain value iteration stops when successive iterates differ by less than ε — which says
//! nothing about the distance to the true value (see the golden test where it stops at 0.476
//! on a model whose value is 1/2). Interval iteration (Haddad & Monmege 2014; Baier, Klein,
//! Leuschner, Parker, Wunderlich, CAV 2017) keeps a lower and an upper bound that are sound at
//! every step, so stopping when they are close is safe. The upper bound only converges when
//! the MDP has no end components outside the target and the probability-0 states, so we first
//!
//! 1. fix the states with probability 0 and 1 by graph analysis ([`super::graph`]),
//! 2. for `Pmax`, collapse every maximal end component of the remaining states into one state
//!    whose choices are the component's exits (for `Pmin` no end component is left),
//! 3. fold self-loops into the choice (`x = (c + Σ p x') / (1 - p_self)`, exact for one state),
//! 4. order the quotient by strongly connected components, successors first, and inside each
//!    component by depth-first post-order, so a Gauss–Seidel sweep mostly reads values it has
//!    already updated;
//! 5. solve each component in turn until its bounds are as close as its exits allow plus a
//!    share `ε / D` of the precision (`D` = most non-trivial components on a path), so the
//!    widths add up to at most `ε` at the initial state.
//!
//! Step 5 is *optimistic* (Hartmanns & Kaminski, CAV 2020): sweeps of the lower bounds alone,
//! then a guess `upper = lower + 0.9 w` that sweeps of both bounds try to
//! prove inductive (`B(u) ≤ u` puts `u` above the least fixed point, the true values). Most
//! guesses hold within a few sweeps; one that fails is dropped, and after a few failures plain
//! interval iteration from `[lower, 1]` finishes. The reported interval is sound either way.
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
            let one = graph::prob1_max_within(mdp, &pred, target, &pos);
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
struct CollapsedMdp {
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

fn build_quotient(mdp: &SparseMdp, q: &Qualitative, opt: Opt) -> CollapsedMdp {
    const NONE: u32 = u32::MAX;
    let n = mdp.num_states();
    // Nodes: one per MEC (max) or per state, over all numeric states; those the initial state
    // cannot reach are dropped with the SCC search below. An end component that meets the
    // reachable part lies inside it (it is strongly connected), so computing them over all of
    // `maybe` collapses the same ones.
    let region = &q.maybe;
    let (mec, mec_count, internal) = match opt {
        Opt::Max => graph::mecs(mdp, region),
        Opt::Min => (vec![NONE; n], 0, vec![false; mdp.num_choices()]),
    };
    let mut node_of = vec![NONE; n];
    let mut mec_node = vec![NONE; mec_count as usize];
    let mut nodes = 0usize;
    for s in 0..n {
        if !region[s] {
            continue;
        }
        let m = mec[s];
        let slot = if m == NONE { &mut node_of[s] } else { &mut mec_node[m as usize] };
        if *slot == NONE {
            *slot = nodes as u32;
            nodes += 1;
        }
        node_of[s] = *slot;
    }
    // Members of each node, grouped by a counting sort (states ascending within a node).
    let mut member_start = vec![0u32; nodes + 1];
    for &v in node_of.iter().filter(|&&v| v != NONE) {
        member_start[v as usize + 1] += 1;
    }
    for v in 0..nodes {
        member_start[v + 1] += member_start[v];
    }
    let mut members = vec![0u32; member_start[nodes] as usize];
    let mut fill = member_start.clone();
    for (s, &v) in node_of.iter().enumerate().filter(|(_, &v)| v != NONE) {
        members[fill[v as usize] as usize] = s as u32;
        fill[v as usize] += 1;
    }
    // Unordered quotient.
    let mut node_start = vec![0u32];
    let mut choice_const = Vec::new();
    let mut choice_start = vec![0u32];
    let mut succ = Vec::new();
    let mut prob = Vec::new();
    for v in 0..nodes {
        for &s in &members[member_start[v] as usize..member_start[v + 1] as usize] {
            for c in mdp.choices(s) {
                if internal[c] {
                    continue;
                }
                let (mut k, mut leave) = (0.0, 0.0);
                let first = succ.len();
                for b in mdp.branches(c) {
                    let t = mdp.succ[b] as usize;
                    let p = mdp.prob[b];
                    if node_of[t] == v as u32 {
                        // A self-loop of the node: folded by rescaling to the mass that leaves.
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
    let root = node_of[mdp.initial as usize];
    let (comp, ncomp, post) = graph::scc_postorder_from(&gstart, &succ, root);
    // Relabel the reached nodes so components are contiguous, in completion order, and each
    // component's nodes in depth-first post-order (successors mostly first).
    let mut comp_start = vec![0u32; ncomp as usize + 1];
    for &k in comp.iter().filter(|&&k| k != NONE) {
        comp_start[k as usize + 1] += 1;
    }
    for k in 0..ncomp as usize {
        comp_start[k + 1] += comp_start[k];
    }
    let mut fill = comp_start.clone();
    let reached = comp_start[ncomp as usize] as usize;
    let mut new_id = vec![NONE; nodes];
    let mut order = vec![0u32; reached];
    let mut by_post = vec![0u32; reached];
    for (v, &rank) in post.iter().enumerate().filter(|(_, &rank)| rank != NONE) {
        by_post[rank as usize] = v as u32;
    }
    for &v in &by_post {
        let v = v as usize;
        let k = comp[v] as usize;
        new_id[v] = fill[k];
        order[fill[k] as usize] = v as u32;
        fill[k] += 1;
    }
    let mut q2 = CollapsedMdp {
        node_start: Vec::with_capacity(nodes + 1),
        choice_const: Vec::with_capacity(choice_const.len()),
        choice_start: Vec::with_capacity(choice_start.len()),
        succ: Vec::with_capacity(succ.len()),
        prob: Vec::with_capacity(prob.len()),
        comp_start,
        initial: new_id[root as usize],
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

/// What one sweep over both bounds saw.
struct BoundsSweep {
    /// Largest `upper − lower` after the sweep.
    width: f64,
    /// Some node's guessed upper bound had to grow.
    upper_violated: bool,
    /// Some node's upper bound fell below its lower bound: the guess was wrong.
    crossed: bool,
}

impl CollapsedMdp {
    /// The best (max or min) choice value of node `v` under `x`; `None` when `v` has no choice.
    #[inline(always)]
    fn bellman<const MAX: bool>(&self, v: usize, x: &[f64]) -> Option<f64> {
        let (c0, c1) = (self.node_start[v] as usize, self.node_start[v + 1] as usize);
        if c0 == c1 {
            return None;
        }
        let mut best = if MAX { f64::NEG_INFINITY } else { f64::INFINITY };
        for c in c0..c1 {
            let (b0, b1) = (self.choice_start[c] as usize, self.choice_start[c + 1] as usize);
            let mut val = self.choice_const[c];
            for (&t, &p) in self.succ[b0..b1].iter().zip(&self.prob[b0..b1]) {
                val += p * x[t as usize];
            }
            best = if MAX { best.max(val) } else { best.min(val) };
        }
        Some(best)
    }

    /// [`Self::bellman`] of the lower and the upper bounds at once.
    #[inline(always)]
    fn bellman2<const MAX: bool>(&self, v: usize, x: &[[f64; 2]]) -> Option<[f64; 2]> {
        let (c0, c1) = (self.node_start[v] as usize, self.node_start[v + 1] as usize);
        if c0 == c1 {
            return None;
        }
        let mut best = if MAX { [f64::NEG_INFINITY; 2] } else { [f64::INFINITY; 2] };
        for c in c0..c1 {
            let (b0, b1) = (self.choice_start[c] as usize, self.choice_start[c + 1] as usize);
            let k = self.choice_const[c];
            let (mut l, mut h) = (k, k);
            for (&t, &p) in self.succ[b0..b1].iter().zip(&self.prob[b0..b1]) {
                let [tl, th] = x[t as usize];
                l += p * tl;
                h += p * th;
            }
            best = if MAX { [best[0].max(l), best[1].max(h)] } else { [best[0].min(l), best[1].min(h)] };
        }
        Some(best)
    }

    /// Prefetches the values read a few dozen branches ahead of node `v`: sweeps are bound by
    /// the latency of those scattered reads.
    #[inline(always)]
    fn prefetch<T>(&self, v: usize, x: &[T]) {
        #[cfg(target_arch = "x86_64")]
        {
            const AHEAD: usize = 48;
            let nb = self.succ.len();
            let (c0, c1) = (self.node_start[v] as usize, self.node_start[v + 1] as usize);
            let (b0, b1) = (self.choice_start[c0] as usize + AHEAD, self.choice_start[c1] as usize + AHEAD);
            for &t in &self.succ[b0.min(nb)..b1.min(nb)] {
                // SAFETY: `t` is a node index (< x.len()); prefetching has no side effects.
                unsafe {
                    std::arch::x86_64::_mm_prefetch(
                        x.as_ptr().add(t as usize) as *const i8,
                        std::arch::x86_64::_MM_HINT_T0,
                    );
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (v, x);
    }

    /// One Gauss–Seidel sweep of the lower bounds alone over nodes `a..b`; returns the largest
    /// increase. From 0 upwards every iterate is a sound lower bound.
    fn sweep_lower<const MAX: bool>(&self, a: usize, b: usize, lower: &mut [f64]) -> f64 {
        let mut delta = 0.0f64;
        for v in a..b {
            self.prefetch(v, lower);
            if let Some(n) = self.bellman::<MAX>(v, lower) {
                let n = n.min(1.0);
                if n > lower[v] {
                    delta = delta.max(n - lower[v]);
                    lower[v] = n;
                }
            }
        }
        delta
    }

    /// One Gauss–Seidel sweep of both bounds over nodes `a..b`. The lower bounds are sound and
    /// only grow.
    ///
    /// With `upper_proven`, the upper bounds are sound too and only shrink. Without, they are a
    /// guess: each takes its Bellman value as it is, and the sweep reports whether any of them
    /// had to grow. A sweep in which none did proves the guess: every value read during the
    /// sweep was at least its final value, so `u(v) = B(u_read)(v) ≥ B(u)(v)`; `u` is a
    /// pre-fixed point of the Bellman operator `B`, hence above its least fixed point, which is
    /// the vector of true values.
    fn sweep_bounds<const MAX: bool>(&self, a: usize, b: usize, x: &mut [[f64; 2]], upper_proven: bool) -> BoundsSweep {
        let mut r = BoundsSweep { width: 0.0, upper_violated: false, crossed: false };
        for v in a..b {
            self.prefetch(v, x);
            if let Some([l, h]) = self.bellman2::<MAX>(v, x) {
                let [ol, oh] = x[v];
                let nh = if upper_proven {
                    oh.min(h.max(0.0))
                } else {
                    r.upper_violated |= h > oh;
                    h
                };
                x[v] = [ol.max(l.min(1.0)), nh];
            }
            let [l, h] = x[v];
            r.crossed |= h < l;
            r.width = r.width.max(h - l);
        }
        r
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

/// Largest change in a sweep of the lower bounds, relative to the component's width goal, at
/// which an upper bound is first guessed.
const GUESS_TOLERANCE: f64 = 0.1;
/// The guessed upper bound is the lower bound plus this share of the component's width goal.
/// Roughly, a uniform shift `c` is proven once no node's lower bound grows by more than `c`
/// times the smallest probability with which one of its choices leaves the component, so a wide
/// shift is proven early; it must stay below 1 so that a proven guess meets the goal.
const GUESS_MARGIN: f64 = 0.9;
/// Sweeps spent on proving one guess before the lower bounds are tightened further.
const VERIFY_SWEEPS: u64 = 8;
/// Guesses tried (each from tighter lower bounds) before plain interval iteration takes over.
const GUESSES: u32 = 4;

fn iterate_quotient(quot: &CollapsedMdp, opt: Opt, precision: f64, max_sweeps: u64) -> (ReachBounds, Vec<[f64; 2]>) {
    match opt {
        Opt::Max => iterate_quotient_opt::<true>(quot, precision, max_sweeps),
        Opt::Min => iterate_quotient_opt::<false>(quot, precision, max_sweeps),
    }
}

fn iterate_quotient_opt<const MAX: bool>(
    quot: &CollapsedMdp,
    precision: f64,
    max_sweeps: u64,
) -> (ReachBounds, Vec<[f64; 2]>) {
    let nodes = quot.node_start.len() - 1;
    let ncomp = quot.comp_start.len() - 1;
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
    let max_depth = depth.iter().copied().max().unwrap_or(0).max(1);
    // Leave a little room for rounding in the final comparison against `precision`.
    let share = precision * 0.999 / max_depth as f64;
    let mut x = vec![[0.0f64, 1.0f64]; nodes];
    // The lower bounds alone, kept equal to `x[..][0]` for finished components, which later
    // components read.
    let mut lower = vec![0.0f64; nodes];
    let mut sweeps = 0u64;
    let mut converged = true;
    let init = quot.initial as usize;
    let init_comp = node_comp[init] as usize;
    'components: for k in 0..=init_comp {
        let (a, b) = (quot.comp_start[k] as usize, quot.comp_start[k + 1] as usize);
        let size = (b - a) as u64;
        if !nontrivial[k] {
            // No cycle: one Bellman step is exact given the successors' bounds.
            if let Some([l, h]) = quot.bellman2::<MAX>(a, &x) {
                x[a] = [l.clamp(0.0, 1.0), h.clamp(0.0, 1.0)];
            }
            lower[a] = x[a][0];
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
        let last = k == init_comp;
        let done = |x: &[[f64; 2]], width: f64| {
            // Upstream components need every node of this one tight; the initial node's own
            // component only needs the initial node.
            width <= goal || (last && x[init][1] - x[init][0] <= precision * 0.999)
        };
        // Optimistic value iteration (Hartmanns & Kaminski, CAV 2020): Gauss–Seidel on the lower
        // bounds alone (sound from 0 upwards, and cheaper than sweeping both bounds), then
        // a guess `upper = lower + GUESS_MARGIN · goal` that a few sweeps of both bounds try to
        // prove. A guess that fails is dropped and the lower bounds are tightened further.
        let mut tolerance = goal * GUESS_TOLERANCE;
        for _ in 0..GUESSES {
            loop {
                let delta = quot.sweep_lower::<MAX>(a, b, &mut lower);
                sweeps += size;
                if delta <= tolerance || sweeps >= max_sweeps {
                    break;
                }
            }
            for v in a..b {
                x[v] = [lower[v], (lower[v] + goal * GUESS_MARGIN).min(1.0)];
            }
            let mut proven = false;
            for _ in 0..VERIFY_SWEEPS {
                let s = quot.sweep_bounds::<MAX>(a, b, &mut x, false);
                sweeps += size;
                if s.crossed {
                    break;
                }
                if !s.upper_violated || sweeps >= max_sweeps {
                    proven = !s.upper_violated;
                    break;
                }
            }
            for v in a..b {
                lower[v] = x[v][0];
                if !proven {
                    x[v][1] = 1.0;
                }
            }
            if proven || sweeps >= max_sweeps {
                break;
            }
            tolerance *= 0.25;
        }
        // Interval iteration from sound bounds; it converges on the collapsed quotient.
        let mut width = (a..b).map(|v| x[v][1] - x[v][0]).fold(0.0, f64::max);
        while !done(&x, width) {
            if sweeps >= max_sweeps {
                converged = false;
                break 'components;
            }
            width = quot.sweep_bounds::<MAX>(a, b, &mut x, true).width;
            sweeps += size;
        }
        for v in a..b {
            lower[v] = x[v][0];
        }
    }
    let r = x[init];
    (ReachBounds { lower: r[0], upper: r[1], sweeps, converged, numeric_states: nodes }, x)
}

/// `Pmax`/`Pmin` of reaching `target` within `steps` steps, by backward induction. Returns the
/// value at the initial state. Stops early once a round changes no value (a fixed point: every
/// further round gives the same values), so a huge bound costs no more than the rounds that
/// change something.
pub fn reach_bounded(mdp: &SparseMdp, target: &[bool], opt: Opt, steps: u64) -> f64 {
    reach_bounded_capped(mdp, target, opt, steps, steps).value
}

/// The outcome of [`reach_bounded_capped`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundedReach {
    /// The value at the initial state after `rounds` rounds.
    pub value: f64,
    /// The rounds of backward induction done.
    pub rounds: u64,
    /// Whether `value` is the answer for the full bound: every round was done, or the last one
    /// changed nothing.
    pub settled: bool,
}

/// [`reach_bounded`] doing at most `max_rounds` rounds. When it stops before `steps` rounds
/// without a fixed point, `value` is a lower bound of the `steps`-step value for `Pmax` and
/// `Pmin` alike (bounded reachability only grows with the bound).
pub fn reach_bounded_capped(mdp: &SparseMdp, target: &[bool], opt: Opt, steps: u64, max_rounds: u64) -> BoundedReach {
    let n = mdp.num_states();
    let mut cur: Vec<f64> = target.iter().map(|&t| if t { 1.0 } else { 0.0 }).collect();
    let mut next = cur.clone();
    let mut rounds = 0;
    while rounds < steps {
        if rounds >= max_rounds {
            return BoundedReach { value: cur[mdp.initial as usize], rounds, settled: false };
        }
        rounds += 1;
        let mut changed = false;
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
            changed |= next[s] != cur[s];
        }
        std::mem::swap(&mut cur, &mut next);
        if !changed {
            break;
        }
    }
    BoundedReach { value: cur[mdp.initial as usize], rounds, settled: true }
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
        // A huge bound stops at the fixed point: the values stop changing long before.
        let r = reach_bounded_capped(&m, &target, Opt::Max, u64::MAX, u64::MAX);
        assert!(r.settled && r.rounds < 10_000, "{r:?}");
        assert_eq!(r.value, reach_bounded(&m, &target, Opt::Max, r.rounds));
        // Out of rounds before the bound and the fixed point: not settled, a lower bound.
        let r = reach_bounded_capped(&m, &target, Opt::Max, 1_000, 6);
        assert_eq!((r.rounds, r.settled), (6, false));
        assert_eq!(r.value, reach_bounded(&m, &target, Opt::Max, 6));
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

    /// Plain Jacobi interval iteration on the MDP itself (no quotient, no guessing), for models
    /// whose only end components are absorbing: the reference for the optimised engine.
    fn reference(mdp: &SparseMdp, target: &[bool], opt: Opt, width: f64) -> (Vec<f64>, Vec<f64>) {
        let q = qualitative(mdp, target, opt);
        let n = mdp.num_states();
        let mut lo: Vec<f64> = (0..n).map(|s| if q.one[s] { 1.0 } else { 0.0 }).collect();
        let mut hi: Vec<f64> = (0..n).map(|s| if q.one[s] || q.maybe[s] { 1.0 } else { 0.0 }).collect();
        loop {
            let (mut nlo, mut nhi) = (lo.clone(), hi.clone());
            for s in (0..n).filter(|&s| q.maybe[s]) {
                let vals = mdp.choices(s as u32).map(|c| {
                    mdp.branches(c).fold((0.0, 0.0), |(l, h), b| {
                        let t = mdp.succ[b] as usize;
                        (l + mdp.prob[b] * lo[t], h + mdp.prob[b] * hi[t])
                    })
                });
                let (l, h) = match opt {
                    Opt::Max => vals.fold((0.0f64, 0.0f64), |a, v| (a.0.max(v.0), a.1.max(v.1))),
                    Opt::Min => vals.fold((1.0f64, 1.0f64), |a, v| (a.0.min(v.0), a.1.min(v.1))),
                };
                (nlo[s], nhi[s]) = (l, h);
            }
            (lo, hi) = (nlo, nhi);
            if (0..n).all(|s| hi[s] - lo[s] <= width) {
                return (lo, hi);
            }
        }
    }

    #[test]
    fn tangled_models_bracket_the_exact_value() {
        use super::super::exact::reach_exact;
        use super::super::random::random_tangled_mdp;
        use num_traits::ToPrimitive;
        for seed in 0..300 {
            let (m, target) = random_tangled_mdp(seed);
            for opt in [Opt::Max, Opt::Min] {
                let exact = reach_exact(&m, &target, opt).to_f64().unwrap();
                let r = reach_interval(&m, &target, opt, 1e-9, u64::MAX);
                assert!(r.converged && r.upper - r.lower <= 1e-9, "seed {seed} {opt:?}: {r:?}");
                assert!(
                    r.lower <= exact + 1e-12 && exact <= r.upper + 1e-12,
                    "seed {seed} {opt:?}: exact {exact} outside [{}, {}]",
                    r.lower,
                    r.upper
                );
            }
        }
    }

    #[test]
    fn guessed_upper_bounds_agree_with_the_reference() {
        use super::super::random::{random_mdp, RandomMdpSpec};
        // Small exit probabilities make some first guesses fail.
        for (seed, exit) in [(3, 0.05), (4, 0.02)] {
            let spec = RandomMdpSpec { states: 40_000, transitions: 240_000, actions: 2, exit, seed };
            let r = random_mdp(&spec).unwrap();
            let mut target = vec![false; r.mdp.num_states()];
            target[r.goal as usize] = true;
            for opt in [Opt::Max, Opt::Min] {
                let (rlo, rhi) = reference(&r.mdp, &target, opt, 1e-9);
                let v = reach_interval_values(&r.mdp, &target, opt, 1e-6, u64::MAX);
                assert!(v.bounds.converged);
                assert!(v.bounds.upper - v.bounds.lower <= 1e-6, "{:?}", v.bounds);
                for s in 0..r.mdp.num_states() {
                    assert!(
                        v.lower[s] <= rhi[s] + 1e-12 && rlo[s] <= v.upper[s] + 1e-12,
                        "seed {seed} {opt:?} state {s}: [{}, {}] vs reference [{}, {}]",
                        v.lower[s],
                        v.upper[s],
                        rlo[s],
                        rhi[s]
                    );
                }
            }
        }
    }

    #[test]
    fn slowly_mixing_walk_matches_the_exact_value() {
        // A random walk on a 60-state ring that leaves rarely: to the goal from state 0, to a
        // sink from state 30, each w.p. 1e-3. Iteration converges slowly, the guessed upper
        // bounds fail and plain interval iteration finishes the job.
        let (n, e) = (60u32, 1e-3);
        let mut b = SparseMdpBuilder::new(false);
        for s in 0..n {
            b.choice(0);
            let stay = if s == 0 || s == 30 { 1.0 - e } else { 1.0 };
            b.branch((s + 1) % n, stay / 2.0, 0);
            b.branch((s + n - 1) % n, stay / 2.0, 0);
            match s {
                0 => b.branch(n, e, 0),
                30 => b.branch(n + 1, e, 0),
                _ => {}
            }
            b.end_state();
        }
        for s in [n, n + 1] {
            b.choice(0);
            b.branch(s, 1.0, 0);
            b.end_state();
        }
        let m = b.finish(5);
        let mut target = vec![false; n as usize + 2];
        target[n as usize] = true;
        let exact = crate::check::prob::rational_to_f64(&super::super::exact::reach_exact(&m, &target, Opt::Max));
        let r = reach_interval(&m, &target, Opt::Max, 1e-9, u64::MAX);
        assert!(r.converged && r.upper - r.lower <= 1e-9, "{r:?}");
        assert!(r.lower <= exact + 1e-15 && exact <= r.upper + 1e-15, "{r:?} vs {exact}");
    }
}
