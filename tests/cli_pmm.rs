//! `enap learn pmm`, `enap run pmm` and `enap bench pmm-scale` end to end.

mod support;

use std::process::{Command, Output};

fn enap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_enap")).args(args).output().expect("enap runs")
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn frozenlake() -> String {
    support::root().join("examples/data/frozenlake.jsonl").display().to_string()
}

fn tmp(name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("enap-cli-pmm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name).display().to_string()
}

#[test]
fn learn_pmm_writes_the_design_schema_and_stats() {
    let (out, stats) = (tmp("fl.json"), tmp("stats.json"));
    let o = enap(&[
        "learn",
        "pmm",
        "--data",
        &frozenlake(),
        "--encoder",
        "random-rnn",
        "--action-check",
        "mean",
        "--out",
        &out,
        "--stats",
        &stats,
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["format"], "enap.pmm");
    assert_eq!(v["version"], 1);
    assert_eq!(v["initial"], 0);
    assert_eq!(v["outputs"], serde_json::json!([]));
    assert_eq!(v["states"].as_array().unwrap().len(), 10);
    let t = &v["transitions"][3];
    assert_eq!(t["from"], 3);
    assert_eq!(t["input"], "c9");
    assert_eq!(t["output"], serde_json::Value::Null);
    assert_eq!(t["prob"], 0.5);
    assert_eq!(t["count"], 1);
    assert_eq!(t["action_mean"], serde_json::json!([0.0, 1.0, 0.0, 0.0]));
    assert_eq!(t["nis"], serde_json::json!(["c13"]));
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["rounds"], 2);
    assert_eq!(s["states"], 10);
    assert_eq!(s["eq_passed"], true);
    assert_eq!(s["tau_sim"], 0.6);
}

#[test]
fn learn_pmm_is_byte_identical_and_writes_dot() {
    let a = enap(&["learn", "pmm", "--data", &frozenlake(), "--encoder", "random-rnn", "--seed", "3"]);
    let b = enap(&["learn", "pmm", "--data", &frozenlake(), "--encoder", "random-rnn", "--seed", "3"]);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
    let dot = tmp("fl.dot");
    assert!(enap(&["learn", "pmm", "--data", &frozenlake(), "--out", &dot]).status.success());
    let d = std::fs::read_to_string(&dot).unwrap();
    assert!(d.contains(r#"q3 -> q4 [label="c9 / [0, 1, 0, 0] / 0.5 / {c13}"];"#), "{d}");
}

#[test]
fn learn_pmm_bad_input_exits_2_naming_the_place() {
    let bad = support::root().join("tests/data/datasets/ragged.jsonl").display().to_string();
    let o = enap(&["learn", "pmm", "--data", &bad]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("episode ep1, step 2"), "{:?}", text(&o));
    let o = enap(&["learn", "pmm", "--data", &frozenlake(), "--encoder", "embeddings"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("needs an `embedding`"), "{:?}", text(&o));
    let o = enap(&["learn", "pmm", "--data", &frozenlake(), "--encoder", "lstm"]);
    assert_eq!(o.status.code(), Some(2));
    let o = enap(&["learn", "pmm", "--data", &frozenlake(), "--tau-sim", "3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("tau_sim"), "{:?}", text(&o));
}

#[test]
fn run_pmm_prints_the_controller_trace() {
    let out = tmp("run.json");
    assert!(enap(&["learn", "pmm", "--data", &frozenlake(), "--out", &out]).status.success());
    let o = enap(&["run", "pmm", &out, "--inputs", "c0,c4,c8,c9,c10,c14,c15", "--json"]);
    assert!(o.status.success(), "{:?}", text(&o));
    let lines: Vec<serde_json::Value> = text(&o).0.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let states: Vec<&str> = lines.iter().map(|l| l["next"].as_str().unwrap()).collect();
    assert_eq!(states, ["q1", "q2", "q3", "q5", "q7", "q8", "q9"], "c10 after c9 selects the upper branch");
    assert_eq!(lines[3]["a_base"], serde_json::json!([0.0, 0.5, 0.5, 0.0]));
    assert_eq!(lines[4]["a_base"], serde_json::json!([0.0, 1.0, 0.0, 0.0]));
    // An unseen (state, input) re-localises.
    let o = enap(&["run", "pmm", &out, "--inputs", "c0,c14"]);
    assert!(o.status.success());
    assert!(text(&o).0.contains("fallback"), "{:?}", text(&o));
    // Unknown symbol: exit 2.
    let o = enap(&["run", "pmm", &out, "--inputs", "c0,c99"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("`c99` is not an input"), "{:?}", text(&o));
}

#[test]
fn bench_pmm_scale_runs_small_sizes() {
    let o = enap(&["bench", "pmm-scale", "--steps", "2000,4000", "--dim", "16", "--naive-max", "4000", "--json"]);
    assert!(o.status.success(), "{:?}", text(&o));
    let rows: Vec<serde_json::Value> = text(&o).0.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1]["steps"], 4000);
    // 12 hidden phases (plus the empty history) are recovered from clean embeddings.
    assert_eq!(rows[1]["states"], 13);
    assert_eq!(rows[1]["eq_passed"], true);
}
