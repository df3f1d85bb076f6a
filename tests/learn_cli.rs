//! `enap learn active` end to end: statistics, output files, errors (exit 2), determinism.

mod support;

use std::process::{Command, Output};

use enap::automata::{ops, DetMachine};
use enap::io::{load_model, AnyModel};

fn enap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_enap")).args(args).output().expect("enap runs")
}

fn target(name: &str) -> String {
    support::benchmarks().join(name).display().to_string()
}

#[test]
fn stats_json_has_every_field_with_the_right_values() {
    let dir = support::TempDir::new("learn-cli");
    let stats = dir.join("stats.json");
    let out = enap(&[
        "learn",
        "active",
        "--target",
        &target("Angluin_Mealy.dot"),
        "--type",
        "mealy",
        "--algorithm",
        "lstar",
        "--oracle",
        "perfect",
        "--stats",
        stats.to_str().unwrap(),
        "--out",
        dir.join("m.dot").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        [
            "algorithm",
            "oracle",
            "states",
            "learning_rounds",
            "membership_queries",
            "membership_symbols",
            "cache_hits",
            "equivalence_queries",
            "eq_oracle_queries",
            "eq_oracle_symbols",
            "learning_seconds",
            "total_seconds",
            "equivalent_to_target"
        ]
    );
    assert_eq!(v["algorithm"], "lstar");
    assert_eq!(v["oracle"], "perfect");
    assert_eq!(v["states"], 4);
    assert_eq!(v["equivalent_to_target"], true);
    assert_eq!(v["eq_oracle_queries"], 0, "the perfect oracle asks no test queries");
    assert_eq!(v["learning_rounds"], v["equivalence_queries"]);
    let mq = v["membership_queries"].as_u64().unwrap();
    assert!(mq > 0 && v["membership_symbols"].as_u64().unwrap() >= mq);
    assert!(v["total_seconds"].as_f64().unwrap() >= v["learning_seconds"].as_f64().unwrap());
}

#[test]
fn the_learned_model_is_written_as_dot_or_json_and_equals_the_target() {
    let dir = support::TempDir::new("learn-cli");
    for (file, kind) in [
        ("TLS/OpenSSL_1.0.2_server_regular.dot", "mealy"),
        ("car_alarm.dot", "moore"),
        ("tomitaGrammars/tomita_4.dot", "dfa"),
    ] {
        for ext in ["dot", "json"] {
            let out_path = dir.join(&format!("learned-{kind}.{ext}"));
            let out = enap(&[
                "learn",
                "active",
                "--target",
                &target(file),
                "--type",
                kind,
                "--algorithm",
                "lstar",
                "--oracle",
                "wp:2",
                "--out",
                out_path.to_str().unwrap(),
            ]);
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            let learned = load_model(&out_path).unwrap();
            let original = load_model(&support::benchmarks().join(file)).unwrap();
            match (&learned, &original) {
                (AnyModel::Mealy(a), AnyModel::Mealy(b)) => {
                    assert!(ops::equivalent(a, b).unwrap());
                    assert_eq!(a.num_states(), ops::minimize(b).num_states());
                }
                (AnyModel::Moore(a), AnyModel::Moore(b)) => assert!(ops::equivalent(a, b).unwrap()),
                (AnyModel::Dfa(a), AnyModel::Dfa(b)) => assert!(ops::equivalent(a, b).unwrap()),
                _ => panic!("{file}: learned a {} from a {}", learned.kind(), original.kind()),
            }
        }
    }
}

#[test]
fn same_seed_same_bytes() {
    let dir = support::TempDir::new("learn-cli");
    let run = |tag: &str| {
        let (o, s) = (dir.join(&format!("det-{tag}.dot")), dir.join(&format!("det-{tag}.json")));
        let out = enap(&[
            "learn",
            "active",
            "--target",
            &target("MQTT/mosquitto__two_client_will_retain.dot"),
            "--type",
            "mealy",
            "--algorithm",
            "lstar",
            "--seed",
            "5",
            "--out",
            o.to_str().unwrap(),
            "--stats",
            s.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let mut stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&s).unwrap()).unwrap();
        stats["learning_seconds"] = 0.into();
        stats["total_seconds"] = 0.into();
        (std::fs::read(&o).unwrap(), stats)
    };
    let (a, b) = (run("a"), run("b"));
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.1["equivalent_to_target"], true);
    assert!(a.1["oracle"].as_str().unwrap().starts_with("default"));
}

#[test]
fn show_table_prints_each_round() {
    let out = enap(&[
        "learn",
        "active",
        "--target",
        &target("tomitaGrammars/tomita_2.dot"),
        "--type",
        "dfa",
        "--algorithm",
        "lstar",
        "--oracle",
        "perfect",
        "--show-table",
        "--cex",
        "angluin",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("round 1:\nT1 | ε\n"), "{text}");
    assert!(text.contains("learned a DFA with 4 states"), "{text}");
    assert!(text.contains("digraph"), "the model is printed as DOT without --out");
}

#[test]
fn bad_input_exits_with_code_2_and_says_what_was_expected() {
    let coffee = target("coffee_mealy.dot");
    let cases: [(&[&str], &str); 6] = [
        (&["--type", "mealy", "--algorithm", "lstar", "--oracle", "wp:two"], "`two` is not a whole number"),
        (&["--type", "mealy", "--algorithm", "lstar", "--oracle", "magic:3"], "unknown oracle `magic:3`"),
        (&["--type", "nfa", "--algorithm", "lstar"], "unknown --type `nfa`: expected dfa, mealy or moore"),
        (&["--type", "moore", "--algorithm", "lstar"], "the model is a mealy machine, but --type moore was given"),
        (&["--type", "mealy", "--algorithm", "dfs"], "unknown algorithm `dfs`"),
        (&["--type", "mealy", "--algorithm", "lstar", "--cex", "guess"], "unknown counterexample processing `guess`"),
    ];
    for (extra, message) in cases {
        let mut args = vec!["learn", "active", "--target", coffee.as_str()];
        args.extend_from_slice(extra);
        let out = enap(&args);
        assert_eq!(out.status.code(), Some(2), "{extra:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{extra:?}: {err}");
    }
    let out = enap(&["learn", "active", "--target", "/nonexistent/m.dot", "--type", "dfa", "--algorithm", "lstar"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/m.dot"));
}

#[test]
fn a_model_the_oracle_got_wrong_exits_1_and_is_still_written() {
    let dir = support::TempDir::new("learn-cli");
    // wp:0 tests only the hypothesis' own transitions: the one-state first hypothesis passes.
    let out_path = dir.join("wrong.dot");
    let out = enap(&[
        "learn",
        "active",
        "--target",
        &target("TCP/TCP_Linux_Client.dot"),
        "--type",
        "mealy",
        "--algorithm",
        "lstar",
        "--oracle",
        "wp:0",
        "--out",
        out_path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("with 1 state in 1 rounds") && text.contains("equivalent to the target: no"), "{text}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("missed a difference"));
    assert!(std::fs::read_to_string(&out_path).unwrap().contains("digraph"));
}
