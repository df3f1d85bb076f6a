//! `enap bench prob`: the probabilistic engine on a seeded random MDP (scale), and random PMMs
//! exported to PRISM with enap's answers (differential check against Storm, see
//! `scripts/storm_compare.py`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use serde_json::json;

use super::super::progress::{self, Progress};
use super::super::CliError;
use crate::bench::prob::differential_pmm;
use crate::check::prob::interval::{reach_interval, Opt};
use crate::check::prob::random::{random_mdp, RandomMdpSpec};
use crate::check::prob::{evaluate_str, ProbOptions};
use crate::io::AnyModel;

/// Arguments of `enap bench prob`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Scale: generates a random MDP (absorbing states `goal` and `fail`, every choice can exit to one of
them) and computes Pmax(F goal) by sound interval iteration; prints the interval and the time of
each phase. --export-explicit PREFIX (alias --export-prism) writes PREFIX.tra and PREFIX.lab, the
explicit transition/label format that `storm --explicit PREFIX.tra PREFIX.lab` and
stormpy.build_model_from_explicit read (PRISM's explicit layout with Storm's `mdp` header line).

Differential: --differential DIR writes COUNT random PMMs as DIR/pmm_<i>.prism (enap's PRISM export)
and enap's answers to Pmax/Pmin [F \"goal\"] and [F<=K \"goal\"] as DIR/enap.json.

Examples:
  enap bench prob --states 1000000 --transitions 6000000 --seed 1
  enap bench prob --states 1000000 --transitions 6000000 --seed 1 --export-explicit /tmp/mdp
  enap bench prob --differential /tmp/diff --count 50 --seed 1")]
pub struct Args {
    /// Number of states of the random MDP (including goal and fail).
    #[arg(long, default_value_t = 1_000_000, value_name = "N")]
    pub states: usize,
    /// Number of transitions (branches) of the random MDP.
    #[arg(long, default_value_t = 6_000_000, value_name = "N")]
    pub transitions: usize,
    /// Choices (actions) per state.
    #[arg(long, default_value_t = 2, value_name = "N")]
    pub actions: usize,
    /// Mean probability with which a choice exits to goal or fail.
    #[arg(long, default_value_t = 0.05, value_name = "P")]
    pub exit: f64,
    /// Seed of the generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Width of the reported interval: iteration stops once the bounds are this close.
    #[arg(long, default_value_t = 1e-6, value_name = "EPS")]
    pub precision: f64,
    /// Compute Pmin instead of Pmax.
    #[arg(long)]
    pub min: bool,
    /// Write the MDP as PREFIX.tra / PREFIX.lab (explicit format for Storm) and stop.
    #[arg(long, value_name = "PREFIX", alias = "export-prism")]
    pub export_explicit: Option<PathBuf>,
    /// Differential mode: write random PMMs and enap's answers into this directory.
    #[arg(long, value_name = "DIR")]
    pub differential: Option<PathBuf>,
    /// Number of random PMMs in differential mode.
    #[arg(long, default_value_t = 50, value_name = "N")]
    pub count: usize,
    /// Step bound of the bounded queries in differential mode.
    #[arg(long, default_value_t = 5, value_name = "K")]
    pub steps: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `enap bench prob`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if let Some(dir) = &args.differential {
        return differential(&args, dir);
    }
    let spec = RandomMdpSpec {
        states: args.states,
        transitions: args.transitions,
        actions: args.actions,
        exit: args.exit,
        seed: args.seed,
    };
    let t0 = Instant::now();
    let message = format!("generating a random MDP with {} states", args.states);
    let r = progress::spin(message, args.json, || random_mdp(&spec)).map_err(CliError::bad_input)?;
    let generate_s = t0.elapsed().as_secs_f64();
    if let Some(prefix) = &args.export_explicit {
        let tra_path = prefix.with_extension("tra");
        let lab_path = prefix.with_extension("lab");
        let (mut tra, mut lab) = (Vec::new(), Vec::new());
        r.mdp
            .write_prism_explicit(&mut tra, &mut lab, &[("goal", vec![r.goal]), ("fail", vec![r.fail])])
            .map_err(|e| CliError::failure(format!("{}: cannot write: {e}", tra_path.display())))?;
        for (p, bytes) in [(&tra_path, tra), (&lab_path, lab)] {
            crate::io::write_atomic(p, bytes)
                .map_err(|e| CliError::failure(format!("{}: cannot write: {e}", p.display())))?;
        }
        outln!("wrote {} and {}", tra_path.display(), lab_path.display());
        return Ok(ExitCode::SUCCESS);
    }
    let opt = if args.min { Opt::Min } else { Opt::Max };
    let mut target = vec![false; r.mdp.num_states()];
    target[r.goal as usize] = true;
    let t1 = Instant::now();
    let b = progress::spin("checking", args.json, || reach_interval(&r.mdp, &target, opt, args.precision, u64::MAX));
    let check_s = t1.elapsed().as_secs_f64();
    let query = if args.min { "Pmin=? [ F \"goal\" ]" } else { "Pmax=? [ F \"goal\" ]" };
    if args.json {
        outln!(
            "{}",
            json!({
                "query": query,
                "states": r.mdp.num_states(),
                "transitions": r.mdp.num_branches(),
                "choices": r.mdp.num_choices(),
                "seed": args.seed,
                "lower": b.lower,
                "upper": b.upper,
                "width": b.upper - b.lower,
                "converged": b.converged,
                "numeric_states": b.numeric_states,
                "state_updates": b.sweeps,
                "generate_seconds": generate_s,
                "check_seconds": check_s,
            })
        );
    } else {
        outln!(
            "random MDP: {} states, {} choices, {} transitions (seed {})",
            r.mdp.num_states(),
            r.mdp.num_choices(),
            r.mdp.num_branches(),
            args.seed
        );
        outln!("{query} ∈ [{:.9}, {:.9}] (width {:.2e})", b.lower, b.upper, b.upper - b.lower);
        outln!(
            "generate {generate_s:.3} s, check {check_s:.3} s ({} numeric states, {} state updates)",
            b.numeric_states,
            b.sweeps
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Writes random PMMs (with `goal` on a few states) as PRISM, and enap's exact-enough answers.
fn differential(args: &Args, dir: &PathBuf) -> Result<ExitCode, CliError> {
    std::fs::create_dir_all(dir).map_err(|e| CliError::failure(format!("{}: {e}", dir.display())))?;
    let mut cases = Vec::new();
    let bar = Progress::bar(args.count as u64, "PMMs", args.json);
    for i in 0..args.count {
        bar.inc(1);
        let pmm = differential_pmm(i, args.seed).map_err(CliError::failure)?;
        let name = format!("pmm_{i}.prism");
        let text = crate::io::prism::to_prism(&AnyModel::Pmm(pmm.clone()));
        crate::io::write_atomic(dir.join(&name), text).map_err(|e| CliError::failure(format!("{name}: {e}")))?;
        let k = args.steps;
        let mut results = Vec::new();
        for q in [
            "Pmax=? [ F \"goal\" ]".to_string(),
            "Pmin=? [ F \"goal\" ]".to_string(),
            format!("Pmax=? [ F<={k} \"goal\" ]"),
            format!("Pmin=? [ F<={k} \"goal\" ]"),
        ] {
            let o = ProbOptions { precision: args.precision, ..Default::default() };
            let r = evaluate_str(&pmm, &q, &o).map_err(CliError::failure)?;
            results.push(json!({"query": q, "lower": r.lower, "upper": r.upper, "method": r.method}));
        }
        cases.push(json!({"file": name, "states": pmm.num_states(), "inputs": pmm.inputs().len(), "results": results}));
    }
    bar.finish();
    let out = dir.join("enap.json");
    crate::io::write_atomic(&out, serde_json::to_string_pretty(&json!({"cases": cases})).expect("json"))
        .map_err(|e| CliError::failure(format!("{}: {e}", out.display())))?;
    outln!("wrote {} PMMs and {}", args.count, out.display());
    Ok(ExitCode::SUCCESS)
}
