//! Every deterministic benchmark model (`../shared/benchmarks/aalpy-dotmodels`) is learned
//! exactly — equivalent to the model and minimal — by KV and L# under the perfect oracle and
//! under the Wp-method with two extra states; and `enap bench active` rejects bad arguments.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use enap::automata::ops::{equivalent, minimize, Quotient};
use enap::automata::DetMachine;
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

fn learn_exactly<H>(target: &H, what: &str, oracle: OracleSpec)
where
    H: LearnedMachine + Quotient + Clone + 'static,
{
    let minimal = minimize(target).num_states();
    for algorithm in [Algorithm::Kv, Algorithm::LSharp] {
        let mut learner = algorithm.learner::<H>(target.inputs().clone(), &LearnerConfig::default());
        let mut eq = oracle.build::<H, H>(target, 1);
        let outcome = Experiment::new(algorithm.name(), oracle.describe())
            .run(&mut *learner, &mut *eq, MachineOracle::symbols(target), target.inputs())
            .unwrap_or_else(|e| panic!("{what} / {algorithm} / {oracle}: {e}"));
        assert!(equivalent(&outcome.hypothesis, target).unwrap(), "{what} / {algorithm} / {oracle}: not equivalent");
        assert_eq!(outcome.hypothesis.num_states(), minimal, "{what} / {algorithm} / {oracle}: not minimal");
    }
}

fn learn_suite(oracle: OracleSpec) {
    let all = deterministic_models();
    assert!(all.len() >= 40, "expected the benchmark suite, found {} deterministic models", all.len());
    for (name, model) in &all {
        match model {
            AnyModel::Dfa(m) => learn_exactly(m, name, oracle),
            AnyModel::Mealy(m) => learn_exactly(m, name, oracle),
            AnyModel::Moore(m) => learn_exactly(m, name, oracle),
            AnyModel::Pmm(_) => unreachable!(),
        }
    }
}

#[test]
fn benchmarks_are_learned_exactly_under_the_perfect_oracle() {
    learn_suite(OracleSpec::Perfect);
}

#[test]
fn benchmarks_are_learned_exactly_under_wp_with_two_extra_states() {
    learn_suite(OracleSpec::Wp(2));
}

fn enap(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_enap")).args(args).output().unwrap()
}

#[test]
fn bench_active_prints_one_row_per_model_and_algorithm() {
    let suite = support::benchmarks().join("tomitaGrammars");
    let csv = std::env::temp_dir().join(format!("enap-bench-active-{}.csv", std::process::id()));
    let out = enap(&[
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
    std::fs::remove_file(&csv).ok();
    assert!(rows.starts_with("model,type,target_states,minimal_states,algorithm,oracle,states,equivalent,"), "{rows}");
    assert_eq!(rows.lines().count(), 15);
    assert!(rows.lines().nth(1).unwrap().starts_with("tomita_1.dot,dfa,2,2,kv,perfect,2,true,"), "{rows}");
}

#[test]
fn bench_active_rejects_bad_arguments_with_exit_2() {
    let suite = support::benchmarks().join("tomitaGrammars");
    let suite = suite.to_str().unwrap();
    let out = enap(&["bench", "active", "--suite", suite, "--algorithms", "dfs"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown algorithm `dfs`"));
    let out = enap(&["bench", "active", "--suite", suite, "--oracle", "wp:two"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`two` is not a whole number"));
    let out = enap(&["bench", "active", "--suite", "/nonexistent/folder"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a folder"));
}
