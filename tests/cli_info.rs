//! `enap info` and `enap convert` end to end: snapshots of the report on several models, the
//! true state count of every benchmark model, and conversions that round trip.

mod support;

use std::collections::BTreeSet;

#[test]
fn info_snapshots() {
    for (name, file) in [
        ("info_angluin_mealy", "Angluin_Mealy.dot"),
        ("info_tcp_bsd", "TCP/tcp_server_bsd_trans.dot"),
        ("info_tomita_3", "tomitaGrammars/tomita_3.dot"),
        ("info_coffee_moore", "coffee_moore.dot"),
        ("info_faulty_car_alarm", "MDPs/faulty_car_alarm.dot"),
        ("info_jsse", "TLS/JSSE_1.8.0_25_server_regular.dot"),
    ] {
        let (code, out, err) = support::run_enap_in(support::benchmarks(), &["info", file]);
        assert_eq!(code, 0, "{file}: {err}");
        support::snapshot_settings().bind(|| insta::assert_snapshot!(name, out));
    }
    let (code, out, err) =
        support::run_enap_in(support::benchmarks(), &["info", "MQTT/ActiveMQ__two_client_will_retain.dot", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    support::snapshot_settings().bind(|| insta::assert_json_snapshot!("info_activemq_json", v));
}

/// The state names of a benchmark file, counted independently of the DOT reader: every
/// identifier at either end of an `->` and every declared node, minus the start marker.
fn states_by_text(src: &str) -> usize {
    let mut names = BTreeSet::new();
    let clean = |s: &str| s.trim().trim_matches('"').to_string();
    for line in src.lines() {
        let line = line.split('[').next().unwrap_or("").trim().trim_end_matches(';');
        if line.is_empty() || line.starts_with("digraph") || line == "}" {
            continue;
        }
        for part in line.split("->") {
            let n = clean(part);
            if !n.is_empty() && !n.starts_with("__start") {
                names.insert(n);
            }
        }
    }
    names.len()
}

#[test]
fn info_reports_the_true_state_count_of_every_loadable_benchmark() {
    let mut checked = 0;
    let mut stack = vec![support::benchmarks()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.extension().is_none_or(|x| x != "dot") {
                continue;
            }
            let (code, out, _) = support::run_enap_in(support::benchmarks(), &["info", "--json", p.to_str().unwrap()]);
            if code != 0 {
                continue; // the failures are covered by io_dot's expectations
            }
            let v: serde_json::Value = serde_json::from_str(&out).unwrap();
            let expected = states_by_text(&std::fs::read_to_string(&p).unwrap());
            assert_eq!(v["states"].as_u64().unwrap() as usize, expected, "{}", p.display());
            checked += 1;
        }
    }
    assert_eq!(checked, 51);
}

#[test]
fn known_counts_and_minimal_forms() {
    for (file, states, minimal) in [
        ("TCP/tcp_server_bsd_trans.dot", 55, true),
        ("MQTT/ActiveMQ__two_client_will_retain.dot", 18, true),
        ("mooreModel.dot", 9, true),
    ] {
        let (_, out, err) = support::run_enap_in(support::benchmarks(), &["info", "--json", file]);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|_| panic!("{file}: {err}"));
        assert_eq!(v["states"], states, "{file}");
        assert_eq!(v["minimal"], minimal, "{file}");
    }
}

#[test]
fn convert_writes_stdout_or_file_and_round_trips() {
    let dir = support::TempDir::new("cli-convert");
    let json = dir.join("angluin.json");
    let (code, _, err) = support::run_enap_in(
        support::benchmarks(),
        &["convert", "Angluin_Mealy.dot", "--to", "json", "-o", json.to_str().unwrap()],
    );
    assert_eq!(code, 0, "{err}");
    let (code, dot_from_json, err) =
        support::run_enap_in(support::benchmarks(), &["convert", json.to_str().unwrap(), "--to", "dot"]);
    assert_eq!(code, 0, "{err}");
    let (_, dot_direct, _) =
        support::run_enap_in(support::benchmarks(), &["convert", "Angluin_Mealy.dot", "--to", "dot"]);
    assert_eq!(dot_from_json, dot_direct);
    assert!(dot_direct.starts_with("digraph g {\n") && dot_direct.ends_with("}\n"));
    let (code, prism, err) =
        support::run_enap_in(support::benchmarks(), &["convert", "MDPs/faulty_car_alarm.dot", "--to", "prism"]);
    assert_eq!(code, 0, "{err}");
    support::snapshot_settings().bind(|| insta::assert_snapshot!("prism_faulty_car_alarm", prism));
}

#[test]
fn help_shows_examples() {
    for cmd in ["info", "convert"] {
        let (code, out, _) = support::run_enap_in(support::benchmarks(), &[cmd, "--help"]);
        assert_eq!(code, 0);
        assert!(out.contains("Examples:\n  enap "), "{cmd} --help: {out}");
    }
}

#[test]
fn type_override_and_normalisation_flags() {
    let (code, out, err) =
        support::run_enap_in(support::benchmarks(), &["info", "--json", "--type", "dfa", "arithmetics.dot"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!((v["type"].as_str(), v["states"].as_u64(), v["inputs"].as_u64()), (Some("dfa"), Some(2), Some(4)));
    let (code, _, err) = support::run_enap_in(support::benchmarks(), &["info", "Bluetooth/CYW43455_stochastic.dot"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("CYW43455_stochastic.dot:91: the probabilities of state 0 on input `length_req` sum to 2"),
        "{err}"
    );
    let (code, out, err) = support::run_enap_in(
        support::benchmarks(),
        &["info", "--json", "--normalize", "Bluetooth/CYW43455_stochastic.dot"],
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["states"], 89);
    let (code, _, err) = support::run_enap_in(support::benchmarks(), &["info", "--type", "nfa", "Angluin_Mealy.dot"]);
    assert_eq!(code, 2, "clap rejects an unknown type");
    assert!(err.contains("unknown model type `nfa`"), "{err}");
}
