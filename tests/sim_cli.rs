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

/// The whole loop on one task: record → learn a PMM from the features → roll the PMM controller
/// out (`--policy pmm:FILE`) → the structural metrics. The figures are the real ones, and the
/// honest result: a_base alone (mean actions per state and symbol, blind to where the hole is)
/// moves the gripper through approach, descend and search in every episode, but never inserts.
#[test]
fn pmm_policy_closed_loop_reports_success_structure_and_metrics() {
    let dir = support::TempDir::new("closed_loop");
    let (demos, pmm, sym) = (dir.file("d.jsonl"), dir.file("p.json"), dir.file("s.json"));
    let o = run_enap(&["sim", "record", "--task", "peg-insert", "--episodes", "30", "--seed", "1", "--out", &demos]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let o = run_enap(&["learn", "pmm", "--data", &demos, "--save-symbolizer", &sym, "--out", &pmm]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let pmm_arg = format!("pmm:{pmm}");
    let eval = ["eval", "--task", "peg-insert", "--policy", &pmm_arg, "--symbolizer", &sym, "--episodes", "20"];
    let o = run_enap(&[&eval[..], &["--seed", "2", "--json"]].concat());
    assert!(o.status.success(), "{:?}", output_text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((v["episodes"].as_u64(), v["successes"].as_u64()), (Some(20), Some(0)), "{v}");
    let hi = v["interval"][1].as_f64().unwrap();
    assert!(v["interval"][0] == 0.0 && (hi - 0.161125).abs() < 1e-5, "{v}");
    assert_eq!(v["mean_length"], 400.0, "every episode runs to the step limit");
    let reached: Vec<u64> = v["phases"].as_array().unwrap().iter().map(|p| p["episodes"].as_u64().unwrap()).collect();
    assert_eq!(reached, [20, 20, 20, 0]);
    assert_eq!(
        v["structure"],
        serde_json::json!({"states": 13, "truth_states": 5, "skeleton_states": 0, "isomorphic": false,
            "quotient_isomorphic": false, "quotient_demonstrated": false})
    );
    // Same command, same bytes; a PMM policy without its symbolizer is bad input.
    assert_eq!(run_enap(&[&eval[..], &["--seed", "2", "--json"]].concat()).stdout, o.stdout);
    let o = run_enap(&["eval", "--task", "peg-insert", "--policy", &pmm_arg, "--episodes", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(output_text(&o).1.contains("needs --symbolizer"), "{:?}", output_text(&o));

    let metrics = ["metrics", "--model", &pmm, "--data", &demos, "--symbolizer", &sym, "--json"];
    let o = run_enap(&metrics);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(m["SR"].is_null() && m["SRN"].is_null(), "no rollouts without --task: {m}");
    for (k, want) in [("APF", 0.100999), ("LVR", 11.0 / 71.0), ("ASD", 0.834483)] {
        assert!((m[k].as_f64().unwrap() - want).abs() < 1e-5, "{k}: {m}");
    }
    assert_eq!(m["states"], 13);
    let o = run_enap(&[&metrics[..], &["--task", "peg-insert", "--episodes", "5", "--seed", "2"]].concat());
    assert!(o.status.success(), "{:?}", output_text(&o));
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((m["SR"].as_f64(), m["SRN"].as_f64()), (Some(0.0), Some(0.0)), "{m}");
    assert_eq!(m["structure_rollouts"]["isomorphic"], false);

    // Safety properties over the task's phases, checked on the learned PMM: each state labelled
    // by its majority phase (every phase names at least one state), then `enap check` with the
    // task's spec. The learned PMM does not keep the phase order (its noise states mix them),
    // and each counterexample step names demonstration steps that really take that edge.
    let labelled = dir.file("phases.json");
    let o =
        run_enap(&[&metrics[..], &["--task", "peg-insert", "--episodes", "1", "--label-phases", &labelled]].concat());
    assert!(o.status.success(), "{:?}", output_text(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&labelled).unwrap()).unwrap();
    let props: Vec<String> = v["states"].as_array().unwrap().iter().map(|s| s["props"].to_string()).collect();
    assert_eq!(
        props,
        [
            "[]",
            "[]",
            "[]",
            "[]",
            "[]",
            "[\"phase_approach\",\"phase_descend\",\"phase_insert\"]",
            "[\"phase_approach\"]",
            "[\"phase_search\"]",
            "[\"phase_approach\"]",
            "[\"phase_approach\"]",
            "[\"phase_search\"]",
            "[\"phase_search\"]",
            "[\"phase_search\"]"
        ]
    );
    let spec = support::root().join("specs/peg_insert_learned.spec");
    let o = run_enap(&["check", &labelled, "--spec", spec.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(1), "{:?}", output_text(&o));
    let results: Vec<serde_json::Value> =
        String::from_utf8(o.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let verdicts: Vec<(&str, &str)> =
        results.iter().map(|r| (r["name"].as_str().unwrap(), r["result"].as_str().unwrap())).collect();
    assert_eq!(
        verdicts,
        [
            ("descend_before_insert", "violated"),
            ("insert_stays", "violated"),
            ("no_approach_after_descend", "violated")
        ]
    );
    // Counterexample → demonstrations: the learner's own symbolization of the recorded steps
    // (the same HDBSCAN fit as `learn pmm`) gives every evidence step the edge's input.
    let data = enap::io::dataset::Dataset::read(&demos).unwrap();
    let (symbolized, _) = enap::robot::symbolize_dataset(data, &enap::robot::SymbolizerConfig::default()).unwrap();
    let names = symbolized.inputs().symbols().to_vec();
    let symbols = symbolized.symbols().unwrap();
    let mut checked = 0;
    for step in results[1]["counterexample"]["steps"].as_array().unwrap() {
        let evidence = step["evidence"].as_array().unwrap();
        assert!(!evidence.is_empty(), "{step}");
        for e in evidence {
            let ep = e["episode"].as_u64().unwrap() as usize;
            assert_eq!(e["id"], symbolized.episode_ids()[ep].as_str());
            let row = symbolized.episode_range(ep).start + e["step"].as_u64().unwrap() as usize;
            assert_eq!(names[symbols[row].index()], step["input"].as_str().unwrap(), "{e}");
            checked += 1;
        }
    }
    assert_eq!(checked, 11 + 5 + 11, "{}", results[1]["counterexample"]);
}

/// A policy whose actions overflow (a BC file whose action scale is at the edge of f64) is
/// stopped at the first non-finite action, with the episode and step; exit 2.
#[test]
fn a_non_finite_action_stops_eval_naming_the_step() {
    let dir = support::TempDir::new("nan_action");
    let (demos, policy) = (dir.file("d.jsonl"), dir.file("bc.policy"));
    let o = run_enap(&["sim", "record", "--task", "grasp-retry", "--episodes", "4", "--seed", "3", "--out", &demos]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let o = run_enap(&["train", "bc", "--data", &demos, "--epochs", "1", "--hidden", "8", "--out", &policy]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&policy).unwrap()).unwrap();
    v["normalisation"]["action"]["mean"] = serde_json::json!([1e308, 1e308, 1e308, 1e308]);
    v["normalisation"]["action"]["std"] = serde_json::json!([1e308, 1e308, 1e308, 1e308]);
    let huge = dir.write("huge.policy", &v.to_string());
    let o = run_enap(&["eval", "--task", "grasp-retry", "--policy", &huge, "--episodes", "3", "--json"]);
    let (out, err) = output_text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(out.is_empty(), "{out}");
    assert_eq!(
        err.trim_end(),
        "error: episode 0, step 10: the policy's action was refused: action coordinate 0 is inf (actions must be finite)"
    );
}
