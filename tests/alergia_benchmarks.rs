//! IOAlergia on AALpy's benchmark MDPs: sample traces from the true model with random inputs,
//! learn a stochastic Mealy machine from them, and check that the learned model answers the
//! benchmark's own PCTL properties (`prism_eval_props/`) like the true model does.
//!
//! The true values are the exact answers on the DOT models (enap's exact solver, which Storm
//! matches on the PRISM export); the learned values must be within a tolerance that the number
//! of sampled steps justifies.

mod support;

use enap::automata::{Pmm, StateId, SymbolIdx};
use enap::check::prob::{evaluate_str, ProbOptions};
use enap::io::{load_model, AnyModel};
use enap::learn::alergia::{io_alergia, AlergiaConfig, IoTrace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn benchmark_pmm(rel: &str) -> Pmm {
    match load_model(&support::benchmarks().join(rel)).unwrap() {
        AnyModel::Pmm(m) => m,
        other => panic!("{rel} is not an MDP: {:?}", other.kind()),
    }
}

/// `count` traces of `len` steps from the initial state, each input drawn uniformly among the
/// enabled ones, each outcome by its probability.
fn sample(pmm: &Pmm, count: usize, len: usize, seed: u64) -> Vec<IoTrace> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let mut s: StateId = pmm.initial();
            let mut steps = Vec::with_capacity(len);
            for _ in 0..len {
                let enabled: Vec<SymbolIdx> = pmm.enabled(s).collect();
                if enabled.is_empty() {
                    break;
                }
                let i = enabled[rng.random_range(0..enabled.len())];
                let mut u: f64 = rng.random();
                let dist = pmm.distribution(s, i);
                let b = dist
                    .iter()
                    .find(|b| {
                        u -= b.prob;
                        u < 0.0
                    })
                    .unwrap_or(dist.last().unwrap());
                steps.push((i, b.output.expect("benchmark MDPs have symbolic outputs")));
                s = b.to;
            }
            IoTrace::new(steps)
        })
        .collect()
}

fn value(pmm: &Pmm, query: &str) -> f64 {
    let r = evaluate_str(pmm, query, &ProbOptions::default()).unwrap();
    assert!(r.upper - r.lower <= 1e-6, "{query}: [{}, {}]", r.lower, r.upper);
    (r.lower + r.upper) / 2.0
}

/// Learns `rel` from `count` traces of `len` steps and compares every `(query, true value)`.
/// Queries speak about outputs, which both models have (the true model's state labels are also
/// propositions, the learned one's are not): `out = x` at step i is the label of state i + 1,
/// so AALpy's `F<12 "goal"` (some state 0..11) is `F<=10 out = …goal` (some step 0..10).
fn learned_answers_match(rel: &str, count: usize, len: usize, checks: &[(&str, f64)], tolerance: f64) {
    let truth = benchmark_pmm(rel);
    let traces = sample(&truth, count, len, 1);
    let learned = io_alergia(truth.inputs(), truth.outputs(), &traces, &AlergiaConfig::default()).unwrap().model;
    for &(query, expected) in checks {
        let t = value(&truth, query);
        assert!((t - expected).abs() <= 1e-6, "{rel}, {query}: true model gives {t}, expected {expected}");
        let l = value(&learned, query);
        assert!(
            (l - t).abs() <= tolerance,
            "{rel}, {query}: learned model ({} states) gives {l}, true model {t}",
            learned.num_states()
        );
    }
}

/// `first_eval.props`: `Pmax=?[F<12 "goal"]`, `Pmax=? [ !"grass" U<=14 "goal" ]`,
/// `Pmax=? [ !"sand" U<=16 "goal" ]`. Storm gives the same true values on enap's PRISM export
/// (0.9621753400, 0.6499274957, 0.6911765747). With 20,000 traces of 40 steps the learned
/// model's answers are within 0.004 of them.
#[test]
fn first_grid_is_learned_well_enough_to_answer_its_properties() {
    let goal = "(out = grass__goal | out = wall__goal)";
    learned_answers_match(
        "MDPs/first_grid.dot",
        20_000,
        40,
        &[
            (&format!("Pmax=? [ F<=10 {goal} ]"), 0.96217534),
            (&format!("Pmax=? [ !(out = grass) U<=13 {goal} ]"), 0.64992750),
            (&format!("Pmax=? [ !(out = sand) U<=15 {goal} ]"), 0.69117657),
        ],
        0.004,
    );
}

/// `second_eval.props`: `Pmax=?[F<15 "goal"]`, `Pmax=?[F<13 "goal"]`,
/// `Pmax=? [ !"mud" U<=18 "goal" ]`, `Pmax=? [ !"sand" U<=20 "goal" ]`. The goal lies further
/// from the start than in the first grid, so random traces reach it less often: 50,000 traces of
/// 60 steps (3 million steps) bring all four within 0.02. Storm agrees with the true values
/// (0.9348079509, 0.6711947700, 0.9742903305, 0.1424421933).
#[test]
fn second_grid_is_learned_well_enough_to_answer_its_properties() {
    let goal = "(out = mud__goal | out = wall__goal)";
    learned_answers_match(
        "MDPs/second_grid.dot",
        50_000,
        60,
        &[
            (&format!("Pmax=? [ F<=13 {goal} ]"), 0.93480795),
            (&format!("Pmax=? [ F<=11 {goal} ]"), 0.67119477),
            (&format!("Pmax=? [ !(out = mud) U<=17 {goal} ]"), 0.97429033),
            (&format!("Pmax=? [ !(out = sand) U<=19 {goal} ]"), 0.14244219),
        ],
        0.02,
    );
}
