//! `enap train enap` and `enap eval --policy enap:FILE` end to end: record → the whole ENAP
//! pipeline → closed-loop rollouts with the real success rate and structure; the same command
//! gives the same bytes; bad input exits 2 naming the file with nothing written.

mod support;

use support::{output_text, run_enap};

fn record(dir: &support::TempDir, task: &str, episodes: &str, name: &str) -> String {
    let out = dir.file(name);
    let o = run_enap(&["sim", "record", "--task", task, "--episodes", episodes, "--seed", "0", "--out", &out]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    out
}

#[test]
fn an_enap_policy_trains_deterministically_and_runs_in_closed_loop() {
    let dir = support::TempDir::new("enap_ok");
    let demos = record(&dir, "peg-insert", "40", "d.jsonl");
    let (a, b) = (dir.file("a.enap"), dir.file("b.enap"));
    let train = ["train", "enap", "--data", &demos, "--epochs", "20", "--seed", "1"];
    let o = run_enap(&[&train[..], &["--out", &a]].concat());
    let (_, err) = output_text(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("trained ENAP (3 symbols, 6 PMM states, residual 6148 parameters, paper inputs)"), "{err}");
    let o = run_enap(&[&train[..], &["--out", &b, "--json"]].concat());
    assert!(o.status.success(), "{:?}", output_text(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((summary["states"].as_u64(), summary["symbols"].as_u64()), (Some(6), Some(3)));
    // The residual lowers the held-out error well below the PMM's a_base alone.
    let (h, p) = (summary["held_out_loss"].as_f64().unwrap(), summary["held_out_loss_pmm"].as_f64().unwrap());
    assert!(h < 0.5 * p, "{summary}");
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "same command, same bytes");

    let enap_arg = format!("enap:{a}");
    let eval = ["eval", "--task", "peg-insert", "--episodes", "30", "--seed", "7", "--json"];
    let o = run_enap(&[&eval[..], &["--policy", &enap_arg]].concat());
    assert!(o.status.success(), "{:?}", output_text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // Measured: 24 of 30 (the PMM controller alone inserts no peg, see tests/sim_cli.rs).
    assert_eq!((v["episodes"].as_u64(), v["successes"].as_u64()), (Some(30), Some(24)), "{v}");
    let [lo, hi] = [v["interval"][0].as_f64().unwrap(), v["interval"][1].as_f64().unwrap()];
    assert!((lo - 0.626943).abs() < 1e-5 && (hi - 0.904949).abs() < 1e-5, "{v}");
    assert_eq!(
        v["structure"],
        serde_json::json!({"states": 6, "truth_states": 5, "skeleton_states": 2, "isomorphic": false,
            "quotient_isomorphic": false, "quotient_demonstrated": false})
    );
    // The file names its own kind: `--policy FILE` runs the same policy.
    let plain = run_enap(&[&eval[..], &["--policy", &a]].concat());
    let mut w: serde_json::Value = serde_json::from_slice(&plain.stdout).unwrap();
    w["policy"] = v["policy"].clone();
    assert_eq!(v, w);
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = support::TempDir::new("enap_bad");
    let demos = record(&dir, "peg-insert", "8", "d.jsonl");
    let good = dir.file("good.enap");
    let o = run_enap(&["train", "enap", "--data", &demos, "--epochs", "2", "--hidden", "8", "--out", &good]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let nan = dir.write("nan.enap", &support::with_nan_last_weight(&std::fs::read_to_string(&good).unwrap()));
    let no_actions = dir.write("noact.jsonl", "{\"id\": \"e\", \"steps\": [{\"features\": [1, 2], \"action\": []}]}\n");
    let symbols = dir.write("sym.jsonl", "{\"id\": \"e\", \"steps\": [{\"input\": \"c0\", \"action\": [1.0]}]}\n");
    let nan_features =
        dir.write("nanf.jsonl", "{\"id\": \"e\", \"steps\": [{\"features\": [NaN], \"action\": [1.0]}]}\n");
    let out = dir.file("never.enap");
    let enap_good = format!("enap:{good}");
    let enap_demos = format!("enap:{demos}");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["train", "enap", "--data", &no_actions, "--out", &out], "the dataset has no actions"),
        (vec!["train", "enap", "--data", &symbols, "--out", &out], "the dataset has no `features`"),
        (vec!["train", "enap", "--data", &nan_features, "--out", &out], "episode e, step 0"),
        (vec!["train", "enap", "--data", &demos, "--epochs", "0", "--out", &out], "at least 1"),
        (vec!["eval", "--task", "pick-place", "--policy", &enap_good, "--episodes", "1"], "task `pick-place` has 16-d"),
        (vec!["eval", "--task", "peg-insert", "--policy", &nan, "--episodes", "1"], "a weight is not a finite number"),
        (vec!["eval", "--task", "peg-insert", "--policy", &enap_demos, "--episodes", "1"], "not a policy file"),
    ];
    for (args, want) in cases {
        let o = run_enap(&args);
        let (_, err) = output_text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want) && !err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(!std::path::Path::new(&out).exists());
}

#[test]
fn em_co_training_reports_every_round_and_its_encoder_runs_in_the_policy() {
    let dir = support::TempDir::new("enap_em");
    let demos = record(&dir, "peg-insert", "12", "d.jsonl");
    let (a, b) = (dir.file("a.enap"), dir.file("b.enap"));
    let train = [
        "train",
        "enap",
        "--data",
        &demos,
        "--epochs",
        "3",
        "--hidden",
        "16",
        "--seed",
        "1",
        "--em-rounds",
        "2",
        "--em-epochs",
        "2",
        "--em-hidden",
        "8",
        "--em-stop-ari",
        "2",
    ];
    let o = run_enap(&[&train[..], &["--out", &a]].concat());
    let (_, err) = output_text(&o);
    assert!(o.status.success(), "{err}");
    let table: Vec<&str> = err.lines().filter(|l| !l.starts_with("trained ENAP")).collect();
    assert!(
        table[0].starts_with("EM round  symbols  noise  states  ARI(phases)")
            && table[0].ends_with("(task peg-insert)")
    );
    assert_eq!(table.len(), 5, "header, rounds 0, 1, 2, stop line: {err}");
    assert_eq!(table[4], "EM stopped: all rounds run");
    let o = run_enap(&[&train[..], &["--out", &b, "--json"]].concat());
    assert!(o.status.success(), "{:?}", output_text(&o));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "same command, same bytes");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rounds = v["em"]["rounds"].as_array().unwrap();
    assert_eq!(
        (rounds.len(), v["em"]["stopped"].as_str(), v["em"]["task"].as_str()),
        (3, Some("rounds"), Some("peg-insert"))
    );
    for (k, r) in rounds.iter().enumerate() {
        assert_eq!(r["round"].as_u64(), Some(k as u64));
        for f in ["symbols", "noise_steps", "states", "ari", "bc_loss", "held_out_bc_loss"] {
            assert!(r[f].is_number(), "round {k} field {f}: {r}");
        }
        assert!(r["structure"]["isomorphic"].is_boolean(), "{r}");
        assert_eq!(r["center_loss"].is_number(), k < 2, "{r}");
        assert_eq!(r["ari_previous"].is_number(), k > 0, "{r}");
    }
    assert_eq!((&rounds[2]["symbols"], &rounds[2]["states"]), (&v["symbols"], &v["states"]));

    // `enap eval --policy FILE` runs the policy with its encoder.
    let o = run_enap(&["eval", "--task", "peg-insert", "--episodes", "3", "--seed", "7", "--json", "--policy", &a]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["episodes"].as_u64(), Some(3));

    // A NaN in the encoder's weights: exit 2, naming the file and the place.
    let mut p: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&a).unwrap()).unwrap();
    let enc = support::with_nan_last_weight(&p["feature_encoder"].to_string());
    p["feature_encoder"] = serde_json::from_str(&enc).unwrap();
    let nan = dir.write("nan.enap", &p.to_string());
    let o = run_enap(&["eval", "--task", "peg-insert", "--episodes", "1", "--policy", &nan]);
    let (_, err) = output_text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("{nan}: at $.feature_encoder.weights.data: tensor `encoder."))
            && err.contains("a weight is not a finite number")
            && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn the_gaussian_nll_option_and_bench_enap_map_their_arguments() {
    let dir = support::TempDir::new("enap_nll");
    let demos = record(&dir, "peg-insert", "8", "d.jsonl");
    let out = dir.file("nll.enap");
    let o = run_enap(&[
        "train",
        "enap",
        "--data",
        &demos,
        "--epochs",
        "2",
        "--hidden",
        "8",
        "--loss",
        "gaussian-nll",
        "--json",
        "--out",
        &out,
    ]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["loss"], "gaussian-nll");
    let states = summary["states"].as_u64().unwrap();
    assert_eq!(summary["parameters"].as_u64(), Some((states + 9 + 4) * 8 + 8 + 8 * 4 + 4 + 4), "{summary}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["residual"]["loss"], "gaussian-nll");
    let o = run_enap(&["train", "enap", "--data", &demos, "--loss", "nll", "--out", &dir.file("never.enap")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(output_text(&o).1.contains("unknown residual loss `nll`"), "{:?}", output_text(&o));

    // `enap bench enap` refuses settings that cannot work before recording anything.
    for (args, want) in [
        (vec!["--variants", "no-state-head"], "it needs --encoder rnn:train"),
        (vec!["--variants", "enap,gmm"], "unknown variant `gmm`"),
        (vec!["--fractions", "0"], "a data fraction must be in (0, 1], got 0"),
    ] {
        let o = run_enap(&[&["bench", "enap", "--tasks", "peg-insert"][..], &args].concat());
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(output_text(&o).1.contains(want), "{args:?}: {:?}", output_text(&o));
    }
    // A journal that is not one is refused by file and line, before any work.
    let journal = dir.file("runs.jsonl");
    std::fs::write(&journal, "\nnot json\n").unwrap();
    let o = run_enap(&["bench", "enap", "--tasks", "peg-insert", "--journal", &journal]);
    assert_eq!(o.status.code(), Some(2));
    assert!(output_text(&o).1.contains("runs.jsonl:2: not a run of `enap bench enap`"), "{:?}", output_text(&o));
}
