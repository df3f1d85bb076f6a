//! `enap bench active`: learn every deterministic model of a folder (or one seeded random
//! Mealy machine) with each chosen learner, and print what it cost.
//!
//! One row per (model, algorithm): the states learned, whether the result is equivalent to the
//! model, the membership queries and symbols that reached the system (after the cache), the
//! equivalence queries, and the seconds of the learning run in-process (the fastest of
//! `--repeat` runs; model loading and the final equivalence check are outside the clock).
//! `--csv` writes every statistics field.

use std::path::PathBuf;
use std::process::ExitCode;

use super::super::progress::Progress;
use super::super::CliError;
use crate::automata::ops::random_mealy;
use crate::bench::active::{collect_models, csv, table, Target};
use crate::io::{load_model, AnyModel};
use crate::learn::{Algorithm, OracleError, OracleSpec};

/// Arguments of `enap bench active`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Every .dot/.json model under --suite (recursively, in path order) that is a DFA, Mealy or Moore
machine is learned by each algorithm; other models (MDPs, stochastic or non-deterministic
machines) are skipped and counted on standard error. --random-mealy N instead learns one seeded
random minimal Mealy machine with N states. Queries are counted after the cache, as in
`enap learn active --stats`. The system answers with output numbers (Mealy and Moore outputs
are replaced by their indices before learning); seconds are the learning run in-process
(learner, cache and equivalence oracle; no model loading), the fastest of --repeat runs.

Examples:
  enap bench active --suite examples/models/aalpy --algorithms lstar,kv,lsharp --oracle perfect
  enap bench active --suite models/ --oracle wp:2 --csv results.csv
  enap bench active --suite models/ --repeat 10 --csv times.csv
  enap bench active --random-mealy 1000 --inputs 5 --outputs 5 --seed 1 --algorithms lsharp")]
pub struct Args {
    /// Folder of models to learn (searched recursively).
    #[arg(long, value_name = "DIR", required_unless_present = "random_mealy", conflicts_with = "random_mealy")]
    pub suite: Option<PathBuf>,
    /// Learn one random minimal Mealy machine with this many states instead of a suite.
    #[arg(long, value_name = "STATES")]
    pub random_mealy: Option<usize>,
    /// With --random-mealy: number of inputs of the random machine.
    #[arg(long, default_value_t = 5, requires = "random_mealy")]
    pub inputs: usize,
    /// With --random-mealy: number of outputs of the random machine.
    #[arg(long, default_value_t = 5, requires = "random_mealy")]
    pub outputs: usize,
    /// Comma-separated learners: lstar, kv, lsharp.
    #[arg(long, default_value = "lstar,kv,lsharp", value_delimiter = ',')]
    pub algorithms: Vec<String>,
    /// Equivalence oracle: perfect, w:K, wp:K (K: extra states), random-wp:N, random-walk:N,
    /// random-words:N or state-prefix:N (N: tests, or steps, per query), as in `enap learn
    /// active`.
    #[arg(long, default_value = "perfect")]
    pub oracle: String,
    /// Seed of the random machine and of random equivalence oracles.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Also write every statistics field, one row per (model, algorithm), to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Learn each (model, algorithm) this many times and report the fastest run's seconds
    /// (query counts are the same every time), so that microsecond runs are not noise.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
}

/// Runs `enap bench active`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let algorithms: Vec<Algorithm> = args
        .algorithms
        .iter()
        .map(|a| a.trim().parse::<Algorithm>().map_err(|e| CliError::bad_input(format!("--algorithms: {e}"))))
        .collect::<Result<_, _>>()?;
    if algorithms.is_empty() {
        return Err(CliError::bad_input("--algorithms: name at least one of lstar, kv, lsharp"));
    }
    let oracle: OracleSpec = args.oracle.parse().map_err(|e| CliError::bad_input(format!("--oracle: {e}")))?;

    let mut models: Vec<(String, AnyModel)> = Vec::new();
    let mut skipped = Vec::new();
    if let Some(n) = args.random_mealy {
        let m = random_mealy(n, args.inputs, args.outputs, args.seed).map_err(CliError::bad_input)?;
        models.push((format!("random-mealy-{n}x{}-seed{}", args.inputs, args.seed), AnyModel::Mealy(m)));
    } else if let Some(dir) = &args.suite {
        if !dir.is_dir() {
            return Err(CliError::bad_input(format!("--suite {}: not a folder", dir.display())));
        }
        let mut files = Vec::new();
        collect_models(dir, &mut files).map_err(|e| CliError::bad_input(format!("--suite {}: {e}", dir.display())))?;
        files.sort();
        for f in files {
            let name = f.strip_prefix(dir).unwrap_or(&f).display().to_string();
            match load_model(&f) {
                Ok(AnyModel::Pmm(_)) => skipped.push(format!("{name}: not deterministic")),
                Ok(m) => models.push((name, m)),
                Err(e) => skipped.push(format!("{name}: {e}")),
            }
        }
    }

    // Outputs are learned as output indices (the system answers with ids, not fresh strings),
    // built here, before any clock starts.
    let models: Vec<(String, Target)> =
        models.into_iter().filter_map(|(name, m)| Target::new(m).map(|t| (name, t))).collect();
    let total = models.len() * algorithms.len();
    let bar = Progress::bar(total as u64, "runs", false);
    let mut rows = Vec::with_capacity(total);
    for (name, model) in &models {
        for &algorithm in &algorithms {
            if bar.is_shown() {
                bar.set_message(format!("{name} / {algorithm}"));
            }
            let run = |model: &Target| model.measure(name, algorithm, oracle, args.seed);
            let failed = |e: OracleError| CliError::failure(format!("{name} / {algorithm}: {e}"));
            let mut row = run(model).map_err(failed)?;
            for _ in 1..args.repeat {
                let again = run(model).map_err(failed)?;
                row.stats.learning_seconds = row.stats.learning_seconds.min(again.stats.learning_seconds);
                row.stats.total_seconds = row.stats.total_seconds.min(again.stats.total_seconds);
            }
            rows.push(row);
            bar.inc(1);
        }
    }
    bar.finish();
    out!("{}", table(&rows));
    for s in &skipped {
        eprintln!("skipped {s}");
    }
    if let Some(path) = &args.csv {
        crate::io::write_atomic(path, csv(&rows))
            .map_err(|e| CliError::failure(format!("cannot write {}: {e}", path.display())))?;
    }
    Ok(ExitCode::SUCCESS)
}
