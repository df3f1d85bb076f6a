//! DOT reader and writer on every public benchmark model: type detection, round trips
//! (DOT → model → DOT → model equal, and identical bytes when written again), state counts.

mod support;

use std::path::{Path, PathBuf};

use enap::automata::{DetMachine, MachineKind, StateId, SymbolIdx};
use enap::io::dot::{read_dot, read_dot_file, to_dot, DotModelType, DotOptions, DotReadOptions};
use enap::io::{load_model, AnyModel, Location};

fn dot_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir).expect("benchmark folder exists").flatten().collect();
        entries.sort_by_key(|e| e.path());
        for e in entries {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "dot") {
                out.push(p);
            }
        }
    }
    let mut v = Vec::new();
    walk(&support::benchmarks(), &mut v);
    assert!(v.len() >= 58, "expected the 58 benchmark DOT files, found {}", v.len());
    v
}

fn rel(p: &Path) -> String {
    p.strip_prefix(support::benchmarks()).unwrap().to_string_lossy().replace('\\', "/")
}

/// Files that are not DFA/Mealy/Moore/MDP models, or are inconsistent, and what the reader says.
fn expected_failure(rel: &str) -> Option<&'static str> {
    // onfsm_0 and onfsm_3 happen to be deterministic and load as Mealy machines.
    if ["onfsm_1.dot", "onfsm_2.dot", "onfsm_4.dot", "onfsm_5.dot"].contains(&rel) {
        Some("non-deterministic (ONFSM) models are not supported")
    } else if rel == "arithmetics.dot" {
        Some("pushdown automaton")
    } else if rel == "Bluetooth/CYW43455_stochastic.dot"
        || rel == "Bluetooth/CYBLE-416045-02_Crash_No_Response_stochastic.dot"
    {
        Some("sum to 2, expected 1")
    } else {
        None
    }
}

/// The type AALpy's LICENSE-NOTE lists for each file.
fn expected_kind(rel: &str) -> MachineKind {
    if rel.starts_with("MDPs/") || rel.ends_with("_stochastic.dot") {
        MachineKind::Pmm
    } else if rel.starts_with("tomitaGrammars/") || rel == "SimpleABC/simple_abc_dfa.dot" {
        MachineKind::Dfa
    } else if [
        "Angluin_Moore.dot",
        "coffee_moore.dot",
        "mooreModel.dot",
        "car_alarm.dot",
        "SimpleABC/simple_abc_moore.dot",
    ]
    .contains(&rel)
    {
        MachineKind::Moore
    } else {
        MachineKind::Mealy
    }
}

fn roundtrip(path: &Path, model: &AnyModel) {
    let dot1 = to_dot(model, &DotOptions::default());
    let again = read_dot(&dot1, path, &DotReadOptions::default())
        .unwrap_or_else(|e| panic!("{}: re-reading the written DOT failed: {e}\n{dot1}", rel(path)));
    if &again != model {
        let dot_again = to_dot(&again, &DotOptions::default());
        let first_diff = dot1.lines().zip(dot_again.lines()).find(|(a, b)| a != b);
        panic!("{}: DOT round trip changed the model (first differing DOT line: {first_diff:?})", rel(path));
    }
    let dot2 = to_dot(&again, &DotOptions::default());
    assert_eq!(dot1, dot2, "{}: writing the re-read model gave different bytes", rel(path));
}

#[test]
fn every_benchmark_model_loads_with_the_right_type_and_round_trips() {
    let mut loaded = 0;
    for path in dot_files() {
        let r = rel(&path);
        match (load_model(&path), expected_failure(&r)) {
            (Ok(m), None) => {
                assert_eq!(m.kind(), expected_kind(&r), "{r}: detected type");
                roundtrip(&path, &m);
                loaded += 1;
            }
            (Err(e), Some(why)) => {
                let msg = e.to_string();
                assert!(msg.contains(why), "{r}: expected an error about `{why}`, got: {msg}");
                assert!(matches!(e.location(), Location::Line { line, .. } if *line > 0), "{r}: no line in {msg}");
            }
            (Ok(m), Some(why)) => panic!("{r}: expected an error ({why}), loaded a {}", m.kind()),
            (Err(e), None) => panic!("{r}: failed to load: {e}"),
        }
    }
    assert_eq!(loaded, 51);
}

#[test]
fn inconsistent_bluetooth_mdps_load_when_normalised() {
    let opts = DotReadOptions { normalize_probabilities: true, ..Default::default() };
    for name in ["Bluetooth/CYW43455_stochastic.dot", "Bluetooth/CYBLE-416045-02_Crash_No_Response_stochastic.dot"] {
        let path = support::benchmarks().join(name);
        let AnyModel::Pmm(m) = read_dot_file(&path, &opts).unwrap() else { panic!("{name}: not a PMM") };
        // `0 -> s01 length_req:0.2`, `0 -> s00 length_req:0.8`, `0 -> s00 length_req:1.0`.
        if name.starts_with("Bluetooth/CYW") {
            let s0 = StateId(m.states().iter().position(|s| s.label == "0").unwrap() as u32);
            let i = m.inputs().index_of(&"length_req".to_string()).unwrap();
            let probs: Vec<f64> = m.distribution(s0, i).iter().map(|b| b.prob).collect();
            assert_eq!(probs, vec![0.1, 0.4, 0.5]);
        }
        roundtrip(&path, &AnyModel::Pmm(m));
    }
}

fn num_states(m: &AnyModel) -> usize {
    match m {
        AnyModel::Dfa(m) => m.num_states(),
        AnyModel::Mealy(m) => m.num_states(),
        AnyModel::Moore(m) => m.num_states(),
        AnyModel::Pmm(m) => m.num_states(),
    }
}

#[test]
fn state_counts_of_known_models() {
    for (name, n) in [
        ("TCP/tcp_server_bsd_trans.dot", 55),
        ("MQTT/ActiveMQ__two_client_will_retain.dot", 18),
        ("TLS/JSSE_1.8.0_25_server_regular.dot", 9),
        ("Angluin_Mealy.dot", 4),
        ("tomitaGrammars/tomita_3.dot", 5),
        ("MDPs/faulty_car_alarm.dot", 7),
    ] {
        let m = load_model(&support::benchmarks().join(name)).unwrap();
        assert_eq!(num_states(&m), n, "{name}");
    }
}

#[test]
fn html_labels_of_jsse_split_into_inputs_and_output() {
    let AnyModel::Mealy(m) = load_model(&support::benchmarks().join("TLS/JSSE_1.8.0_25_server_regular.dot")).unwrap()
    else {
        panic!("JSSE is a Mealy machine")
    };
    assert_eq!(m.inputs().len(), 8);
    assert!(m.is_complete());
    let out = m
        .run(&["ClientHelloRSA".to_string(), "ClientKeyExchange".to_string(), "ChangeCipherSpec".to_string()])
        .unwrap();
    assert_eq!(out, vec!["ServerHello / Certificate / ServerHelloDone", "Empty", "Empty"]);
    // `s8 -> s2 [label=<EmptyCertificate | ChangeCipherSpec | ... <br />Alert Fatal ...>]`
    let s8 = StateId(m.names().iter().position(|n| n == "s8").unwrap() as u32);
    let ecc = m.inputs().index_of(&"EmptyCertificate".to_string()).unwrap();
    let (to, o) = m.transition(s8, ecc).unwrap();
    assert_eq!(m.state_name(to), "s2");
    assert_eq!(m.outputs().symbol(o), "Alert Fatal (Unexpected message) / ConnectionClosed");
}

#[test]
fn angluin_mealy_dot_snapshot() {
    let m = load_model(&support::benchmarks().join("Angluin_Mealy.dot")).unwrap();
    support::snapshot_settings()
        .bind(|| insta::assert_snapshot!("angluin_mealy_dot", to_dot(&m, &DotOptions::default())));
}

#[test]
fn highlighted_edges_are_red() {
    let AnyModel::Mealy(m) = load_model(&support::benchmarks().join("Angluin_Mealy.dot")).unwrap() else { panic!() };
    let opts = DotOptions::highlighting([(StateId(0), SymbolIdx(1))]);
    let dot = enap::io::dot::mealy_to_dot(&m, &opts);
    let red: Vec<&str> = dot.lines().filter(|l| l.contains("color=red")).collect();
    assert_eq!(red, vec!["s0 -> s1 [label=\"b/0\", color=red, penwidth=2];"]);
}

#[test]
fn mdp_state_labels_become_outputs_and_props() {
    let AnyModel::Pmm(m) = load_model(&support::benchmarks().join("MDPs/shared_coin.dot")).unwrap() else { panic!() };
    let s = m.states().iter().find(|s| s.label == "134").unwrap();
    assert_eq!(s.props, vec!["agree", "six", "c1_heads", "c2_heads"]);
    let AnyModel::Pmm(car) = load_model(&support::benchmarks().join("MDPs/faulty_car_alarm.dot")).unwrap() else {
        panic!()
    };
    let q4 = StateId(car.states().iter().position(|s| s.label == "q4_faulty").unwrap() as u32);
    let d = car.inputs().index_of(&"d".to_string()).unwrap();
    let dist: Vec<(String, String, f64)> = car
        .distribution(q4, d)
        .iter()
        .map(|b| (car.state(b.to).label.clone(), car.outputs().symbol(b.output.unwrap()).clone(), b.prob))
        .collect();
    assert_eq!(
        dist,
        vec![
            ("q2_locked_open".to_string(), "A".to_string(), 0.9),
            ("q7_locked_open".to_string(), "N".to_string(), 0.1)
        ]
    );
}

#[test]
fn type_override_reads_pushdown_labels_as_plain_inputs() {
    let opts = DotReadOptions { kind: Some(DotModelType::Dfa), ..Default::default() };
    let AnyModel::Dfa(d) = read_dot_file(&support::benchmarks().join("arithmetics.dot"), &opts).unwrap() else {
        panic!()
    };
    assert_eq!(d.inputs().symbols(), &["( / push(()", ") / pop(()", "+", "1"]);
    assert!(d.accepts(&["1".to_string(), "+".to_string(), "1".to_string()]).unwrap());
}

#[test]
fn random_machines_round_trip_through_dot() {
    use enap::automata::ops::{find_separating_word, random_dfa, random_mealy, random_moore};
    let p = Path::new("random.dot");
    let opts = DotReadOptions::default();
    for seed in 0..12 {
        let models = [
            AnyModel::Dfa(random_dfa(9, 3, seed).unwrap()),
            AnyModel::Mealy(random_mealy(12, 4, 12, seed).unwrap()),
            AnyModel::Moore(random_moore(10, 30, 3, seed).unwrap()),
        ];
        for m in models {
            let dot = to_dot(&m, &DotOptions::default());
            let back = read_dot(&dot, p, &opts).unwrap_or_else(|e| panic!("seed {seed}: {e}\n{dot}"));
            assert_eq!(to_dot(&back, &DotOptions::default()), dot, "seed {seed}: bytes differ");
            // DOT has no alphabet declaration: an output no transition shows cannot come back,
            // so compare behaviour (and exact equality where every output is used).
            let separated = match (&m, &back) {
                (AnyModel::Dfa(a), AnyModel::Dfa(b)) => find_separating_word(a, b).unwrap().is_some(),
                (AnyModel::Mealy(a), AnyModel::Mealy(b)) => find_separating_word(a, b).unwrap().is_some(),
                (AnyModel::Moore(a), AnyModel::Moore(b)) => find_separating_word(a, b).unwrap().is_some(),
                _ => panic!("seed {seed}: the type changed from {} to {}", m.kind(), back.kind()),
            };
            assert!(!separated, "seed {seed}: the re-read {} behaves differently", m.kind());
            if let (AnyModel::Dfa(_), AnyModel::Dfa(_)) = (&m, &back) {
                assert_eq!(back, m);
            }
        }
    }
}

#[test]
fn stochastic_mealy_machines_round_trip_through_dot() {
    use enap::automata::ops::{random_pmm, RandomPmmConfig};
    let cfg = RandomPmmConfig { states: 5, inputs: 3, outputs: 2, branching: 2, seed: 7, ..Default::default() };
    let m = AnyModel::Pmm(random_pmm(&cfg).unwrap());
    let dot = to_dot(&m, &DotOptions::default());
    assert!(dot.lines().any(|l| l.contains("/o1:")), "SMM labels `input/output:probability`:\n{dot}");
    roundtrip(Path::new("smm.dot"), &m);
}

#[test]
fn learned_pmm_edges_show_mean_action_probability_and_nis() {
    use enap::automata::ops::{random_pmm, RandomPmmConfig};
    let cfg = RandomPmmConfig {
        states: 3,
        inputs: 2,
        outputs: 0,
        branching: 1,
        action_dim: 2,
        seed: 3,
        ..Default::default()
    };
    let m = random_pmm(&cfg).unwrap();
    let dot = enap::io::dot::pmm_to_dot(&m, &DotOptions::default());
    let s0 = m.initial();
    let b = &m.distribution(s0, SymbolIdx(0))[0];
    let st = b.stats.as_ref().unwrap();
    let mean: Vec<String> = st
        .action_mean
        .iter()
        .map(|x| format!("{:.3}", x).trim_end_matches('0').trim_end_matches('.').to_string())
        .collect();
    let nis: Vec<&str> = st.nis.iter().map(|&i| m.inputs().symbol(i).as_str()).collect();
    let expected = format!("a / [{}] / 1 / {{{}}}", mean.join(", "), nis.join(", "));
    assert!(dot.contains(&expected), "expected `{expected}` in\n{dot}");
}

#[test]
fn learned_pmm_pictures_are_refused_with_a_pointer_to_json() {
    use enap::automata::ops::{random_pmm, RandomPmmConfig};
    let cfg = RandomPmmConfig {
        states: 2,
        inputs: 2,
        outputs: 0,
        branching: 1,
        action_dim: 1,
        seed: 1,
        ..Default::default()
    };
    let dot = to_dot(&AnyModel::Pmm(random_pmm(&cfg).unwrap()), &DotOptions::default());
    let err = read_dot(&dot, Path::new("learned.dot"), &DotReadOptions::default()).unwrap_err();
    assert!(matches!(err.location(), Location::Line { line: 4, .. }), "{err}");
    assert!(err.to_string().contains("load the model's JSON file instead"), "{err}");
}

#[test]
fn stochastic_mealy_state_propositions_round_trip_as_xlabels() {
    use enap::automata::{Alphabet, Pmm, PmmBranch, PmmState};
    let b = |o: u32, to: u32, prob: f64| PmmBranch { output: Some(SymbolIdx(o)), to: StateId(to), prob, stats: None };
    let pmm = Pmm::from_parts(
        Alphabet::new(["go".to_string()]),
        Alphabet::new(["fail".to_string(), "ok".to_string()]),
        StateId(0),
        vec![
            PmmState { label: "start".into(), props: vec!["init".into(), "safe".into()] },
            PmmState { label: "done".into(), props: vec!["goal".into()] },
        ],
        vec![vec![b(1, 1, 0.75), b(0, 0, 0.25)], vec![b(1, 1, 1.0)]],
    )
    .unwrap();
    let m = AnyModel::Pmm(pmm);
    let dot = to_dot(&m, &DotOptions::default());
    assert!(dot.contains("start [label=\"start\", xlabel=\"{init,safe}\"];"), "{dot}");
    assert!(dot.contains("start -> done [label=\"go/ok:0.75\"];"), "{dot}");
    roundtrip(Path::new("smm.dot"), &m);
}
