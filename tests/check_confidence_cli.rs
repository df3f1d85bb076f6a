//! `enap check --exact` and `--confidence` on the shipped FrozenLake PMM.

mod support;

const MODEL: &str = "examples/models/frozenlake.json";

#[test]
fn exact_gives_the_fraction() {
    // One of the two demonstrations goes down at the decision point c9.
    let (code, out, _) = support::run_enap_in(
        env!("CARGO_MANIFEST_DIR"),
        &["check", MODEL, "--prob", "Pmax=? [ F in = c13 ]", "--exact"],
    );
    assert_eq!(code, 0);
    assert!(out.contains("= 1/2"), "{out}");
}

#[test]
fn confidence_widens_the_answer_from_two_demonstrations() {
    // Two episodes say little: the 95% interval around 1/2 is wide, so the threshold is undecided.
    let (code, out, err) = support::run_enap_in(
        env!("CARGO_MANIFEST_DIR"),
        &["check", MODEL, "--prob", "P<=0.6 [ F in = c13 ]", "--confidence", "0.95"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("unknown"), "{out}");
    assert!(out.contains("with 95% confidence"), "{out}");
    let (code, out, _) = support::run_enap_in(
        env!("CARGO_MANIFEST_DIR"),
        &["check", MODEL, "--prob", "P<=0.6 [ F in = c13 ]", "--confidence", "0.95", "--json"],
    );
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.lines().next().unwrap()).unwrap();
    let value = v["value"].as_array().expect("an interval");
    let (lo, hi) = (value[0].as_f64().unwrap(), value[1].as_f64().unwrap());
    assert!(lo < 0.5 && 0.5 < hi && lo > 0.0 && hi < 1.0, "{lo} {hi}");
}

#[test]
fn a_confidence_level_outside_zero_one_is_bad_input() {
    let (code, _, err) = support::run_enap_in(
        env!("CARGO_MANIFEST_DIR"),
        &["check", MODEL, "--prob", "P<=0.6 [ F in = c13 ]", "--confidence", "1.5"],
    );
    assert_eq!(code, 2);
    assert!(err.contains("--confidence 1.5"), "{err}");
}

#[test]
fn confidence_on_a_model_without_counts_fails_before_any_verdict() {
    // The spec starts with LTL properties; the missing counts are still reported first and alone.
    let (code, out, err) = support::run_enap_in(
        env!("CARGO_MANIFEST_DIR"),
        &["check", "examples/models/req_ack_chain.json", "--spec", "specs/req_ack_chain.spec", "--confidence", "0.95"],
    );
    assert_eq!(code, 2);
    assert!(out.is_empty(), "{out}");
    assert!(err.contains("state s0 on input step has a transition without one"), "{err}");
}
