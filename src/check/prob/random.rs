//! Seeded random MDPs for benchmarks and differential tests.
//!
//! [`random_mdp`] builds, directly in CSR form, an MDP with absorbing `goal` and `fail` states:
//! every other state has `actions` choices; each choice has `branches − 1` successors drawn
//! uniformly among the non-absorbing states plus one branch into `goal` or `fail` (a fair
//! coin), whose probability is drawn uniformly from `(0, 2 · exit]`, the rest being split at
//! random over the other successors. Every choice can leave, so there are no end components
//! besides the absorbing states: the values are not settled by graph analysis and the numeric
//! engine does the work. Same arguments, same model, byte for byte.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::sparse::{SparseMdp, SparseMdpBuilder};
use crate::automata::ops::{random_pmm, RandomError, RandomPmmConfig};
use crate::automata::{Pmm, PmmState};

/// Parameters of [`random_mdp`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RandomMdpSpec {
    /// Total number of states (including `goal` and `fail`), at least 3.
    pub states: usize,
    /// Total number of transitions (branches), including the two absorbing self-loops.
    pub transitions: usize,
    /// Choices per non-absorbing state.
    pub actions: usize,
    /// Mean probability of the branch into `goal`/`fail` of each choice.
    pub exit: f64,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
}

impl RandomMdpSpec {
    /// `states` states, `transitions` transitions, 2 actions, mean exit probability 0.05.
    pub fn new(states: usize, transitions: usize, seed: u64) -> Self {
        Self { states, transitions, actions: 2, exit: 0.05, seed }
    }
}

/// A random MDP with its two absorbing states.
#[derive(Clone, Debug)]
pub struct RandomMdp {
    /// The model; the initial state is 0.
    pub mdp: SparseMdp,
    /// The absorbing goal state.
    pub goal: u32,
    /// The absorbing fail state.
    pub fail: u32,
}

/// Why [`random_mdp`] cannot build the MDP asked for.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RandomMdpError {
    /// Fewer than 3 states, or more than `u32::MAX / 2`.
    #[error("--states must be between 3 and {max}, got {states}", max = u32::MAX / 2)]
    States {
        /// The states asked for.
        states: usize,
    },
    /// The exit probability is outside (0, 0.5].
    #[error("the exit probability must be in (0, 0.5], got {exit}")]
    Exit {
        /// The probability asked for.
        exit: f64,
    },
    /// Fewer transitions than two per choice plus the absorbing self-loops.
    #[error(
        "--transitions {transitions} is too few: {states} states with {actions} actions need at least {needed} (two \
         branches per choice, plus the two absorbing self-loops)"
    )]
    TooFewTransitions {
        /// The transitions asked for.
        transitions: usize,
        /// The states.
        states: usize,
        /// Actions per state.
        actions: usize,
        /// The least that works.
        needed: usize,
    },
}

/// Generates the MDP described in the module docs.
///
/// # Errors
/// [`RandomMdpError`] when the sizes do not fit: fewer than 3 states, or fewer than 2 transitions per
/// choice on average (each choice needs a successor and an exit).
pub fn random_mdp(spec: &RandomMdpSpec) -> Result<RandomMdp, RandomMdpError> {
    let n = spec.states;
    if n < 3 || n > u32::MAX as usize / 2 {
        return Err(RandomMdpError::States { states: n });
    }
    if !(spec.exit > 0.0 && spec.exit <= 0.5) {
        return Err(RandomMdpError::Exit { exit: spec.exit });
    }
    let regular = n - 2;
    let choices = regular * spec.actions.max(1);
    let budget = spec.transitions.saturating_sub(2);
    if budget < 2 * choices {
        return Err(RandomMdpError::TooFewTransitions {
            transitions: spec.transitions,
            states: n,
            actions: spec.actions,
            needed: 2 * choices + 2,
        });
    }
    let (base, extra) = (budget / choices, budget % choices);
    let (goal, fail) = (regular as u32, regular as u32 + 1);
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut b = SparseMdpBuilder::new(false);
    let mut targets: Vec<u32> = Vec::new();
    let mut weights: Vec<f64> = Vec::new();
    let mut c = 0usize;
    for _ in 0..regular {
        for a in 0..spec.actions.max(1) {
            let k = base + usize::from(c < extra);
            c += 1;
            b.choice(a as u32);
            // Distinct regular successors (the builder would merge repeats otherwise).
            targets.clear();
            while targets.len() < (k - 1).min(regular) {
                let t = rng.random_range(0..regular as u32);
                if !targets.contains(&t) {
                    targets.push(t);
                }
            }
            let e: f64 = rng.random_range(f64::EPSILON..=2.0 * spec.exit);
            weights.clear();
            weights.extend(targets.iter().map(|_| rng.random_range(0.05..1.0f64)));
            let total: f64 = weights.iter().sum();
            for (&t, &w) in targets.iter().zip(&weights) {
                b.branch(t, (1.0 - e) * w / total, 0);
            }
            b.branch(if rng.random_bool(0.5) { goal } else { fail }, e, 0);
        }
        b.end_state();
    }
    for s in [goal, fail] {
        b.choice(0);
        b.branch(s, 1.0, 0);
        b.end_state();
    }
    Ok(RandomMdp { mdp: b.finish(0), goal, fail })
}

/// A random PMM ([`random_pmm`]) whose every third state counted from the last one carries the
/// proposition `goal` (never the initial state): the model of the differential benchmarks and
/// the random query tests.
///
/// # Errors
/// As [`random_pmm`].
pub fn random_goal_pmm(cfg: &RandomPmmConfig) -> Result<Pmm, RandomError> {
    let (ins, outs, init, states, dist) = random_pmm(cfg)?.into_parts();
    let n = states.len();
    let states: Vec<PmmState> = states
        .into_iter()
        .enumerate()
        .map(|(s, mut st)| {
            if s != init.index() && (n - 1 - s) % 3 == 0 {
                st.props.push("goal".into());
            }
            st
        })
        .collect();
    Ok(Pmm::from_parts(ins, outs, init, states, dist).expect("marking states keeps a valid PMM"))
}

/// A small MDP with every kind of structure graph analysis has to handle: states without an
/// exit (end components), sinks, unreachable parts, deadlocks, and 1–3 choices of 1–3 branches
/// with dyadic probabilities (exact in binary, so exact solvers agree bit for bit). Returns the
/// model (initial state 0) and a random target set. For tests of the engines against each other.
#[cfg(test)]
pub(crate) fn random_tangled_mdp(seed: u64) -> (SparseMdp, Vec<bool>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = rng.random_range(2..30u32);
    let mut b = SparseMdpBuilder::new(false);
    for _ in 0..n {
        if rng.random_bool(0.05) {
            b.end_state();
            continue;
        }
        for label in 0..rng.random_range(1..=3u32) {
            b.choice(label);
            let k = rng.random_range(1..=3u32);
            // Probabilities k⁻¹-ish but dyadic: halves, quarters, the rest to the last branch.
            let mut left = 1.0;
            for i in 0..k {
                let p = if i + 1 == k { left } else { left / 2.0 };
                left -= p;
                b.branch(rng.random_range(0..n), p, 0);
            }
        }
        b.end_state();
    }
    let target = (0..n).map(|_| rng.random_bool(0.15)).collect();
    (b.finish(0), target)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_determinism() {
        let spec = RandomMdpSpec::new(1000, 6000, 7);
        let a = random_mdp(&spec).unwrap();
        assert_eq!(a.mdp.num_states(), 1000);
        assert_eq!(a.mdp.num_branches(), 6000);
        assert_eq!(a.mdp.num_choices(), 998 * 2 + 2);
        for c in 0..a.mdp.num_choices() {
            let s: f64 = a.mdp.branches(c).map(|b| a.mdp.prob[b]).sum();
            assert!((s - 1.0).abs() < 1e-12);
        }
        let b = random_mdp(&spec).unwrap();
        assert_eq!(a.mdp, b.mdp);
        assert!(random_mdp(&RandomMdpSpec::new(1000, 3000, 7)).unwrap_err().to_string().contains("too few"));
    }
}
