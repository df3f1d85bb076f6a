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
    evaluate_task_monitored, evaluate_tracked_monitored, load_pmm_policy, policy_file_format, EvalReport, PolicySource,
    BC_POLICY_FORMAT, ENAP_POLICY_FORMAT,
};
use crate::robot::monitor::{MonitorTally, RolloutMonitor};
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
structure (PMM and ENAP policies): its state count, whether its phase skeleton is isomorphic to
the task's automaton, and whether its phase quotient is the task's automaton (or the rollouts' own
phase automaton; see the book's \"Tasks and closed-loop evaluation\", Structure recovery).
Episode e is seeded from (--seed, e): the same command gives the same report.

--monitor SPEC checks the `ltlf:` properties of a spec file on every rollout (at each step the
task's phase holds as a proposition, e.g. \"carry-red\", and \"success\" at the last step of a
successful episode) and reports per property how many episodes violate it and the first one.

Exit status: 0 evaluated (also when a monitored property is violated: the counts are the result),
2 bad input (unknown task, a policy file of the wrong kind, a policy that returns a NaN action,
zero episodes, a spec the monitor cannot check).

Examples:
  enap eval --task pick-place --policy expert --episodes 100 --seed 1
  enap eval --task peg-insert --policy pmm:peg.json --symbolizer peg-sym.json --json
  enap eval --task peg-insert --policy enap:peg.policy --episodes 100 --seed 1
  enap eval --task pick-place --policy expert --monitor specs/pick_place_rollouts.spec")]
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
    /// Count the episodes that violate each `ltlf:` property of this spec file (over the phases).
    #[arg(long, value_name = "SPEC")]
    pub monitor: Option<PathBuf>,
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
            "structure: {} states (truth {}), minimised skeleton {} states, isomorphic: {}, phase quotient = task: {}, \
             = rollouts' own: {}",
            s.states,
            s.truth_states,
            s.skeleton_states,
            s.isomorphic,
            s.quotient_isomorphic,
            s.quotient_demonstrated
        );
    }
}

type Outcome = (Result<EvalReport, crate::robot::eval::EvalError>, Option<crate::robot::metrics::Structure>);

/// Loads and rolls out an ENAP policy file.
fn eval_enap(
    task: Task,
    a: &Args,
    file: &std::path::Path,
    tick: impl FnMut(usize),
    monitor: Option<&mut MonitorTally>,
) -> Result<Outcome, CliError> {
    let mut p = EnapPolicy::load(file).map_err(CliError::bad_input)?;
    check_widths(file, (p.observation_dim(), p.action_dim()), task, &a.task)?;
    Ok(match evaluate_tracked_monitored(task, &mut p, EnapPolicy::base_mut, a.episodes, a.seed, tick, monitor) {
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
    let mut tally = match &a.monitor {
        Some(spec) => {
            let text = std::fs::read_to_string(spec)
                .map_err(|e| CliError::bad_input(format!("{}: cannot read: {e}", spec.display())))?;
            let origin = spec.display().to_string();
            let props = crate::check::spec::parse_spec_file(&origin, &text).map_err(CliError::bad_input)?;
            let phases: Vec<String> = task.phases().iter().map(|s| s.to_string()).collect();
            Some(MonitorTally::new(RolloutMonitor::new(&props, &phases).map_err(CliError::bad_input)?))
        }
        None => None,
    };
    let bar = Progress::bar(a.episodes as u64, "episodes", a.json);
    let tick = |n: usize| bar.set_position(n as u64);
    let (report, structure) = match PolicySource::parse(&a.policy) {
        PolicySource::Expert => {
            (evaluate_task_monitored(task, &mut Expert::new(task), a.episodes, a.seed, tick, tally.as_mut()), None)
        }
        PolicySource::Pmm(file) => {
            let sym = a.symbolizer.as_ref().ok_or_else(|| {
                CliError::bad_input(
                    "--policy pmm:FILE needs --symbolizer S.json (saved by `enap learn pmm --save-symbolizer`)",
                )
            })?;
            let mut p = load_pmm_policy(task, &file, sym).map_err(CliError::bad_input)?;
            match evaluate_tracked_monitored(task, &mut p, |p| p, a.episodes, a.seed, tick, tally.as_mut()) {
                Ok((r, s)) => (Ok(r), Some(s)),
                Err(e) => (Err(e), None),
            }
        }
        PolicySource::Enap(file) => {
            let (r, s) = eval_enap(task, &a, &file, tick, tally.as_mut())?;
            (r, s)
        }
        PolicySource::File(file) => {
            let format = policy_file_format(&file).map_err(CliError::bad_input)?;
            match format.as_str() {
                ENAP_POLICY_FORMAT => eval_enap(task, &a, &file, tick, tally.as_mut())?,
                BC_POLICY_FORMAT => {
                    let mut p = BcPolicy::load(&file).map_err(CliError::bad_input)?;
                    check_widths(&file, (p.observation_dim(), p.action_dim()), task, &a.task)?;
                    (evaluate_task_monitored(task, &mut p, a.episodes, a.seed, tick, tally.as_mut()), None)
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
        if let (Some(t), Some(spec)) = (&tally, &a.monitor) {
            v["monitor"] = json!({"spec": spec.display().to_string(), "properties": t.counts()});
        }
        outln!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
    } else {
        print_text(&report, &a.policy, structure.as_ref());
        if let (Some(t), Some(spec)) = (&tally, &a.monitor) {
            outln!("monitor {}:", spec.display());
            for c in t.counts() {
                outln!(
                    "  {:<28} violated in {:>5} of {} episodes{}",
                    c.property,
                    c.violations,
                    report.episodes,
                    c.first_episode.map_or(String::new(), |e| format!(" (first: episode {e})"))
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
