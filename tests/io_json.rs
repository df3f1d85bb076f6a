//! JSON round trips for every model type, the PMM schema of the book's formats chapter, and JSON-path errors.

mod support;

use std::path::Path;

use enap::automata::{Alphabet, EdgeStats, Pmm, PmmBranch, PmmState, Provenance, StateId, SymbolIdx};
use enap::io::json::{read_json, to_json_string};
use enap::io::{load_model, AnyModel, Location};

fn json_roundtrip(m: &AnyModel, what: &str) {
    let text = to_json_string(m);
    let back = read_json(&text, Path::new(what)).unwrap_or_else(|e| panic!("{what}: {e}"));
    if &back != m {
        let again = to_json_string(&back);
        let diff = text.lines().zip(again.lines()).find(|(a, b)| a != b);
        panic!("{what}: JSON round trip changed the model (first differing line: {diff:?})");
    }
    assert_eq!(to_json_string(&back), text, "{what}: JSON re-write differs");
}

#[test]
fn benchmark_models_round_trip_through_json() {
    let mut kinds = std::collections::BTreeSet::new();
    for name in [
        "Angluin_Mealy.dot",
        "Angluin_Moore.dot",
        "tomitaGrammars/tomita_3.dot",
        "coffee_moore.dot",
        "car_alarm.dot",
        "TLS/JSSE_1.8.0_25_server_regular.dot",
        "TCP/tcp_server_bsd_trans.dot",
        "MDPs/faulty_car_alarm.dot",
        "MDPs/shared_coin.dot",
        "Bluetooth/CC2640R2-no-feature-req_stochastic.dot",
    ] {
        let m = load_model(&support::benchmarks().join(name)).unwrap();
        kinds.insert(m.kind().name());
        json_roundtrip(&m, name);
    }
    assert_eq!(kinds.into_iter().collect::<Vec<_>>(), vec!["dfa", "mealy", "moore", "pmm"]);
}

/// A two-state learned PMM with action statistics, NIS and provenance.
fn learned_pmm() -> Pmm {
    let stats = |count, mean: Vec<f64>, nis: Vec<u32>, prov: Vec<(u32, u32)>| EdgeStats {
        count,
        action_var: vec![0.25; mean.len()],
        action_mean: mean,
        nis: nis.into_iter().map(SymbolIdx).collect(),
        provenance: prov.into_iter().map(|(episode, step)| Provenance { episode, step }).collect(),
    };
    let dist = vec![
        vec![
            PmmBranch {
                output: None,
                to: StateId(1),
                prob: 0.75,
                stats: Some(Box::new(stats(3, vec![0.0, 1.0], vec![1], vec![(0, 0), (1, 0), (2, 0)]))),
            },
            PmmBranch {
                output: None,
                to: StateId(0),
                prob: 0.25,
                stats: Some(Box::new(stats(1, vec![1.0, 0.0], vec![0], vec![(3, 0)]))),
            },
        ],
        vec![],
        vec![],
        vec![PmmBranch {
            output: None,
            to: StateId(1),
            prob: 1.0,
            stats: Some(Box::new(stats(4, vec![0.5, 0.5], vec![], vec![(0, 1)]))),
        }],
    ];
    let states = vec![
        PmmState { label: "q0".into(), props: vec!["start".into()] },
        PmmState { label: "q1".into(), props: vec![] },
    ];
    Pmm::from_parts(Alphabet::new(["c0".to_string(), "c4".to_string()]), Alphabet::default(), StateId(0), states, dist)
        .unwrap()
}

#[test]
fn learned_pmm_round_trips_with_statistics() {
    json_roundtrip(&AnyModel::Pmm(learned_pmm()), "learned");
}

#[test]
fn pmm_json_has_the_design_schema() {
    let text = to_json_string(&AnyModel::Pmm(learned_pmm()));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys, ["format", "version", "initial", "inputs", "outputs", "states", "transitions"]);
    assert_eq!(v["format"], "enap.pmm");
    assert_eq!(v["version"], 1);
    assert_eq!(v["states"][0], serde_json::json!({"id": 0, "label": "q0", "props": ["start"]}));
    assert_eq!(
        v["transitions"][0],
        serde_json::json!({"from": 0, "input": "c0", "output": null, "to": 1, "prob": 0.75, "count": 3,
            "action_mean": [0.0, 1.0], "action_var": [0.25, 0.25], "nis": ["c4"],
            "provenance": [[0, 0], [1, 0], [2, 0]]})
    );
}

#[test]
fn pmm_episode_ids_round_trip_and_must_cover_the_provenance() {
    let ids: Vec<String> = ["tau1", "tau2", "tau3", "tau4"].map(String::from).to_vec();
    let m = learned_pmm().with_episode_ids(ids.clone());
    json_roundtrip(&AnyModel::Pmm(m.clone()), "learned with ids");
    let text = to_json_string(&AnyModel::Pmm(m.clone()));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["episodes"], serde_json::json!(ids), "after the schema's fields");
    assert_eq!((m.episode_name(3), learned_pmm().episode_name(3)), ("tau4".to_string(), "ep3".to_string()));
    // Provenance names episode 3, so three ids are too few.
    let short = text.replace("\"tau4\"", "").replace("\"tau3\",", "\"tau3\"");
    let (loc, msg) = json_err(&short);
    assert_eq!(loc, Location::JsonPath("$.transitions[1].provenance[0]".into()), "{msg}");
    assert!(msg.contains("episode 3 is past the 3 ids of `episodes`"), "{msg}");
}

fn json_err(text: &str) -> (Location, String) {
    let e = read_json(text, Path::new("bad.json")).unwrap_err();
    (e.location().clone(), e.to_string())
}

#[test]
fn errors_name_the_json_path() {
    let ok = r#"{"format": "enap.pmm", "version": 1, "initial": 0, "inputs": ["a"], "outputs": ["x"],
        "states": [{"id": 0, "label": "q0", "props": []}, {"id": 1, "label": "q1", "props": []}],
        "transitions": [{"from": 0, "input": "a", "output": "x", "to": 1, "prob": 0.5},
                        {"from": 0, "input": "a", "output": "x", "to": 0, "prob": 0.5}]}"#;
    assert!(read_json(ok, Path::new("ok.json")).is_ok());
    let cases = [
        (ok.replace("\"prob\": 0.5}]", "\"prob\": 0.25}]"), "$.transitions[0].prob", "sum to 0.75"),
        (ok.replace("\"prob\": 0.5}]", "\"prob\": -1}]"), "$.transitions[1].prob", "not in (0, 1]"),
        (ok.replace("\"to\": 1,", "\"to\": 7,"), "$.transitions[0].to", "unknown state id 7"),
        (
            ok.replace(
                "\"input\": \"a\", \"output\": \"x\", \"to\": 0",
                "\"input\": \"b\", \"output\": \"x\", \"to\": 0",
            ),
            "$.transitions[1].input",
            "unknown input `b`",
        ),
        (ok.replace("\"initial\": 0", "\"initial\": 5"), "$.initial", "unknown state id 5"),
        (ok.replace("enap.pmm", "enap.nfa"), "$.format", "unknown format"),
        (ok.replace("\"version\": 1", "\"version\": 2"), "$.version", "unsupported version"),
        (ok.replace("\"inputs\": [\"a\"]", "\"inputs\": [\"a\", \"a\"]"), "$.inputs[1]", "appears twice"),
    ];
    for (text, path, msg) in cases {
        let (loc, m) = json_err(&text);
        assert_eq!(loc, Location::JsonPath(path.to_string()), "{m}");
        assert!(m.contains(msg), "{m}");
        assert!(m.starts_with("bad.json: at "), "{m}");
    }
}

#[test]
fn deterministic_duplicates_and_truncation_are_rejected() {
    let mealy = r#"{"format": "enap.mealy", "version": 1, "initial": 0, "inputs": ["a"], "outputs": ["x", "y"],
        "states": [{"id": 0, "label": "s0"}],
        "transitions": [{"from": 0, "input": "a", "output": "x", "to": 0},
                        {"from": 0, "input": "a", "output": "y", "to": 0}]}"#;
    let (loc, m) = json_err(mealy);
    assert_eq!(loc, Location::JsonPath("$.transitions[1]".into()));
    assert!(m.contains("must be deterministic"), "{m}");
    let (loc, m) = json_err(&mealy[..60]);
    assert!(matches!(loc, Location::Line { line: 1, .. }), "{loc:?}");
    assert!(m.contains("truncated"), "{m}");
}

#[test]
fn random_models_of_every_type_round_trip_exactly() {
    use enap::automata::ops::{random_dfa, random_mealy, random_moore, random_pmm, RandomPmmConfig};
    for seed in 0..8 {
        json_roundtrip(&AnyModel::Dfa(random_dfa(7, 3, seed).unwrap()), "dfa");
        json_roundtrip(&AnyModel::Mealy(random_mealy(9, 3, 5, seed).unwrap()), "mealy");
        json_roundtrip(&AnyModel::Moore(random_moore(9, 2, 4, seed).unwrap()), "moore");
        for (outputs, action_dim) in [(3, 0), (0, 2), (2, 3)] {
            let cfg = RandomPmmConfig {
                states: 6,
                inputs: 3,
                outputs,
                action_dim,
                self_loop: Some(0.5),
                seed,
                ..Default::default()
            };
            json_roundtrip(&AnyModel::Pmm(random_pmm(&cfg).unwrap()), "pmm");
        }
    }
}
