//! Every deterministic benchmark model (`examples/models/aalpy/`) is learned
//! exactly — equivalent to the model and minimal — by KV and L# under the perfect oracle and
//! under the Wp-method with two extra states (except the three models no `wp:2` test can
//! reach, see [`WP2_BLIND_SPOTS`]); and `enap bench active` rejects bad arguments.

mod support;

use std::path::{Path, PathBuf};

use enap::automata::ops::{equivalent, minimize, Quotient};
use enap::io::{load_model, AnyModel};
use enap::learn::{Algorithm, Experiment, LearnedMachine, LearnerConfig, MachineOracle, OracleSpec};

fn models(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            models(&path, out);
        } else if path.extension().is_some_and(|e| e == "dot") {
            out.push(path);
        }
    }
}

fn deterministic_models() -> Vec<(String, AnyModel)> {
    let mut files = Vec::new();
    models(&support::benchmarks(), &mut files);
    files.sort();
    files
        .into_iter()
        .filter_map(|f| match load_model(&f) {
            Ok(AnyModel::Pmm(_)) | Err(_) => None,
            Ok(m) => Some((f.file_name().unwrap().to_string_lossy().into_owned(), m)),
        })
        .collect()
}

/// Models whose first hypothesis (one state) is so small that no Wp test with two extra states
/// is long enough to reach the difference: every learner, L* included, stops there with `wp:2`
/// (the model needs words of length 4; the tests of a one-state hypothesis have length at most 3).
const WP2_BLIND_SPOTS: [&str; 3] = ["mooreModel.dot", "onfsm_3.dot", "tomita_7.dot"];

/// Learns `target` with `algorithm`; whether the result is exact (equivalent and minimal).
fn learned_exactly<H>(target: &H, what: &str, algorithm: Algorithm, oracle: OracleSpec) -> bool
where
    H: LearnedMachine + Quotient + Clone + 'static,
{
    let minimal = minimize(target).num_states();
    let learner = algorithm.learner::<H>(target.inputs().clone(), &LearnerConfig::default());
    let outcome = Experiment::builder(learner, oracle.build::<H, H>(target, 1))
        .run(MachineOracle::symbols(target))
        .unwrap_or_else(|e| panic!("{what} / {algorithm} / {oracle}: {e}"));
    equivalent(&outcome.hypothesis, target).unwrap() && outcome.hypothesis.num_states() == minimal
}

fn learn_suite(algorithm: Algorithm, oracle: OracleSpec, blind_spots: &[&str]) {
    let all = deterministic_models();
    assert!(all.len() >= 40, "expected the benchmark suite, found {} deterministic models", all.len());
    for (name, model) in &all {
        let exact = match model {
            AnyModel::Dfa(m) => learned_exactly(m, name, algorithm, oracle),
            AnyModel::Mealy(m) => learned_exactly(m, name, algorithm, oracle),
            AnyModel::Moore(m) => learned_exactly(m, name, algorithm, oracle),
            AnyModel::Pmm(_) => unreachable!(),
        };
        if blind_spots.contains(&name.as_str()) {
            assert!(!exact, "{name} / {algorithm} / {oracle} is now learned exactly: drop it from the blind spots");
        } else {
            assert!(exact, "{name} / {algorithm} / {oracle}: not learned exactly");
        }
    }
}

#[test]
fn kv_learns_every_benchmark_exactly_under_the_perfect_oracle() {
    learn_suite(Algorithm::Kv, OracleSpec::Perfect, &[]);
}

#[test]
fn lsharp_learns_every_benchmark_exactly_under_the_perfect_oracle() {
    learn_suite(Algorithm::LSharp, OracleSpec::Perfect, &[]);
}

#[test]
fn kv_learns_the_benchmarks_exactly_under_wp_with_two_extra_states() {
    learn_suite(Algorithm::Kv, OracleSpec::Wp(2), &WP2_BLIND_SPOTS);
}

#[test]
fn lsharp_learns_the_benchmarks_exactly_under_wp_with_two_extra_states() {
    learn_suite(Algorithm::LSharp, OracleSpec::Wp(2), &WP2_BLIND_SPOTS);
}

#[test]
fn bench_active_prints_one_row_per_model_and_algorithm() {
    let suite = support::benchmarks().join("tomitaGrammars");
    let dir = support::TempDir::new("bench-active");
    let csv = dir.join("out.csv");
    let out = support::run_enap(&[
        "bench",
        "active",
        "--suite",
        suite.to_str().unwrap(),
        "--algorithms",
        "kv,lsharp",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("model") && lines[0].contains("membership_queries"), "{text}");
    assert_eq!(lines.len(), 1 + 7 * 2, "{text}");
    assert!(lines[1].starts_with("tomita_1.dot") && lines[1].contains(" kv "), "{text}");
    assert!(lines[1..].iter().all(|l| l.contains(" true ")), "{text}");
    let rows = std::fs::read_to_string(&csv).unwrap();
    assert!(rows.starts_with("model,type,target_states,minimal_states,algorithm,oracle,states,equivalent,"), "{rows}");
    assert_eq!(rows.lines().count(), 15);
    assert!(rows.lines().nth(1).unwrap().starts_with("tomita_1.dot,dfa,2,2,kv,perfect,2,true,"), "{rows}");
}

#[test]
fn bench_active_rejects_bad_arguments_with_exit_2() {
    let suite = support::benchmarks().join("tomitaGrammars");
    let suite = suite.to_str().unwrap();
    let out = support::run_enap(&["bench", "active", "--suite", suite, "--algorithms", "dfs"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown algorithm `dfs`"));
    let out = support::run_enap(&["bench", "active", "--suite", suite, "--oracle", "wp:two"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`two` is not a whole number"));
    let out = support::run_enap(&["bench", "active", "--suite", "/nonexistent/folder"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a folder"));
}
