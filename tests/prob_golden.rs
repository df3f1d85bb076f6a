//! Golden models for the probabilistic engine, with answers derived by hand in the comments.

use enap::automata::{Alphabet, EdgeStats, Pmm, PmmBranch, PmmState, StateId};
use enap::check::prob::interval::{naive_value_iteration, reach_interval, Opt};
use enap::check::prob::{evaluate_str, Confidence, IntervalMethod, ProbError, ProbOptions, SparseMdpBuilder, Verdict};

/// Builds a PMM from `(label, props)` states and `(from, input, output, to, prob, count)` rows.
fn pmm(
    inputs: &[&str],
    outputs: &[&str],
    states: &[(&str, &[&str])],
    rows: &[(u32, &str, &str, u32, f64, u64)],
) -> Pmm {
    let ins = Alphabet::new(inputs.iter().map(|s| s.to_string()));
    let outs = Alphabet::new(outputs.iter().map(|s| s.to_string()));
    let k = ins.len();
    let mut dist = vec![Vec::new(); states.len() * k];
    for &(from, i, o, to, prob, count) in rows {
        let i = ins.index_of(&i.to_string()).expect("input");
        let output = if o.is_empty() { None } else { Some(outs.index_of(&o.to_string()).expect("output")) };
        let stats = (count > 0).then(|| EdgeStats { count, ..Default::default() });
        dist[from as usize * k + i.index()].push(PmmBranch {
            output,
            to: StateId(to),
            prob,
            stats: stats.map(Box::new),
        });
    }
    let states = states
        .iter()
        .map(|(l, p)| PmmState { label: l.to_string(), props: p.iter().map(|s| s.to_string()).collect() })
        .collect();
    Pmm::from_parts(ins, outs, StateId(0), states, dist).expect("valid golden PMM")
}

fn exact() -> ProbOptions {
    ProbOptions { exact: true, ..Default::default() }
}

/// The MDP with Pmax(F goal) = 2/3 and Pmax(F<=3 goal) = 5/8.
///
/// ```text
/// init --x--> s0 (prob 1)              init --y--> goal 3/5, fail 2/5
/// s0   --a--> goal 1/2, s0 1/4, fail 1/4
/// s0   --b--> s0 (prob 1: waiting, an end component)
/// goal, fail: absorbing
/// ```
/// Unbounded: from s0, V = max(1/2 + V/4, V); waiting forever gives 0, so the least fixed point
/// is V = 1/2 + V/4, V = 2/3; from init max(2/3, 3/5) = 2/3 (take x).
/// Bounded, goal at position <= 3 (at most 3 transitions): y gives 3/5 at once; x spends one
/// step, leaving 2 from s0, where a twice gives 1/2 + 1/4 * 1/2 = 5/8 (waiting only wastes steps).
/// max(3/5, 5/8) = 5/8. Pmin(F goal) = 0 (wait forever); so Pmax(G !goal) = 1.
/// Under the uniform input distribution: s0 goes to goal 1/4, fail 1/8, s0 5/8, so
/// P_s0 = (1/4) / (3/8) = 2/3 and P_init = 1/2 * 2/3 + 1/2 * 3/5 = 19/30.
fn two_thirds() -> Pmm {
    pmm(
        &["x", "y", "a", "b"],
        &[],
        &[("init", &[]), ("s0", &[]), ("goal", &["goal"]), ("fail", &["fail"])],
        &[
            (0, "x", "", 1, 1.0, 0),
            (0, "y", "", 2, 0.6, 0),
            (0, "y", "", 3, 0.4, 0),
            (1, "a", "", 2, 0.5, 0),
            (1, "a", "", 1, 0.25, 0),
            (1, "a", "", 3, 0.25, 0),
            (1, "b", "", 1, 1.0, 0),
            (2, "a", "", 2, 1.0, 0),
            (3, "a", "", 3, 1.0, 0),
        ],
    )
}

#[test]
fn pmax_two_thirds_and_bounded_five_eighths() {
    let m = two_thirds();
    let r = evaluate_str(&m, "Pmax=? [ F \"goal\" ]", &exact()).unwrap();
    assert_eq!(r.exact.as_deref(), Some("2/3"));
    assert_eq!(r.verdict, Verdict::Value);
    let r = evaluate_str(&m, "Pmax=? [ F \"goal\" ]", &ProbOptions::default()).unwrap();
    assert!(r.lower <= 2.0 / 3.0 && 2.0 / 3.0 <= r.upper && r.upper - r.lower <= 1e-6, "{r}");
    assert_eq!(r.method, "interval-iteration");

    let r = evaluate_str(&m, "Pmax=? [ F<=3 \"goal\" ]", &exact()).unwrap();
    assert_eq!(r.exact.as_deref(), Some("5/8"));
    let r = evaluate_str(&m, "Pmax=? [ F<=3 \"goal\" ]", &ProbOptions::default()).unwrap();
    assert!((r.lower - 0.625).abs() < 1e-15 && r.method == "backward-induction", "{r}");
    // One step fewer: y's 3/5 beats x-then-a (1/2).
    let r = evaluate_str(&m, "Pmax=? [ F<2 \"goal\" ]", &exact()).unwrap();
    assert_eq!(r.exact.as_deref(), Some("3/5"));

    for q in ["Pmin=? [ F \"goal\" ]", "Pmin=? [ F<=3 \"goal\" ]"] {
        let r = evaluate_str(&m, q, &exact()).unwrap();
        assert_eq!(r.exact.as_deref(), Some("0"), "{q}");
    }
    let r = evaluate_str(&m, "Pmax=? [ G !\"goal\" ]", &ProbOptions::default()).unwrap();
    assert_eq!((r.lower, r.upper), (1.0, 1.0));
    // Pmin(G !fail) = 1 - Pmax(F fail); Pmax(F fail): y gives 2/5, x then a gives 1/3.
    let r = evaluate_str(&m, "Pmin=? [ G !\"fail\" ]", &exact()).unwrap();
    assert_eq!(r.exact.as_deref(), Some("3/5"));
}

#[test]
fn thresholds_hold_fail_or_are_unknown() {
    let m = two_thirds();
    let check = |q: &str, o: &ProbOptions| evaluate_str(&m, q, o).unwrap().verdict;
    let sound = ProbOptions::default();
    // "For every adversary P <= b" is Pmax <= b.
    assert_eq!(check("P<=0.7 [ F \"goal\" ]", &sound), Verdict::Holds);
    assert_eq!(check("P<=0.6 [ F \"goal\" ]", &sound), Verdict::Violated);
    assert_eq!(check("P>=0.1 [ F \"goal\" ]", &sound), Verdict::Violated, "Pmin is 0");
    assert_eq!(check("Pmax>0.66 [ F \"goal\" ]", &sound), Verdict::Holds);
    assert_eq!(check("P<=0.6667 [ F \"goal\" ]", &exact()), Verdict::Holds);
    assert_eq!(check("P<0.6666 [ F \"goal\" ]", &exact()), Verdict::Violated);
    assert_eq!(check("Pmax<=0.625 [ F<=3 \"goal\" ]", &exact()), Verdict::Holds);
    assert_eq!(check("Pmax<0.625 [ F<=3 \"goal\" ]", &exact()), Verdict::Violated);
}

/// The value-iteration trap.
///
/// ```text
/// s0 --a--> s1 23999/24000, goal 1/48000, fail 1/48000      s0 --b--> goal 0.4, fail 0.6
/// s1 --a--> s0 (prob 1)                                      goal, fail absorbing
/// ```
/// Pmax from s0 via a: V = 1/48000 + (23999/24000) V, so V = 1/2 (> 0.4 of b). Value iteration
/// from 0 climbs to 0.5 by a factor (1 - 1/24000) every two sweeps; its update falls below 1e-6
/// while it is still 0.024 short, so it stops at about 0.476.
fn trap_mdp() -> enap::check::prob::SparseMdp {
    let mut b = SparseMdpBuilder::new(false);
    let (goal, fail) = (2, 3);
    b.choice(0);
    b.branch(1, 1.0 - 1.0 / 24000.0, 0);
    b.branch(goal, 1.0 / 48000.0, 0);
    b.branch(fail, 1.0 / 48000.0, 0);
    b.choice(1);
    b.branch(goal, 0.4, 0);
    b.branch(fail, 0.6, 0);
    b.end_state();
    b.choice(0);
    b.branch(0, 1.0, 0);
    b.end_state();
    for s in [goal, fail] {
        b.choice(0);
        b.branch(s, 1.0, 0);
        b.end_state();
    }
    b.finish(0)
}

#[test]
fn value_iteration_trap_is_real_and_avoided() {
    let m = trap_mdp();
    let target = [false, false, true, false];
    let (naive, sweeps) = naive_value_iteration(&m, &target, Opt::Max, 1e-6);
    assert!((naive - 0.476).abs() < 5e-4, "naive value iteration stops at {naive} after {sweeps} sweeps");
    let r = reach_interval(&m, &target, Opt::Max, 1e-6, u64::MAX);
    assert!(r.converged);
    assert!(r.lower <= 0.5 && 0.5 <= r.upper && r.upper - r.lower <= 1e-6, "{r:?}");

    // The same model as a PMM, through the query front end, exactly and soundly.
    let p = pmm(
        &["a", "b"],
        &[],
        &[("s0", &[]), ("s1", &[]), ("goal", &["goal"]), ("fail", &["fail"])],
        &[
            (0, "a", "", 1, 1.0 - 1.0 / 24000.0, 0),
            (0, "a", "", 2, 1.0 / 48000.0, 0),
            (0, "a", "", 3, 1.0 / 48000.0, 0),
            (0, "b", "", 2, 0.4, 0),
            (0, "b", "", 3, 0.6, 0),
            (1, "a", "", 0, 1.0, 0),
            (2, "a", "", 2, 1.0, 0),
            (3, "a", "", 3, 1.0, 0),
        ],
    );
    let r = evaluate_str(&p, "Pmax=? [ F \"goal\" ]", &exact()).unwrap();
    assert_eq!(r.exact.as_deref(), Some("1/2"));
    let r = evaluate_str(&p, "Pmax=? [ F \"goal\" ]", &ProbOptions::default()).unwrap();
    assert!(r.lower <= 0.5 && 0.5 <= r.upper && r.upper - r.lower <= 1e-6, "{r}");
    assert_eq!(evaluate_str(&p, "P>=0.5 [ F \"goal\" ]", &exact()).unwrap().verdict, Verdict::Violated, "Pmin is 0.4");
    assert_eq!(evaluate_str(&p, "Pmin=? [ F \"goal\" ]", &exact()).unwrap().exact.as_deref(), Some("2/5"));
    // A bound at the value itself: a loose interval straddles it (unknown), exact decides.
    let loose = ProbOptions { precision: 0.1, ..Default::default() };
    let r = evaluate_str(&p, "P<=0.5 [ F \"goal\" ]", &loose).unwrap();
    assert!(r.lower < 0.5 && r.upper > 0.5 && r.upper - r.lower <= 0.1, "{r}");
    assert_eq!(r.verdict, Verdict::Unknown);
    assert_eq!(evaluate_str(&p, "P<=0.5 [ F \"goal\" ]", &exact()).unwrap().verdict, Verdict::Holds);
    assert_eq!(evaluate_str(&p, "P<0.5 [ F \"goal\" ]", &exact()).unwrap().verdict, Verdict::Violated);
}

#[test]
fn markov_chain_under_an_input_distribution() {
    let m = two_thirds();
    let dist = enap::io::input_dist::parse_input_dist(
        r#"{"format": "enap.input-dist", "version": 1,
            "states": {"init": {"x": 0.5, "y": 0.5}, "s0": {"a": 0.5, "b": 0.5}},
            "default": {"a": 1.0}}"#,
        "uniform.json",
    )
    .unwrap();
    let o = ProbOptions { input_dist: Some(dist.clone()), exact: true, ..Default::default() };
    let r = evaluate_str(&m, "P=? [ F \"goal\" ]", &o).unwrap();
    assert_eq!(r.exact.as_deref(), Some("19/30"));
    assert_eq!(r.semantics, "markov-chain");
    assert_eq!(r.quantity, "P(F \"goal\")");
    // goal and fail are reached almost surely, so P(G !fail) = P(F goal).
    let r = evaluate_str(&m, "P=? [ G !\"fail\" ]", &o).unwrap();
    assert_eq!(r.exact.as_deref(), Some("19/30"));
    let sound = ProbOptions { input_dist: Some(dist), ..Default::default() };
    let r = evaluate_str(&m, "P=? [ F \"goal\" ]", &sound).unwrap();
    assert!(r.lower <= 19.0 / 30.0 && 19.0 / 30.0 <= r.upper && r.upper - r.lower <= 1e-6, "{r}");
    // Bounded, goal within 2 transitions: y then goal (1/2 * 3/5) or x, a (1/2 * 1/2 * 1/2).
    let r = evaluate_str(&m, "P=? [ F<=2 \"goal\" ]", &ProbOptions { exact: true, ..sound.clone() }).unwrap();
    assert_eq!(r.exact.as_deref(), Some("17/40"));
    // Without a distribution P=? is ambiguous on a model with choices.
    let e = evaluate_str(&m, "P=? [ F \"goal\" ]", &ProbOptions::default()).unwrap_err();
    assert!(e.to_string().contains("Pmax=?"), "{e}");
}

/// Step formulas: `out = y` and `in = x` at positions, `U` with a hold condition.
///
/// ```text
/// q0 --go--> ok/q1 0.9, err/q0 0.1        q0 --wait--> ok/q0 (prob 1)
/// q1 --go--> ok/q1 (prob 1)   ("done" holds in q1)
/// ```
/// Pmax(F out = err) = 1/10: go errs w.p. 1/10, otherwise moves to q1, which never errs
/// (waiting first changes nothing). Pmin(F out = err) = 0 (wait forever).
/// Pmax(F "done") = 1 (retry go until it moves), Pmin(F "done") = 0 (wait forever).
/// Pmax(out != err U "done") = 9/10: the first go must not err. Pmax(F in = wait) = 1;
/// Pmin(F (in = wait & "init")) = 0 (never wait). Pmax(F<=0 out = err) = 1/10 (position 0).
/// Pmax(G<=1 out = ok) = 1 (wait twice); Pmin(G<=1 out = ok) = 1 - Pmax(F<=1 out != ok) = 9/10.
#[test]
fn step_propositions_and_until() {
    let m = pmm(
        &["go", "wait"],
        &["ok", "err"],
        &[("q0", &[]), ("q1", &["done"])],
        &[
            (0, "go", "ok", 1, 0.9, 0),
            (0, "go", "err", 0, 0.1, 0),
            (0, "wait", "ok", 0, 1.0, 0),
            (1, "go", "ok", 1, 1.0, 0),
        ],
    );
    let val = |q: &str| evaluate_str(&m, q, &exact()).unwrap().exact.unwrap();
    assert_eq!(val("Pmax=? [ F out = err ]"), "1/10");
    assert_eq!(val("Pmin=? [ F out = err ]"), "0");
    assert_eq!(val("Pmax=? [ F \"done\" ]"), "1");
    assert_eq!(val("Pmin=? [ F \"done\" ]"), "0");
    assert_eq!(val("Pmax=? [ out != err U \"done\" ]"), "9/10");
    assert_eq!(val("Pmax=? [ F in = wait ]"), "1");
    assert_eq!(val("Pmin=? [ F in = wait & \"init\" ]"), "0");
    assert_eq!(val("Pmax=? [ F<=0 out = err ]"), "1/10");
    assert_eq!(val("Pmax=? [ G<=1 out = ok ]"), "1");
    assert_eq!(val("Pmin=? [ G<=1 out = ok ]"), "9/10");
}

#[test]
fn unknown_names_point_at_the_column() {
    let m = two_thirds();
    for (q, col, needle) in [
        ("Pmax=? [ F \"gaol\" ]", 12, "unknown proposition \"gaol\" (known propositions: fail, goal)"),
        ("Pmax=? [ F in = z ]", 12, "unknown input `z` (inputs: x, y, a, b)"),
        ("Pmax=? [ F out = z ]", 12, "unknown output `z` (the model has no symbolic outputs)"),
    ] {
        match evaluate_str(&m, q, &ProbOptions::default()) {
            Err(ProbError::Query(e)) => {
                assert_eq!(e.column, col, "{q}: {e}");
                assert!(e.message.contains(needle), "{q}: {e}");
            }
            other => panic!("{q}: expected a query error, got {other:?}"),
        }
    }
    let big = ProbOptions { exact: true, exact_max_states: 3, ..Default::default() };
    let e = evaluate_str(&m, "Pmax=? [ F \"goal\" ]", &big).unwrap_err();
    assert!(e.to_string().contains("limited to 3 states"), "{e}");
}

#[test]
fn input_distribution_errors_name_the_place() {
    let m = two_thirds();
    for (text, needle) in [
        (r#"{"default": {"q": 1.0}}"#, "d.json: at $.default.q: the model has no input `q` (inputs: x, y, a, b)"),
        (r#"{"states": {"nowhere": {"a": 1.0}}}"#, "at $.states.nowhere: the model has no state `nowhere`"),
        (r#"{"states": {"init": {"x": 1.0}}}"#, "state s0 has no input distribution"),
        (
            r#"{"default": {"a": 1.0}}"#,
            "at $.default: state init enables inputs x, y but the distribution gives them probability 0",
        ),
    ] {
        let d = enap::io::input_dist::parse_input_dist(text, "d.json").unwrap();
        let o = ProbOptions { input_dist: Some(d), ..Default::default() };
        let e = evaluate_str(&m, "P=? [ F \"goal\" ]", &o).unwrap_err();
        assert!(matches!(e, ProbError::InputDist(_)), "{e:?}");
        assert!(e.to_string().contains(needle), "{text}: {e}");
    }
}

/// A learned chain with counts:
///
/// ```text
/// s0 --a--> goal: 30 of 40 steps, fail: 10 of 40
/// ```
/// Two estimated probabilities, so at 95% each interval is built at level 1 - 0.05/2.
/// Hoeffding: eps = sqrt(ln(2/0.025) / (2 * 40)) = sqrt(ln 80 / 80) ≈ 0.23408; goal in
/// [0.75 - eps, 0.75 + eps], fail in [0.25 - eps, 0.25 + eps]. Nature's best for the goal: as
/// much as possible, min(0.75 + eps, 1 - (0.25 - eps)) = 0.75 + eps; its worst 0.75 - eps.
#[test]
fn interval_mdp_from_counts() {
    let m = pmm(
        &["a"],
        &[],
        &[("s0", &[]), ("goal", &["goal"]), ("fail", &["fail"])],
        &[(0, "a", "", 1, 0.75, 30), (0, "a", "", 2, 0.25, 10), (1, "a", "", 1, 1.0, 5), (2, "a", "", 2, 1.0, 5)],
    );
    let eps = (80f64.ln() / 80.0).sqrt();
    let hoeffding = ProbOptions {
        confidence: Some(Confidence { level: 0.95, method: IntervalMethod::Hoeffding }),
        ..Default::default()
    };
    let r = evaluate_str(&m, "P=? [ F \"goal\" ]", &hoeffding).unwrap();
    assert!((r.lower - (0.75 - eps)).abs() < 1e-12 && (r.upper - (0.75 + eps)).abs() < 1e-12, "{r}");
    assert_eq!(r.method, "interval-mdp");
    assert_eq!(r.confidence, Some(0.95));
    assert!(r.to_string().contains("with 95% confidence"), "{r}");
    let r = evaluate_str(&m, "P<=0.99 [ F \"goal\" ]", &hoeffding).unwrap();
    assert_eq!(r.verdict, Verdict::Holds);
    let r = evaluate_str(&m, "P<=0.8 [ F \"goal\" ]", &hoeffding).unwrap();
    assert_eq!(r.verdict, Verdict::Unknown, "0.8 is inside the confidence interval");
    // Clopper–Pearson is tighter than Hoeffding here and still contains the estimate.
    let cp = ProbOptions {
        confidence: Some(Confidence { level: 0.95, method: IntervalMethod::ClopperPearson }),
        ..Default::default()
    };
    let r = evaluate_str(&m, "P=? [ F \"goal\" ]", &cp).unwrap();
    assert!(r.lower < 0.75 && r.upper > 0.75 && r.lower > 0.75 - eps && r.upper < 0.75 + eps, "{r}");
    // A loop: s0 --a--> s0 (20), goal (20), fail (10). Point estimate 2/3; the robust bounds
    // bracket it and the fixed point is found although s0 loops.
    let m = pmm(
        &["a"],
        &[],
        &[("s0", &[]), ("goal", &["goal"]), ("fail", &["fail"])],
        &[
            (0, "a", "", 0, 0.4, 20),
            (0, "a", "", 1, 0.4, 20),
            (0, "a", "", 2, 0.2, 10),
            (1, "a", "", 1, 1.0, 1),
            (2, "a", "", 2, 1.0, 1),
        ],
    );
    let r = evaluate_str(&m, "P=? [ F \"goal\" ]", &cp).unwrap();
    assert!(r.converged && r.lower < 2.0 / 3.0 && 2.0 / 3.0 < r.upper && r.upper < 1.0 && r.lower > 0.0, "{r}");
    // Without counts the option is refused.
    let e = evaluate_str(&two_thirds(), "Pmax=? [ F \"goal\" ]", &cp).unwrap_err();
    assert!(e.to_string().contains("need observation counts"), "{e}");
}

/// A deterministic Mealy machine as a Dirac PMM: a 3-state counter that outputs `tick` and
/// `boom` when it wraps. Every adversary reaches `boom` within 3 steps if it only presses `inc`,
/// and `reset` lets it avoid `boom` forever.
#[test]
fn deterministic_machines_are_dirac_pmms() {
    use enap::check::prob::pmm_from_det;
    let mut b = enap::automata::MealyBuilder::<String, String>::new();
    for (from, i, o, to) in [("c0", "inc", "tick", "c1"), ("c1", "inc", "tick", "c2"), ("c2", "inc", "boom", "c0")] {
        b.add_transition(from, i, o, to).unwrap();
    }
    for s in ["c0", "c1", "c2"] {
        b.add_transition(s, "reset", "tick", "c0").unwrap();
    }
    let m = pmm_from_det(&b.build("c0").unwrap());
    assert!(m.is_deterministic());
    let val = |q: &str| evaluate_str(&m, q, &exact()).unwrap().exact.unwrap();
    assert_eq!(val("Pmax=? [ F out = boom ]"), "1");
    assert_eq!(val("Pmin=? [ F out = boom ]"), "0");
    assert_eq!(val("Pmax=? [ F<=1 out = boom ]"), "0");
    assert_eq!(val("Pmax=? [ F<=2 out = boom ]"), "1");
    assert_eq!(val("Pmax=? [ in = inc U out = boom ]"), "1");
    // The minimiser presses reset at once, which breaks `in = inc` before any boom.
    assert_eq!(val("Pmin=? [ in = inc U out = boom ]"), "0");
}

/// The book's example: 1000 recorded steps from s0, 900 back to s0, 99 to `ok`, 1 to `crash`.
/// Point estimate P(F unsafe) = 0.001 / (1 - 0.9) = 1/100. Clopper–Pearson (3 estimates, each at
/// level 1 - 0.05/3) bounds it well below 0.1; Hoeffding's ±sqrt(ln(120)/2000) ≈ ±0.049 on each
/// branch lets nature shrink the exit to `ok` a lot, so its upper bound is far looser.
#[test]
fn rare_events_need_clopper_pearson() {
    let m = pmm(
        &["a"],
        &[],
        &[("s0", &[]), ("ok", &["ok"]), ("crash", &["unsafe"])],
        &[
            (0, "a", "", 0, 0.9, 900),
            (0, "a", "", 1, 0.099, 99),
            (0, "a", "", 2, 0.001, 1),
            (1, "a", "", 1, 1.0, 50),
            (2, "a", "", 2, 1.0, 1),
        ],
    );
    let exact_value = evaluate_str(&m, "P=? [ F \"unsafe\" ]", &exact()).unwrap();
    assert_eq!(exact_value.exact.as_deref(), Some("1/100"));
    let with = |method| ProbOptions { confidence: Some(Confidence { level: 0.95, method }), ..Default::default() };
    let cp = evaluate_str(&m, "P<=0.1 [ F \"unsafe\" ]", &with(IntervalMethod::ClopperPearson)).unwrap();
    assert_eq!(cp.verdict, Verdict::Holds, "{cp}");
    assert!(cp.lower > 0.0 && cp.lower < 0.01 && cp.upper > 0.01 && cp.upper < 0.1, "{cp}");
    let h = evaluate_str(&m, "P<=0.1 [ F \"unsafe\" ]", &with(IntervalMethod::Hoeffding)).unwrap();
    assert_eq!(h.verdict, Verdict::Unknown, "{h}");
    assert!(h.lower == 0.0 && h.upper > 0.4, "{h}");
}

/// The book's example (`book/src/probabilistic.md`) checks this model from a file: it is the
/// one above.
#[test]
fn the_books_file_is_two_thirds() {
    use enap::io::{load_model, to_json_string, AnyModel};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/witness/two_thirds.json");
    let AnyModel::Pmm(m) = load_model(&path).unwrap() else { panic!("a PMM") };
    assert_eq!(to_json_string(&AnyModel::Pmm(m)), to_json_string(&AnyModel::Pmm(two_thirds())));
}
