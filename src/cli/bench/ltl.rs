//! `enap bench ltl`: LTL model checking on a large seeded random Mealy machine.
//!
//! Builds a random minimal complete Mealy machine (default 100,000 states, 5 inputs,
//! 3 outputs) and checks a fixed set of LTL formulas: one that holds (the whole product is
//! explored) and response/fairness properties. Prints one JSON line per formula with the
//! time, the Büchi and product sizes and the verdict. Measure peak memory with
//! `/usr/bin/time -v enap bench ltl`.

use std::process::ExitCode;
use std::time::Instant;

use serde_json::json;

use crate::automata::ops::random_mealy;
use crate::check::ltl::check_ltl;
use crate::check::spec::parse_formula;
use crate::check::system::TransitionSystem;
use crate::cli::progress::{self, Progress};
use crate::cli::CliError;

/// Arguments of `enap bench ltl`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Checks five fixed LTL formulas over `in = a, b, ...` and `out = o0, o1, ...` on a seeded random
minimal Mealy machine; prints one JSON line for the machine, one per formula (verdict, seconds,
Büchi and product states) and the total seconds.

Examples:
  enap bench ltl --states 10000
  /usr/bin/time -v target/release/enap bench ltl   # peak memory: Maximum resident set size")]
pub struct Args {
    /// Number of states of the random machine.
    #[arg(long, default_value_t = 100_000, value_name = "N")]
    pub states: usize,
    /// Number of inputs (at least 2).
    #[arg(long, default_value_t = 5, value_name = "K")]
    pub inputs: usize,
    /// Number of outputs (at least 3).
    #[arg(long, default_value_t = 3, value_name = "M")]
    pub outputs: usize,
    /// Seed of the random machine.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// The formulas checked (over the random machine's symbols `a, b, ..` and `o0, o1, ..`).
pub const FORMULAS: [&str; 5] = [
    "G (out = o0 | out = o1 | out = o2)",
    "G (in = a -> F out = o1)",
    "G F in = a -> G F out = o2",
    "G (out = o0 -> X (out = o1 U out = o2))",
    "(G F out = o0 & G F out = o1) -> G (in = b -> X X F out = o2)",
];

/// Runs the benchmark.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if args.outputs < 3 || args.inputs < 2 {
        return Err(CliError::bad_input("the benchmark formulas need at least 2 inputs and 3 outputs"));
    }
    let t0 = Instant::now();
    let m = progress::spin(format!("generating a random Mealy machine with {} states", args.states), false, || {
        random_mealy(args.states, args.inputs, args.outputs, args.seed)
    })
    .map_err(CliError::bad_input)?;
    let gen = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let sys = TransitionSystem::from_det(&m);
    let build = t1.elapsed().as_secs_f64();
    outln!(
        "{}",
        json!({"machine": {"states": args.states, "inputs": args.inputs, "outputs": args.outputs, "seed": args.seed,
               "generate_seconds": gen, "support_graph_seconds": build}})
    );
    let mut total = 0.0;
    let bar = Progress::bar(FORMULAS.len() as u64, "formulas", false);
    for f in FORMULAS {
        let p = parse_formula(f).map_err(CliError::bad_input)?;
        bar.set_message(format!("formulas: {f}"));
        let t = Instant::now();
        let out = check_ltl(&sys, &p).map_err(CliError::bad_input)?;
        let secs = t.elapsed().as_secs_f64();
        bar.inc(1);
        total += secs;
        let cex_len = out.counterexample.as_ref().map(|r| (r.prefix.len(), r.cycle.len()));
        let line = json!({"formula": f, "result": if out.holds { "holds" } else { "violated" }, "seconds": secs,
               "buchi_states": out.buchi_states, "product_states": out.product_states,
               "lasso_prefix_cycle": cex_len});
        bar.suspend(|| outln!("{line}"));
    }
    bar.finish();
    outln!("{}", json!({"total_check_seconds": total}));
    Ok(ExitCode::SUCCESS)
}
