//! `enap eval`: closed-loop rollouts of a policy on a simulator task.

use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::json;

use crate::cli::progress::Progress;
use crate::cli::sim::task_arg;
use crate::cli::CliError;
use crate::robot::bc::BcPolicy;
use crate::robot::enap::EnapPolicy;
use crate::robot::eval::{
    evaluate_pmm, evaluate_task, evaluate_tracked, load_pmm_policy, policy_file_format, EvalReport, PolicySource,
    BC_POLICY_FORMAT, ENAP_POLICY_FORMAT,
};
use crate::robot::sim::Expert;
use crate::robot::sim::Task;

/// Arguments of `enap eval`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
--policy takes `expert` (the task's scripted expert), `pmm:FILE` (the PMM controller alone: a_base
of each step, features symbolized by --symbolizer, the symbolizer saved by `learn pmm
--save-symbolizer`), `enap:FILE` (an ENAP policy of `enap train enap`: a_base plus the residual
network), or a saved policy FILE, whose \"format\" field names its kind.

Reports the success rate with its 95% Wilson interval, mean episode length, how many episodes
reached each phase, retries, for pick-place the either/matched bin split, and for a PMM policy the
structure (PMM and ENAP policies): its state count and whether its phase skeleton is isomorphic to
the task's automaton.
Episode e is seeded from (--seed, e): the same command gives the same report.

Exit status: 0 evaluated, 2 bad input (unknown task, a policy file of the wrong kind, a policy
that returns a NaN action, zero episodes).

Examples:
  enap eval --task pick-place --policy expert --episodes 100 --seed 1
  enap eval --task peg-insert --policy pmm:peg.json --symbolizer peg-sym.json --json
  enap eval --task peg-insert --policy enap:peg.policy --episodes 100 --seed 1")]
pub struct Args {
    /// The task (see `enap sim list`).
    #[arg(long, value_name = "NAME")]
    pub task: String,
    /// `expert`, `pmm:FILE`, `enap:FILE` or a saved policy file.
    #[arg(long, value_name = "POLICY")]
    pub policy: String,
    /// With `pmm:FILE`: the saved symbolizer that turns features into the PMM's symbols.
    #[arg(long, value_name = "FILE")]
    pub symbolizer: Option<PathBuf>,
    /// How many episodes.
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub episodes: usize,
    /// The seed of the evaluation.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

fn print_text(r: &EvalReport, policy: &str, structure: Option<&crate::robot::metrics::Structure>) {
    outln!("task {}, policy {policy}: {} episodes", r.task, r.episodes);
    outln!(
        "success {}/{} = {:.3}  (95% Wilson [{:.3}, {:.3}])",
        r.successes,
        r.episodes,
        r.success_rate,
        r.interval[0],
        r.interval[1]
    );
    outln!("mean length {:.1} steps; retries {} in {} episodes", r.mean_length, r.retries, r.episodes_with_retries);
    for p in &r.phases {
        outln!("  phase {:<14} reached in {:>5} episodes ({:.3})", p.phase, p.episodes, p.rate);
    }
    if let Some(b) = &r.branch {
        outln!(
            "branch: either bin {:.3}, matched bin {:.3}; red {}/{}, blue {}/{}",
            b.either_rate,
            b.matched_rate,
            b.red[1],
            b.red[0],
            b.blue[1],
            b.blue[0]
        );
    }
    if let Some(s) = structure {
        outln!(
            "structure: {} states (truth {}), minimised skeleton {} states, isomorphic: {}",
            s.states,
            s.truth_states,
            s.skeleton_states,
            s.isomorphic
        );
    }
}

type Outcome = (Result<EvalReport, crate::robot::eval::EvalError>, Option<crate::robot::metrics::Structure>);

/// Loads and rolls out an ENAP policy file.
fn eval_enap(task: Task, a: &Args, file: &std::path::Path, tick: impl FnMut(usize)) -> Result<Outcome, CliError> {
    let mut p = EnapPolicy::load(file).map_err(CliError::bad_input)?;
    check_widths(file, (p.observation_dim(), p.action_dim()), task, &a.task)?;
    Ok(match evaluate_tracked(task, &mut p, EnapPolicy::base_mut, a.episodes, a.seed, tick) {
        Ok((r, s)) => (Ok(r), Some(s)),
        Err(e) => (Err(e), None),
    })
}

/// Refuses a policy whose observation and action widths are not the task's.
fn check_widths(file: &std::path::Path, (obs, act): (usize, usize), task: Task, name: &str) -> Result<(), CliError> {
    if (obs, act) != (task.observation_dim(), task.action_dim()) {
        return Err(CliError::bad_input(format!(
            "{}: the policy maps {obs}-d observations to {act}-d actions; task `{name}` has {}-d observations \
             and {}-d actions",
            file.display(),
            task.observation_dim(),
            task.action_dim()
        )));
    }
    Ok(())
}

/// Runs `enap eval`.
pub fn run(a: Args) -> Result<ExitCode, CliError> {
    let task = task_arg(&a.task)?;
    if a.episodes == 0 {
        return Err(CliError::bad_input("--episodes 0: evaluate at least one episode"));
    }
    let bar = Progress::bar(a.episodes as u64, "episodes", a.json);
    let tick = |n: usize| bar.set_position(n as u64);
    let (report, structure) = match PolicySource::parse(&a.policy) {
        PolicySource::Expert => (evaluate_task(task, &mut Expert::new(task), a.episodes, a.seed, tick), None),
        PolicySource::Pmm(file) => {
            let sym = a.symbolizer.as_ref().ok_or_else(|| {
                CliError::bad_input(
                    "--policy pmm:FILE needs --symbolizer S.json (saved by `enap learn pmm --save-symbolizer`)",
                )
            })?;
            let mut p = load_pmm_policy(task, &file, sym).map_err(CliError::bad_input)?;
            match evaluate_pmm(task, &mut p, a.episodes, a.seed, tick) {
                Ok((r, s)) => (Ok(r), Some(s)),
                Err(e) => (Err(e), None),
            }
        }
        PolicySource::Enap(file) => {
            let (r, s) = eval_enap(task, &a, &file, tick)?;
            (r, s)
        }
        PolicySource::File(file) => {
            let format = policy_file_format(&file).map_err(CliError::bad_input)?;
            match format.as_str() {
                ENAP_POLICY_FORMAT => eval_enap(task, &a, &file, tick)?,
                BC_POLICY_FORMAT => {
                    let mut p = BcPolicy::load(&file).map_err(CliError::bad_input)?;
                    check_widths(&file, (p.observation_dim(), p.action_dim()), task, &a.task)?;
                    (evaluate_task(task, &mut p, a.episodes, a.seed, tick), None)
                }
                "enap.pmm" => {
                    return Err(CliError::bad_input(format!(
                        "{}: this is a PMM, not a saved policy: pass it as pmm:{}",
                        file.display(),
                        file.display()
                    )))
                }
                other => {
                    return Err(CliError::bad_input(format!(
                        "{}: `{other}` is not a policy format enap can evaluate",
                        file.display()
                    )))
                }
            }
        }
    };
    bar.finish();
    let report = report.map_err(CliError::bad_input)?;
    if a.json {
        let mut v = serde_json::to_value(&report).expect("JSON");
        v["policy"] = json!(a.policy);
        if let Some(s) = &structure {
            v["structure"] = serde_json::to_value(s).expect("JSON");
        }
        outln!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
    } else {
        print_text(&report, &a.policy, structure.as_ref());
    }
    Ok(ExitCode::SUCCESS)
}
