//! `enap learn pmm`, `enap run pmm` and `enap bench pmm-scale` end to end.

mod support;

use support::{output_text as text, run_enap as enap};

fn frozenlake() -> String {
    support::root().join("examples/data/frozenlake.jsonl").display().to_string()
}

#[test]
fn learn_pmm_writes_the_design_schema_and_stats() {
    let dir = support::TempDir::new("cli-pmm");
    let (out, stats) = (dir.file("fl.json"), dir.file("stats.json"));
    let o = enap(&[
        "learn",
        "pmm",
        "--data",
        &frozenlake(),
        "--encoder",
        "random-rnn",
        "--action-check",
        "mean",
        "--out",
        &out,
        "--stats",
        &stats,
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    // Success says what was learned and where it went.
    assert_eq!(
        text(&o).0,
        format!("learned a PMM with 10 states and 10 edges from 2 episodes (14 steps) in 2 rounds; wrote {out}\n")
    );
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["format"], "enap.pmm");
    assert_eq!(v["version"], 1);
    assert_eq!(v["initial"], 0);
    assert_eq!(v["outputs"], serde_json::json!([]));
    assert_eq!(v["states"].as_array().unwrap().len(), 10);
    let t = &v["transitions"][3];
    assert_eq!(t["from"], 3);
    assert_eq!(t["input"], "c9");
    assert_eq!(t["output"], serde_json::Value::Null);
    assert_eq!(t["prob"], 0.5);
    assert_eq!(t["count"], 1);
    assert_eq!(t["action_mean"], serde_json::json!([0.0, 1.0, 0.0, 0.0]));
    assert_eq!(t["nis"], serde_json::json!(["c13"]));
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["rounds"], 2);
    assert_eq!(s["states"], 10);
    assert_eq!(s["eq_passed"], true);
    assert_eq!(s["tau_sim"], 0.6);
}

#[test]
fn learn_pmm_is_byte_identical_and_writes_dot() {
    let dir = support::TempDir::new("cli-pmm");
    let a = enap(&["learn", "pmm", "--data", &frozenlake(), "--encoder", "random-rnn", "--seed", "3"]);
    let b = enap(&["learn", "pmm", "--data", &frozenlake(), "--encoder", "random-rnn", "--seed", "3"]);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
    let dot = dir.file("fl.dot");
    assert!(enap(&["learn", "pmm", "--data", &frozenlake(), "--out", &dot]).status.success());
    let d = std::fs::read_to_string(&dot).unwrap();
    assert!(d.contains(r#"q3 -> q4 [label="c9 / [0, 1, 0, 0] / 0.5 / {c13}"];"#), "{d}");
}

#[test]
fn learn_pmm_bad_input_exits_2_naming_the_place() {
    let bad = support::root().join("tests/data/datasets/ragged.jsonl").display().to_string();
    let o = enap(&["learn", "pmm", "--data", &bad]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("episode ep1, step 2"), "{:?}", text(&o));
    let o = enap(&["learn", "pmm", "--data", &frozenlake(), "--encoder", "embeddings"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("needs an `embedding`"), "{:?}", text(&o));
    let o = enap(&["learn", "pmm", "--data", &frozenlake(), "--encoder", "lstm"]);
    assert_eq!(o.status.code(), Some(2));
    let o = enap(&["learn", "pmm", "--data", &frozenlake(), "--tau-sim", "3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("tau_sim"), "{:?}", text(&o));
}

#[test]
fn run_pmm_prints_the_controller_trace() {
    let dir = support::TempDir::new("cli-pmm");
    let out = dir.file("run.json");
    assert!(enap(&["learn", "pmm", "--data", &frozenlake(), "--out", &out]).status.success());
    let o = enap(&["run", "pmm", &out, "--inputs", "c0,c4,c8,c9,c10,c14,c15", "--json"]);
    assert!(o.status.success(), "{:?}", text(&o));
    let lines: Vec<serde_json::Value> = text(&o).0.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let states: Vec<&str> = lines.iter().map(|l| l["next"].as_str().unwrap()).collect();
    assert_eq!(states, ["q1", "q2", "q3", "q5", "q7", "q8", "q9"], "c10 after c9 selects the upper branch");
    assert_eq!(lines[3]["a_base"], serde_json::json!([0.0, 0.5, 0.5, 0.0]));
    assert_eq!(lines[4]["a_base"], serde_json::json!([0.0, 1.0, 0.0, 0.0]));
    // An unseen (state, input) re-localises.
    let o = enap(&["run", "pmm", &out, "--inputs", "c0,c14"]);
    assert!(o.status.success());
    assert!(text(&o).0.contains("fallback"), "{:?}", text(&o));
    // Unknown symbol: exit 2.
    let o = enap(&["run", "pmm", &out, "--inputs", "c0,c99"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("`c99` is not an input"), "{:?}", text(&o));
}

/// The trace table keeps its columns aligned whatever the actions' signs and widths, and a
/// value that rounds to zero prints as `0.000`, never `-0.000`.
#[test]
fn run_pmm_table_columns_stay_aligned() {
    let dir = support::TempDir::new("cli-pmm");
    let data = dir.write(
        "neg.jsonl",
        concat!(
            r#"{"id": "e0", "steps": [{"input": "a", "action": [-0.25, -0.0001]}, "#,
            r#"{"input": "long-symbol", "action": [12.5, 0.5]}, {"input": "a", "action": [1.0, -3.0]}]}"#,
            "\n"
        ),
    );
    let model = dir.file("neg.json");
    assert!(enap(&["learn", "pmm", "--data", &data, "--encoder", "exact", "--out", &model]).status.success());
    let o = enap(&["run", "pmm", &model, "--inputs", "a,long-symbol,a"]);
    assert!(o.status.success(), "{:?}", text(&o));
    let table = text(&o).0;
    assert!(!table.contains("-0.000"), "{table}");
    assert!(table.contains("[-0.250, 0.000]"), "{table}");
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 4, "{table}");
    let next_at = lines[0].find("next").unwrap();
    for l in &lines[1..] {
        assert!(l.get(next_at..).is_some_and(|rest| rest.starts_with('q')), "`next` moved:\n{table}");
    }
}

#[test]
fn bench_pmm_scale_runs_small_sizes() {
    let o = enap(&["bench", "pmm-scale", "--steps", "2000,4000", "--dim", "16", "--naive-max", "4000", "--json"]);
    assert!(o.status.success(), "{:?}", text(&o));
    let rows: Vec<serde_json::Value> = text(&o).0.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1]["steps"], 4000);
    // 12 hidden phases (plus the empty history) are recovered from clean embeddings.
    assert_eq!(rows[1]["states"], 13);
    assert_eq!(rows[1]["eq_passed"], true);
}

/// Ten copies of the two FrozenLake episodes and one whose step 3 (from 0) takes an action no
/// demonstration takes at that cell.
fn frozenlake_with_an_odd_episode(dir: &support::TempDir) -> String {
    let lines: Vec<String> = std::fs::read_to_string(frozenlake()).unwrap().lines().map(str::to_owned).collect();
    let mut out = String::new();
    for k in 0..5 {
        for (i, l) in lines.iter().enumerate() {
            out += &l.replace(&format!("\"id\":\"tau{}\"", i + 1), &format!("\"id\":\"tau{}-{k}\"", i + 1));
            out.push('\n');
        }
    }
    let mut odd: serde_json::Value = serde_json::from_str(&lines[0]).unwrap();
    odd["id"] = "odd".into();
    odd["steps"][3]["action"] = serde_json::json!([1, 0, 0, 0]);
    out += &odd.to_string();
    out.push('\n');
    let path = dir.file("fl11.jsonl");
    std::fs::write(&path, out).unwrap();
    path
}

#[test]
fn learn_pmm_holdout_reports_the_episodes_it_cannot_explain() {
    let dir = support::TempDir::new("cli-pmm");
    let data = frozenlake_with_an_odd_episode(&dir);
    // The book runs this example on the shipped copy of the dataset.
    let shipped = support::root().join("tests/data/datasets/frozenlake-odd.jsonl");
    assert_eq!(std::fs::read_to_string(&data).unwrap(), std::fs::read_to_string(shipped).unwrap());
    let stats = dir.file("holdout-stats.json");
    let held_out = |seed: &str| {
        let o = enap(&[
            "learn",
            "pmm",
            "--data",
            &data,
            "--holdout",
            "0.3",
            "--seed",
            seed,
            "--out",
            &dir.file("h.json"),
            "--stats",
            &stats,
        ]);
        assert!(o.status.success(), "{:?}", text(&o));
        let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        (text(&o).1, s)
    };
    // Seed 0 trains on the odd episode: the three held-out copies are all explained.
    let (err, s) = held_out("0");
    assert_eq!(err.trim(), "held out 3 of 11 episodes (seed 0): 3 explained by the learned PMM");
    assert_eq!(s["episodes"], 8, "learned from the other 8");
    assert_eq!(s["held_out"]["ids"], serde_json::json!(["tau1-1", "tau1-3", "tau1-4"]));
    assert_eq!(s["held_out"]["explained"], 3);
    // Seed 9 holds it out: nothing learned takes that action at c9.
    let (err, s) = held_out("9");
    assert_eq!(
        err.trim(),
        "held out 3 of 11 episodes (seed 9): 2 explained by the learned PMM; not explained: odd at step 3"
    );
    assert_eq!(s["held_out"]["failures"], serde_json::json!([{"episode": "odd", "step": 3}]));
    assert_eq!(s["held_out"]["fraction"], 0.3);
    // Same seed, same split and the same model bytes.
    let model = std::fs::read(dir.file("h.json")).unwrap();
    assert_eq!(held_out("9").1["held_out"], s["held_out"]);
    assert_eq!(std::fs::read(dir.file("h.json")).unwrap(), model);
}

#[test]
fn learn_pmm_holdout_rejects_bad_fractions_and_single_episodes() {
    let dir = support::TempDir::new("cli-pmm");
    for bad in ["0", "1", "1.5", "-0.2", "NaN"] {
        let o = enap(&["learn", "pmm", "--data", &frozenlake(), &format!("--holdout={bad}")]);
        assert_eq!(o.status.code(), Some(2), "--holdout {bad}: {:?}", text(&o));
        assert!(text(&o).1.contains("strictly between 0 and 1"), "{:?}", text(&o));
    }
    let one = dir.file("one.jsonl");
    std::fs::write(&one, std::fs::read_to_string(frozenlake()).unwrap().lines().next().unwrap()).unwrap();
    let o = enap(&["learn", "pmm", "--data", &one, "--holdout", "0.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("at least 2 episodes, the dataset has 1"), "{:?}", text(&o));
}
