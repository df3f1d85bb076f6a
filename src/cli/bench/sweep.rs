//! The arguments `enap bench bc` and `enap bench enap` share: which tasks, how many
//! demonstrations and rollouts, the recording and evaluation seeds, the epoch cap, and the
//! report files both write (through `cli::write_report`).

use std::path::PathBuf;

use crate::cli::sim::task_arg;
use crate::cli::CliError;
use crate::robot::sim::Task;

/// Shared arguments of the closed-loop experiments (flattened into each command's own).
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Tasks, comma-separated [default: all four].
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub tasks: Vec<String>,
    /// Demonstrations recorded per task (the 100% point).
    #[arg(long, default_value_t = 400, value_name = "N")]
    pub demos: usize,
    /// Shares of the demonstrations to train on, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.25,0.5,1", value_name = "F,...")]
    pub fractions: Vec<f64>,
    /// Closed-loop episodes per trained policy.
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub rollouts: usize,
    /// Most epochs of every network [default: each one's own, as `enap train`].
    #[arg(long, value_name = "N")]
    pub epochs: Option<usize>,
    /// Seed of the recorded demonstrations.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub record_seed: u64,
    /// Seed of the evaluation episodes.
    #[arg(long, default_value_t = 1_000_003, value_name = "S")]
    pub eval_seed: u64,
    /// Also write the whole report (every run) as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also write the plot of success against data share (SVG) to this file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Print one line per finished run on standard error (instead of a progress bar).
    #[arg(long)]
    pub log: bool,
}

impl SweepArgs {
    /// The tasks asked for, every task when none is named.
    pub fn tasks(&self) -> Result<Vec<Task>, CliError> {
        if self.tasks.is_empty() {
            Ok(Task::ALL.to_vec())
        } else {
            self.tasks.iter().map(|t| task_arg(t)).collect()
        }
    }
}
