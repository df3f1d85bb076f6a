//! Every model the JSON format holds survives JSON → DOT → JSON unchanged (issue 17): one
//! regression test per case the issue names, a property test over random models with
//! adversarial symbols, and the command line (`enap convert`) end to end.

mod support;

use std::path::Path;

use proptest::prelude::*;

use enap::automata::{Alphabet, Dfa, Mealy, Moore, Pmm, PmmBranch, PmmState, StateId, SymbolIdx};
use enap::io::dot::{read_dot, to_dot, DotOptions, DotReadOptions};
use enap::io::json::{read_json, to_json_string};
use enap::io::AnyModel;

/// JSON → model → DOT → model → JSON; returns the DOT text.
fn assert_round_trip(model: &AnyModel) -> String {
    let dot = to_dot(model, &DotOptions::default());
    let back = read_dot(&dot, Path::new("rt.dot"), &DotReadOptions::default())
        .unwrap_or_else(|e| panic!("re-reading the written DOT failed: {e}\n{dot}"));
    assert_eq!(to_json_string(&back), to_json_string(model), "the model changed; DOT was\n{dot}");
    assert_eq!(&back, model);
    assert_eq!(to_dot(&back, &DotOptions::default()), dot, "writing again gave other bytes");
    dot
}

fn from_json(src: &str) -> AnyModel {
    read_json(src, Path::new("case.json")).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_mealy_input_with_a_line_break() {
    let m = from_json(
        r#"{"format": "enap.mealy", "version": 1, "initial": 0, "inputs": ["a\nb", "c"], "outputs": ["x"],
            "states": [{"id": 0, "label": "s0"}],
            "transitions": [{"from": 0, "input": "a\nb", "output": "x", "to": 0},
                            {"from": 0, "input": "c", "output": "x", "to": 0}]}"#,
    );
    let dot = assert_round_trip(&m);
    assert!(dot.contains("enap_kind=\"mealy\""), "{dot}");
}

#[test]
fn a_state_label_with_a_bar() {
    for (format, extra) in
        [("enap.mealy", ""), ("enap.dfa", ", \"accepting\": true"), ("enap.moore", ", \"output\": \"x\"")]
    {
        let outputs = if format == "enap.dfa" { "" } else { r#""outputs": ["x"],"# };
        let output = if format == "enap.mealy" { r#", "output": "x""# } else { "" };
        let m = from_json(&format!(
            r#"{{"format": "{format}", "version": 1, "initial": 0, "inputs": ["a"], {outputs}
                "states": [{{"id": 0, "label": "s|t"{extra}}}, {{"id": 1, "label": "s|t"{extra}}}],
                "transitions": [{{"from": 0, "input": "a"{output}, "to": 1}}, {{"from": 1, "input": "a"{output}, "to": 0}}]}}"#
        ));
        assert_round_trip(&m);
    }
}

#[test]
fn a_moore_output_ending_in_a_backslash() {
    let m = from_json(
        r#"{"format": "enap.moore", "version": 1, "initial": 0, "inputs": ["a"], "outputs": ["o\\", "\\|{x}"],
            "states": [{"id": 0, "label": "q", "output": "o\\"}, {"id": 1, "label": "r\\", "output": "\\|{x}"}],
            "transitions": [{"from": 0, "input": "a", "to": 1}, {"from": 1, "input": "a", "to": 0}]}"#,
    );
    assert_round_trip(&m);
}

#[test]
fn a_dfa_input_with_a_slash() {
    let m = from_json(
        r#"{"format": "enap.dfa", "version": 1, "initial": 0, "inputs": ["a/b", "x:0.5"],
            "states": [{"id": 0, "label": "s0", "accepting": false}, {"id": 1, "label": "s1", "accepting": true}],
            "transitions": [{"from": 0, "input": "a/b", "to": 1}, {"from": 1, "input": "x:0.5", "to": 0}]}"#,
    );
    let dot = assert_round_trip(&m);
    assert!(dot.contains("enap_kind=\"dfa\""), "{dot}");
}

#[test]
fn empty_symbols() {
    let m = from_json(
        r#"{"format": "enap.mealy", "version": 1, "initial": 0, "inputs": ["", "/"], "outputs": ["", "/"],
            "states": [{"id": 0, "label": ""}],
            "transitions": [{"from": 0, "input": "", "output": "/", "to": 0},
                            {"from": 0, "input": "/", "output": "", "to": 0}]}"#,
    );
    let dot = assert_round_trip(&m);
    // `//` splits as ""+"/" and as "/"+"": the edge says which input it is.
    assert!(dot.contains("label=\"//\", enap_input=\"\""), "{dot}");
}

#[test]
fn an_unused_input_keeps_the_model_partial() {
    let m = from_json(
        r#"{"format": "enap.mealy", "version": 1, "initial": 0, "inputs": ["b", "a"], "outputs": ["x", "unused"],
            "states": [{"id": 0, "label": "s0"}, {"id": 1, "label": "s1"}],
            "transitions": [{"from": 0, "input": "b", "output": "x", "to": 1}]}"#,
    );
    let dot = assert_round_trip(&m);
    assert!(dot.contains(r#"enap_inputs="[\"b\",\"a\"]""#), "{dot}");
}

#[test]
fn a_mealy_machine_without_inputs_stays_mealy() {
    let m = from_json(
        r#"{"format": "enap.mealy", "version": 1, "initial": 0, "inputs": [], "outputs": [],
            "states": [{"id": 0, "label": "s0"}], "transitions": []}"#,
    );
    assert!(matches!(m, AnyModel::Mealy(_)));
    assert_round_trip(&m);
}

#[test]
fn probabilistic_models_round_trip_exactly() {
    // An MDP (outputs are the entered state's label) with an unused input and awkward names.
    let mdp = from_json(
        r#"{"format": "enap.pmm", "version": 1, "initial": 0, "inputs": ["go", "go:1", "idle"],
            "outputs": ["goal", "init__safe"],
            "states": [{"id": 0, "label": "q0", "props": ["init", "safe"]}, {"id": 1, "label": "q1", "props": ["goal"]}],
            "transitions": [{"from": 0, "input": "go", "output": "goal", "to": 1, "prob": 0.1},
                            {"from": 0, "input": "go", "output": "init__safe", "to": 0, "prob": 0.9},
                            {"from": 0, "input": "go:1", "output": "goal", "to": 1, "prob": 1},
                            {"from": 1, "input": "go", "output": "goal", "to": 1, "prob": 1}]}"#,
    );
    let dot = assert_round_trip(&mdp);
    assert!(dot.contains("q0 [label=\"init__safe\"];"), "MDP style:\n{dot}");
    // A stochastic Mealy machine with props a `{a,b}` xlabel cannot hold, and episode ids.
    let smm = from_json(
        r#"{"format": "enap.pmm", "version": 1, "initial": 0, "inputs": ["a/b", "a"], "outputs": ["b/c", "c"],
            "states": [{"id": 0, "label": "same", "props": ["x,y", ""]}, {"id": 1, "label": "same", "props": []}],
            "transitions": [{"from": 0, "input": "a/b", "output": "c", "to": 1, "prob": 1},
                            {"from": 0, "input": "a", "output": "b/c", "to": 0, "prob": 1},
                            {"from": 1, "input": "a", "output": "c", "to": 1, "prob": 1}],
            "episodes": ["e0", "e1"]}"#,
    );
    let dot = assert_round_trip(&smm);
    assert!(dot.contains("enap_input="), "`a/b/c` splits two ways:\n{dot}");
}

#[test]
fn a_pmm_without_outputs_stays_one() {
    // As read from DRN: no outputs at all; `"0 / 0.5"` used to read back as a Mealy machine.
    let m = from_json(
        r#"{"format": "enap.pmm", "version": 1, "initial": 0, "inputs": ["0", "a/b"], "outputs": [],
            "states": [{"id": 0, "label": "q0", "props": ["init"]}, {"id": 1, "label": "q1", "props": ["goal"]}],
            "transitions": [{"from": 0, "input": "0", "output": null, "to": 0, "prob": 0.5},
                            {"from": 0, "input": "0", "output": null, "to": 1, "prob": 0.5},
                            {"from": 0, "input": "a/b", "output": null, "to": 1, "prob": 1},
                            {"from": 1, "input": "0", "output": null, "to": 1, "prob": 1}]}"#,
    );
    let dot = assert_round_trip(&m);
    assert!(dot.contains("q0 -> q0 [label=\"0:0.5\", enap_input=\"0\"];"), "{dot}");
    // Edges with and without an output in one model, an input that looks like `input/output`.
    let mixed = from_json(
        r#"{"format": "enap.pmm", "version": 1, "initial": 0, "inputs": ["a", "a/b"], "outputs": ["b"],
            "states": [{"id": 0, "label": "q0"}],
            "transitions": [{"from": 0, "input": "a", "output": "b", "to": 0, "prob": 0.5},
                            {"from": 0, "input": "a", "output": null, "to": 0, "prob": 0.5},
                            {"from": 0, "input": "a/b", "output": null, "to": 0, "prob": 1}]}"#,
    );
    assert_round_trip(&mixed);
}

#[test]
fn plain_models_are_written_in_aalpy_syntax_alone() {
    let m = from_json(
        r#"{"format": "enap.mealy", "version": 1, "initial": 0, "inputs": ["a", "b"], "outputs": ["0", "1"],
            "states": [{"id": 0, "label": "s0"}],
            "transitions": [{"from": 0, "input": "a", "output": "0", "to": 0},
                            {"from": 0, "input": "b", "output": "1", "to": 0}]}"#,
    );
    let dot = assert_round_trip(&m);
    assert!(!dot.contains("enap_"), "{dot}");
}

#[test]
fn convert_round_trips_through_dot_files() {
    let dir = support::TempDir::new("dot-rt");
    let json = dir.write(
        "m.json",
        r#"{"format": "enap.moore", "version": 1, "initial": 0, "inputs": ["a\nb", "unused"], "outputs": ["o\\"],
            "states": [{"id": 0, "label": "s|t", "output": "o\\"}],
            "transitions": [{"from": 0, "input": "a\nb", "to": 0}]}"#,
    );
    let dot = dir.join("m.dot");
    let out = support::run_enap(&["convert", &json, "--to", "dot", "-o", dot.to_str().unwrap()]);
    assert!(out.status.success(), "{out:?}");
    let back = support::run_enap(&["convert", dot.to_str().unwrap(), "--to", "json"]);
    assert!(back.status.success(), "{back:?}");
    let original = to_json_string(&from_json(&std::fs::read_to_string(&json).unwrap()));
    assert_eq!(String::from_utf8(back.stdout).unwrap(), original);
}

// ---- property test: random models with adversarial symbols ----

/// Symbols that break naive DOT: the conventions' separators, quotes, escapes, line breaks,
/// the start marker, numbers in and out of natural order, nothing at all.
fn symbol() -> impl Strategy<Value = String> {
    let nasty = prop::sample::select(vec![
        "", " ", "a", "b", "a/b", "/", "//", "s|t", "|", "x\\", "\\", "\"", "a\nb", "\r\n", "{", "}", "{a|b}", "<b>",
        "x:0.5", ":", ":1", "__start0", "a__b", "_", ",", "a,b", "é", "2", "10", "a b", "node", "[x]", " / ",
    ]);
    prop_oneof![3 => nasty.prop_map(str::to_string), 1 => "[a-c/|:\\\\\"\n {}<>,_0-9]{0,4}"]
}

fn alphabet(max: usize) -> impl Strategy<Value = Alphabet<String>> {
    prop::collection::vec(symbol(), 0..=max).prop_map(Alphabet::new)
}

#[derive(Debug, Clone)]
struct Raw {
    kind: u8,
    inputs: Alphabet<String>,
    outputs: Alphabet<String>,
    names: Vec<String>,
    props: Vec<Vec<String>>,
    /// Per (state, input): `None` (no transition) or a target and an output choice.
    cells: Vec<Option<(usize, usize, u8)>>,
    accepting: Vec<bool>,
    episodes: Vec<String>,
}

fn raw() -> impl Strategy<Value = Raw> {
    (0u8..6, alphabet(3), alphabet(3), 1usize..=4).prop_flat_map(|(kind, inputs, outputs, n)| {
        let k = inputs.len();
        (
            Just(kind),
            Just(inputs),
            Just(outputs),
            prop::collection::vec(symbol(), n),
            prop::collection::vec(prop::collection::vec(symbol(), 0..3), n),
            prop::collection::vec(prop::option::weighted(0.8, (0..n, 0usize..8, 0u8..4)), n * k),
            prop::collection::vec(any::<bool>(), n),
            prop::collection::vec(symbol(), 0..2),
        )
            .prop_map(|(kind, inputs, outputs, names, props, cells, accepting, episodes)| Raw {
                kind,
                inputs,
                outputs,
                names,
                props,
                cells,
                accepting,
                episodes,
            })
    })
}

const SPLITS: [&[f64]; 4] = [&[1.0], &[0.5, 0.5], &[0.25, 0.75], &[0.125, 0.375, 0.5]];

/// The model `r` describes, or `None` when it needs outputs it has not got.
fn build(r: Raw) -> Option<AnyModel> {
    let (n, k, ko) = (r.names.len(), r.inputs.len(), r.outputs.len());
    let target = |c: &Option<(usize, usize, u8)>| c.map(|(t, _, _)| StateId(t as u32));
    match r.kind {
        0 => Dfa::from_parts(r.inputs, StateId(0), r.accepting, r.cells.iter().map(target).collect(), r.names)
            .ok()
            .map(AnyModel::Dfa),
        1 => {
            if ko == 0 && r.cells.iter().any(Option::is_some) {
                return None;
            }
            let tr = r.cells.iter().map(|c| c.map(|(t, o, _)| (StateId(t as u32), SymbolIdx((o % ko.max(1)) as u32))));
            Mealy::from_parts(r.inputs, r.outputs, StateId(0), tr.collect(), r.names).ok().map(AnyModel::Mealy)
        }
        2 => {
            if ko == 0 {
                return None;
            }
            let outs = (0..n).map(|s| SymbolIdx((s % ko) as u32)).collect();
            Moore::from_parts(r.inputs, r.outputs, StateId(0), outs, r.cells.iter().map(target).collect(), r.names)
                .ok()
                .map(AnyModel::Moore)
        }
        kind => {
            // 3: outputs are the entered state's joined props (an MDP); 4: free outputs; 5: some
            // or all edges without an output (as read from DRN or PRISM).
            let mdp = kind == 3;
            let outputless = kind == 5;
            let states: Vec<PmmState> =
                r.names.iter().zip(&r.props).map(|(l, p)| PmmState { label: l.clone(), props: p.clone() }).collect();
            let outputs = if mdp {
                let mut a = Alphabet::new(states.iter().map(|s| s.props.join("__")));
                for o in r.outputs.symbols() {
                    a.insert(o.clone());
                }
                a
            } else {
                r.outputs
            };
            if outputs.is_empty() && !outputless {
                return None;
            }
            let mut dist = vec![Vec::new(); n * k];
            for (cell, c) in r.cells.iter().enumerate() {
                let Some((t, o, split)) = *c else { continue };
                for (j, &p) in SPLITS[split as usize].iter().enumerate() {
                    let to = (t + j) % n;
                    let output = if mdp {
                        outputs.index_of(&states[to].props.join("__")).expect("listed")
                    } else if outputless && (outputs.is_empty() || (o + j) % 2 == 0) {
                        dist[cell].push(PmmBranch { output: None, to: StateId(to as u32), prob: p, stats: None });
                        continue;
                    } else {
                        SymbolIdx(((o + j) % outputs.len()) as u32)
                    };
                    dist[cell].push(PmmBranch { output: Some(output), to: StateId(to as u32), prob: p, stats: None });
                }
            }
            let _ = k;
            Pmm::from_parts(r.inputs, outputs, StateId(0), states, dist)
                .ok()
                .map(|m| AnyModel::Pmm(m.with_episode_ids(r.episodes)))
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(256),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_model_survives_json_dot_json(r in raw()) {
        if let Some(model) = build(r) {
            // Through JSON first: the model as the JSON format holds it.
            let model = read_json(&to_json_string(&model), Path::new("m.json")).unwrap();
            assert_round_trip(&model);
        }
    }

    /// The same with plain symbols (letters), which AALpy's syntax mostly says alone.
    #[test]
    fn plain_models_survive_json_dot_json(r in raw()) {
        if let Some(model) = build(plain(r)) {
            let model = read_json(&to_json_string(&model), Path::new("m.json")).unwrap();
            assert_round_trip(&model);
        }
    }
}

/// `r` with every symbol made of letters only and alphabets sorted (so many models need no
/// declaration).
fn plain(mut r: Raw) -> Raw {
    let fix = |s: &String| {
        let t: String = s.chars().map(|c| char::from(b'a' + (c as u32 % 26) as u8)).collect();
        if t.is_empty() {
            "e".to_string()
        } else {
            t
        }
    };
    let sorted = |a: &Alphabet<String>| {
        let mut v: Vec<String> = a.symbols().iter().map(fix).collect();
        v.sort();
        Alphabet::new(v)
    };
    r.inputs = sorted(&r.inputs);
    r.outputs = sorted(&r.outputs);
    let k = r.inputs.len();
    let n = r.names.len();
    r.cells.truncate(n * k);
    r.names = r.names.iter().enumerate().map(|(i, s)| format!("{}{i}", fix(s))).collect();
    r.props = r.props.iter().map(|p| p.iter().map(fix).collect()).collect();
    r.episodes.clear();
    r
}
