//! Property test: random minimal DFA, Mealy and Moore machines (fixed seeds, 2–40 states,
//! 2–6 inputs) are learned exactly — equivalent and with the same number of states — by every
//! learner (L*, KV, L#) under the perfect oracle.

use enap::automata::ops::{equivalent, random_dfa, random_mealy, random_moore};
use enap::learn::{Algorithm, Experiment, LearnedMachine, LearnerConfig, MachineOracle, PerfectOracle};

const MACHINES_PER_TYPE: u64 = 300;

/// States, inputs and outputs of the `i`-th machine: every size from 2 to 40 states, 2 to 6
/// inputs and 2 to 4 outputs occurs.
fn shape(i: u64) -> (usize, usize, usize) {
    (2 + (i * 7 % 39) as usize, 2 + (i % 5) as usize, 2 + (i % 3) as usize)
}

fn learn_all<H>(target: &H, what: &str)
where
    H: LearnedMachine + Clone + 'static + std::fmt::Debug,
{
    for &algorithm in Algorithm::ALL {
        let learner = algorithm.learner::<H>(target.inputs().clone(), &LearnerConfig::default());
        let outcome = Experiment::builder(learner, PerfectOracle::symbols(target))
            .run(MachineOracle::symbols(target))
            .unwrap_or_else(|e| panic!("{what} / {algorithm}: {e}"));
        assert!(equivalent(&outcome.hypothesis, target).unwrap(), "{what} / {algorithm}: not equivalent");
        assert_eq!(outcome.hypothesis.num_states(), target.num_states(), "{what} / {algorithm}: not minimal");
    }
}

#[test]
fn random_dfas_are_learned_exactly() {
    for i in 0..MACHINES_PER_TYPE {
        let (n, k, _) = shape(i);
        let target = random_dfa(n, k, i).unwrap();
        learn_all(&target, &format!("dfa #{i} ({n} states, {k} inputs)"));
    }
}

#[test]
fn random_mealy_machines_are_learned_exactly() {
    for i in 0..MACHINES_PER_TYPE {
        let (n, k, m) = shape(i);
        let target = random_mealy(n, k, m, 1000 + i).unwrap();
        learn_all(&target, &format!("mealy #{i} ({n} states, {k} inputs, {m} outputs)"));
    }
}

#[test]
fn random_moore_machines_are_learned_exactly() {
    for i in 0..MACHINES_PER_TYPE {
        let (n, k, m) = shape(i);
        let target = random_moore(n, k, m, 2000 + i).unwrap();
        learn_all(&target, &format!("moore #{i} ({n} states, {k} inputs, {m} outputs)"));
    }
}
