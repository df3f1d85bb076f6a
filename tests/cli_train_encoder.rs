//! `enap train encoder` and `enap learn pmm --encoder rnn:FILE|rnn:train` end to end: the same
//! command gives the same bytes, the learner reads the file, and bad input exits 2 naming the
//! file and the place with nothing written.

mod support;

use support::{output_text, run_enap};

/// Ten peg-insert demonstrations, symbolized once so that both commands see the same symbols.
fn symbolized(dir: &support::TempDir) -> String {
    let raw = dir.file("raw.jsonl");
    let o = run_enap(&["sim", "record", "--task", "peg-insert", "--episodes", "10", "--seed", "0", "--out", &raw]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let sym = dir.file("sym.jsonl");
    let o = run_enap(&["symbolize", "--data", &raw, "--out", &sym]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    sym
}

const SMALL: [&str; 6] = ["--epochs", "3", "--hidden", "8", "--symbol-dim", "4"];

#[test]
fn an_encoder_trains_deterministically_and_the_learner_reads_it() {
    let dir = support::TempDir::new("encoder_ok");
    let data = symbolized(&dir);
    let (a, b) = (dir.file("a.json"), dir.file("b.json"));
    let o = run_enap(&[&["train", "encoder", "--data", &data, "--out", &a], &SMALL[..]].concat());
    let (_, err) = output_text(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.starts_with("trained the history encoder (") && err.contains("3 epochs"), "{err}");
    let o = run_enap(&[&["train", "encoder", "--data", &data, "--out", &b, "--json"], &SMALL[..]].concat());
    assert!(o.status.success(), "{:?}", output_text(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (summary["hidden"].as_u64(), summary["action_dim"].as_u64(), summary["epochs"].as_u64()),
        (Some(8), Some(4), Some(3))
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "same command, same bytes");

    let stats = dir.file("s.json");
    let rnn = format!("rnn:{a}");
    let o = run_enap(&[
        "learn",
        "pmm",
        "--data",
        &data,
        "--encoder",
        &rnn,
        "--out",
        &dir.file("m.json"),
        "--stats",
        &stats,
    ]);
    assert!(o.status.success(), "{:?}", output_text(&o));
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["encoder"].as_str(), Some(rnn.as_str()));
    assert!(s["states"].as_u64().unwrap() >= 2, "{s}");
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = support::TempDir::new("encoder_bad");
    let data = symbolized(&dir);
    let good = dir.file("good.json");
    let o = run_enap(&[&["train", "encoder", "--data", &data, "--out", &good], &SMALL[..]].concat());
    assert!(o.status.success(), "{:?}", output_text(&o));
    let nan = dir.write("nan.json", &support::with_nan_last_weight(&std::fs::read_to_string(&good).unwrap()));
    let no_actions = dir.write(
        "noact.jsonl",
        "{\"id\": \"e\", \"steps\": [{\"input\": \"c0\", \"action\": []}, {\"input\": \"c0\", \"action\": []}]}\n",
    );
    let narrow = dir.write("narrow.jsonl", "{\"id\": \"e\", \"steps\": [{\"input\": \"c0\", \"action\": [1.0]}]}\n");
    let out = dir.file("never.json");
    let (rnn_good, rnn_nan, rnn_missing) =
        (format!("rnn:{good}"), format!("rnn:{nan}"), format!("rnn:{}", dir.file("missing.json")));
    let cases: Vec<(Vec<&str>, String)> = vec![
        (
            vec!["train", "encoder", "--data", &no_actions, "--out", &out],
            format!("{no_actions}: the dataset has no actions"),
        ),
        (vec!["train", "encoder", "--data", &data, "--epochs", "0", "--out", &out], "at least 1".into()),
        (
            vec!["learn", "pmm", "--data", &narrow, "--encoder", &rnn_good, "--out", &out],
            format!("{good}: at $.action_dim: the encoder reads 4-d actions, {narrow} has 1-d actions"),
        ),
        (
            vec!["learn", "pmm", "--data", &data, "--encoder", &rnn_nan, "--out", &out],
            format!("{nan}: at $.weights.data: tensor `state_head.weight`: a weight is not a finite number"),
        ),
        (
            vec!["learn", "pmm", "--data", &data, "--encoder", &rnn_missing, "--out", &out],
            "missing.json: cannot read".into(),
        ),
        (
            vec!["learn", "pmm", "--data", &no_actions, "--encoder", "rnn:train", "--out", &out],
            "the dataset has no actions".into(),
        ),
    ];
    for (args, want) in cases {
        let o = run_enap(&args);
        let (_, err) = output_text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&want) && !err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(!std::path::Path::new(&out).exists());
}
