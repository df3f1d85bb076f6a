//! A probabilistic query on a learned PMM from the library, with and without confidence
//! (the book's "Probabilistic model checking", section Library).
//!
//! The FrozenLake PMM was learned from two demonstrations that split at the decision point, so
//! P(F in = c13) = 1/2 as a point estimate; with 95% confidence from those two episodes it can
//! be almost anything, and the threshold query `P<=0.6` is undecided.
//!
//! Run: `cargo run --example prob_confidence`

use enap::check::prob::{evaluate_str, Confidence, IntervalMethod, ProbOptions, Verdict};
use enap::io::{load_model, AnyModel};

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/models/frozenlake.json");
    let AnyModel::Pmm(pmm) = load_model(path.as_ref()).expect("the shipped model loads") else {
        panic!("{path} is a PMM")
    };

    let point = evaluate_str(&pmm, "P<=0.6 [ F in = c13 ]", &ProbOptions::default()).expect("a valid query");
    println!("{point}");
    assert_eq!(point.verdict, Verdict::Holds); // 0.5 <= 0.6

    let options = ProbOptions {
        confidence: Some(Confidence { level: 0.95, method: IntervalMethod::ClopperPearson }),
        ..Default::default()
    };
    let r = evaluate_str(&pmm, "P<=0.6 [ F in = c13 ]", &options).expect("a valid query");
    println!("{r}"); // the interval, the level and the method
    assert_eq!(r.verdict, Verdict::Unknown); // [0.006, 0.994]: two episodes settle nothing
}
