//! Bounded model checking with Z3 agrees with the explicit checkers (feature `smt`).
#![cfg(feature = "smt")]

use enap::automata::{Alphabet, Mealy, MealyBuilder};
use enap::check::ltl::{check_ltl, lasso_violates};
use enap::check::ltlf::{check_ltlf, run_violates, RunEnd};
use enap::check::smt::{bmc_ltl, bmc_ltlf};
use enap::check::spec::parse_formula;
use enap::check::system::TransitionSystem;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const ATOMS: [&str; 4] = ["in = a", "in = b", "out = x", "state = s0"];

fn random_formula(rng: &mut ChaCha8Rng, depth: u32) -> String {
    if depth == 0 || rng.random_bool(0.3) {
        return format!("({})", ATOMS[rng.random_range(0..ATOMS.len())]);
    }
    let a = random_formula(rng, depth - 1);
    match rng.random_range(0..10) {
        0 => format!("!{a}"),
        1 => format!("X {a}"),
        2 => format!("WX {a}"),
        3 => format!("F {a}"),
        4 => format!("G {a}"),
        k => {
            let b = random_formula(rng, depth - 1);
            format!("({a} {} {b})", ["&", "|", "U", "R", "W"][(k - 5) as usize])
        }
    }
}

fn random_mealy(rng: &mut ChaCha8Rng, n: usize, partial: bool) -> Mealy {
    let mut b: MealyBuilder =
        MealyBuilder::with_alphabets(Alphabet::new(["a".into(), "b".into()]), Alphabet::new(["x".into(), "y".into()]));
    for s in 0..n {
        b.add_state(&format!("s{s}"));
        for i in ["a", "b"] {
            if partial && rng.random_bool(0.3) {
                continue;
            }
            let t = rng.random_range(0..n);
            let o = if rng.random_bool(0.5) { "x" } else { "y" };
            b.add_transition(&format!("s{s}"), i, o, &format!("s{t}")).unwrap();
        }
    }
    b.build("s0").unwrap()
}

#[test]
fn bmc_ltl_is_sound_and_finds_short_lassos() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut found = 0;
    for round in 0..60 {
        let m = random_mealy(&mut rng, 3, round % 3 == 0);
        let sys = TransitionSystem::from_det(&m);
        let text = random_formula(&mut rng, 3);
        let f = parse_formula(&text).unwrap();
        let explicit = check_ltl(&sys, &f).unwrap();
        let bmc = bmc_ltl(&sys, &f, 6).unwrap();
        match &bmc.counterexample {
            Some(run) => {
                assert!(!explicit.holds, "round {round}: BMC found a counterexample to {text}, which holds");
                assert!(run.is_valid(&sys));
                if run.is_lasso() {
                    assert!(lasso_violates(&sys, &f, run).unwrap(), "round {round}: {text}");
                }
                found += 1;
            }
            None => {
                if let Some(l) = &explicit.counterexample {
                    assert!(
                        l.prefix.len() + l.cycle.len() > 6,
                        "round {round}: {text}: a lasso within the bound exists"
                    );
                }
            }
        }
    }
    assert!(found > 15, "{found}");
}

#[test]
fn bmc_ltlf_matches_the_explicit_shortest_violation() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for round in 0..60 {
        let m = random_mealy(&mut rng, 3, round % 2 == 0);
        let sys = TransitionSystem::from_det(&m);
        let text = random_formula(&mut rng, 3);
        let f = parse_formula(&text).unwrap();
        let end = if round % 4 == 1 { RunEnd::Deadlock } else { RunEnd::Any };
        let explicit = check_ltlf(&sys, &f, &end).unwrap().counterexample;
        let bmc = bmc_ltlf(&sys, &f, &end, 5).unwrap().counterexample;
        match (&explicit, &bmc) {
            (Some(e), Some(b)) if e.prefix.len() <= 5 => {
                assert_eq!(e.prefix.len(), b.prefix.len(), "round {round}: {text}: both are shortest");
                assert!(run_violates(&sys, &f, b).unwrap());
            }
            (Some(e), None) => assert!(e.prefix.len() > 5, "round {round}: {text}"),
            (None, Some(_)) => panic!("round {round}: {text} holds but BMC found a violation"),
            _ => {}
        }
    }
}
