//! `enap check` end to end: verdicts, exit codes, JSON fields, errors with columns, traces.

mod support;

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn json_lines(s: &str) -> Vec<serde_json::Value> {
    s.lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

const TCP: &str = "examples/models/tcp_linux_client.dot";
const CHAIN: &str = "examples/models/req_ack_chain.json";

#[test]
fn tcp_spec_file_verdicts_and_json_fields() {
    let (code, out, _) =
        support::run_enap_in(root(), &["check", TCP, "--spec", "specs/tcp_linux_client.spec", "--json"]);
    assert_eq!(code, 1, "two properties are violated");
    let v = json_lines(&out);
    let results: Vec<(&str, &str)> =
        v.iter().map(|o| (o["name"].as_str().unwrap(), o["result"].as_str().unwrap())).collect();
    assert_eq!(
        results,
        [
            ("syn_on_connect", "holds"),
            ("rst_silent", "holds"),
            ("handshake", "holds"),
            ("connect_syn", "violated"),
            ("no_syn_ack", "violated")
        ]
    );
    for o in &v {
        let keys: Vec<&str> = o.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(keys, ["property", "name", "kind", "result", "value", "counterexample"]);
        assert!(o["value"].is_null());
    }
    let lasso = &v[3]["counterexample"];
    assert_eq!(lasso["kind"], "lasso");
    assert_eq!(lasso["inputs"], serde_json::json!(["CLOSE", "CONNECT"]));
    assert_eq!(lasso["cycle_inputs"], serde_json::json!(["ACK(V,V,0)"]));
    assert_eq!(lasso["cycle_outputs"], serde_json::json!(["RST(ZERO,ZERO,0)"]));
    let fin = &v[4]["counterexample"];
    assert_eq!(fin["kind"], "finite");
    assert_eq!(fin["outputs"].as_array().unwrap().last().unwrap(), "ACK+SYN(FRESH,NEXT,0)");
}

#[test]
fn exit_zero_when_everything_holds() {
    let (code, out, _) = support::run_enap_in(
        root(),
        &["check", TCP, "--ltl", "G (in = \"RST(V,V,0)\" -> out = TIMEOUT)", "--ltlf", "true"],
    );
    assert_eq!(code, 0);
    assert_eq!(out.lines().filter(|l| l.starts_with("holds")).count(), 2);
}

#[test]
fn golden_chain_is_violated_on_a_path() {
    let (code, out, _) = support::run_enap_in(root(), &["check", CHAIN, "--ltl", "G (\"req\" -> F \"ack\")", "--json"]);
    assert_eq!(code, 1);
    let v = &json_lines(&out)[0];
    assert_eq!(v["result"], "violated");
    let cyc = v["counterexample"]["cycle"].as_array().unwrap();
    assert_eq!(cyc.len(), 1);
    assert_eq!(
        (cyc[0]["state"].as_str(), cyc[0]["to"].as_str(), cyc[0]["prob"].as_f64()),
        (Some("s0"), Some("s0"), Some(0.5))
    );
}

#[test]
fn malformed_formulas_and_unknown_atoms_exit_2_with_a_column() {
    let (code, _, err) = support::run_enap_in(root(), &["check", TCP, "--ltl", "G (in = CONNECT -> )"]);
    assert_eq!(code, 2);
    assert_eq!(
        err,
        "error: --ltl, column 20: expected a formula, found `)`\n  G (in = CONNECT -> )\n                     ^\n"
    );
    let (code, _, err) = support::run_enap_in(root(), &["check", TCP, "--ltlf", "F out = SYN"]);
    assert_eq!(code, 2);
    assert!(err.starts_with("error: --ltlf, column 3: unknown output `SYN`"), "{err}");
    let (code, _, err) = support::run_enap_in(root(), &["check", CHAIN, "--ltl", "G !\"unsafe\""]);
    assert_eq!(code, 2);
    assert!(err.contains("column 4: unknown proposition `unsafe`; the model's propositions are `ack`, `req`"), "{err}");
}

#[test]
fn spec_file_errors_name_file_line_and_column() {
    let dir = support::TempDir::new("check-cli");
    let spec = dir.join("bad.spec");
    std::fs::write(&spec, "# ok\nfine: ltl: G true\nbroken: ltl: G (in = CONNECT U)\n").unwrap();
    let (code, out, err) = support::run_enap_in(root(), &["check", TCP, "--spec", spec.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(out.is_empty(), "nothing is checked when a property is malformed");
    assert!(err.contains("bad.spec:3:31: expected a formula, found `)`"), "{err}");
    std::fs::write(&spec, "fine: ltl: G true\nlater: ltlf: F out = nope\n").unwrap();
    let (code, out, err) = support::run_enap_in(root(), &["check", TCP, "--spec", spec.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(out.is_empty(), "atoms are resolved before any verdict");
    assert!(err.contains("bad.spec:2:16: unknown output `nope`"), "{err}");
}

#[test]
fn bad_model_and_missing_properties_exit_2() {
    assert_eq!(support::run_enap_in(root(), &["check", "no/such/model.dot", "--ltl", "true"]).0, 2);
    assert_eq!(support::run_enap_in(root(), &["check", TCP]).0, 2);
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn ltlf_monitors_traces() {
    let dir = support::TempDir::new("check-traces");
    let traces = write(
        dir.path(),
        "t.jsonl",
        concat!(
            r#"{"id": "ok", "steps": [{"input": "CONNECT", "output": "SYN(FRESH,ZERO,0)"}, {"input": "SYN+ACK(V,V,0)"}]}"#,
            "\n",
            r#"{"id": "bad", "steps": [{"input": "CONNECT"}, {"input": "RST(V,V,0)"}, {"input": "SYN(V,V,0)", "action": [0.5]}]}"#,
            "\n"
        ),
    );
    let (code, out, _) = support::run_enap_in(
        root(),
        &["check", TCP, "--ltlf", "G out != \"ACK+SYN(FRESH,NEXT,0)\"", "--traces", &traces, "--json"],
    );
    assert_eq!(code, 1);
    let v = &json_lines(&out)[0];
    assert_eq!(v["counterexample"]["trace"], "bad");
    assert_eq!(v["counterexample"]["violating_traces"], serde_json::json!(["bad"]));
    let (code, _, _) = support::run_enap_in(
        root(),
        &["check", TCP, "--ltlf", "F out = \"ACK(NEXT,NEXT,0)\" | F out = TIMEOUT", "--traces", &traces],
    );
    assert_eq!(code, 0);
    // A trace the model cannot replay is bad input naming episode and step.
    let bad = write(
        dir.path(),
        "bad.jsonl",
        "{\"id\": \"e7\", \"steps\": [{\"input\": \"CONNECT\", \"output\": \"TIMEOUT\"}]}\n",
    );
    let (code, _, err) = support::run_enap_in(root(), &["check", TCP, "--ltlf", "true", "--traces", &bad]);
    assert_eq!(code, 2);
    assert!(
        err.contains(
            "episode e7, step 0: the model has no step from state `s0` on input `CONNECT` with output `TIMEOUT`"
        ),
        "{err}"
    );
    let bad = write(dir.path(), "bad2.jsonl", "{\"id\": 3, \"steps\": [{\"output\": \"x\"}]}\n");
    let (code, _, err) = support::run_enap_in(root(), &["check", TCP, "--ltlf", "true", "--traces", &bad]);
    assert_eq!(code, 2);
    assert!(err.contains("bad2.jsonl:1: episode 3, step 0: missing field `input`"), "{err}");
}

#[test]
fn dot_counterexample_highlights_the_path() {
    let dir = support::TempDir::new("check-dot");
    let dot = dir.join("cex.dot");
    let (code, _, _) = support::run_enap_in(
        root(),
        &["check", TCP, "--ltl", "G (in = CONNECT -> F out = \"SYN(FRESH,ZERO,0)\")", "--dot", dot.to_str().unwrap()],
    );
    assert_eq!(code, 1);
    let text = std::fs::read_to_string(&dot).unwrap();
    let red: Vec<&str> = text.lines().filter(|l| l.contains("color=red, fontcolor=red")).collect();
    assert_eq!(
        red,
        [
            "  \"s0\" -> \"s1\" [label=\"CLOSE/TIMEOUT [0]\", color=red, fontcolor=red, penwidth=2.5];",
            "  \"s1\" -> \"s1\" [label=\"ACK(V,V,0)/RST(ZERO,ZERO,0) [2]\", color=red, fontcolor=red, penwidth=2.5];",
            "  \"s1\" -> \"s1\" [label=\"CONNECT/TIMEOUT [1]\", color=red, fontcolor=red, penwidth=2.5];",
        ]
    );
}

#[test]
fn probabilistic_queries_report_intervals() {
    let (code, out, _) =
        support::run_enap_in(root(), &["check", CHAIN, "--spec", "specs/req_ack_chain.spec", "--json"]);
    assert_eq!(code, 1, "the response property is violated on a path");
    let v = json_lines(&out);
    let got: Vec<(&str, &str)> =
        v.iter().map(|o| (o["name"].as_str().unwrap(), o["result"].as_str().unwrap())).collect();
    assert_eq!(
        got,
        [
            ("response", "violated"),
            ("fair", "holds"),
            ("ack_then_req", "holds"),
            ("reach_ack", "holds"),
            ("ack_in_2", "holds")
        ]
    );
    assert_eq!(v[3]["value"], serde_json::json!([1.0, 1.0]));
    assert_eq!(v[4]["value"], serde_json::json!([0.75, 0.75]));
    let (code, _, err) = support::run_enap_in(root(), &["check", CHAIN, "--prob", "P>=1 [ F \"acks\" ]"]);
    assert_eq!(code, 2);
    assert!(err.contains("--prob, column 10: unknown proposition"), "{err}");
}
