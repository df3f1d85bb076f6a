//! `enap bench enap`: the ENAP against behaviour cloning experiment of
//! [`crate::robot::enap_sweep`]: the Markdown tables on standard output, the CSV, JSON and SVG
//! to files.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::bench::sweep::SweepArgs;
use crate::cli::progress::Progress;
use crate::cli::write_report;
use crate::cli::CliError;
use crate::learn::extended::EncoderSpec;
use crate::robot::em::EmConfig;
use crate::robot::enap::{EnapConfig, ResidualLoss};
use crate::robot::enap_sweep::{
    markdown_table, run_enap_sweep_with, svg_plot, to_csv, to_json, EnapSweepConfig, EnapSweepError, RunJournal,
    Variant,
};

/// Arguments of `enap bench enap`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
For each task the expert records --demos demonstrations (seed --record-seed); for each share and
seed a seeded subset (the same subsets as `enap bench bc`) trains every variant, the seed also
seeding training, and each policy is rolled out --rollouts times (seed --eval-seed, the same
episodes for every policy).

Variants: enap (PMM a_base + residual, structure co-trained with --em-rounds of EM), enap-pmm
(its PMM controller alone), enap-no-em (the same without EM), bc-mlp, bc-gru (hidden widths sized to the residual's parameter count; --bc-default-width
keeps BC's own), and the ablations tau-F (τ_sim = F), no-contrastive, no-state-head (the last two
need --encoder rnn:train). Variants with equal settings are trained once.

Prints the success table (pooled rate, 95% Wilson interval, per-seed rates), the structure table
(PMM states, seeds whose phase skeleton is isomorphic to the task automaton, the six metrics) and
the parameter counts. The same arguments give the same bytes in every output.

With --journal FILE every finished training is kept in FILE with its settings, and the runs FILE
already holds are reused instead of trained again: run the same command again to continue an
interrupted experiment, or separate commands (shares, seeds, variants) into one journal and a last
command over all of them to get one report and one plot. Start a new journal after changing enap.

Examples:
  enap bench enap --csv enap.csv --json enap.json --svg enap.svg
  enap bench enap --journal grid.jsonl --fractions 1 && enap bench enap --journal grid.jsonl --svg all.svg
  enap bench enap --tasks peg-insert --variants enap,bc-mlp --demos 20 --fractions 1 --seeds 0 --rollouts 10 --epochs 5
  enap bench enap --variants enap,tau-0.4,tau-0.8,no-contrastive,no-state-head --encoder rnn:train")]
pub struct Args {
    /// Tasks, shares, rollouts, seeds of recording and evaluation, report files.
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Variants, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "enap,enap-pmm,enap-no-em,bc-mlp,bc-gru", value_name = "V,...")]
    pub variants: Vec<Variant>,
    /// Training seeds, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2,3,4", value_name = "S,...")]
    pub seeds: Vec<u64>,
    /// History encoder of the ENAP variants (window:K, random-rnn, rnn:train, ...) [default: window:1].
    #[arg(long, value_parser = |s: &str| s.parse::<EncoderSpec>(), value_name = "ENCODER")]
    pub encoder: Option<EncoderSpec>,
    /// The residual's training loss.
    #[arg(long, default_value = "mse", value_name = "mse|gaussian-nll")]
    pub loss: ResidualLoss,
    /// EM rounds (M-steps) of the full variants, the other EM settings `EmConfig`'s defaults;
    /// 0: no EM (then enap and enap-no-em are the same).
    #[arg(long, default_value_t = 3, value_name = "K")]
    pub em_rounds: usize,
    /// Keep BC's default hidden widths instead of matching the residual's parameter count.
    #[arg(long)]
    pub bc_default_width: bool,
    /// Also write the pooled cells as CSV to this file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Also write the Markdown tables to this file (as printed).
    #[arg(long, value_name = "FILE")]
    pub markdown: Option<PathBuf>,
    /// Keep every finished run in this file (JSON Lines) and reuse the runs it holds.
    #[arg(long, value_name = "FILE")]
    pub journal: Option<PathBuf>,
}

impl Args {
    /// The experiment these arguments ask for.
    pub fn config(&self) -> Result<EnapSweepConfig, CliError> {
        let s = &self.sweep;
        let enap = EnapConfig { encoder: self.encoder.clone(), loss: self.loss, ..EnapConfig::default() };
        let c = EnapSweepConfig {
            tasks: s.tasks()?,
            variants: self.variants.clone(),
            demos: s.demos,
            fractions: s.fractions.clone(),
            seeds: self.seeds.clone(),
            rollouts: s.rollouts,
            record_seed: s.record_seed,
            eval_seed: s.eval_seed,
            epochs: s.epochs,
            enap,
            match_parameters: !self.bc_default_width,
            em: (self.em_rounds > 0).then(|| EmConfig { rounds: self.em_rounds, ..EmConfig::default() }),
        };
        Ok(c)
    }
}

/// Runs `enap bench enap`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let config = args.config()?;
    let total = config.tasks.len() * config.variants.len() * config.fractions.len() * config.seeds.len();
    let bar = Progress::bar(total as u64, "runs", args.sweep.log);
    let journal = args.journal.as_ref().map(RunJournal::open).transpose().map_err(CliError::bad_input)?;
    let start = std::time::Instant::now();
    let report = run_enap_sweep_with(&config, journal.as_ref(), |r, done, total| {
        bar.set_position(done as u64);
        if args.sweep.log {
            eprintln!(
                "[{done}/{total} {:.0}s] {} {} {} demos seed {}: {}/{} (states {}, parameters {}, epochs {}{})",
                start.elapsed().as_secs_f64(),
                r.task,
                r.variant,
                r.demos,
                r.seed,
                r.successes,
                r.rollouts,
                r.states.map_or("–".into(), |s| s.to_string()),
                r.parameters,
                r.epochs_run,
                r.error.as_ref().map_or(String::new(), |e| format!("; no policy: {e}")),
            );
        }
    })
    .map_err(|e| match e {
        EnapSweepError::Journal { .. } => CliError::failure(e.to_string()),
        e => CliError::bad_input(e),
    })?;
    bar.finish();
    let table = markdown_table(&report);
    if let Some(p) = &args.csv {
        write_report(p, to_csv(&report), "table")?;
    }
    if let Some(p) = &args.sweep.json {
        write_report(p, to_json(&report), "report")?;
    }
    if let Some(p) = &args.sweep.svg {
        write_report(p, svg_plot(&report), "plot")?;
    }
    if let Some(p) = &args.markdown {
        write_report(p, &table, "tables")?;
    }
    out!("{table}");
    Ok(ExitCode::SUCCESS)
}
