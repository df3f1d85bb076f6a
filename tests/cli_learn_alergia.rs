//! `enap learn alergia`: learning from JSON Lines (symbol traces and input/output traces),
//! output files, and every kind of bad input (exit 2, naming file, episode and step).

mod support;

use serde_json::Value;

use support::run_enap as enap;

use support::TempDir;

/// Two FrozenLake paths (0,4,8,9,13,14,15 and 0,4,8,9,10,14,15), alternating, 100 each.
fn frozen_lake() -> String {
    let mut s = String::new();
    for e in 0..200 {
        let path: &[u32] = if e % 2 == 0 { &[0, 4, 8, 9, 13, 14, 15] } else { &[0, 4, 8, 9, 10, 14, 15] };
        let steps: Vec<String> =
            path.iter().map(|c| format!(r#"{{"input": "c{c}", "action": [{}.0, 1.0]}}"#, c % 2)).collect();
        s.push_str(&format!("{{\"id\": \"ep{e}\", \"steps\": [{}]}}\n", steps.join(", ")));
    }
    s
}

/// With one trace per branch the frequency test cannot tell states apart: the two shipped
/// demonstrations merge into one state with the default ε, and with a permissive ε the two
/// branch states still merge into the initial one (`book/src/pmm-benchmarks.md` says so).
#[test]
fn two_demonstrations_are_too_few_for_alergia() {
    let data = support::root().join("examples/data/frozenlake.jsonl");
    let learn = |eps: &str| -> Value {
        let out = enap(&["learn", "alergia", "--data", data.to_str().unwrap(), "--eps", eps]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    assert_eq!(learn("0.005")["states"].as_array().unwrap().len(), 1);
    let v = learn("0.8");
    assert_eq!(v["states"].as_array().unwrap().len(), 7);
    let t = v["transitions"].as_array().unwrap();
    let to = |input: &str| t.iter().find(|e| e["input"] == input).unwrap()["to"].clone();
    assert_eq!((to("c10"), to("c13")), (Value::from(0), Value::from(0)));
}

#[test]
fn symbol_traces_give_an_enap_form_pmm_with_the_shared_future_merged() {
    let dir = TempDir::new("fl");
    let data = dir.write("fl.jsonl", &frozen_lake());
    let out = enap(&["learn", "alergia", "--data", &data]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let again = enap(&["learn", "alergia", "--data", &data]);
    assert_eq!(out.stdout, again.stdout, "same data, same bytes");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["format"], "enap.pmm");
    assert_eq!(v["outputs"], serde_json::json!([]));
    // Natural order of the symbols.
    assert_eq!(v["inputs"], serde_json::json!(["c0", "c4", "c8", "c9", "c10", "c13", "c14", "c15"]));
    // c0 c4 c8 c9, branch on c10 | c13, both continue with c14 c15 alike: Alergia merges the
    // two branch states (their futures are the same), unlike ENAP's history-based states.
    assert_eq!(v["states"].as_array().unwrap().len(), 8);
    let t = v["transitions"].as_array().unwrap();
    assert_eq!(t.len(), 8);
    let edge = |input: &str| t.iter().find(|e| e["input"] == input).unwrap();
    assert_eq!(edge("c10")["to"], edge("c13")["to"]);
    assert_eq!(edge("c10")["count"], 100);
    assert_eq!(edge("c9")["nis"], serde_json::json!(["c10", "c13"]));
    assert_eq!(edge("c9")["action_mean"], serde_json::json!([1.0, 1.0]));
    assert!(t.iter().all(|e| e["prob"] == 1.0 && e["output"].is_null()));
    // Provenance names the episodes by index; `episodes` gives their ids, in file order.
    let ids = v["episodes"].as_array().unwrap();
    assert_eq!((ids.len(), &ids[0], &ids[199]), (200, &Value::from("ep0"), &Value::from("ep199")));
    assert_eq!(edge("c10")["provenance"][0], serde_json::json!([1, 4]), "ep1 goes right at step 4");

    let dot = dir.join("fl.dot");
    let out = enap(&["learn", "alergia", "--data", &data, "--out", dot.to_str().unwrap()]);
    assert!(out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stdout).starts_with("alergia: 8 states, 8 edges from 200 episodes (1400 steps)")
    );
    let text = std::fs::read_to_string(&dot).unwrap();
    assert!(text.starts_with("digraph") && text.contains("__start0 -> q0"), "{text}");
}

#[test]
fn input_output_traces_give_a_stochastic_mealy_machine() {
    // One state: on `x`, output `a` with probability 3/4 and `b` with 1/4 (drawn i.i.d. by a
    // fixed linear congruential generator); always back to itself.
    let mut s = String::new();
    let mut lcg: u64 = 12345;
    let mut draw = || {
        lcg = lcg.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (lcg >> 33).is_multiple_of(4)
    };
    for _ in 0..400 {
        let steps: Vec<String> =
            (0..5).map(|_| format!(r#"{{"input": "x", "output": "{}"}}"#, if draw() { "b" } else { "a" })).collect();
        s.push_str(&format!("{{\"steps\": [{}]}}\n", steps.join(",")));
    }
    let dir = TempDir::new("io");
    let data = dir.write("io.jsonl", &s);
    let out = enap(&["learn", "alergia", "--data", &data, "--eps", "0.05"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outputs"], serde_json::json!(["a", "b"]));
    assert_eq!(v["states"].as_array().unwrap().len(), 1);
    let t = v["transitions"].as_array().unwrap();
    assert_eq!(t.len(), 2);
    assert_eq!((t[0]["output"].as_str(), t[1]["output"].as_str()), (Some("a"), Some("b")));
    // 2000 draws: the standard error of the frequency is about 0.01.
    let pa = t[0]["prob"].as_f64().unwrap();
    assert!((pa - 0.75).abs() < 0.04, "{pa}");
    assert_eq!(t[0]["count"].as_u64().unwrap() + t[1]["count"].as_u64().unwrap(), 2000);
}

/// Runs on `text` and expects exit 2 with every `needles` in stderr (and the file name).
fn rejects(name: &str, text: &str, needles: &[&str]) {
    let dir = TempDir::new(name);
    let data = dir.write(&format!("{name}.jsonl"), text);
    let out = enap(&["learn", "alergia", "--data", &data]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    assert!(err.contains(&format!("{name}.jsonl")), "{name}: {err}");
    for n in needles {
        assert!(err.contains(n), "{name}: expected {n:?} in {err}");
    }
}

#[test]
fn empty_data_is_rejected() {
    rejects("empty", "", &["no episodes"]);
    rejects("blank", "\n  \n", &["no episodes"]);
    rejects("nosteps", "{\"id\": \"e0\", \"steps\": []}\n", &["nosteps.jsonl:1: episode e0: the episode has no steps"]);
}

#[test]
fn unknown_fields_are_rejected_with_episode_and_step() {
    rejects(
        "epfield",
        "{\"id\": \"a\", \"steps\": [{\"input\": \"c\"}], \"extra\": 1}\n",
        &["epfield.jsonl:1: episode a: unknown field `extra`"],
    );
    rejects(
        "stepfield",
        "{\"steps\": [{\"input\": \"c\"}]}\n{\"id\": \"b\", \"steps\": [{\"input\": \"c\"}, {\"input\": \"c\", \"reward\": 1}]}\n",
        &["stepfield.jsonl:2: episode b, step 1: unknown field `reward`"],
    );
}

#[test]
fn nan_where_numbers_are_expected_is_rejected() {
    rejects(
        "nan",
        "{\"id\": \"e0\", \"steps\": [{\"input\": \"c\", \"action\": [0.0, 1.0]}, {\"input\": \"c\", \"action\": [0.0, NaN]}]}\n",
        &["nan.jsonl:1: episode e0, step 1: `action[1]` is NaN: expected a finite number"],
    );
    rejects(
        "inf",
        "{\"id\": \"e0\", \"steps\": [{\"input\": \"c\", \"action\": [-Infinity]}]}\n",
        &["step 0", "-Infinity"],
    );
    rejects(
        "nanstring",
        "{\"id\": \"e0\", \"steps\": [{\"input\": \"c\", \"action\": [\"NaN\"]}]}\n",
        &["step 0", "expected a finite number"],
    );
    rejects(
        "nanfeatures",
        "{\"id\": \"e0\", \"steps\": [{\"input\": \"c\", \"features\": [NaN]}]}\n",
        &["step 0", "`features[0]` is NaN"],
    );
}

#[test]
fn other_malformed_episodes_are_rejected() {
    rejects("syntax", "{\"steps\": [\n", &["syntax.jsonl:1:", "not a JSON episode"]);
    rejects(
        "noinput",
        "{\"id\": 3, \"steps\": [{\"action\": [1.0]}]}\n",
        &["noinput.jsonl:1: episode 3, step 0: missing field `input`"],
    );
    rejects(
        "features",
        "{\"id\": \"e\", \"steps\": [{\"features\": [1.0]}]}\n",
        &["step 0", "symbolize the features first"],
    );
    rejects(
        "mixed",
        "{\"id\": \"e\", \"steps\": [{\"input\": \"c\", \"output\": \"o\"}, {\"input\": \"c\"}]}\n",
        &["step 1", "has an `output` but", "has none"],
    );
    rejects(
        "ragged",
        "{\"id\": \"e\", \"steps\": [{\"input\": \"c\", \"action\": [1.0]}, {\"input\": \"c\", \"action\": [1.0, 2.0]}]}\n",
        &["ragged.jsonl:1: episode e, step 1: ragged actions: action has 2 dimensions, expected 1 (as in episode e, step 0)"],
    );
    rejects(
        "badinput",
        "{\"id\": \"e\", \"steps\": [{\"input\": [1]}]}\n",
        &["step 0", "`input` must be a symbol name"],
    );
}

#[test]
fn bad_arguments_exit_2() {
    let dir = TempDir::new("args");
    let data = dir.write("ok.jsonl", "{\"steps\": [{\"input\": \"c\"}]}\n");
    let out = enap(&["learn", "alergia", "--data", &data, "--eps", "3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("eps must be a number in (0, 2]"));
    let out = enap(&["learn", "alergia", "--data", &dir.join("missing.jsonl").to_string_lossy()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.jsonl"));
    let out = enap(&["learn", "alergia", "--data", &data, "--out", &dir.join("m.txt").to_string_lossy()]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn npz_datasets_are_read_through_the_dataset_reader() {
    use ndarray::{arr1, arr2};
    // Two episodes of symbols 0 1 1 2 (ids become the symbol names).
    let dir = TempDir::new("npz");
    let p = dir.join("d.npz");
    let mut w = ndarray_npy::NpzWriter::new(std::fs::File::create(&p).unwrap());
    w.add_array("actions", &arr2(&[[0.5f64], [1.0], [1.0], [0.0], [0.5], [1.0], [1.0], [0.0]])).unwrap();
    w.add_array("inputs", &arr1(&[0i64, 1, 1, 2, 0, 1, 1, 2])).unwrap();
    w.add_array("episode_starts", &arr1(&[0i64, 4])).unwrap();
    w.finish().unwrap();
    let out = enap(&["learn", "alergia", "--data", p.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["inputs"], serde_json::json!(["0", "1", "2"]));
    let t = v["transitions"].as_array().unwrap();
    assert_eq!(t.iter().map(|e| e["count"].as_u64().unwrap()).sum::<u64>(), 8);
    assert_eq!(t[0]["action_mean"], serde_json::json!([0.5]));
}
