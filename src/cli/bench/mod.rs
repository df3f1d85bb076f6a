//! `enap bench`: measured benchmarks (learning suites, PMM recovery, probabilistic engines).

use std::process::ExitCode;

use super::CliError;

pub mod active;

/// The benchmarks.
#[derive(Debug, clap::Subcommand)]
pub enum BenchCommand {
    /// Learn every deterministic model of a folder with L*, KV and L#; print the queries and time.
    Active(active::Args),
}

/// Runs `enap bench ...`.
pub fn run(cmd: BenchCommand) -> Result<ExitCode, CliError> {
    match cmd {
        BenchCommand::Active(a) => active::run(a),
    }
}
