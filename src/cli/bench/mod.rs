//! `enap bench`: measured benchmarks (learning suites, PMM recovery, probabilistic engines).

use std::process::ExitCode;

use super::CliError;

/// The benchmarks.
#[derive(Debug, clap::Subcommand)]
pub enum BenchCommand {}

/// Runs `enap bench ...`.
pub fn run(cmd: BenchCommand) -> Result<ExitCode, CliError> {
    match cmd {}
}
