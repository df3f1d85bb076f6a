//! Witnesses of probabilistic queries (`enap check`): the optimal scheduler, its value checked
//! on the chain it induces, and the most probable path — on golden models whose answers are
//! derived by hand in the comments. Also: bad input in any property is reported before output.

use std::path::PathBuf;

use serde_json::{json, Value};

mod support;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The one JSON object of a single-property `check --json`.
fn json_of(args: &[&str]) -> (i32, Value) {
    let mut a = args.to_vec();
    a.push("--json");
    let (code, out, err) = support::run_enap_in(root(), &a);
    assert!(code == 0 || code == 1, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1, "{out}");
    (code, serde_json::from_str(lines[0]).unwrap())
}

/// `(state, input, output, to)` of every step of a witness path.
fn steps(w: &Value) -> Vec<(String, String, Option<String>, String)> {
    w["path"]["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                s["state"].as_str().unwrap().to_string(),
                s["input"].as_str().unwrap().to_string(),
                s["output"].as_str().map(str::to_string),
                s["to"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn close(a: &Value, b: f64) -> bool {
    (a.as_f64().unwrap() - b).abs() < 1e-9
}

/// s0 and s1 form an end component under input `a` (s0 -a-> s1 -a-> s0). Input `b` leaves:
/// from s0 to goal w.p. 0.2, from s1 w.p. 0.6 (else to fail). Pmax(F goal) = 0.6 (go to s1,
/// then b); after collapsing the component both states carry the value 0.6, so at s1 the loop
/// `a` (value of s0 = 0.6) ties with `b` (0.6) — a scheduler taking `a` there reaches nothing.
const TRAP: &str = "tests/data/witness/tie_trap.json";

/// One input `go`: s0 -> goal w.p. 0.1 (output lucky) or m1 w.p. 0.9; m1 -> m2 0.8 | sink 0.2;
/// m2 -> goal 0.9 | sink 0.1. P(F goal) = 0.1 + 0.9·0.8·0.9 = 0.748. The shortest path to goal
/// (1 step) has probability 0.1; the most probable (3 steps) 0.648.
const LONG: &str = "tests/data/witness/long_way.json";

#[test]
fn the_max_scheduler_leaves_the_end_component() {
    let (code, v) = json_of(&["check", TRAP, "--prob", "P<=0.5 [ F \"goal\" ]"]);
    assert_eq!(code, 1);
    assert_eq!(v["result"], "violated");
    let w = &v["witness"];
    assert_eq!(w["scheduler_kind"], "memoryless");
    assert_eq!(w["optimizes"], "max");
    assert_eq!(w["scheduler"], json!({"s0": "a", "s1": "b"}));
    assert_eq!(w["path_kind"], "satisfies");
    assert_eq!(
        steps(w),
        [("s0".into(), "a".into(), None, "s1".into()), ("s1".into(), "b".into(), None, "goal".into())]
    );
    assert!(close(&w["path"]["probability"], 0.6));
    assert_eq!(w["path"]["ends"], "goal-state");
    // The scheduler's own chain reaches goal with 0.6 = the optimum: it did not stay in the loop.
    let c = &w["value_check"];
    assert_eq!(c["agrees"], true);
    assert!(close(&c["scheduler"][0], 0.6) && close(&c["scheduler"][1], 0.6), "{c}");
}

#[test]
fn exact_value_check_compares_fractions() {
    let (_, v) = json_of(&["check", TRAP, "--prob", "P<=0.5 [ F \"goal\" ]", "--exact"]);
    let c = &v["witness"]["value_check"];
    assert_eq!(c["method"], "exact");
    assert_eq!(c["scheduler_exact"], "3/5");
    assert_eq!(c["agrees"], true);
}

#[test]
fn the_min_scheduler_stays_in_the_loop() {
    // Pmin(F goal) = 0: loop on `a` forever. A lower bound is violated, so the path shown is
    // one on which F goal fails: already at s0, nothing can reach goal under this scheduler.
    let (code, v) = json_of(&["check", TRAP, "--prob", "P>=0.5 [ F \"goal\" ]"]);
    assert_eq!(code, 1);
    let w = &v["witness"];
    assert_eq!(w["optimizes"], "min");
    assert_eq!(w["scheduler"], json!({"s0": "a", "s1": "a"}));
    assert_eq!(w["path_kind"], "violates");
    assert_eq!(w["path"]["steps"], json!([]));
    assert_eq!(w["path"]["ends"], "no-return");
    assert_eq!(w["path"]["end"], "s0");
    assert!(close(&w["path"]["probability"], 1.0));
}

#[test]
fn a_globally_query_is_explained_by_the_path_that_breaks_it() {
    // Pmin(G !fail) = 1 - Pmax(F fail) = 1 - 0.8 (b at s0): the adversary of a lower bound
    // drives towards fail, and the most probable violating path is s0 -b-> fail.
    let (code, v) = json_of(&["check", TRAP, "--prob", "P>=0.5 [ G !\"fail\" ]"]);
    assert_eq!(code, 1);
    let w = &v["witness"];
    assert_eq!(w["optimizes"], "min");
    assert_eq!(w["scheduler"], json!({"s0": "b"}));
    assert_eq!(steps(w), [("s0".into(), "b".into(), None, "fail".into())]);
    assert!(close(&w["path"]["probability"], 0.8));
    let c = &w["value_check"];
    assert!(close(&c["scheduler"][0], 0.2) && close(&c["optimum"][1], 0.2), "{c}");
    // An upper bound on G is violated by staying safe: P(G !fail) is 1 when looping on `a`.
    let (_, v) = json_of(&["check", TRAP, "--prob", "P<=0.1 [ G !\"fail\" ]"]);
    let w = &v["witness"];
    assert_eq!((w["optimizes"].as_str(), w["path_kind"].as_str()), (Some("max"), Some("satisfies")));
    assert_eq!(w["path"]["ends"], "no-return");
}

#[test]
fn the_most_probable_path_is_not_the_shortest() {
    let (_, v) = json_of(&["check", LONG, "--prob", "P<=0.5 [ F \"goal\" ]"]);
    let w = &v["witness"];
    assert_eq!(
        steps(w),
        [
            ("s0".into(), "go".into(), Some("ok".into()), "m1".into()),
            ("m1".into(), "go".into(), Some("ok".into()), "m2".into()),
            ("m2".into(), "go".into(), Some("ok".into()), "goal".into())
        ]
    );
    assert!(close(&w["path"]["probability"], 0.648));
    let cumulative: Vec<f64> =
        w["path"]["steps"].as_array().unwrap().iter().map(|s| s["cumulative"].as_f64().unwrap()).collect();
    assert!(cumulative.iter().zip([0.9, 0.72, 0.648]).all(|(a, b)| (a - b).abs() < 1e-12), "{cumulative:?}");
    // P >= 0.8 is violated (0.748): the most probable way to miss the goal is to slip at m1
    // (0.9 · 0.2 = 0.18, more than 0.9 · 0.8 · 0.1 = 0.072 at m2).
    let (_, v) = json_of(&["check", LONG, "--prob", "P>=0.8 [ F \"goal\" ]"]);
    let w = &v["witness"];
    assert_eq!(
        steps(w),
        [
            ("s0".into(), "go".into(), Some("ok".into()), "m1".into()),
            ("m1".into(), "go".into(), Some("slip".into()), "sink".into())
        ]
    );
    assert!(close(&w["path"]["probability"], 0.18));
    assert_eq!(w["path"]["explanation"], "from sink on, \"goal\" has probability 0 under this scheduler");
}

#[test]
fn bounded_queries_use_the_step_dependent_choice() {
    // Within position 1 only b at s0 reaches goal (0.2); within position 2, a then b (0.6).
    let (_, v) = json_of(&["check", TRAP, "--prob", "P<=0.1 [ F<=1 \"goal\" ]"]);
    let w = &v["witness"];
    assert_eq!(w["scheduler_kind"], "step-dependent");
    assert_eq!(w["scheduler"], Value::Null);
    assert_eq!(steps(w), [("s0".into(), "b".into(), None, "goal".into())]);
    assert!(close(&w["path"]["probability"], 0.2));
    assert_eq!(w["value_check"]["method"], "forward-propagation");
    assert!(close(&w["value_check"]["scheduler"][0], 0.2));
    let (_, v) = json_of(&["check", TRAP, "--prob", "P<=0.5 [ F<=2 \"goal\" ]"]);
    let w = &v["witness"];
    assert_eq!(
        steps(w),
        [("s0".into(), "a".into(), None, "s1".into()), ("s1".into(), "b".into(), None, "goal".into())]
    );
    assert!(close(&w["value_check"]["scheduler"][0], 0.6));
    // in = b holds at the first step whatever its outcome: one step, probability 1, not the
    // tied but longer a, a, a, b.
    let (_, v) = json_of(&["check", TRAP, "--prob", "Pmax=? [ F<=3 in = b ]", "--witness"]);
    let w = &v["witness"];
    assert_eq!(w["path"]["steps"].as_array().unwrap().len(), 1);
    assert!(close(&w["path"]["probability"], 1.0));
    assert_eq!(w["path"]["ends"], "goal-step");
    // Pmax(F<=1 goal) = 0.2 < 0.9: the most probable way to miss it under the maximiser is
    // s0 -b-> fail (0.8), after which the goal cannot come within the bound.
    let (_, v) = json_of(&["check", TRAP, "--prob", "Pmax>=0.9 [ F<=1 \"goal\" ]"]);
    let w = &v["witness"];
    assert_eq!(w["path_kind"], "violates");
    assert_eq!(steps(w), [("s0".into(), "b".into(), None, "fail".into())]);
    assert!(close(&w["path"]["probability"], 0.8));
    assert_eq!(
        w["path"]["explanation"],
        "from fail on, \"goal\" cannot hold within the bound of 1 steps under this scheduler"
    );
}

#[test]
fn markov_chain_witness_is_the_most_probable_path_only() {
    // Uniform inputs: x0 = ½·x1 + ½·0.2, x1 = ½·x0 + ½·0.6, so x0 = 1/3. Paths to goal:
    // s0 -b-> goal ½·0.2 = 0.1; s0 -a-> s1 -b-> goal ½·½·0.6 = 0.15 (the most probable).
    let (_, v) = json_of(&[
        "check",
        TRAP,
        "--prob",
        "P=? [ F \"goal\" ]",
        "--input-dist",
        "tests/data/witness/uniform.json",
        "--exact",
        "--witness",
    ]);
    assert_eq!(v["result"], "value");
    let w = &v["witness"];
    assert_eq!(w["scheduler_kind"], "input-distribution");
    assert_eq!((w["scheduler"].clone(), w["value_check"].clone()), (Value::Null, Value::Null));
    assert_eq!(
        steps(w),
        [("s0".into(), "a".into(), None, "s1".into()), ("s1".into(), "b".into(), None, "goal".into())]
    );
    assert!(close(&w["path"]["probability"], 0.15));
}

#[test]
fn frozenlake_witness_names_the_demonstrations() {
    // The learned PMM goes down at c9 in one of its two demonstrations: P(F in = c13) = 1/2.
    let (code, out, _) =
        support::run_enap_in(root(), &["check", "examples/models/frozenlake.json", "--prob", "P<=0.3 [ F in = c13 ]"]);
    assert_eq!(code, 1);
    assert!(out.contains("most probable path on which F in = c13 holds (probability 0.5000):"), "{out}");
    assert!(out.contains("3     q3     c9     -       q4    0.5000  0.5000      from tau1 step 3"), "{out}");
    let (_, v) = json_of(&["check", "examples/models/frozenlake.json", "--prob", "P<=0.3 [ F in = c13 ]"]);
    let s = &v["witness"]["path"]["steps"];
    assert_eq!(
        s[0]["evidence"],
        json!([{"episode": 0, "step": 0, "id": "tau1"}, {"episode": 1, "step": 0, "id": "tau2"}])
    );
    assert_eq!(s[3]["evidence"], json!([{"episode": 0, "step": 3, "id": "tau1"}]));
    // The other demonstration (episode 1) explains the path that misses c13.
    let (_, v) = json_of(&["check", "examples/models/frozenlake.json", "--prob", "P>=0.7 [ F in = c13 ]"]);
    let s = &v["witness"]["path"]["steps"];
    assert_eq!(s[3]["evidence"], json!([{"episode": 1, "step": 3, "id": "tau2"}]));
}

/// A goal about a step is shown at that step, also when the state before it has no other step:
/// the path to `in = c15` ends with the c15 step (it used to stop in the state before it).
#[test]
fn a_step_goal_path_ends_with_the_step() {
    let (code, v) =
        json_of(&["check", "examples/models/frozenlake.json", "--prob", "Pmax=? [ F in = c15 ]", "--witness"]);
    assert_eq!(code, 0);
    let w = &v["witness"];
    let inputs: Vec<&str> = w["path"]["inputs"].as_array().unwrap().iter().map(|i| i.as_str().unwrap()).collect();
    assert_eq!(inputs.last(), Some(&"c15"), "{w}");
    assert_eq!(inputs.len(), 7, "{w}");
    assert_eq!(w["path"]["ends"], "goal-step");
    assert_eq!(w["path"]["explanation"], "in = c15 holds at the last step");
}

#[test]
fn deterministic_machines_get_witnesses_too() {
    let (_, v) = json_of(&[
        "check",
        "examples/models/tcp_linux_client.dot",
        "--prob",
        "Pmax=? [ F out = \"ACK+SYN(FRESH,NEXT,0)\" ]",
        "--witness",
    ]);
    let w = &v["witness"];
    let last = steps(w).pop().unwrap();
    assert_eq!(last.2.as_deref(), Some("ACK+SYN(FRESH,NEXT,0)"));
    assert_eq!(w["path"]["ends"], "goal-step");
    assert!(close(&w["path"]["probability"], 1.0));
}

#[test]
fn answers_without_witness_keep_their_output() {
    // Value queries and thresholds that hold print no witness unless asked.
    let (code, out, _) = support::run_enap_in(
        root(),
        &["check", TRAP, "--prob", "Pmax=? [ F \"goal\" ]", "--prob", "P<=0.7 [ F \"goal\" ]"],
    );
    assert_eq!(code, 0);
    assert_eq!(
        out,
        "value     prob: Pmax=? [ F \"goal\" ]\n    Pmax(F \"goal\") = 0.6 (mdp, interval-iteration)\n\
         holds     prob: P<=0.7 [ F \"goal\" ]\n    P<=0.7 [ F \"goal\" ]: holds — Pmax(F \"goal\") = 0.6 (mdp, interval-iteration)\n"
    );
    let (_, v) = json_of(&["check", TRAP, "--prob", "Pmax=? [ F \"goal\" ]"]);
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys, ["property", "name", "kind", "result", "value", "counterexample"]);
}

#[test]
fn witness_text_and_json_snapshots() {
    let settings = support::snapshot_settings();
    let (_, text, _) = support::run_enap_in(root(), &["check", TRAP, "--prob", "P<=0.5 [ F \"goal\" ]"]);
    settings.bind(|| insta::assert_snapshot!("witness_tie_trap_text", text));
    let (_, v) = json_of(&["check", TRAP, "--prob", "P<=0.5 [ F \"goal\" ]"]);
    settings.bind(|| insta::assert_json_snapshot!("witness_tie_trap_json", v));
    let (_, v) = json_of(&["check", "examples/models/frozenlake.json", "--prob", "P>=0.7 [ F in = c13 ]"]);
    settings.bind(|| insta::assert_json_snapshot!("witness_frozenlake_json", v));
}

#[test]
fn bad_input_in_a_later_property_comes_before_any_output() {
    let (code, out, err) =
        support::run_enap_in(root(), &["check", TRAP, "--spec", "tests/data/witness/later_query_unknown_prop.spec"]);
    assert_eq!(code, 2);
    assert_eq!(out, "", "no verdict before the error");
    assert!(
        err.contains(
            "later_query_unknown_prop.spec:5:24: unknown proposition \"gaol\" (known propositions: fail, goal)"
        ),
        "{err}"
    );
    let (code, out, err) =
        support::run_enap_in(root(), &["check", TRAP, "--spec", "tests/data/witness/later_query_unsupported.spec"]);
    assert_eq!(code, 2);
    assert_eq!(out, "");
    assert!(err.contains("`P=?` asks for one probability"), "{err}");
    // Command-line queries too: the bad one is last.
    let (code, out, err) = support::run_enap_in(
        root(),
        &["check", TRAP, "--ltl", "G true", "--prob", "Pmax=? [ F \"goal\" ]", "--prob", "Pmax=? [ F in = z ]"],
    );
    assert_eq!((code, out.as_str()), (2, ""));
    assert!(err.contains("unknown input `z` (inputs: a, b)"), "{err}");
}

/// On seeded random PMMs with self-loops (end components for the maximiser), the witness's
/// scheduler attains the optimum — exactly when solved exactly — and its path is a real run of
/// the model whose probability is the product of its steps.
#[test]
fn random_pmm_witnesses_attain_the_optimum() {
    use enap::automata::ops::RandomPmmConfig;
    use enap::check::prob::random::random_goal_pmm;
    use enap::check::prob::{evaluate_str, PathKind, ProbOptions, WitnessWhen};
    for seed in 0..24u64 {
        let cfg = RandomPmmConfig {
            states: 5 + (seed as usize % 8),
            inputs: 1 + seed as usize % 3,
            branching: 1 + seed as usize % 3,
            self_loop: (seed % 2 == 0).then_some(0.7),
            seed,
            ..Default::default()
        };
        let pmm = random_goal_pmm(&cfg).unwrap();
        for q in [
            "Pmax=? [ F \"goal\" ]",
            "Pmin=? [ F \"goal\" ]",
            "Pmax=? [ G !\"goal\" ]",
            "Pmin=? [ G !\"goal\" ]",
            "Pmax=? [ F<=4 \"goal\" ]",
            "Pmin=? [ F<=3 \"goal\" ]",
        ] {
            for exact in [false, true] {
                let o = ProbOptions { exact, witness: WitnessWhen::Always, ..Default::default() };
                let r = evaluate_str(&pmm, q, &o).unwrap();
                let w = r.witness.as_ref().expect("asked for");
                let c = w.value_check.as_ref().expect("MDP semantics");
                assert!(c.agrees, "seed {seed} {q} exact={exact}: {c:?} vs {r}");
                if exact && !q.contains("<=") {
                    assert_eq!(c.scheduler_exact, r.exact, "seed {seed} {q}");
                }
                let Some(path) = &w.path else {
                    // No path of that kind: the formula has probability 0 (or 1) under the scheduler.
                    let p = c.scheduler[0];
                    assert!(if w.path_kind == PathKind::Satisfies { p == 0.0 } else { p == 1.0 }, "seed {seed} {q}");
                    continue;
                };
                let mut at = pmm.initial();
                let mut product = 1.0;
                for st in &path.steps {
                    assert_eq!(st.from, at, "seed {seed} {q}: the path chains up");
                    let br = &pmm.distribution(st.from, st.input)[st.branch];
                    assert_eq!(br.to, st.to);
                    if st.outcomes == 1 {
                        assert_eq!(st.prob, br.prob);
                    }
                    product *= st.prob;
                    assert!((st.cumulative - product).abs() < 1e-15);
                    at = st.to;
                }
                assert_eq!(path.last_state(pmm.initial()), at);
                // A path of the kind shown is at most as likely as that kind of outcome.
                let event = if w.path_kind == PathKind::Satisfies { c.scheduler[1] } else { 1.0 - c.scheduler[0] };
                assert!(path.probability <= event + 1e-9, "seed {seed} {q}: {} > {event}", path.probability);
            }
        }
    }
}

/// The scheduler functions on flat random MDPs where every state also has a pure self-loop
/// choice, listed first: it always ties with the best choice on the values (a state's value is
/// its best choice's), so every state is a trap for a scheduler that takes the first maximum.
/// The chain the max (or min) scheduler induces reaches the goal with the optimal probability.
#[test]
fn schedulers_of_random_mdps_attain_the_optimum() {
    use enap::check::prob::interval::{reach_interval, reach_interval_values, Opt};
    use enap::check::prob::random::{random_mdp, RandomMdpSpec};
    use enap::check::prob::witness::{induced_chain, max_scheduler, min_scheduler};
    use enap::check::prob::SparseMdpBuilder;
    for seed in 0..6 {
        let spec = RandomMdpSpec { states: 3000, transitions: 3000 * 6, actions: 2, exit: 0.05, seed };
        let r = random_mdp(&spec).unwrap();
        let m = &r.mdp;
        let mut b = SparseMdpBuilder::new(false);
        for s in 0..m.num_states() as u32 {
            if s != r.goal && s != r.fail {
                b.choice(7);
                b.branch(s, 1.0, 0);
            }
            for c in m.choices(s) {
                b.choice(m.choice_label[c]);
                for br in m.branches(c) {
                    b.branch(m.succ[br], m.prob[br], 0);
                }
            }
            b.end_state();
        }
        let mdp = b.finish(m.initial);
        let mut target = vec![false; mdp.num_states()];
        target[r.goal as usize] = true;
        for opt in [Opt::Max, Opt::Min] {
            let v = reach_interval_values(&mdp, &target, opt, 1e-8, u64::MAX);
            // (Pmin is 0: staying forever avoids the goal.)
            assert!(opt == Opt::Min || v.bounds.lower > 0.1, "seed {seed}: a model worth checking");
            let chosen = match opt {
                Opt::Max => max_scheduler(&mdp, &target, &v.lower, 1e-8),
                Opt::Min => min_scheduler(&mdp, &v.upper),
            };
            let chain = induced_chain(&mdp, &chosen);
            let c = reach_interval(&chain, &target, Opt::Max, 1e-8, u64::MAX);
            let expected =
                if opt == Opt::Max { v.bounds } else { reach_interval(&mdp, &target, Opt::Min, 1e-8, u64::MAX) };
            assert!(
                c.upper >= expected.lower - 1e-8 && c.lower <= expected.upper + 1e-8,
                "seed {seed} {opt:?}: scheduler {c:?} vs optimum {expected:?}"
            );
        }
        // The first maximum of the lower bounds is the self-loop everywhere: it reaches nothing.
        let v = reach_interval_values(&mdp, &target, Opt::Max, 1e-8, u64::MAX);
        let naive: Vec<usize> = (0..mdp.num_states() as u32)
            .map(|s| {
                let value =
                    |c: usize| -> f64 { mdp.branches(c).map(|x| mdp.prob[x] * v.lower[mdp.succ[x] as usize]).sum() };
                mdp.choices(s).fold(mdp.choices(s).start, |a, c| if value(c) > value(a) + 1e-12 { c } else { a })
            })
            .collect();
        let c = reach_interval(&induced_chain(&mdp, &naive), &target, Opt::Max, 1e-8, u64::MAX);
        assert!(c.upper < v.bounds.lower - 0.05, "seed {seed}: the trap is real ({c:?})");
    }
}

#[test]
fn dot_highlights_the_witness_path() {
    let dir = support::TempDir::new("witness-dot");
    let dot = dir.join("w.dot");
    let (code, _, _) = support::run_enap_in(
        root(),
        &["check", TRAP, "--prob", "P<=0.5 [ F \"goal\" ]", "--dot", dot.to_str().unwrap()],
    );
    assert_eq!(code, 1);
    let text = std::fs::read_to_string(&dot).unwrap();
    let red: Vec<&str> = text.lines().filter(|l| l.contains("color=red, fontcolor=red")).collect();
    assert_eq!(
        red,
        [
            "  \"s0\" -> \"s1\" [label=\"a:1 [0]\", color=red, fontcolor=red, penwidth=2.5];",
            "  \"s1\" -> \"goal\" [label=\"b:0.6 [1]\", color=red, fontcolor=red, penwidth=2.5];"
        ]
    );
}

#[test]
fn with_confidence_the_witness_uses_the_learned_probabilities() {
    // Two demonstrations: the 95% interval of P(F in = c13) starts above 0.006 > 0.001.
    let (code, out, _) = support::run_enap_in(
        root(),
        &["check", "examples/models/frozenlake.json", "--prob", "P<=0.001 [ F in = c13 ]", "--confidence", "0.95"],
    );
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("witness: no state on the way has a choice of input (on the learned probabilities"), "{out}");
    assert!(out.contains("P(F in = c13) = 0.5 under this scheduler"), "{out}");
}

#[test]
fn witnesses_that_cannot_be_given_say_why() {
    // (k + 2) · 6 step-states above the limit: the answer stands, the witness is declined.
    let (code, out, _) = support::run_enap_in(root(), &["check", TRAP, "--prob", "P<=0.1 [ F<=1000000 \"goal\" ]"]);
    assert_eq!(code, 1);
    assert!(
        out.ends_with(
            "    witness: none, the step-dependent scheduler of 1000000 steps on 6 states is too large to keep \
             (at most 4000000 step-states)\n"
        ),
        "{out}"
    );
    // No state is both goal and fail: no path satisfies the formula.
    let (_, v) = json_of(&["check", TRAP, "--prob", "Pmax=? [ F \"goal\" & \"fail\" ]", "--witness"]);
    assert_eq!(v["witness"]["path"], Value::Null);
    assert_eq!(v["witness"]["value_check"]["agrees"], true);
    let (_, out, _) =
        support::run_enap_in(root(), &["check", TRAP, "--prob", "Pmax=? [ F \"goal\" & \"fail\" ]", "--witness"]);
    assert!(
        out.ends_with("(no path satisfies F \"goal\" & \"fail\": its probability is 0 under this scheduler)\n"),
        "{out}"
    );
}

/// The console examples of the book's "Witnesses and schedulers" section are real output.
#[test]
fn book_examples_are_real_output() {
    let book = std::fs::read_to_string(root().join("book/src/probabilistic.md")).unwrap();
    for (command, args) in [
        (
            "$ enap check tests/data/witness/tie_trap.json --prob 'P<=0.5 [ F \"goal\" ]'",
            vec!["check", TRAP, "--prob", "P<=0.5 [ F \"goal\" ]"],
        ),
        (
            "$ enap check examples/models/frozenlake.json --prob 'P>=0.7 [ F in = c13 ]'",
            vec!["check", "examples/models/frozenlake.json", "--prob", "P>=0.7 [ F in = c13 ]"],
        ),
    ] {
        let (_, out, _) = support::run_enap_in(root(), &args);
        assert!(
            book.contains(&format!("{command}\n{out}```")),
            "book/src/probabilistic.md: update the output of {command}:\n{out}"
        );
    }
}
