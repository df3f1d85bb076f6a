//! `enap symbolize` and `enap learn pmm` on a dataset with features instead of input symbols.

mod support;

use support::{output_text as text, run_enap as enap};

fn pick_place() -> String {
    support::root().join("examples/data/pick-place-features.jsonl").display().to_string()
}

fn tmp(name: &str) -> String {
    support::temp_path("cli-symbolize", name)
}

/// The phases of an episode's symbols, runs collapsed: `c0 c0 c1 c2` → `["c0", "c1", "c2"]`.
fn runs(steps: &[serde_json::Value]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in steps {
        let sym = s["input"].as_str().expect("every step has a symbol").to_string();
        if out.last() != Some(&sym) {
            out.push(sym);
        }
    }
    out
}

#[test]
fn symbolize_recovers_the_five_phases_of_every_episode() {
    let out = tmp("pp.jsonl");
    let o = enap(&["symbolize", "--data", &pick_place(), "--out", &out, "--json"]);
    assert!(o.status.success(), "{:?}", text(&o));
    let summary: serde_json::Value = serde_json::from_str(text(&o).0.trim()).unwrap();
    assert_eq!(summary["clusters"], 5);
    assert_eq!(summary["noise_steps"], 0);
    assert_eq!(summary["min_cluster_size"], 28, "max(10, round(0.035 × 786))");
    assert_eq!(summary["min_samples"], 7);
    assert_eq!(summary["pca_dims"], 8, "8-d features: every component kept");
    assert_eq!(summary["symbols"], serde_json::json!(["c0", "c1", "c2", "c3", "c4"]));
    let written = std::fs::read_to_string(&out).unwrap();
    // The generator's plan: reach, grasp, (a failed grasp: reach, grasp again,) lift, place,
    // release; numbered by first appearance, the phases are c0..c4 in that order.
    let (plain, retry) = (["c0", "c1", "c2", "c3", "c4"], ["c0", "c1", "c0", "c1", "c2", "c3", "c4"]);
    let mut retries = 0;
    for line in written.lines() {
        let ep: serde_json::Value = serde_json::from_str(line).unwrap();
        let r = runs(ep["steps"].as_array().unwrap());
        assert!(r == plain || r == retry, "{}: {r:?}", ep["id"]);
        retries += usize::from(r == retry);
        // Step by step: phase i's prototype is 3.0 in feature i (the generator's noise is σ 0.25),
        // so the true phase is the largest of the first five features.
        for (t, step) in ep["steps"].as_array().unwrap().iter().enumerate() {
            let f: Vec<f64> =
                step["features"].as_array().expect("features are kept").iter().map(|x| x.as_f64().unwrap()).collect();
            let phase = (0..5).max_by(|&a, &b| f[a].total_cmp(&f[b])).unwrap();
            assert_eq!(step["input"], format!("c{phase}"), "{} step {t}", ep["id"]);
        }
    }
    assert_eq!(written.lines().count(), 40);
    assert_eq!(retries, 12, "episodes with a failed first grasp in the shipped data (seed 7)");
    // Same input, same bytes.
    let again = enap(&["symbolize", "--data", &pick_place()]);
    assert_eq!(String::from_utf8(again.stdout).unwrap(), written);
}

#[test]
fn learn_pmm_symbolizes_features_and_learns_the_retry_loop() {
    let (dot, stats) = (tmp("pp.dot"), tmp("pp-stats.json"));
    let o = enap(&["learn", "pmm", "--data", &pick_place(), "--out", &dot, "--stats", &stats]);
    assert!(o.status.success(), "{:?}", text(&o));
    assert_eq!(
        text(&o).1.trim(),
        "symbolized 786 steps of 8-d features: 5 clusters, 0 noise steps (min_cluster_size 28, \
         min_samples 7, 8 principal components)"
    );
    let d = std::fs::read_to_string(&dot).unwrap();
    // One state per phase after the start, and the failed grasp going back to reaching.
    let edges: Vec<&str> = d.lines().filter(|l| l.contains(" -> q")).map(|l| l.split(" [").next().unwrap()).collect();
    assert_eq!(
        edges,
        [
            "q0 -> q1",
            "q1 -> q1",
            "q1 -> q2",
            "q2 -> q1",
            "q2 -> q2",
            "q2 -> q3",
            "q3 -> q3",
            "q3 -> q4",
            "q4 -> q4",
            "q4 -> q5",
            "q5 -> q5",
            "__start0 -> q0"
        ]
    );
    assert!(d.contains(r#"q2 -> q1 [label="c0 / [0.494, -0.003, -0.295, 1.005] / 1 / {c0}"];"#), "{d}");
    assert!(d.contains(r#"q2 -> q3 [label="c2 / [0.007, 0.003, 0.505, -1.01] / 1 / {c2}"];"#), "{d}");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["symbolizer"]["clusters"], 5);
    assert_eq!(
        s["symbolizer"]["steps_per_symbol"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).sum::<u64>(),
        786
    );
    assert_eq!(s["states"], 6);
}

#[test]
fn held_out_episodes_are_symbolized_by_the_training_fit() {
    let stats = tmp("pp-holdout.json");
    let o = enap(&[
        "learn",
        "pmm",
        "--data",
        &pick_place(),
        "--holdout",
        "0.25",
        "--seed",
        "1",
        "--out",
        &tmp("h.json"),
        "--stats",
        &stats,
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let err = text(&o).1;
    assert!(
        err.contains("symbolized 596 steps of 8-d features: 5 clusters"),
        "fitted on the 30 training episodes: {err}"
    );
    assert!(err.contains("held out 10 of 40 episodes (seed 1): 10 explained by the learned PMM"), "{err}");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["symbolizer"]["min_cluster_size"], 21, "max(10, round(0.035 × 596))");
    assert_eq!(s["held_out"]["explained"], 10);
}

#[test]
fn symbolize_bad_input_exits_2_with_the_reason() {
    let frozenlake = support::root().join("examples/data/frozenlake.jsonl").display().to_string();
    let cases: [(&[&str], &str); 6] = [
        (&["symbolize", "--data", &frozenlake], "no `features` to symbolize"),
        (&["learn", "pmm", "--data", &frozenlake, "--symbolize"], "no `features` to symbolize"),
        (&["symbolize", "--data", &pick_place(), "--min-cluster-size", "1"], "min_cluster_size must be at least 2"),
        (
            &["symbolize", "--data", &pick_place(), "--min-cluster-size", "1000"],
            "HDBSCAN found no cluster among 786 steps",
        ),
        (&["symbolize", "--data", &pick_place(), "--json"], "give the dataset an --out FILE"),
        (&["symbolize", "--data", &pick_place(), "--noise", "drop"], "expected own or nearest"),
    ];
    for (args, needle) in cases {
        let o = enap(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {:?}", text(&o));
        assert!(text(&o).1.contains(needle), "{args:?}: {:?}", text(&o));
    }
    // Features that are not numbers, or change width, are named by episode and step.
    for (content, needle) in [
        (
            r#"{"id":"a","steps":[{"features":[1.0,2.0],"action":[0]},{"features":[NaN,2.0],"action":[0]}]}"#,
            "episode a, step 1: features[0] is not a finite number",
        ),
        (
            r#"{"id":"a","steps":[{"features":[1.0,2.0],"action":[0]},{"features":[2.0],"action":[0]}]}"#,
            "episode a, step 1: ragged features",
        ),
    ] {
        let path = tmp("bad-features.jsonl");
        std::fs::write(&path, content).unwrap();
        let o = enap(&["symbolize", "--data", &path]);
        assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
        assert!(text(&o).1.contains(needle), "{:?}", text(&o));
    }
}
