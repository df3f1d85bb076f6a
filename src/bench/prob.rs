//! The probabilistic engine's differential workload: the random PMMs `enap bench prob
//! --differential` exports to PRISM for a comparison with Storm (`scripts/storm_compare.py`).

use crate::automata::ops::{RandomError, RandomPmmConfig};
use crate::automata::Pmm;
use crate::check::prob::random::random_goal_pmm;

/// The `i`-th random PMM of the differential suite of `seed` (with `goal` on a few states):
/// 6 to 25 states, 1 to 3 inputs, 1 to 3 branches, every fourth with self-loops of 0.9.
pub fn differential_pmm(i: usize, seed: u64) -> Result<Pmm, RandomError> {
    let cfg = RandomPmmConfig {
        states: 6 + (i % 20),
        inputs: 1 + i % 3,
        outputs: 2,
        branching: 1 + i % 3,
        self_loop: if i.is_multiple_of(4) { Some(0.9) } else { None },
        seed: seed.wrapping_mul(1_000_003).wrapping_add(i as u64),
        ..Default::default()
    };
    random_goal_pmm(&cfg)
}
