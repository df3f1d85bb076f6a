//! `enap bench bc`: the behaviour-cloning baseline sweep of [`crate::robot::bc_sweep`]: the
//! Markdown table on standard output, the JSON report and the SVG plot to files.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::progress::Progress;
use crate::cli::sim::task_arg;
use crate::cli::CliError;
use crate::robot::bc::BcArch;
use crate::robot::bc_sweep::{markdown_table, run_sweep, svg_plot, to_json, SweepConfig};

/// Arguments of `enap bench bc`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
For each task the expert records --demos demonstrations (seed --record-seed); for each fraction
and seed a seeded subset trains each architecture (the defaults of `enap train bc`, the seed also
seeds training), and each policy is rolled out --rollouts times (seed --eval-seed, the same
episodes for every policy). Prints the Markdown table (pooled success with its 95% Wilson
interval, and per seed). The same arguments give the same bytes in every output.

Examples:
  enap bench bc --json bc.json --svg bc.svg
  enap bench bc --tasks peg-insert --archs mlp --demos 40 --rollouts 20 --epochs 5")]
pub struct Args {
    /// Tasks, comma-separated [default: all four].
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub tasks: Vec<String>,
    /// Architectures, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "mlp,gru", value_name = "mlp|gru,...")]
    pub archs: Vec<BcArch>,
    /// Demonstrations recorded per task (the 100% point).
    #[arg(long, default_value_t = 400, value_name = "N")]
    pub demos: usize,
    /// Shares of the demonstrations to train on, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.25,0.5,1", value_name = "F,...")]
    pub fractions: Vec<f64>,
    /// Training seeds, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2", value_name = "S,...")]
    pub seeds: Vec<u64>,
    /// Closed-loop episodes per trained policy.
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub rollouts: usize,
    /// Most epochs [default: each architecture's, as `enap train bc`].
    #[arg(long, value_name = "N")]
    pub epochs: Option<usize>,
    /// Hidden width [default: each architecture's].
    #[arg(long, value_name = "H")]
    pub hidden: Option<usize>,
    /// Seed of the recorded demonstrations.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub record_seed: u64,
    /// Seed of the evaluation episodes.
    #[arg(long, default_value_t = 1_000_003, value_name = "S")]
    pub eval_seed: u64,
    /// Also write the whole report (every run) as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also write the plot of success against data fraction (SVG) to this file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Print one line per finished run on standard error (instead of a progress bar).
    #[arg(long)]
    pub log: bool,
}

impl Args {
    /// The sweep these arguments ask for.
    pub fn config(&self) -> Result<SweepConfig, CliError> {
        let tasks = if self.tasks.is_empty() {
            crate::robot::sim::Task::ALL.to_vec()
        } else {
            self.tasks.iter().map(|t| task_arg(t)).collect::<Result<_, _>>()?
        };
        Ok(SweepConfig {
            tasks,
            archs: self.archs.clone(),
            demos: self.demos,
            fractions: self.fractions.clone(),
            seeds: self.seeds.clone(),
            rollouts: self.rollouts,
            record_seed: self.record_seed,
            eval_seed: self.eval_seed,
            epochs: self.epochs,
            hidden: self.hidden,
        })
    }
}

/// Runs `enap bench bc`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let config = args.config()?;
    let total = config.tasks.len() * config.archs.len() * config.fractions.len() * config.seeds.len();
    // With --log each run is a line instead.
    let bar = Progress::bar(total as u64, "runs", args.log);
    let start = std::time::Instant::now();
    let report = run_sweep(&config, |r, done, total| {
        bar.set_position(done as u64);
        if args.log {
            eprintln!(
                "[{done}/{total} {:.0}s] {} {} {} demos seed {}: {}/{} (epochs {}, kept {})",
                start.elapsed().as_secs_f64(),
                r.task,
                r.arch,
                r.demos,
                r.seed,
                r.successes,
                r.rollouts,
                r.epochs_run,
                r.best_epoch
            );
        }
    })
    .map_err(CliError::bad_input)?;
    bar.finish();
    let write = |path: &PathBuf, text: String, what: &str| {
        crate::io::write_atomic(path, text)
            .map_err(|e| CliError::failure(format!("{}: cannot write the {what}: {e}", path.display())))
    };
    if let Some(p) = &args.json {
        write(p, to_json(&report), "report")?;
    }
    if let Some(p) = &args.svg {
        write(p, svg_plot(&report), "plot")?;
    }
    out!("{}", markdown_table(&report));
    Ok(ExitCode::SUCCESS)
}
