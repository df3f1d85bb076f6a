//! The paper's FrozenLake walkthrough (appendix "Extended L* Algorithm") round by round, as the
//! classical L* tables are in `lstar_walkthrough.rs`: with `--rules paper` on the appendix's two
//! episodes, the four hypotheses (text table with the round's counterexample, and DOT) as
//! snapshots, the text's claims checked by the example, and the same history through the CLI's
//! `--stats`.

mod support;

#[allow(dead_code)]
#[path = "../examples/frozenlake.rs"]
mod walkthrough;

use enap::io::dot::{pmm_to_dot, DotOptions};

#[test]
fn the_four_hypotheses_match_the_snapshots() {
    let l = walkthrough::paper_walkthrough();
    walkthrough::check_paper_walkthrough(&l);
    assert_eq!(l.iterations.len(), 4);
    support::snapshot_settings().bind(|| {
        for it in &l.iterations {
            insta::assert_snapshot!(format!("frozenlake_paper_iter{}_table", it.round), walkthrough::round_text(it));
            insta::assert_snapshot!(
                format!("frozenlake_paper_iter{}_dot", it.round),
                pmm_to_dot(&it.pmm, &DotOptions::default())
            );
        }
    });
}

#[test]
fn the_walkthrough_example_runs_and_checks_its_result() {
    walkthrough::main();
}

#[test]
fn the_cli_records_the_history_in_stats() {
    let dir = support::TempDir::new("frozenlake-paper");
    let stats = dir.file("stats.json");
    let seed = walkthrough::PAPER_SEED.to_string();
    let o = support::run_enap(&[
        "learn",
        "pmm",
        "--data",
        &support::root().join("examples/data/frozenlake-paper.jsonl").display().to_string(),
        "--rules",
        "paper",
        "--encoder",
        "random-rnn",
        "--seed",
        &seed,
        "--stats",
        &stats,
    ]);
    assert!(o.status.success(), "{}", support::output_text(&o).1);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(v["hypotheses"], serde_json::json!([2, 4, 6, 8]));
    assert_eq!(
        v["counterexamples"],
        serde_json::json!([
            ["c0", "c4", "c8"],
            ["c0", "c4", "c8", "c9", "c13"],
            ["c0", "c4", "c8", "c9", "c10", "c14"]
        ])
    );
    assert_eq!(v["reading"]["closedness"], "initial");
    assert_eq!(v["reading"]["support"], "similar");
    assert_eq!(v["states"], 8);
    // The same data under enap's default reading: one hypothesis, no counterexample.
    let o = support::run_enap(&[
        "learn",
        "pmm",
        "--data",
        &support::root().join("examples/data/frozenlake-paper.jsonl").display().to_string(),
        "--encoder",
        "random-rnn",
        "--seed",
        &seed,
        "--stats",
        &stats,
    ]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(v["hypotheses"], serde_json::json!([8]));
    assert_eq!(v["counterexamples"], serde_json::json!([]));
    assert_eq!(v["reading"]["closedness"], "all");
}

#[test]
fn each_switch_of_the_paper_reading_is_needed() {
    use enap::learn::extended::{learn_pmm, ActionCheck, CexRows, Closedness, Support};
    let data = walkthrough::paper_data();
    let run = |change: &dyn Fn(&mut enap::learn::extended::ExtendedConfig)| {
        let mut cfg = walkthrough::paper_config();
        change(&mut cfg);
        let l = learn_pmm(&data, &cfg).unwrap();
        (l.stats.hypotheses, l.stats.counterexamples.len(), l.stats.eq_passed)
    };
    // Full closedness or nearest support: no counterexample at all.
    assert_eq!(run(&|c| c.closedness = Closedness::All), (vec![8], 0, true));
    assert_eq!(run(&|c| c.support = Support::Nearest), (vec![2], 0, true));
    // Every new counterexample history: τ2's history after c9 becomes a ninth node.
    assert_eq!(run(&|c| c.cex_rows = CexRows::New), (vec![2, 4, 6, 9], 3, true));
    // The mean-action EQ: iteration 3 fails at c9, whose counterexample adds nothing.
    assert_eq!(run(&|c| c.action_check = ActionCheck::Mean), (vec![2, 4, 6], 3, false));
}
