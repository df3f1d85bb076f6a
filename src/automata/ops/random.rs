//! Seeded random machines: minimal DFA/Mealy/Moore machines and random PMMs.
//!
//! Symbol names: inputs are `a, b, c, ...` when there are at most 26 of them, else
//! `i0, i1, ...`; outputs are `o0, o1, ...` (a DFA's outputs are accept/reject); states are
//! `s0, s1, ...` (`q0, q1, ...` in a PMM), with state 0 initial. The same arguments and seed
//! always give the same machine.

use std::fmt;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::minimize::equivalence_classes;
use crate::automata::{Alphabet, Dfa, EdgeStats, Mealy, Moore, Pmm, PmmBranch, PmmState, StateId, SymbolIdx};

/// The requested random machine does not exist (or its parameters are malformed).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RandomError {
    message: String,
}

impl RandomError {
    fn new(message: impl Into<String>) -> Self {
        Self { message: message.into() }
    }
}

impl fmt::Display for RandomError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for RandomError {}

/// Input names: `a..z` for up to 26 inputs, else `i0, i1, ...`.
fn input_names(k: usize) -> Alphabet<String> {
    if k <= 26 {
        Alphabet::new((0..k).map(|i| ((b'a' + i as u8) as char).to_string()))
    } else {
        Alphabet::new((0..k).map(|i| format!("i{i}")))
    }
}

fn output_names(m: usize) -> Alphabet<String> {
    Alphabet::new((0..m).map(|o| format!("o{o}")))
}

/// A successor table `succ[s * k + i]` in which every state is reachable from state 0: a
/// random spanning tree (each new state hangs off a random free (state, input) slot of the
/// states before it), the other slots uniform.
fn reachable_structure(rng: &mut ChaCha8Rng, n: usize, k: usize) -> (Vec<u32>, Vec<bool>) {
    let mut succ = vec![u32::MAX; n * k];
    let mut tree = vec![false; n * k];
    let mut free: Vec<usize> = (0..k).collect();
    for j in 1..n {
        let slot = free.swap_remove(rng.random_range(0..free.len()));
        succ[slot] = j as u32;
        tree[slot] = true;
        free.extend(j * k..(j + 1) * k);
    }
    for t in succ.iter_mut().filter(|t| **t == u32::MAX) {
        *t = rng.random_range(0..n as u32);
    }
    (succ, tree)
}

/// The most transitions (states × inputs; × branching for a PMM) a random machine may have.
pub const MAX_RANDOM_CELLS: usize = 1 << 26;

/// The largest action dimension of a random PMM's edges.
pub const MAX_RANDOM_ACTION_DIM: usize = 4096;

fn check_shape(kind: &str, states: usize, inputs: usize, outputs: usize) -> Result<(), RandomError> {
    if states == 0 {
        return Err(RandomError::new(format!("a random {kind} needs at least 1 state")));
    }
    if states.checked_mul(inputs.max(1)).is_none_or(|c| c > MAX_RANDOM_CELLS) {
        return Err(RandomError::new(format!(
            "{states} states × {inputs} inputs is too large (at most {MAX_RANDOM_CELLS} transitions)"
        )));
    }
    if states > 1 && inputs == 0 {
        return Err(RandomError::new(format!(
            "a random {kind} with {states} states needs at least 1 input, or its states are unreachable"
        )));
    }
    if states > 1 && outputs < 2 {
        return Err(RandomError::new(format!(
            "a minimal {kind} with {states} states needs at least 2 outputs (with {outputs} all states are equivalent)"
        )));
    }
    if outputs == 0 {
        return Err(RandomError::new(format!("a random {kind} needs at least 1 output")));
    }
    Ok(())
}

/// Rounds of repair before giving up.
const MAX_ROUNDS: usize = 100_000;
/// Every this many rounds the whole machine is drawn afresh (some structures cannot be made
/// minimal by outputs alone, e.g. three states with equal successor rows and 2 outputs).
const FRESH_EVERY: usize = 32;

/// A complete machine being drawn: successors and outputs (per state for Moore/DFA, per
/// transition for Mealy).
struct Draft {
    succ: Vec<u32>,
    out: Vec<u32>,
}

/// Draws a reachable structure and outputs, then repairs until `classes` (the equivalence
/// classes of the machine the draft stands for) has `n` classes: each round re-draws the
/// outputs of every state that shares its class (for Mealy: one random transition output of
/// it), and every [`FRESH_EVERY`] rounds the whole draft.
fn draw_minimal(
    rng: &mut ChaCha8Rng,
    n: usize,
    k: usize,
    m: usize,
    per_transition: bool,
    classes: impl Fn(&Draft) -> Vec<u32>,
) -> Result<Draft, RandomError> {
    let fresh = |rng: &mut ChaCha8Rng| {
        let (succ, _) = reachable_structure(rng, n, k);
        let len = if per_transition { n * k } else { n };
        Draft { succ, out: (0..len).map(|_| rng.random_range(0..m as u32)).collect() }
    };
    let mut draft = fresh(rng);
    for round in 1..=MAX_ROUNDS {
        let class = classes(&draft);
        let mut size = vec![0u32; n];
        for &c in &class {
            size[c as usize] += 1;
        }
        if size.iter().all(|&z| z <= 1) {
            return Ok(draft);
        }
        if round % FRESH_EVERY == 0 {
            draft = fresh(rng);
            continue;
        }
        for (s, &c) in class.iter().enumerate() {
            if size[c as usize] > 1 {
                let slot = if per_transition { s * k + rng.random_range(0..k) } else { s };
                draft.out[slot] = rng.random_range(0..m as u32);
            }
        }
    }
    Err(RandomError::new("could not draw a minimal machine of this shape; try another seed"))
}

/// A random minimal, complete DFA with `states` states (all reachable) over `inputs` inputs.
///
/// The structure is a random spanning tree from state 0 plus uniform transitions; acceptance
/// is drawn at random and re-drawn for states found equivalent until the DFA is minimal.
///
/// # Errors
/// When no such DFA exists (0 states; several states but no inputs).
///
/// # Complexity
/// Expected time O(|Σ| · n log n) (a few rounds of minimality checking), space O(|Σ| · n).
///
/// # Example
/// ```
/// use enap::automata::{ops::{is_minimal, random_dfa}, DetMachine};
/// let d = random_dfa(50, 2, 7).unwrap();
/// assert_eq!(d.num_states(), 50);
/// assert!(is_minimal(&d) && d.is_complete());
/// assert_eq!(d, random_dfa(50, 2, 7).unwrap());
/// ```
pub fn random_dfa(states: usize, inputs: usize, seed: u64) -> Result<Dfa<String>, RandomError> {
    check_shape("DFA", states, inputs, 2)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let alphabet = input_names(inputs);
    let make = |d: &Draft| {
        let tr = d.succ.iter().map(|&t| Some(StateId(t))).collect();
        Dfa::from_parts(alphabet.clone(), StateId(0), d.out.iter().map(|&o| o == 1).collect(), tr, vec![])
            .expect("random DFA is valid")
    };
    let draft = draw_minimal(&mut rng, states, inputs, 2, false, |d| equivalence_classes(&make(d)))?;
    Ok(make(&draft))
}

/// A random minimal, complete Moore machine with `states` states (all reachable), `inputs`
/// inputs and `outputs` outputs.
///
/// # Errors
/// When no such machine exists: 0 states or 0 outputs; several states but no inputs, or fewer
/// than 2 outputs.
///
/// # Complexity
/// Expected time O(|Σ| · n log n), space O(|Σ| · n).
///
/// # Example
/// ```
/// use enap::automata::{ops::{is_minimal, random_moore}, DetMachine};
/// let m = random_moore(200, 3, 2, 1).unwrap();
/// assert!(is_minimal(&m) && m.is_complete());
/// assert_eq!(m.inputs().symbols(), &["a", "b", "c"]);
/// ```
pub fn random_moore(
    states: usize,
    inputs: usize,
    outputs: usize,
    seed: u64,
) -> Result<Moore<String, String>, RandomError> {
    check_shape("Moore machine", states, inputs, outputs)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (ins, outs) = (input_names(inputs), output_names(outputs));
    let make = |d: &Draft| {
        let tr = d.succ.iter().map(|&t| Some(StateId(t))).collect();
        let so = d.out.iter().map(|&o| SymbolIdx(o)).collect();
        Moore::from_parts(ins.clone(), outs.clone(), StateId(0), so, tr, vec![]).expect("random Moore machine is valid")
    };
    let draft = draw_minimal(&mut rng, states, inputs, outputs, false, |d| equivalence_classes(&make(d)))?;
    Ok(make(&draft))
}

/// A random minimal, complete Mealy machine with `states` states (all reachable), `inputs`
/// inputs and `outputs` outputs.
///
/// Transition outputs are uniform; for states found equivalent, the output of one random
/// transition is re-drawn until the machine is minimal.
///
/// # Errors
/// When no such machine exists: 0 states, 0 outputs with inputs, several states but no
/// inputs or fewer than 2 outputs.
///
/// # Complexity
/// Expected time O(|Σ| · n log n), space O(|Σ| · n).
///
/// # Example
/// ```
/// use enap::automata::{ops::{is_minimal, random_mealy}, DetMachine};
/// let m = random_mealy(1000, 5, 3, 42).unwrap();
/// assert!(is_minimal(&m) && m.is_complete());
/// assert_eq!(m.outputs().symbols(), &["o0", "o1", "o2"]);
/// ```
pub fn random_mealy(
    states: usize,
    inputs: usize,
    outputs: usize,
    seed: u64,
) -> Result<Mealy<String, String>, RandomError> {
    check_shape("Mealy machine", states, inputs, if inputs == 0 { outputs.max(2) } else { outputs })?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (ins, outs) = (input_names(inputs), output_names(outputs));
    let make = |d: &Draft| {
        let tr = d.succ.iter().zip(&d.out).map(|(&t, &o)| Some((StateId(t), SymbolIdx(o)))).collect();
        let names = (0..states).map(|s| format!("s{s}")).collect();
        Mealy::from_parts(ins.clone(), outs.clone(), StateId(0), tr, names).expect("random Mealy machine is valid")
    };
    let draft = draw_minimal(&mut rng, states, inputs, outputs.max(1), true, |d| equivalence_classes(&make(d)))?;
    Ok(make(&draft))
}

/// Parameters of [`random_pmm`].
///
/// Every (state, input) gets `branching` outcomes (distinct (output, next state) pairs, as
/// far as there are enough), with random probabilities bounded away from 0; with
/// `self_loop = Some(p)` it gets, in addition, a self-loop of probability `p`, so the time spent
/// in a state under a repeated input is geometric with mean 1 / (1 - p). With
/// `action_dim > 0` each edge carries Gaussian action statistics: a mean drawn from
/// N(0, `action_spread`²) per dimension and variance `action_std`², for samplers that turn
/// the PMM into demonstration trajectories.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomPmmConfig {
    /// Number of states (all reachable from state 0).
    pub states: usize,
    /// Number of inputs (all enabled everywhere).
    pub inputs: usize,
    /// Number of discrete outputs; 0 for outputs that are continuous actions only
    /// (`output: None` on every branch).
    pub outputs: usize,
    /// Outcomes per (state, input), besides the optional self-loop; at least 1.
    pub branching: usize,
    /// Probability of an extra self-loop on every (state, input), in [0, 1).
    pub self_loop: Option<f64>,
    /// Dimension of the per-edge action statistics; 0 for none.
    pub action_dim: usize,
    /// Standard deviation of the per-edge action means.
    pub action_spread: f64,
    /// Standard deviation of the actions around their edge's mean.
    pub action_std: f64,
    /// Seed of the `ChaCha8Rng` that draws everything.
    pub seed: u64,
}

impl Default for RandomPmmConfig {
    fn default() -> Self {
        Self {
            states: 4,
            inputs: 2,
            outputs: 2,
            branching: 2,
            self_loop: None,
            action_dim: 0,
            action_spread: 1.0,
            action_std: 0.1,
            seed: 0,
        }
    }
}

/// A random probabilistic Mealy machine (see [`RandomPmmConfig`]).
///
/// Every state is reachable: the outcomes of a random spanning tree's (state, input) slots
/// include the tree edge. Probabilities sum to 1 exactly up to rounding (within
/// [`PROB_SUM_TOLERANCE`](crate::automata::PROB_SUM_TOLERANCE)).
///
/// # Errors
/// When the parameters are malformed: 0 states or inputs, `branching` 0, `self_loop` outside
/// [0, 1), negative or non-finite action deviations.
///
/// # Complexity
/// Time and space O(n · |Σ| · branching · (1 + action_dim)).
///
/// # Example
/// ```
/// use enap::automata::ops::{random_pmm, RandomPmmConfig};
/// let cfg = RandomPmmConfig { states: 5, self_loop: Some(0.8), action_dim: 2, seed: 3, ..Default::default() };
/// let p = random_pmm(&cfg).unwrap();
/// assert_eq!(p.num_states(), 5);
/// assert!(p.is_complete());
/// assert_eq!(p, random_pmm(&cfg).unwrap());
/// ```
pub fn random_pmm(config: &RandomPmmConfig) -> Result<Pmm<String, String>, RandomError> {
    let RandomPmmConfig { states: n, inputs: k, outputs: m, branching, self_loop, action_dim, .. } = *config;
    if n == 0 || k == 0 {
        return Err(RandomError::new("a random PMM needs at least 1 state and 1 input"));
    }
    if branching == 0 {
        return Err(RandomError::new("a random PMM needs branching of at least 1"));
    }
    if let Some(p) = self_loop {
        if !(0.0..1.0).contains(&p) {
            return Err(RandomError::new(format!("self-loop probability {p} is not in [0, 1)")));
        }
    }
    let deviation = |x: f64, what: &str| {
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(RandomError::new(format!("{what} {x} must be a finite number >= 0")))
        }
    };
    let spread = deviation(config.action_spread, "action_spread")?;
    let std = deviation(config.action_std, "action_std")?;
    if action_dim > MAX_RANDOM_ACTION_DIM {
        return Err(RandomError::new(format!(
            "action dimension {action_dim} is too large (at most {MAX_RANDOM_ACTION_DIM})"
        )));
    }
    let edges = n.checked_mul(k).and_then(|c| c.checked_mul(branching));
    if edges.is_none_or(|e| e > MAX_RANDOM_CELLS || e.saturating_mul(action_dim) > MAX_RANDOM_CELLS * 4) {
        return Err(RandomError::new(format!(
            "{n} states × {k} inputs × branching {branching} (action dimension {action_dim}) is too large \
             (at most {MAX_RANDOM_CELLS} edges, and 4 action numbers per allowed edge)"
        )));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let (tree_succ, tree) = reachable_structure(&mut rng, n, k);
    let mean_dist = Normal::new(0.0, spread).expect("spread checked");
    let stats = |rng: &mut ChaCha8Rng| {
        (action_dim > 0).then(|| EdgeStats {
            action_mean: (0..action_dim).map(|_| mean_dist.sample(rng)).collect(),
            action_var: vec![std * std; action_dim],
            ..Default::default()
        })
    };
    let draw_output = |rng: &mut ChaCha8Rng| (m > 0).then(|| SymbolIdx(rng.random_range(0..m as u32)));
    let mut dist = Vec::with_capacity(n * k);
    for s in 0..n {
        for i in 0..k {
            let slot = s * k + i;
            // The self-loop (if any) first; then distinct (output, target) outcomes, none of them
            // another self-loop when there are other states, the tree child first on a tree slot.
            let loop_branch = self_loop.filter(|&p| p > 0.0).map(|p| (draw_output(&mut rng), p));
            let here = s as u32;
            let excluded = |o: &(Option<SymbolIdx>, u32)| match loop_branch {
                Some(_) if n > 1 => o.1 == here,
                Some((lo, _)) => *o == (lo, here),
                None => false,
            };
            let possible = match loop_branch {
                Some(_) if n > 1 => (n - 1) * m.max(1),
                Some(_) => m.max(1) - 1,
                None => n * m.max(1),
            };
            let wanted = branching.min(possible);
            let mut outcomes: Vec<(Option<SymbolIdx>, u32)> = Vec::with_capacity(wanted);
            if tree[slot] {
                outcomes.push((draw_output(&mut rng), tree_succ[slot]));
            }
            while outcomes.len() < wanted {
                let o = (draw_output(&mut rng), rng.random_range(0..n as u32));
                if !excluded(&o) && !outcomes.contains(&o) {
                    outcomes.push(o);
                }
            }
            let weights: Vec<f64> = outcomes.iter().map(|_| rng.random_range(0.2..1.0)).collect();
            let total: f64 = weights.iter().sum();
            let mut branches: Vec<PmmBranch> = Vec::with_capacity(outcomes.len() + 1);
            let mut rest = 1.0;
            if let Some((output, p)) = loop_branch {
                // With nowhere else to go the self-loop takes all the mass.
                let prob = if outcomes.is_empty() { 1.0 } else { p };
                rest -= prob;
                branches.push(PmmBranch { output, to: StateId(here), prob, stats: stats(&mut rng).map(Box::new) });
            }
            for (&(output, to), w) in outcomes.iter().zip(&weights) {
                branches.push(PmmBranch {
                    output,
                    to: StateId(to),
                    prob: rest * w / total,
                    stats: stats(&mut rng).map(Box::new),
                });
            }
            dist.push(branches);
        }
    }
    let states = (0..n).map(|s| PmmState { label: format!("q{s}"), props: vec![] }).collect();
    let outputs = Alphabet::new((0..m).map(|o| format!("o{o}")));
    Ok(Pmm::from_parts(input_names(k), outputs, StateId(0), states, dist).expect("random PMM is valid"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::ops::is_minimal;
    use crate::automata::DetMachine;

    #[test]
    fn random_machines_are_minimal_reachable_complete() {
        for seed in 0..20 {
            for (n, k) in [(1, 1), (2, 1), (7, 1), (30, 2), (60, 3)] {
                let d = random_dfa(n, k, seed).unwrap_or_else(|e| panic!("dfa {n} {k} {seed}: {e}"));
                assert!(is_minimal(&d) && d.is_complete() && d.num_states() == n, "dfa {n} {k} {seed}");
                let mo = random_moore(n, k, 2, seed).unwrap_or_else(|e| panic!("moore {n} {k} {seed}: {e}"));
                assert!(is_minimal(&mo) && mo.is_complete() && mo.num_states() == n);
                let me = random_mealy(n, k, 2, seed).unwrap_or_else(|e| panic!("mealy {n} {k} {seed}: {e}"));
                assert!(is_minimal(&me) && me.is_complete() && me.num_states() == n);
            }
        }
    }

    #[test]
    fn impossible_shapes_are_errors() {
        assert!(random_mealy(0, 2, 2, 0).is_err());
        assert!(random_mealy(3, 0, 2, 0).is_err());
        assert!(random_mealy(3, 2, 1, 0).unwrap_err().to_string().contains("at least 2 outputs"));
        assert!(random_moore(1, 2, 1, 0).is_ok());
        assert!(random_mealy(1, 0, 0, 0).is_ok());
        assert!(random_pmm(&RandomPmmConfig { branching: 0, ..Default::default() }).is_err());
        assert!(random_pmm(&RandomPmmConfig { self_loop: Some(1.0), ..Default::default() }).is_err());
    }

    #[test]
    fn input_names_switch_to_indexed_past_26() {
        assert_eq!(input_names(3).symbols(), &["a", "b", "c"]);
        assert_eq!(input_names(27).symbol(SymbolIdx(26)), "i26");
    }

    #[test]
    fn random_pmm_is_reachable_and_sums_to_one() {
        for seed in 0..30 {
            let cfg = RandomPmmConfig {
                states: 1 + seed as usize % 8,
                inputs: 1 + seed as usize % 3,
                outputs: seed as usize % 3,
                branching: 1 + seed as usize % 3,
                self_loop: (seed % 2 == 0).then_some(0.7),
                action_dim: seed as usize % 2 * 3,
                seed,
                ..Default::default()
            };
            let p = random_pmm(&cfg).unwrap();
            let mut seen = vec![false; p.num_states()];
            let mut stack = vec![p.initial()];
            seen[0] = true;
            while let Some(s) = stack.pop() {
                for i in p.inputs().indices() {
                    let d = p.distribution(s, i);
                    let sum: f64 = d.iter().map(|b| b.prob).sum();
                    assert!((sum - 1.0).abs() < 1e-12);
                    for b in d {
                        assert_eq!(b.stats.as_ref().map_or(0, |st| st.action_mean.len()), cfg.action_dim);
                        if !seen[b.to.index()] {
                            seen[b.to.index()] = true;
                            stack.push(b.to);
                        }
                    }
                }
            }
            assert!(seen.iter().all(|&x| x), "seed {seed}");
            if let Some(p_loop) = cfg.self_loop {
                let d = p.distribution(StateId(0), SymbolIdx(0));
                let expected = if cfg.states == 1 && cfg.outputs <= 1 { 1.0 } else { p_loop };
                assert_eq!((d[0].to, d[0].prob), (StateId(0), expected));
            }
            // No two branches of one distribution share (output, target).
            for s in p.state_ids() {
                for i in p.inputs().indices() {
                    let d = p.distribution(s, i);
                    for (x, b) in d.iter().enumerate() {
                        assert!(d[..x].iter().all(|c| (c.output, c.to) != (b.output, b.to)), "seed {seed}");
                    }
                }
            }
        }
    }
}
