//! `enap bench pmm`: the PMM recovery benchmark of [`crate::bench::pmm`], with a progress bar on
//! standard error, the Markdown table on standard output and, with `--csv`, the CSV.
//!
//! Everything is seeded by `--seed`: the same command prints the same bytes (the seconds
//! column appears only with `--timing`).

use std::path::PathBuf;
use std::process::ExitCode;

use crate::bench::pmm::{csv, markdown, run_bench, settings, PmmLearner, Sweep};
use crate::bench::task::TaskClass;
use crate::cli::progress::Progress;
use crate::cli::CliError;

/// Arguments of `enap bench pmm`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Prints a Markdown table, one row per (class, setting, learner): how many learned PMMs are
isomorphic to the truth, the state-count error, and the total-variation error of δ and of the
next-symbol frequencies on matched states. Settings vary one axis at a time around the base
(--base-episodes, no noise, no flips). The same arguments print the same bytes (without --timing).

Examples:
  enap bench pmm --seed 0 --csv pmm.csv
  enap bench pmm --models 2 --classes last-two --learners alergia,ext-window:1")]
pub struct Args {
    /// Seed of everything (task PMMs, episodes, learners).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Random task PMMs per class and setting.
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub models: usize,
    /// Task classes to run, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "last-two,general")]
    pub classes: Vec<ClassArg>,
    /// Learners to run, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = PmmLearner::ALL_NAMES)]
    pub learners: Vec<PmmLearner>,
    /// Episode count of the base setting.
    #[arg(long, default_value_t = 200, value_name = "N")]
    pub base_episodes: usize,
    /// Episode counts to sweep (noise-free), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "50,1000", value_name = "N,...")]
    pub episodes: Vec<usize>,
    /// Action-noise standard deviations to sweep (with the base episode count), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.05,0.2", value_name = "SD,...")]
    pub noise: Vec<f64>,
    /// Symbol-flip rates to sweep (with the base episode count), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.01,0.05", value_name = "RATE,...")]
    pub flip: Vec<f64>,
    /// Alergia's Hoeffding eps (as `enap learn alergia --eps`).
    #[arg(long, default_value_t = 0.005, value_name = "F")]
    pub eps: f64,
    /// Add the mean seconds per learning run (not byte-reproducible).
    #[arg(long)]
    pub timing: bool,
    /// Also write the table to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// `--classes`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ClassArg {
    /// The state is a function of the last two symbols.
    LastTwo,
    /// Unrestricted random task PMMs.
    General,
}

impl Args {
    /// The benchmark these arguments ask for.
    pub fn sweep(&self) -> Sweep {
        Sweep {
            seed: self.seed,
            models: self.models,
            classes: self
                .classes
                .iter()
                .map(|c| match c {
                    ClassArg::LastTwo => TaskClass::LastTwo,
                    ClassArg::General => TaskClass::General,
                })
                .collect(),
            learners: self.learners.clone(),
            base_episodes: self.base_episodes,
            episodes: self.episodes.clone(),
            noise: self.noise.clone(),
            flip: self.flip.clone(),
            eps: self.eps,
        }
    }
}

/// Runs `enap bench pmm`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if args.models == 0 || args.base_episodes == 0 || args.episodes.contains(&0) {
        return Err(CliError::bad_input("--models and episode counts must be at least 1"));
    }
    if let Some(x) = args.noise.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
        return Err(CliError::bad_input(format!("--noise {x}: expected a finite standard deviation >= 0")));
    }
    if let Some(x) = args.flip.iter().find(|x| !(0.0..=1.0).contains(*x)) {
        return Err(CliError::bad_input(format!("--flip {x}: expected a rate in [0, 1]")));
    }
    if !(args.eps.is_finite() && args.eps > 0.0 && args.eps <= 2.0) {
        return Err(CliError::bad_input(format!("--eps {}: expected a number in (0, 2]", args.eps)));
    }
    let sweep = args.sweep();
    let total = (args.classes.len() * settings(&sweep).len() * args.models) as u64;
    let bar = Progress::bar(total, "models learned", false);
    let rows = run_bench(&sweep, &|| bar.inc(1));
    bar.finish();
    if let Some(path) = &args.csv {
        crate::cli::write_report(path, csv(&rows, args.timing), "CSV")?;
    }
    out!("{}", markdown(&rows, args.timing));
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cmd {
        #[command(flatten)]
        args: Args,
    }

    #[test]
    fn list_defaults_are_the_documented_ones() {
        assert_eq!(PmmLearner::ALL.map(PmmLearner::name).join(","), PmmLearner::ALL_NAMES);
        let a = Cmd::parse_from(["bench-pmm"]).args;
        assert_eq!(a.learners, PmmLearner::ALL);
        assert_eq!(a.classes, [ClassArg::LastTwo, ClassArg::General]);
        assert_eq!(a.episodes, [50, 1000]);
        assert_eq!(a.noise, [0.05, 0.2]);
        assert_eq!(a.flip, [0.01, 0.05]);
    }
}
