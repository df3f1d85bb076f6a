//! `enap sim`, `enap eval` and `enap metrics` from the command line: the JSON contract, same
//! command and seed = same bytes, bad input = exit 2 with nothing written.

mod support;

use support::{output_text, run_enap};

#[test]
fn sim_list_json_names_every_task_with_its_sizes() {
    let o = run_enap(&["sim", "list", "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = v.as_array().unwrap().iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["pick-place", "grasp-retry", "drawer-sequence", "peg-insert"]);
    assert_eq!(v[0]["observation_dim"], 16);
    assert_eq!(v[0]["action_dim"], 4);
    assert_eq!(v[3]["phases"], serde_json::json!(["approach", "descend", "search", "insert"]));
}

#[test]
fn recording_is_deterministic_and_carries_the_phases() {
    let dir = support::TempDir::new("t");
    let a = dir.file("a.jsonl");
    let b = dir.file("b.jsonl");
    for f in [&a, &b] {
        let o = run_enap(&["sim", "record", "--task", "grasp-retry", "--episodes", "6", "--seed", "4", "--out", f]);
        assert!(o.status.success(), "{:?}", output_text(&o));
    }
    let (ta, tb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ta, tb);
    let data = enap::io::dataset::Dataset::read(&a).unwrap();
    assert_eq!(data.num_episodes(), 6);
    assert_eq!(data.features().unwrap().dim, 11);
    assert_eq!(data.phases().unwrap().0.symbols()[0], "reach");
    let npz = dir.file("a.npz");
    let o = run_enap(&["sim", "record", "--task", "grasp-retry", "--episodes", "6", "--seed", "4", "--out", &npz]);
    assert!(o.status.success());
    let back = enap::io::dataset::Dataset::read(&npz).unwrap();
    assert_eq!(back.features(), data.features());
    assert_eq!(back.phases().unwrap().1, data.phases().unwrap().1);
}

#[test]
fn eval_json_reports_the_contract_keys() {
    let o =
        run_enap(&["eval", "--task", "pick-place", "--policy", "expert", "--episodes", "30", "--seed", "2", "--json"]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in ["task", "policy", "episodes", "successes", "success_rate", "interval", "mean_length", "phases", "branch"]
    {
        assert!(v.get(k).is_some(), "missing {k}: {v}");
    }
    assert_eq!(v["episodes"], 30);
    assert_eq!(v["policy"], "expert");
    let ok = v["successes"].as_u64().unwrap();
    assert!(ok >= 29, "{v}");
    let again =
        run_enap(&["eval", "--task", "pick-place", "--policy", "expert", "--episodes", "30", "--seed", "2", "--json"]);
    assert_eq!(o.stdout, again.stdout);
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = support::TempDir::new("t");
    let out = dir.file("never.jsonl");
    let cases: Vec<Vec<&str>> = vec![
        vec!["sim", "record", "--task", "stack", "--episodes", "3", "--out", &out],
        vec!["sim", "record", "--task", "peg-insert", "--episodes", "0", "--out", &out],
        vec!["eval", "--task", "nope", "--policy", "expert"],
        vec!["eval", "--task", "peg-insert", "--policy", "expert", "--episodes", "0"],
        vec!["eval", "--task", "peg-insert", "--policy", "examples/models/frozenlake.json"],
        vec!["eval", "--task", "peg-insert", "--policy", "pmm:examples/models/frozenlake.json"],
        vec!["eval", "--task", "peg-insert", "--policy", "Cargo.toml"],
    ];
    for args in cases {
        let o = run_enap(&args);
        let (_, err) = output_text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.is_empty() && !err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(!std::path::Path::new(&out).exists());
}
