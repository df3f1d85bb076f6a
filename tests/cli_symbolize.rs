//! `enap symbolize` and `enap learn pmm` on a dataset with features instead of input symbols.

mod support;

use support::{output_text as text, run_enap as enap};

fn pick_place() -> String {
    support::root().join("examples/data/pick-place-features.jsonl").display().to_string()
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
    let dir = support::TempDir::new("cli-symbolize");
    let out = dir.file("pp.jsonl");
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
    let dir = support::TempDir::new("cli-symbolize");
    let (dot, stats) = (dir.file("pp.dot"), dir.file("pp-stats.json"));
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
    let dir = support::TempDir::new("cli-symbolize");
    let stats = dir.file("pp-holdout.json");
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
        &dir.file("h.json"),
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
    let dir = support::TempDir::new("cli-symbolize");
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
        (
            &["symbolize", "--data", &pick_place(), "--noise", "drop"],
            "invalid value 'drop' for '--noise <own|nearest>'",
        ),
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
            "bad-features.jsonl:1: episode a, step 1: `features[0]` is NaN: expected a finite number",
        ),
        (
            r#"{"id":"a","steps":[{"features":[1.0,2.0],"action":[0]},{"features":[2.0],"action":[0]}]}"#,
            "episode a, step 1: ragged features",
        ),
    ] {
        let path = dir.file("bad-features.jsonl");
        std::fs::write(&path, content).unwrap();
        let o = enap(&["symbolize", "--data", &path]);
        assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
        assert!(text(&o).1.contains(needle), "{:?}", text(&o));
    }
}

#[test]
fn run_pmm_symbolizes_new_steps_with_the_saved_symbolizer() {
    let dir = support::TempDir::new("cli-symbolize");
    let (model, saved) = (dir.file("online.json"), dir.file("symbolizer.json"));
    let o = enap(&["learn", "pmm", "--data", &pick_place(), "--out", &model, "--save-symbolizer", &saved]);
    assert!(o.status.success(), "{:?}", text(&o));
    // ep07 fails its first grasp: reach, grasp, reach again, grasp, lift, place, release.
    let args =
        ["run", "pmm", &model, "--features", &pick_place(), "--symbolizer", &saved, "--episode", "ep07", "--json"];
    let o = enap(&args);
    assert!(o.status.success(), "{:?}", text(&o));
    let steps: Vec<serde_json::Value> = text(&o).0.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let mut states: Vec<&str> = Vec::new();
    for s in &steps {
        let q = s["next"].as_str().unwrap();
        if states.last() != Some(&q) {
            states.push(q);
        }
        assert_eq!(s["fallback"], false, "every step follows a learned edge");
    }
    assert_eq!(states, ["q1", "q2", "q1", "q2", "q3", "q4", "q5"]);
    // Online, each step goes to its nearest centroid: here the same symbols HDBSCAN gave.
    let symbolized = enap(&["symbolize", "--data", &pick_place()]);
    let ep07: serde_json::Value =
        serde_json::from_str(text(&symbolized).0.lines().find(|l| l.contains("\"ep07\"")).unwrap()).unwrap();
    let offline: Vec<&str> = ep07["steps"].as_array().unwrap().iter().map(|s| s["input"].as_str().unwrap()).collect();
    let online: Vec<&str> = steps.iter().map(|s| s["input"].as_str().unwrap()).collect();
    assert_eq!(online, offline);

    // A symbolizer for other features, or no symbolizer at all, is bad input.
    let narrow = dir.file("narrow.jsonl");
    let lines: Vec<String> = (0..24)
        .map(|i| format!(r#"{{"id":"n{i}","steps":[{{"features":[{}.0,0.5],"action":[0]}}]}}"#, (i % 2) * 10 + i % 3))
        .collect();
    std::fs::write(&narrow, lines.join("\n")).unwrap();
    let narrow_saved = dir.file("narrow-symbolizer.json");
    let o = enap(&[
        "symbolize",
        "--data",
        &narrow,
        "--min-cluster-size",
        "5",
        "--out",
        &dir.file("n.jsonl"),
        "--save-symbolizer",
        &narrow_saved,
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let o = enap(&["run", "pmm", &model, "--features", &pick_place(), "--symbolizer", &narrow_saved]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("episode ep00, step 0: feature vector: expected 2 values, got 8"), "{:?}", text(&o));
    std::fs::write(dir.file("broken.json"), r#"{"format": "enap.pmm"}"#).unwrap();
    let o = enap(&["run", "pmm", &model, "--features", &pick_place(), "--symbolizer", &dir.file("broken.json")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("not a valid enap.symbolizer file"), "{:?}", text(&o));
    let o = enap(&["run", "pmm", &model, "--features", &pick_place()]);
    assert_eq!(o.status.code(), Some(2), "--features needs --symbolizer");
    let o = enap(&["run", "pmm", &model, "--features", &pick_place(), "--symbolizer", &saved, "--episode", "ep99"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("no episode `ep99` (it has 40 episodes)"), "{:?}", text(&o));
}
