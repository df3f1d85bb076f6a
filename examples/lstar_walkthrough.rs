//! The ENAP paper's L* walkthrough (appendix "L* Algorithm"): learning the DFA that accepts
//! strings with an even number of a's and an even number of b's, with Angluin's
//! counterexample handling (every prefix of a counterexample becomes a row).
//!
//! Run it with `cargo run --example lstar_walkthrough`. It prints the tables T1 (initial and
//! closed), T2 and T3 as the paper shows them and checks that the result has 4 states and is
//! equivalent to the target.

use enap::automata::{DetMachine, Dfa, DfaBuilder, SymbolIdx};
use enap::learn::{Counterexample, LStar, LStarConfig, Learner, MachineOracle, MembershipOracle, PerfectOracle};

/// The target: even number of a's and even number of b's.
pub fn target() -> Dfa<char> {
    let mut b = DfaBuilder::new();
    b.set_accepting("ee", true);
    for (from, a, bb) in [("ee", "oe", "eo"), ("oe", "ee", "oo"), ("eo", "oo", "ee"), ("oo", "eo", "oe")] {
        b.add_transition(from, 'a', a).expect("deterministic");
        b.add_transition(from, 'b', bb).expect("deterministic");
    }
    b.build("ee").expect("valid")
}

/// The tables of the walkthrough, titled as in the paper, and the final hypothesis.
pub struct Walkthrough {
    /// (name, table) in order: T1 initial, T1 closed, T2, T3.
    pub tables: Vec<(&'static str, String)>,
    /// The learned automaton.
    pub hypothesis: Dfa<char>,
}

/// Replays the walkthrough: the paper's counterexamples are `bb` (against M1) and `abb`
/// (against M2); each is checked to really be a counterexample before it is used.
pub fn walkthrough() -> Walkthrough {
    let target = target();
    let mut system = MachineOracle::symbols(&target);
    let mut learner = LStar::<Dfa<char>>::new(target.inputs().clone(), LStarConfig::angluin());
    let mut tables = Vec::new();
    learner.initialize(&mut system).expect("the target answers every query");
    tables.push(("T1_initial", learner.render_table("T1")));
    learner.stabilize(&mut system).expect("the target answers every query");
    tables.push(("T1_closed", learner.render_table("T1")));
    for (name, title, word) in [("T2", "T2", "bb"), ("T3", "T3", "abb")] {
        let input: Vec<SymbolIdx> = word.chars().map(|c| target.inputs().index_of(&c).expect("a or b")).collect();
        let output = system.answer_one(&input).expect("the target answers every query");
        let accepted_by_hypothesis =
            learner.hypothesis().expect("started").accepts(&word.chars().collect::<Vec<_>>()).expect("complete");
        assert_ne!(accepted_by_hypothesis, *output.last().expect("non-empty"), "{word} must be a counterexample");
        let changed = learner.refine(&Counterexample { input, output }, &mut system).expect("answers");
        assert!(changed, "the counterexample {word} changes the hypothesis");
        tables.push((name, learner.render_table(title)));
    }
    Walkthrough { tables, hypothesis: learner.hypothesis().expect("started").clone() }
}

pub fn main() {
    let w = walkthrough();
    for (_, table) in &w.tables {
        println!("{table}");
    }
    let target = target();
    assert_eq!(w.hypothesis.num_states(), 4, "the final hypothesis has 4 states");
    let perfect = PerfectOracle::symbols(&target);
    assert!(perfect.shortest_counterexample(&w.hypothesis).is_none(), "M3 is equivalent to the target");
    println!(
        "M3 has {} states and accepts exactly the strings with an even number of a's and b's.",
        w.hypothesis.num_states()
    );
}
