//! The ENAP paper's L* walkthrough (appendix "L* Algorithm"), table by table, as snapshots.
//! The tables must read as the paper prints them: T1 (initial and closed), T2 after the
//! counterexample `bb`, T3 after `abb`, ending with 4 states.

mod support;

#[allow(dead_code)]
#[path = "../examples/lstar_walkthrough.rs"]
mod walkthrough;

use enap::automata::DetMachine;

#[test]
fn the_walkthrough_tables_match_the_paper() {
    let w = walkthrough::walkthrough();
    let names: Vec<&str> = w.tables.iter().map(|(n, _)| *n).collect();
    assert_eq!(names, ["T1_initial", "T1_closed", "T2", "T3"]);
    support::snapshot_settings().bind(|| {
        for (name, table) in &w.tables {
            insta::assert_snapshot!(format!("lstar_walkthrough_{name}"), table);
        }
    });
    assert_eq!(w.hypothesis.num_states(), 4);
}

#[test]
fn the_walkthrough_example_runs_and_checks_its_result() {
    walkthrough::main();
}
