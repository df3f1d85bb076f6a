//! LTL and LTLf verdicts on hand-made machines, the golden Markov chain, re-checked
//! counterexamples, and brute-force cross-checks on random machines and formulas.

use enap::automata::{
    Alphabet, DfaBuilder, Mealy, MealyBuilder, MooreBuilder, Pmm, PmmBranch, PmmState, StateId, SymbolIdx,
};
use enap::check::counterexample;
use enap::check::ltl::{check_ltl, lasso_violates};
use enap::check::ltlf::{check_ltlf, eval_on_trace, run_violates, LtlfAutomaton, RunEnd};
use enap::check::spec::{parse_formula, Atom, Formula};
use enap::check::system::{Labeller, TransitionSystem};
use enap::check::{Run, RunStep};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// s0 -req/wait-> s1 -req/ack-> s0, and `idle/none` self-loops everywhere.
fn req_ack() -> Mealy {
    let mut b: MealyBuilder = MealyBuilder::new();
    b.add_transition("s0", "req", "wait", "s1").unwrap();
    b.add_transition("s1", "req", "ack", "s0").unwrap();
    b.add_transition("s0", "idle", "none", "s0").unwrap();
    b.add_transition("s1", "idle", "none", "s1").unwrap();
    b.build("s0").unwrap()
}

fn ltl(sys: &TransitionSystem, f: &str) -> (bool, Option<Run>) {
    let p = parse_formula(f).unwrap();
    let out = check_ltl(sys, &p).unwrap();
    if let Some(run) = &out.counterexample {
        assert!(run.is_valid(sys), "{f}: the lasso is a run of the model");
        assert!(run.is_lasso(), "{f}: LTL counterexamples are lassos");
        assert!(lasso_violates(sys, &p, run).unwrap(), "{f}: the lasso violates the formula");
    }
    (out.holds, out.counterexample)
}

fn ltlf(sys: &TransitionSystem, f: &str, end: &RunEnd) -> (bool, Option<Run>) {
    let p = parse_formula(f).unwrap();
    let out = check_ltlf(sys, &p, end).unwrap();
    if let Some(run) = &out.counterexample {
        assert!(run.is_valid(sys), "{f}: the counterexample is a run of the model");
        assert!(run_violates(sys, &p, run).unwrap(), "{f}: the run violates the formula");
    }
    (out.holds, out.counterexample)
}

#[test]
fn ltl_verdicts_on_a_mealy_machine() {
    let sys = TransitionSystem::from_det(&req_ack());
    let (holds, cex) = ltl(&sys, "G (in = req -> F out = ack)");
    assert!(!holds);
    let cex = cex.unwrap();
    // Shortest violation: one request answered `wait`, then idle forever.
    assert_eq!(counterexample::to_words(&sys, &cex), "req/wait, then (idle/none)^ω");
    assert!(ltl(&sys, "G (out = wait -> state = s0)").0);
    assert!(ltl(&sys, "G (out = ack -> X (state = s0))").0);
    assert!(ltl(&sys, "G (state = s1 & in = req -> out = ack)").0);
    assert!(!ltl(&sys, "G F in = req").0);
    assert!(ltl(&sys, "G (F in = req) -> G F out = ack | G F out = wait").0);
    assert!(ltl(&sys, "true").0);
    assert!(!ltl(&sys, "false").0);
    assert!(ltl(&sys, "out = wait R (out != ack)").0);
    assert!(!ltl(&sys, "out = ack R (out != wait)").0);
    assert!(ltl(&sys, "(out != ack) W out = wait").0);
    // The first step starts in s0, where `ack` is impossible.
    assert!(ltl(&sys, "out != ack").0);
    assert!(!ltl(&sys, "X out != ack").0);
}

#[test]
fn golden_markov_chain_holds_almost_surely_but_fails_on_a_path() {
    // s0 ("req") -> s0 or s1 with 1/2 each; s1 ("ack") -> s0. With probability 1 the chain
    // visits s1 infinitely often, so G(req -> F ack) holds almost surely; the path that stays
    // in s0 forever violates it, and qualitative LTL reports exactly that lasso.
    let inputs = Alphabet::new(["step".to_string()]);
    let outputs: Alphabet<String> = Alphabet::default();
    let st = |label: &str, prop: &str| PmmState { label: label.into(), props: vec![prop.into()] };
    let br = |to: u32, prob: f64| PmmBranch { output: None, to: StateId(to), prob, stats: None };
    let dist = vec![vec![br(0, 0.5), br(1, 0.5)], vec![br(0, 1.0)]];
    let pmm = Pmm::from_parts(inputs, outputs, StateId(0), vec![st("s0", "req"), st("s1", "ack")], dist).unwrap();
    let sys = TransitionSystem::from_pmm(&pmm);
    let (holds, cex) = ltl(&sys, "G (\"req\" -> F \"ack\")");
    assert!(!holds);
    let cex = cex.unwrap();
    // The run stays in s0 (the automaton needs one step to commit to "never ack").
    assert!(cex.prefix.iter().chain(&cex.cycle).all(|s| sys.step(s.step).to == StateId(0) && s.from == StateId(0)));
    assert_eq!(cex.cycle.len(), 1);
    assert_eq!(sys.state_name(cex.cycle[0].from), "s0");
    assert_eq!(sys.step(cex.cycle[0].step).to, StateId(0));
    // The cycle has probability 1/2 < 1 per round: followed forever with probability 0.
    let cycle_prob: f64 = cex.cycle.iter().map(|s| sys.step(s.step).prob).product();
    assert_eq!(cycle_prob, 0.5);
    assert!(ltl(&sys, "G F \"req\"").0);
    assert!(!ltl(&sys, "G F \"ack\"").0);
    assert!(ltl(&sys, "G (\"ack\" -> X \"req\")").0);
}

#[test]
fn moore_outputs_and_dfa_acceptance_are_state_propositions() {
    let mut b: MooreBuilder = MooreBuilder::new();
    b.set_output("q0", "low");
    b.set_output("q1", "high");
    b.add_transition("q0", "up", "q1").unwrap();
    b.add_transition("q1", "down", "q0").unwrap();
    b.add_transition("q1", "up", "q1").unwrap();
    let m = b.build("q0").unwrap();
    let sys = TransitionSystem::from_det(&m);
    assert!(ltl(&sys, "out = low").0);
    assert!(ltl(&sys, "G (out = low -> in = up)").0);
    assert!(ltl(&sys, "G (in = down -> out = high & X out = low)").0);
    assert!(!ltl(&sys, "F G out = low").0);

    let mut d: DfaBuilder<char> = DfaBuilder::new();
    d.set_accepting("e", true);
    d.set_accepting("o", false);
    d.add_transition("e", 'a', "o").unwrap();
    d.add_transition("o", 'a', "e").unwrap();
    let dfa = d.build("e").unwrap();
    let sys = TransitionSystem::from_det(&dfa);
    assert!(ltl(&sys, "accepting & G (accepting <-> X !accepting)").0);
    assert!(!ltl(&sys, "G accepting").0);
    assert!(ltlf(&sys, "F accepting", &RunEnd::Any).0);
    let (holds, cex) = ltlf(&sys, "G accepting", &RunEnd::Any);
    assert!(!holds);
    assert_eq!(counterexample::to_words(&sys, &cex.unwrap()), "a, ending in o");
}

#[test]
fn finite_maximal_runs_do_not_count_for_ltl() {
    // s0 -a/x-> s1 and s1 has no input enabled: there is no infinite run at all.
    let mut b: MealyBuilder = MealyBuilder::new();
    b.add_transition("s0", "a", "x", "s1").unwrap();
    b.add_state("s1");
    let m = b.build("s0").unwrap();
    let sys = TransitionSystem::from_det(&m);
    assert!(ltl(&sys, "false").0, "no infinite run: every LTL formula holds vacuously");
    // LTLf sees the finite runs: the empty one (just s0) and s0 -a-> s1.
    assert!(!ltlf(&sys, "F out = x", &RunEnd::Any).0);
    assert!(ltlf(&sys, "F out = x", &RunEnd::Deadlock).0);
    assert!(ltlf(&sys, "F state = s1", &RunEnd::Deadlock).0);
    assert!(!ltlf(&sys, "X out = x", &RunEnd::Deadlock).0, "the last position has no output");
    assert!(ltlf(&sys, "WX WX false", &RunEnd::Deadlock).0);
    assert!(!ltlf(&sys, "X X true", &RunEnd::Deadlock).0);
}

#[test]
fn ltlf_on_a_task_pmm_with_episode_ends() {
    // start --pick--> holding --place--> done (or --drop--> start with prob 0.2).
    let inputs = Alphabet::new(["pick".to_string(), "place".to_string()]);
    let outputs = Alphabet::new(["ok".to_string(), "drop".to_string()]);
    let st = |label: &str, props: &[&str]| PmmState {
        label: label.into(),
        props: props.iter().map(|p| p.to_string()).collect(),
    };
    let br = |o: u32, to: u32, prob: f64| PmmBranch { output: Some(SymbolIdx(o)), to: StateId(to), prob, stats: None };
    let dist = vec![vec![br(0, 1, 1.0)], vec![], vec![], vec![br(0, 2, 0.8), br(1, 0, 0.2)], vec![], vec![]];
    let pmm = Pmm::from_parts(
        inputs,
        outputs,
        StateId(0),
        vec![st("start", &[]), st("holding", &["grasped"]), st("done", &["goal"])],
        dist,
    )
    .unwrap();
    let sys = TransitionSystem::from_pmm(&pmm);
    let done = RunEnd::Prop("goal".into());
    assert!(ltlf(&sys, "F \"goal\"", &done).0);
    assert!(ltlf(&sys, "G (in = place -> \"grasped\")", &done).0);
    assert!(ltlf(&sys, "!\"grasped\" U in = pick", &done).0);
    let (holds, cex) = ltlf(&sys, "G out != drop", &done);
    assert!(!holds);
    assert_eq!(counterexample::to_words(&sys, &cex.unwrap()), "pick/ok place/drop pick/ok place/ok, ending in done");
    assert!(!ltlf(&sys, "F \"goal\"", &RunEnd::Any).0);
    assert!(ltlf(&sys, "F \"goal\"", &RunEnd::Deadlock).0);
}

// ---- brute-force cross-checks -------------------------------------------------------------

const ATOMS: [&str; 5] = ["in = a", "in = b", "out = x", "out = y", "state = s0"];

fn random_formula(rng: &mut ChaCha8Rng, depth: u32) -> String {
    if depth == 0 || rng.random_bool(0.25) {
        return match rng.random_range(0..8) {
            0 => "true".into(),
            1 => "false".into(),
            i => format!("({})", ATOMS[(i as usize - 2) % ATOMS.len()]),
        };
    }
    let a = random_formula(rng, depth - 1);
    match rng.random_range(0..12) {
        0 => format!("!{a}"),
        1 => format!("X {a}"),
        2 => format!("WX {a}"),
        3 => format!("F {a}"),
        4 => format!("G {a}"),
        k => {
            let b = random_formula(rng, depth - 1);
            let op = ["&", "|", "->", "<->", "U", "R", "W"][(k - 5) as usize];
            format!("({a} {op} {b})")
        }
    }
}

fn random_mealy(rng: &mut ChaCha8Rng, n: usize, partial: bool) -> Mealy {
    let mut b: MealyBuilder =
        MealyBuilder::with_alphabets(Alphabet::new(["a".into(), "b".into()]), Alphabet::new(["x".into(), "y".into()]));
    b.add_state("s0");
    for s in 0..n {
        for i in ["a", "b"] {
            if partial && rng.random_bool(0.3) {
                continue;
            }
            let t = rng.random_range(0..n);
            let o = if rng.random_bool(0.5) { "x" } else { "y" };
            b.add_transition(&format!("s{s}"), i, o, &format!("s{t}")).unwrap();
        }
        b.add_state(&format!("s{s}"));
    }
    b.build("s0").unwrap()
}

/// All runs of exactly `len` steps from the initial state.
fn runs_of_length(sys: &TransitionSystem, len: usize) -> Vec<Vec<RunStep>> {
    let mut out = vec![Vec::new()];
    for _ in 0..len {
        let mut next = Vec::new();
        for r in &out {
            let q = r.last().map_or(sys.initial(), |s: &RunStep| sys.step(s.step).to);
            for id in sys.step_range(q) {
                let mut r2 = r.clone();
                r2.push(RunStep { from: q, step: id });
                next.push(r2);
            }
        }
        out = next;
    }
    out
}

#[test]
fn ltl_agrees_with_brute_force_lassos_on_random_machines() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut violated = 0;
    for round in 0..150 {
        let m = random_mealy(&mut rng, 3, round % 3 == 0);
        let sys = TransitionSystem::from_det(&m);
        let f = random_formula(&mut rng, 3);
        let (holds, _) = ltl(&sys, &f);
        // Every lasso with a prefix of <= 2 steps and a cycle of <= 3 steps.
        let p = parse_formula(&f).unwrap();
        let mut brute_violation = false;
        'search: for plen in 0..=2 {
            for cyc_len in 1..=3 {
                for r in runs_of_length(&sys, plen + cyc_len) {
                    let end = r.get(plen).map(|s| s.from).unwrap();
                    let last = sys.step(r.last().unwrap().step).to;
                    if last != end {
                        continue;
                    }
                    let run = Run { prefix: r[..plen].to_vec(), cycle: r[plen..].to_vec(), end };
                    if lasso_violates(&sys, &p, &run).unwrap() {
                        brute_violation = true;
                        break 'search;
                    }
                }
            }
        }
        if brute_violation {
            assert!(!holds, "round {round}: {f} has a violating lasso but was reported to hold");
            violated += 1;
        }
    }
    assert!(violated > 30, "the random formulas exercise violations ({violated})");
}

#[test]
fn ltlf_agrees_with_brute_force_runs_on_random_machines() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut violated = 0;
    for round in 0..150 {
        let m = random_mealy(&mut rng, 3, round % 2 == 0);
        let sys = TransitionSystem::from_det(&m);
        let f = random_formula(&mut rng, 3);
        let (holds, cex) = ltlf(&sys, &f, &RunEnd::Any);
        let p = parse_formula(&f).unwrap();
        let brute = (0..=4).flat_map(|len| runs_of_length(&sys, len)).find(|r| {
            let run = Run::finite(&sys, r.clone());
            run_violates(&sys, &p, &run).unwrap()
        });
        match brute {
            Some(r) => {
                assert!(!holds, "round {round}: {f} is violated by a run of {} steps", r.len());
                assert!(cex.unwrap().prefix.len() <= r.len(), "BFS finds a shortest violation");
                violated += 1;
            }
            None => {
                if let Some(c) = cex {
                    assert!(c.prefix.len() > 4, "round {round}: {f}: violations up to 4 steps were all found");
                }
            }
        }
    }
    assert!(violated > 30, "the random formulas exercise violations ({violated})");
}

#[test]
fn ltlf_automaton_matches_the_semantics_on_random_words() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let props = ["p", "q", "r"];
    let bit_of = |a: &Atom| match a {
        Atom::Prop(p) => props.iter().position(|x| x == p).unwrap() as u32,
        _ => unreachable!("only propositions"),
    };
    for _ in 0..300 {
        let text = random_formula(&mut rng, 4)
            .replace("in = a", "\"p\"")
            .replace("in = b", "\"q\"")
            .replace("out = x", "\"r\"")
            .replace("out = y", "\"p\" & \"q\"")
            .replace("state = s0", "\"q\" | \"r\"");
        let f: Formula = parse_formula(&text).unwrap().formula;
        let mut aut = LtlfAutomaton::new(&f, &bit_of);
        for _ in 0..20 {
            let len = rng.random_range(1..7);
            let word: Vec<u64> = (0..len).map(|_| rng.random_range(0..8)).collect();
            assert_eq!(aut.accepts(&word), eval_on_trace(&f, &bit_of, &word), "{text} on {word:?}");
        }
    }
}

#[test]
fn unknown_atoms_are_errors_pointing_at_them() {
    let sys = TransitionSystem::from_det(&req_ack());
    let err = |f: &str| {
        let p = parse_formula(f).unwrap();
        Labeller::new(&sys, &p).unwrap_err()
    };
    let e = err("G (in = req -> F out = ackk)");
    assert_eq!(e.column(), 18);
    assert!(e.message().starts_with("unknown output `ackk`; the model's outputs are `wait`, `ack`, `none`"), "{e}");
    let e = err("F in = reqq");
    assert_eq!(e.column(), 3);
    assert!(e.message().contains("unknown input `reqq`"));
    let e = err("G !\"unsafe\"");
    assert_eq!(e.column(), 4);
    assert!(e.message().contains("this mealy has no state propositions"), "{e}");
    assert_eq!(err("state = s9").column(), 1);
}

#[test]
fn pmm_counterexamples_list_the_demonstrations_behind_each_edge() {
    use enap::automata::{EdgeStats, Provenance};
    let inputs = Alphabet::new(["go".to_string()]);
    let outputs = Alphabet::new(["ok".to_string(), "fail".to_string()]);
    let prov = |v: &[(u32, u32)]| v.iter().map(|&(episode, step)| Provenance { episode, step }).collect::<Vec<_>>();
    let stats = |count, p: Vec<Provenance>| Some(EdgeStats { count, provenance: p, ..Default::default() });
    let st = |label: &str| PmmState { label: label.into(), props: vec![] };
    let dist = vec![
        vec![
            PmmBranch {
                output: Some(SymbolIdx(0)),
                to: StateId(0),
                prob: 0.75,
                stats: stats(3, prov(&[(0, 0), (1, 0), (1, 1)])),
            },
            PmmBranch { output: Some(SymbolIdx(1)), to: StateId(1), prob: 0.25, stats: stats(1, prov(&[(2, 4)])) },
        ],
        vec![PmmBranch {
            output: Some(SymbolIdx(1)),
            to: StateId(1),
            prob: 1.0,
            stats: stats(2, prov(&[(2, 5), (3, 0)])),
        }],
    ];
    let pmm = Pmm::from_parts(inputs, outputs, StateId(0), vec![st("q0"), st("q1")], dist).unwrap();
    let sys = TransitionSystem::from_pmm(&pmm);
    let (holds, cex) = ltl(&sys, "G F out = ok");
    assert!(!holds);
    let run = cex.unwrap();
    let json = counterexample::to_json(&sys, Some(&pmm), &run);
    let all: Vec<&serde_json::Value> =
        json["steps"].as_array().unwrap().iter().chain(json["cycle"].as_array().unwrap()).collect();
    // q0 -go/fail-> q1 (episode 2 step 4), then q1 -go/fail-> q1 forever (episode 2 step 5, episode 3 step 0).
    assert_eq!(all[0]["evidence"], serde_json::json!([{"episode": 2, "step": 4}]));
    assert_eq!(
        all.last().unwrap()["evidence"],
        serde_json::json!([{"episode": 2, "step": 5}, {"episode": 3, "step": 0}])
    );
    let table = counterexample::to_table(&sys, Some(&pmm), &run);
    assert!(table.contains("p=0.2500  from ep2 step 4"), "{table}");
}
