//! `enap sim`: the built-in simulator tasks: list them, record expert demonstrations.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde_json::json;

use crate::cli::progress::Progress;
use crate::cli::CliError;
use crate::robot::eval::record;
use crate::robot::sim::Task;

/// What to do with the simulator.
#[derive(Debug, clap::Subcommand)]
pub enum SimCommand {
    /// List the tasks: name, phases, observation and action sizes.
    List(ListArgs),
    /// Record demonstrations of a task's scripted expert (features, actions, true phases).
    Record(RecordArgs),
}

/// Arguments of `enap sim list`.
#[derive(Debug, clap::Args)]
pub struct ListArgs {
    /// Print a JSON list of objects (`name`, `phases`, `observation_dim`, `action_dim`, ...).
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `enap sim record`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Each step carries the observation `features`, the expert's `action` and the ground-truth `phase`
(learners never read it; `enap metrics` and the tests do). Episode e is seeded from (--seed, e), so
the same command gives the same bytes. The file is written only when every episode is recorded.

Examples:
  enap sim record --task pick-place --episodes 400 --seed 1 --out demos.jsonl
  enap sim record --task peg-insert --episodes 50 --seed 2 --out peg.npz")]
pub struct RecordArgs {
    /// The task (see `enap sim list`).
    #[arg(long, value_name = "NAME")]
    pub task: String,
    /// How many episodes.
    #[arg(long, value_name = "N")]
    pub episodes: usize,
    /// The seed of the whole recording.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Where to write: `.jsonl` (JSON Lines) or `.npz` (NumPy).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// The task called `name`, or bad input listing the known ones.
pub fn task_arg(name: &str) -> Result<Task, CliError> {
    Task::from_name(name).ok_or_else(|| {
        let known: Vec<&str> = Task::ALL.iter().map(|t| t.name()).collect();
        CliError::bad_input(format!("unknown task `{name}`: the tasks are {}", known.join(", ")))
    })
}

/// Writes through a temporary file beside `path`, renamed into place only on success.
pub fn write_via_temp(path: &Path, write: impl FnOnce(&Path) -> Result<(), String>) -> Result<(), CliError> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.partial"));
    if let Err(e) = write(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(CliError::failure(e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        CliError::failure(format!("{}: cannot write: {e}", path.display()))
    })
}

/// Runs `enap sim ...`.
pub fn run(cmd: SimCommand) -> Result<ExitCode, CliError> {
    match cmd {
        SimCommand::List(a) => {
            if a.json {
                let v: Vec<serde_json::Value> = Task::ALL
                    .iter()
                    .map(|t| {
                        json!({"name": t.name(), "phases": t.phases(), "observation_dim": t.observation_dim(),
                               "action_dim": t.action_dim(), "max_steps": t.max_steps(),
                               "features": t.feature_names(), "description": t.description()})
                    })
                    .collect();
                outln!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
            } else {
                outln!("{:<16} {:>4} {:>4} {:>6}  phases", "task", "obs", "act", "steps");
                for t in Task::ALL {
                    outln!(
                        "{:<16} {:>4} {:>4} {:>6}  {}",
                        t.name(),
                        t.observation_dim(),
                        t.action_dim(),
                        t.max_steps(),
                        t.phases().join(" ")
                    );
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        SimCommand::Record(a) => {
            let task = task_arg(&a.task)?;
            if a.episodes == 0 {
                return Err(CliError::bad_input("--episodes 0: record at least one episode"));
            }
            let npz = match a.out.extension().and_then(|e| e.to_str()) {
                Some(e) if e.eq_ignore_ascii_case("npz") => true,
                Some(e) if ["jsonl", "ndjson", "json"].iter().any(|x| e.eq_ignore_ascii_case(x)) => false,
                _ => {
                    return Err(CliError::bad_input(format!(
                        "{}: unknown dataset extension (use .jsonl or .npz)",
                        a.out.display()
                    )))
                }
            };
            let bar = Progress::bar(a.episodes as u64, "episodes", false);
            let (data, ok) =
                record(task, a.episodes, a.seed, |n| bar.set_position(n as u64)).map_err(CliError::bad_input)?;
            bar.finish();
            write_via_temp(&a.out, |tmp| {
                if npz { data.write_npz(tmp) } else { data.write_jsonl(tmp) }.map_err(|e| e.to_string())
            })?;
            eprintln!(
                "recorded {} episodes ({} steps) of {}: the expert succeeded in {ok}; wrote {}",
                a.episodes,
                data.num_steps(),
                task.name(),
                a.out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}
