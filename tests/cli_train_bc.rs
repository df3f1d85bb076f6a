//! `enap train bc` end to end: a policy file is written and loads back, the same command gives
//! the same bytes, and bad input exits 2 naming the file with nothing written.

mod support;

/// Eight episodes of six steps whose action is a fixed linear map of two features.
fn demos() -> String {
    let mut text = String::new();
    for e in 0..8 {
        let steps: Vec<String> = (0..6)
            .map(|t| {
                let (x, y) = ((e as f64 * 0.3 + t as f64 * 0.1).sin(), (t as f64 * 0.7 - e as f64).cos());
                format!(r#"{{"features": [{x}, {y}], "action": [{}, {}]}}"#, x - y, 0.5 * x)
            })
            .collect();
        text.push_str(&format!("{{\"id\": \"ep{e}\", \"steps\": [{}]}}\n", steps.join(", ")));
    }
    text
}

#[test]
fn trains_writes_a_policy_and_repeats_it_byte_for_byte() {
    let tmp = support::TempDir::new("train_ok");
    let dir = tmp.path().to_path_buf();
    std::fs::write(dir.join("demos.jsonl"), demos()).unwrap();
    for arch in ["mlp", "gru"] {
        let args =
            ["train", "bc", "--data", "demos.jsonl", "--arch", arch, "--epochs", "3", "--hidden", "8", "--seed", "4"];
        let (code, _, err) = support::run_enap_in(&dir, &[&args[..], &["--out", "a.policy"]].concat());
        assert_eq!(code, 0, "{err}");
        assert!(err.contains(&format!("trained BC-{arch}")), "{err}");
        let (code, out, err) = support::run_enap_in(&dir, &[&args[..], &["--out", "b.policy", "--json"]].concat());
        assert_eq!(code, 0, "{err}");
        let summary: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(summary["kind"], arch);
        assert_eq!(summary["observation_dim"], 2);
        assert_eq!((summary["train_episodes"].as_u64(), summary["held_out_episodes"].as_u64()), (Some(7), Some(1)));
        let a = std::fs::read(dir.join("a.policy")).unwrap();
        assert_eq!(a, std::fs::read(dir.join("b.policy")).unwrap());
        let policy = enap::robot::bc::BcPolicy::load(dir.join("a.policy")).unwrap();
        assert_eq!((policy.kind().name(), policy.observation_dim(), policy.action_dim()), (arch, 2, 2));
    }
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let tmp = support::TempDir::new("train_bad");
    let dir = tmp.path().to_path_buf();
    std::fs::write(dir.join("symbols.jsonl"), "{\"id\": \"e\", \"steps\": [{\"input\": \"c0\", \"action\": [1.0]}]}\n")
        .unwrap();
    std::fs::write(dir.join("nan.jsonl"), "{\"id\": \"e\", \"steps\": [{\"features\": [NaN], \"action\": [1.0]}]}\n")
        .unwrap();
    std::fs::write(dir.join("demos.jsonl"), demos()).unwrap();
    let cases: [(&[&str], &str); 4] = [
        (&["--data", "symbols.jsonl"], "symbols.jsonl: the dataset has no `features`"),
        (&["--data", "nan.jsonl"], "nan.jsonl:1: episode e, step 0: `features[0]` is NaN: expected a finite number"),
        (&["--data", "missing.jsonl"], "missing.jsonl"),
        (&["--data", "demos.jsonl", "--epochs", "0"], "the number of epochs must be at least 1"),
    ];
    for (args, want) in cases {
        let (code, _, err) = support::run_enap_in(&dir, &[&["train", "bc", "--out", "out.policy"], args].concat());
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!dir.join("out.policy").exists(), "{args:?} left a file");
    }
    let (code, _, err) =
        support::run_enap_in(&dir, &["train", "bc", "--data", "demos.jsonl", "--arch", "lstm", "--out", "o"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("unknown architecture `lstm`: expected mlp or gru"), "{err}");
}

/// A BC policy trained on recorded expert demonstrations runs in closed loop through
/// `enap eval --policy FILE`; a policy for another task's observation width is refused.
#[test]
fn eval_runs_a_trained_bc_policy_and_refuses_a_width_mismatch() {
    let tmp = support::TempDir::new("train_eval");
    let dir = tmp.path().to_path_buf();
    let (code, _, err) = support::run_enap_in(
        &dir,
        &["sim", "record", "--task", "grasp-retry", "--episodes", "6", "--seed", "3", "--out", "d.jsonl"],
    );
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = support::run_enap_in(
        &dir,
        &["train", "bc", "--data", "d.jsonl", "--epochs", "2", "--hidden", "16", "--seed", "1", "--out", "bc.policy"],
    );
    assert_eq!(code, 0, "{err}");
    let args = ["eval", "--task", "grasp-retry", "--policy", "bc.policy", "--episodes", "3", "--seed", "5", "--json"];
    let (code, out, err) = support::run_enap_in(&dir, &args);
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(report["episodes"], 3);
    assert_eq!(report["policy"], "bc.policy");
    let successes = report["successes"].as_u64().unwrap();
    assert!(successes <= 3);
    // Same command, same seed: the same report, byte for byte.
    assert_eq!(support::run_enap_in(&dir, &args).1, out);
    let (code, _, err) = support::run_enap_in(
        &dir,
        &["eval", "--task", "peg-insert", "--policy", "bc.policy", "--episodes", "1", "--seed", "5"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("maps 11-d observations") && err.contains("task `peg-insert` has 9-d observations"), "{err}");
}
