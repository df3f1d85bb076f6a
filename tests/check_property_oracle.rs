//! Property oracles during active learning: real violations end learning with a witness,
//! spurious ones refine the hypothesis.

use enap::automata::{DetMachine, Mealy, MealyBuilder};
use enap::check::ltl::check_ltl;
use enap::check::property_oracle::PropertyOracle;
use enap::check::spec::{parse_formula, PropertyKind};
use enap::check::system::TransitionSystem;
use enap::learn::{Experiment, LStar, LStarConfig, MachineOracle, PerfectOracle};

fn machine(edges: &[(&str, &str, &str, &str)]) -> Mealy {
    let mut b: MealyBuilder = MealyBuilder::new();
    for (f, i, o, t) in edges {
        b.add_transition(f, *i, *o, t).unwrap();
    }
    b.build("s0").unwrap()
}

const RESPONSE: &str = "G (in = req -> F out = ack)";

#[test]
fn a_real_violation_ends_learning_with_a_witness() {
    // A request answered `wait`, then idling forever: never acknowledged.
    let target = machine(&[
        ("s0", "req", "wait", "s1"),
        ("s1", "req", "ack", "s0"),
        ("s0", "idle", "none", "s0"),
        ("s1", "idle", "none", "s1"),
    ]);
    let props = vec![("response".to_string(), PropertyKind::Ltl, parse_formula(RESPONSE).unwrap())];
    let mut oracle = PropertyOracle::new(props, PerfectOracle::symbols(&target));
    let mut learner: LStar<Mealy> = LStar::new(target.inputs().clone(), LStarConfig::default());
    Experiment::builder(&mut learner, &mut oracle).run(MachineOracle::symbols(&target)).unwrap();
    let w = oracle.violation().expect("the system violates the property");
    assert_eq!(w.property, "response");
    let (prefix, cycle) = w.lasso.unwrap();
    assert_eq!(w.input.len(), prefix + 3 * cycle, "the cycle is unrolled three times");
    // The witness is what the system really does on that word.
    let inputs: Vec<String> = target.inputs().decode(&w.input);
    assert_eq!(target.run(&inputs).unwrap(), w.output);
    assert!(w.output.iter().all(|o| o != "ack"));
    assert!(!check_ltl(&TransitionSystem::from_det(&target), &parse_formula(RESPONSE).unwrap()).unwrap().holds);
}

#[test]
fn spurious_violations_refine_the_hypothesis() {
    // Every request is acknowledged at the next step, whatever comes: the property holds, but
    // the first one-state hypothesis (req/wait, idle/none) violates it.
    let target = machine(&[
        ("s0", "req", "wait", "s1"),
        ("s1", "req", "ack", "s0"),
        ("s1", "idle", "ack", "s0"),
        ("s0", "idle", "none", "s0"),
    ]);
    let props = vec![("response".to_string(), PropertyKind::Ltl, parse_formula(RESPONSE).unwrap())];
    let mut oracle = PropertyOracle::new(props, PerfectOracle::symbols(&target));
    let mut learner: LStar<Mealy> = LStar::new(target.inputs().clone(), LStarConfig::default());
    let outcome = Experiment::builder(&mut learner, &mut oracle).run(MachineOracle::symbols(&target)).unwrap();
    assert!(oracle.violation().is_none());
    assert!(oracle.spurious_counterexamples() >= 1, "the spurious violation was used as a counterexample");
    assert_eq!(outcome.hypothesis.num_states(), 2);
    assert!(
        check_ltl(&TransitionSystem::from_det(&outcome.hypothesis), &parse_formula(RESPONSE).unwrap()).unwrap().holds
    );
}

#[test]
fn ltlf_properties_give_exact_finite_witnesses() {
    let target = machine(&[
        ("s0", "a", "ok", "s1"),
        ("s1", "a", "fail", "s0"),
        ("s0", "b", "ok", "s0"),
        ("s1", "b", "ok", "s1"),
    ]);
    let props = vec![("no_fail".to_string(), PropertyKind::Ltlf, parse_formula("G out != fail").unwrap())];
    let mut oracle = PropertyOracle::new(props, PerfectOracle::symbols(&target));
    let mut learner: LStar<Mealy> = LStar::new(target.inputs().clone(), LStarConfig::default());
    Experiment::builder(&mut learner, &mut oracle).run(MachineOracle::symbols(&target)).unwrap();
    let w = oracle.violation().expect("a a gives fail");
    assert_eq!(w.lasso, None);
    assert_eq!(target.inputs().decode(&w.input), ["a", "a"]);
    assert_eq!(w.output, ["ok", "fail"]);
}
