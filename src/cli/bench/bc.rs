//! `enap bench bc`: the behaviour-cloning baseline sweep of [`crate::robot::bc_sweep`]: the
//! Markdown table on standard output, the JSON report and the SVG plot to files.

use std::process::ExitCode;

use crate::cli::bench::sweep::SweepArgs;
use crate::cli::progress::Progress;
use crate::cli::write_report;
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
    /// Tasks, shares, rollouts, seeds of recording and evaluation, report files.
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Architectures, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "mlp,gru", value_name = "mlp|gru,...")]
    pub archs: Vec<BcArch>,
    /// Training seeds, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2", value_name = "S,...")]
    pub seeds: Vec<u64>,
    /// Hidden width [default: each architecture's].
    #[arg(long, value_name = "H")]
    pub hidden: Option<usize>,
}

impl Args {
    /// The sweep these arguments ask for.
    pub fn config(&self) -> Result<SweepConfig, CliError> {
        let s = &self.sweep;
        Ok(SweepConfig {
            tasks: s.tasks()?,
            archs: self.archs.clone(),
            demos: s.demos,
            fractions: s.fractions.clone(),
            seeds: self.seeds.clone(),
            rollouts: s.rollouts,
            record_seed: s.record_seed,
            eval_seed: s.eval_seed,
            epochs: s.epochs,
            hidden: self.hidden,
        })
    }
}

/// Runs `enap bench bc`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let config = args.config()?;
    let total = config.tasks.len() * config.archs.len() * config.fractions.len() * config.seeds.len();
    // With --log each run is a line instead.
    let bar = Progress::bar(total as u64, "runs", args.sweep.log);
    let start = std::time::Instant::now();
    let report = run_sweep(&config, |r, done, total| {
        bar.set_position(done as u64);
        if args.sweep.log {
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
    if let Some(p) = &args.sweep.json {
        write_report(p, to_json(&report), "report")?;
    }
    if let Some(p) = &args.sweep.svg {
        write_report(p, svg_plot(&report), "plot")?;
    }
    out!("{}", markdown_table(&report));
    Ok(ExitCode::SUCCESS)
}
