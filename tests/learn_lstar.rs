//! L* on every deterministic benchmark model: under the perfect oracle with every
//! counterexample strategy, under Wp with two extra states, and under the default oracle;
//! the result must be equivalent to the target and minimal.

mod support;

use std::path::{Path, PathBuf};

use enap::automata::ops;
use enap::io::{load_model, AnyModel};
use enap::learn::{
    CexProcessing, Experiment, LStar, LStarConfig, LearnedMachine, LearningStats, MachineOracle, OracleSpec,
};

fn dot_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir).expect("benchmarks").map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            dot_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "dot") {
            out.push(p);
        }
    }
}

/// Every DFA, Mealy and Moore model of the benchmark folder.
pub fn deterministic_models() -> Vec<(String, AnyModel)> {
    let root = support::benchmarks();
    let mut files = Vec::new();
    dot_files(&root, &mut files);
    files
        .into_iter()
        .filter_map(|p| {
            let name = p.strip_prefix(&root).unwrap().display().to_string();
            match load_model(&p) {
                Ok(m @ (AnyModel::Dfa(_) | AnyModel::Mealy(_) | AnyModel::Moore(_))) => Some((name, m)),
                _ => None,
            }
        })
        .collect()
}

fn learn<H>(target: &H, cex: CexProcessing, oracle: OracleSpec) -> (H, LearningStats)
where
    H: LearnedMachine + ops::Quotient + Clone + 'static,
{
    let learner = LStar::<H>::new(target.inputs().clone(), LStarConfig::default().with_cex(cex));
    let out = Experiment::builder(learner, oracle.build::<H, H>(target, 7))
        .run(MachineOracle::symbols(target))
        .unwrap_or_else(|e| panic!("learning failed: {e}"));
    (out.hypothesis, out.stats)
}

/// Learns `target` and checks the result is exact; returns whether it was.
fn check<H>(name: &str, target: &H, cex: CexProcessing, oracle: OracleSpec, expect_exact: bool)
where
    H: LearnedMachine + ops::Quotient + Clone + 'static,
{
    let (hyp, stats) = learn(target, cex, oracle);
    if !expect_exact {
        assert!(!ops::equivalent(&hyp, target).unwrap(), "{name}: now learned exactly under {oracle}: update the test");
        return;
    }
    let minimal = ops::minimize(target).num_states();
    assert!(ops::equivalent(&hyp, target).unwrap(), "{name}: {cex} under {oracle}: not equivalent");
    assert_eq!(hyp.num_states(), minimal, "{name}: {cex} under {oracle}: not minimal");
    assert_eq!(stats.states, minimal);
    assert!(stats.membership_queries > 0 && stats.learning_rounds >= 1);
}

fn check_any(name: &str, model: &AnyModel, cex: CexProcessing, oracle: OracleSpec, expect_exact: bool) {
    match model {
        AnyModel::Dfa(m) => check(name, m, cex, oracle, expect_exact),
        AnyModel::Mealy(m) => check(name, m, cex, oracle, expect_exact),
        AnyModel::Moore(m) => check(name, m, cex, oracle, expect_exact),
        AnyModel::Pmm(_) => unreachable!("filtered out"),
    }
}

#[test]
fn all_42_deterministic_benchmark_models_load() {
    let models = deterministic_models();
    let count = |k: enap::automata::MachineKind| models.iter().filter(|(_, m)| m.kind() == k).count();
    use enap::automata::MachineKind::*;
    assert_eq!((count(Dfa), count(Mealy), count(Moore)), (8, 29, 5));
}

#[test]
fn every_benchmark_model_is_learned_exactly_under_the_perfect_oracle_with_every_cex_strategy() {
    for (name, model) in deterministic_models() {
        for cex in CexProcessing::ALL {
            check_any(&name, &model, cex, OracleSpec::Perfect, true);
        }
    }
}

/// Wp with K extra states only sees differences within K states of the hypothesis. On these
/// three models the first hypothesis has 1 (or 3) states and every difference lies deeper
/// than a Wp:2 test reaches (mooreModel: output 1 needs 4 inputs; tomita 7 rejects nothing
/// shorter than 4 symbols), so no learner can get past it with wp:2 alone.
const BEYOND_WP_2: [&str; 3] = ["mooreModel.dot", "onfsm_3.dot", "tomitaGrammars/tomita_7.dot"];

#[test]
fn every_benchmark_model_within_reach_of_wp_2_is_learned_exactly_under_wp_2() {
    for (name, model) in deterministic_models() {
        let exact = !BEYOND_WP_2.contains(&name.as_str());
        check_any(&name, &model, CexProcessing::RivestSchapire, OracleSpec::Wp(2), exact);
    }
}

#[test]
fn every_benchmark_model_is_learned_exactly_under_the_default_oracle() {
    for (name, model) in deterministic_models() {
        check_any(&name, &model, CexProcessing::RivestSchapire, OracleSpec::Default, true);
    }
}
