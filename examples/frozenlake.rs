//! The FrozenLake walkthrough of the ENAP paper's appendix ("Extended L* Algorithm"), twice.
//!
//! Two successful trajectories on the 4×4 map SFFF/FHFH/FFFH/HFFG (not slippery) share the
//! past c0 → c4 → c8 → c9, diverge at the decision point c9 (down to c13, or right to c10) and
//! meet again at c14 before the goal c15. Actions are one-hot in Gym's order [Left, Down, Right,
//! Up].
//!
//! 1. **The paper's rounds** (`--rules paper`): the appendix's own episodes
//!    (`examples/data/frozenlake-paper.jsonl`, six steps each, ending with the move out of c14), a
//!    seeded untrained random RNN (seed 13), τ_sim 0.6 and the reading of Algorithm 1 under which
//!    the text can happen ([`ExtendedConfig::paper`]). It prints the four hypotheses and three
//!    counterexamples and checks each against the appendix's text.
//! 2. **enap's default reading** on `examples/data/frozenlake.jsonl` (the same episodes plus a goal
//!    step c15 with the all-zero action), with the EQ of the paper's text (the action must be
//!    within 0.3 of the edge's *mean*): two rounds and a 10-state machine; the window:1 encoder
//!    gives the same machine in one round.
//!
//! Run: `cargo run --example frozenlake`

use enap::automata::{Pmm, StateId, SymbolIdx};
use enap::io::dataset::Dataset;
use enap::io::dot::{pmm_to_dot, DotOptions};
use enap::io::{to_json_string, AnyModel};
use enap::learn::extended::{
    learn_pmm, pmm_table, track_episode, ActionCheck, EncoderSpec, ExtendedConfig, LearnedPmm,
};

const DOWN: [f64; 4] = [0.0, 1.0, 0.0, 0.0];
const RIGHT: [f64; 4] = [0.0, 0.0, 1.0, 0.0];

fn config(encoder: EncoderSpec) -> ExtendedConfig {
    let mut config = ExtendedConfig::default();
    config.encoder = encoder;
    config.seed = 0;
    config.action_check = ActionCheck::Mean;
    config.record_iterations = true;
    config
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

/// The seed of the random RNN for the paper's walkthrough: the first seed (of 0–499; 57 of them
/// do) whose untrained RNN gives every step the appendix describes, self-loop at q4 included.
pub const PAPER_SEED: u64 = 13;

/// The appendix's two episodes, as printed: six steps each, ending with the move out of c14.
pub fn paper_data() -> Dataset {
    Dataset::read(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data/frozenlake-paper.jsonl"))
        .expect("the shipped dataset reads")
}

/// The configuration of the paper's walkthrough: [`ExtendedConfig::paper`] with the random RNN.
pub fn paper_config() -> ExtendedConfig {
    let mut cfg = ExtendedConfig::paper();
    cfg.encoder = EncoderSpec::RandomRnn;
    cfg.seed = PAPER_SEED;
    cfg.record_iterations = true;
    cfg
}

/// The paper's walkthrough, every round recorded.
pub fn paper_walkthrough() -> LearnedPmm {
    learn_pmm(&paper_data(), &paper_config()).expect("learning succeeds")
}

/// The round's hypothesis as a text table followed by its counterexample (or "EQ passes").
pub fn round_text(it: &enap::learn::extended::IterationSnapshot) -> String {
    let cex = match &it.counterexample {
        Some(c) => format!("counterexample in {} at step {}: ({})\n", c.episode_id, c.step, c.prefix.join(", ")),
        None => "EQ passes\n".to_string(),
    };
    pmm_table(&it.pmm) + &cex
}

/// The successors of `q` on `c`, as state numbers.
fn succ(pmm: &Pmm, q: u32, c: &str) -> Vec<u32> {
    match pmm.inputs().index_of(&c.to_string()) {
        Some(c) => pmm.distribution(StateId(q), c).iter().map(|b| b.to.0).collect(),
        None => Vec::new(),
    }
}

/// Checks the four hypotheses and three counterexamples against the appendix's text.
pub fn check_paper_walkthrough(l: &LearnedPmm) {
    let words = |w: &[&str]| w.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(l.stats.hypotheses, [2, 4, 6, 8], "four hypotheses: q0..q1, ..q3, ..q5, ..q7");
    assert_eq!(
        l.stats.counterexamples,
        [
            words(&["c0", "c4", "c8"]),
            words(&["c0", "c4", "c8", "c9", "c13"]),
            words(&["c0", "c4", "c8", "c9", "c10", "c14"])
        ]
    );
    let ids: Vec<&str> =
        l.iterations.iter().filter_map(|it| it.counterexample.as_ref()).map(|c| c.episode_id.as_str()).collect();
    assert_eq!(ids, ["tau1", "tau1", "tau2"], "τ1 fails twice, then τ2");
    let h: Vec<&Pmm> = l.iterations.iter().map(|it| &it.pmm).collect();
    // Iteration 1: q1 (history c0), and the hypothesis only loops at q1.
    assert_eq!(succ(h[0], 0, "c0"), [1]);
    assert_eq!(succ(h[0], 1, "c4"), [1], "the self-loop at q1");
    assert_eq!(h[0].num_branches(), 2);
    // Iteration 2: the linear chain up to c9, nothing on c13 or c10.
    assert_eq!((succ(h[1], 0, "c0"), succ(h[1], 1, "c4"), succ(h[1], 2, "c8")), (vec![1], vec![2], vec![3]));
    assert!((0..4).all(|q| succ(h[1], q, "c13").is_empty() && succ(h[1], q, "c10").is_empty()));
    // Iteration 3: the decision point q4, with c13 -> q5 and a self-loop on c10.
    assert_eq!(succ(h[2], 3, "c9"), [4]);
    assert_eq!(succ(h[2], 4, "c13"), [5]);
    assert_eq!(succ(h[2], 4, "c10"), [4], "the self-loop at q4 on c10");
    assert!(succ(h[2], 4, "c14").is_empty(), "why τ2 fails at c14");
    // Iteration 4: q6 after c10; q5 and q6 both reach q7 on c14; the EQ passes.
    assert_eq!(succ(h[3], 4, "c13"), [5]);
    assert_eq!(succ(h[3], 4, "c10"), [6]);
    assert_eq!((succ(h[3], 5, "c14"), succ(h[3], 6, "c14")), (vec![7], vec![7]), "convergence at q7");
    assert!(l.iterations[3].counterexample.is_none() && l.stats.eq_passed);
    // Pruning has nothing to merge (no self-loop is left): the final machine is iteration 4.
    assert_eq!(l.stats.merged_by_pruning, 0);
    assert_eq!(&l.pmm, h[3]);
}

/// Part 1: the paper's rounds.
fn paper_part() {
    let learned = paper_walkthrough();
    println!("=== The paper's walkthrough: --rules paper --encoder random-rnn --seed {PAPER_SEED}\n");
    for it in &learned.iterations {
        println!("--- iteration {} (|U| = {}, {} states)", it.round, it.representatives, it.pmm.num_states());
        print!("{}", round_text(it));
        print!("{}", pmm_to_dot(&it.pmm, &DotOptions::default()));
        println!();
    }
    check_paper_walkthrough(&learned);
    println!("hypotheses {:?}; counterexamples {:?}\n", learned.stats.hypotheses, learned.stats.counterexamples);
}

/// Runs both parts and checks them.
pub fn main() {
    paper_part();
    println!("=== enap's default reading (--action-check mean) on frozenlake.jsonl\n");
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
