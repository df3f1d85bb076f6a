//! The FrozenLake walkthrough of the ENAP paper's appendix ("Extended L* Algorithm").
//!
//! Two successful trajectories on the 4×4 map SFFF/FHFH/FFFH/HFFG (not slippery) share the
//! past c0 → c4 → c8 → c9, diverge at the decision point c9 (down to c13, or right to c10) and
//! meet again at c14 before the goal c15. Actions are one-hot in Gym's order [Left, Down, Right,
//! Up]; the goal step carries the all-zero action (the episode ends there).
//!
//! The setting is the appendix's own: a seeded, untrained random RNN encoder (hidden 64), τ_sim
//! 0.6, and the EQ of the paper's text (the action must be within 0.3 of the edge's *mean*
//! action), so the conflated decision point is found by a counterexample. The example prints the
//! hypothesis of every round (text table and DOT), then checks the final structure, and checks
//! that the window:1 encoder (which needs no counterexample) gives the same machine.
//!
//! Run: `cargo run --example frozenlake`

use enap::automata::{Pmm, StateId, SymbolIdx};
use enap::io::dataset::Dataset;
use enap::io::dot::{pmm_to_dot, DotOptions};
use enap::io::{to_json_string, AnyModel};
use enap::learn::extended::{learn_pmm, pmm_table, track_episode, ActionCheck, EncoderSpec, ExtendedConfig};

const DOWN: [f64; 4] = [0.0, 1.0, 0.0, 0.0];
const RIGHT: [f64; 4] = [0.0, 0.0, 1.0, 0.0];

fn config(encoder: EncoderSpec) -> ExtendedConfig {
    ExtendedConfig {
        encoder,
        seed: 0,
        action_check: ActionCheck::Mean,
        record_iterations: true,
        ..ExtendedConfig::default()
    }
}

/// The single successor of (q, c) with probability 1.
fn only(pmm: &Pmm, q: StateId, c: &str) -> StateId {
    let c = pmm.inputs().index_of(&c.to_string()).expect("symbol of the map");
    let d = pmm.distribution(q, c);
    assert_eq!(
        d.len(),
        1,
        "{} on {}: expected one successor, found {}",
        pmm.state(q).label,
        pmm.inputs().symbol(c),
        d.len()
    );
    assert!((d[0].prob - 1.0).abs() < 1e-12);
    d[0].to
}

fn sym(pmm: &Pmm, c: &str) -> SymbolIdx {
    pmm.inputs().index_of(&c.to_string()).expect("symbol of the map")
}

/// Checks the paper's final structure; returns (decision state, merged state before c15).
fn check_structure(pmm: &Pmm) -> (StateId, StateId) {
    // Shared past c0 -> c4 -> c8 -> (decision point, input c9).
    let q1 = only(pmm, pmm.initial(), "c0");
    let q2 = only(pmm, q1, "c4");
    let q3 = only(pmm, q2, "c8");
    // The branch at c9: two successors, one per action, each followed by its own next cell.
    let branch = pmm.distribution(q3, sym(pmm, "c9"));
    assert_eq!(branch.len(), 2, "the decision point branches in two");
    let mut by_next = Vec::new();
    for b in branch {
        let st = b.stats.as_ref().expect("learned edges carry statistics");
        assert!((b.prob - 0.5).abs() < 1e-12, "one trajectory each way");
        assert_eq!(st.nis.len(), 1);
        let next = pmm.inputs().symbol(st.nis[0]).clone();
        let expected = if next == "c13" { DOWN } else { RIGHT };
        assert_eq!(st.action_mean, expected.to_vec(), "τ1 goes down to c13, τ2 right to c10");
        by_next.push((next, b.to));
    }
    by_next.sort();
    let (lower, upper) = (by_next[1].1, by_next[0].1); // "c13" > "c10"
    assert_eq!(by_next[0].0, "c10");
    assert_eq!(by_next[1].0, "c13");
    assert_ne!(lower, upper);
    // The two paths, then convergence at c14 into one state before c15.
    let via13 = only(pmm, lower, "c13");
    let via10 = only(pmm, upper, "c10");
    assert_ne!(via13, via10, "c13 and c10 are different cells, different phases");
    let merged = only(pmm, via13, "c14");
    assert_eq!(merged, only(pmm, via10, "c14"), "the two paths converge at c14");
    let goal = only(pmm, merged, "c15");
    assert_eq!(pmm.enabled(goal).count(), 0, "the goal ends both episodes");
    assert_eq!(pmm.num_states(), 10);
    (q3, merged)
}

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data/frozenlake.jsonl");
    let data = Dataset::read(path).expect("the shipped dataset reads");

    let learned = learn_pmm(&data, &config(EncoderSpec::RandomRnn)).expect("learning succeeds");
    for it in &learned.iterations {
        println!("=== round {} (|U| = {}, {} states)", it.round, it.representatives, it.pmm.num_states());
        print!("{}", pmm_table(&it.pmm));
        print!("{}", pmm_to_dot(&it.pmm, &DotOptions::default()));
        match &it.counterexample {
            Some(c) => println!(
                "EQ fails on {} at step {}: counterexample ({}); {} new representative(s)\n",
                c.episode_id,
                c.step,
                c.prefix.join(", "),
                c.added
            ),
            None => println!("EQ passes on both trajectories\n"),
        }
    }
    let s = &learned.stats;
    println!(
        "final: {} states, {} transitions, {} rounds, {} merged by stable-phase pruning",
        s.states, s.transitions, s.rounds, s.merged_by_pruning
    );
    print!("{}", pmm_table(&learned.pmm));

    assert_eq!(learned.iterations.len(), 2, "one counterexample, then the EQ passes");
    let cex = learned.iterations[0].counterexample.as_ref().expect("round 1 fails the EQ");
    assert_eq!(cex.prefix, ["c0", "c4", "c8", "c9"]);
    assert!(learned.stats.eq_passed);
    let (decision, merged) = check_structure(&learned.pmm);
    println!(
        "decision point: {}, convergence state: {}",
        learned.pmm.state(decision).label,
        learned.pmm.state(merged).label
    );
    for e in 0..data.num_episodes() {
        let cfg = config(EncoderSpec::RandomRnn);
        assert_eq!(track_episode(&data, &learned.hypothesis, e, &cfg), None, "{} passes the EQ", data.episode_ids()[e]);
    }

    // Same bytes on a second run.
    let again = learn_pmm(&data, &config(EncoderSpec::RandomRnn)).expect("learning succeeds");
    assert_eq!(to_json_string(&AnyModel::Pmm(again.pmm)), to_json_string(&AnyModel::Pmm(learned.pmm.clone())));

    // The window encoder finds the same machine in one round.
    let window = learn_pmm(&data, &config(EncoderSpec::Window(1))).expect("learning succeeds");
    assert_eq!(window.stats.rounds, 1);
    check_structure(&window.pmm);
    println!("window:1 gives the same structure in {} round", window.stats.rounds);
}
