//! Malformed models: each case exits with code 2 and a message that names the file and the
//! line (or JSON path) and says what was expected; none panics.

mod support;

/// `(fixture, location printed after the file name, words the message must contain)`.
const CASES: &[(&str, &str, &str)] = &[
    ("truncated.dot", ":5:23: ", "ends too early"),
    ("syntax_error.dot", ":3:7: ", "expected a node id"),
    ("unclosed_html.dot", ":3:17: ", "HTML label `<...>` is never closed"),
    ("mealy_missing_output.dot", ":5: ", "edge label \"b\" has no output"),
    ("mealy_empty_input.dot", ":4: ", "the input is empty; expected `input/output`"),
    ("moore_missing_output.dot", ":3: ", "state s1 has no label"),
    ("duplicate_edge.dot", ":6: ", "state s0 has a second transition on input `a`"),
    ("dfa_duplicate_edge.dot", ":6: ", "a DFA must be deterministic"),
    ("mdp_sum.dot", ":4: ", "sum to 0.9, expected 1 (edges on lines 4, 5)"),
    ("mdp_bad_probability.dot", ":4: ", "probability 1.5 is not in (0, 1]"),
    ("unknown_start.dot", ":5: ", "unknown start state `s7`"),
    ("no_start.dot", ":4: ", "no initial state"),
    ("truncated.json", ":4:42: ", "ends too early"),
    ("pmm_sum.json", ": at $.transitions[0].prob: ", "sum to 0.75, expected 1"),
    ("unknown_state.json", ": at $.transitions[0].to: ", "unknown state id 3"),
    ("wrong_type.json", ": at $.states[0].output: ", "expected a string, found a number"),
];

#[test]
fn every_malformed_file_exits_2_naming_file_and_place() {
    for &(file, place, words) in CASES {
        let path = format!("tests/data/bad/{file}");
        for cmd in [vec!["info", path.as_str()], vec!["convert", path.as_str(), "--to", "json"]] {
            let (code, _, err) = support::run_enap_in(support::root(), &cmd);
            assert_eq!(code, 2, "{cmd:?}: exit code; stderr: {err}");
            assert!(!err.contains("panicked"), "{cmd:?} panicked: {err}");
            let expected = format!("error: {path}{place}");
            assert!(err.starts_with(&expected), "{cmd:?}: expected `{expected}...`, got: {err}");
            assert!(err.contains(words), "{cmd:?}: expected `{words}` in: {err}");
        }
    }
}

#[test]
fn every_fixture_has_a_case() {
    let mut files: Vec<String> = std::fs::read_dir(support::root().join("tests/data/bad"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut listed: Vec<String> = CASES.iter().map(|c| c.0.to_string()).collect();
    listed.sort();
    assert_eq!(files, listed);
}

#[test]
fn missing_file_and_unknown_extension_exit_2() {
    let (code, _, err) = support::run_enap_in(support::root(), &["info", "tests/data/bad/nope.dot"]);
    assert_eq!(code, 2);
    assert!(err.starts_with("error: tests/data/bad/nope.dot: cannot read the file"), "{err}");
    let (code, _, err) = support::run_enap_in(support::root(), &["info", "Cargo.toml"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown file extension"), "{err}");
}

#[test]
fn non_deterministic_benchmark_fsm_is_refused_clearly() {
    let bench = support::benchmarks();
    let path = bench.join("onfsm_4.dot");
    let (code, _, err) = support::run_enap_in(support::root(), &["info", path.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("onfsm_4.dot:7: state s0 has a second transition on input `a`"), "{err}");
    assert!(err.contains("non-deterministic (ONFSM) models are not supported"), "{err}");
}

/// Random damage to a real model (cut at every byte offset of a small file) never panics:
/// the reader either loads a model or reports an error with a place.
#[test]
fn every_truncation_of_a_model_is_an_error_not_a_panic() {
    let bench = support::benchmarks();
    for name in ["Angluin_Moore.dot", "MDPs/faulty_car_alarm.dot", "TLS/JSSE_1.8.0_25_server_regular.dot"] {
        let src = std::fs::read_to_string(bench.join(name)).unwrap();
        let opts = enap::io::dot::DotReadOptions::default();
        for cut in (0..src.len()).filter(|&c| src.is_char_boundary(c)) {
            let r = enap::io::dot::read_dot(&src[..cut], std::path::Path::new(name), &opts);
            if let Err(e) = r {
                assert!(!e.message().is_empty());
            }
        }
        let json = enap::io::to_json_string(&enap::io::load_model(&bench.join(name)).unwrap());
        for cut in (0..json.len()).step_by(7) {
            let r = enap::io::json::read_json(&json[..cut], std::path::Path::new("cut.json"));
            assert!(r.is_err(), "{name}: JSON cut at {cut} loaded");
        }
    }
}
