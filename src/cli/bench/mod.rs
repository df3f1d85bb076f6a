//! `enap bench`: measured benchmarks (learning suites, PMM recovery, probabilistic engines).

use std::process::ExitCode;

use super::CliError;

pub mod pmm;
pub mod pmm_scale;

/// The benchmarks.
#[derive(Debug, clap::Subcommand)]
pub enum BenchCommand {
    /// PMM recovery: learn random task PMMs back from sampled episodes (Alergia, extended L*).
    Pmm(pmm::Args),
    /// Extended L* scaling: seconds and peak memory from 10k to 1M steps with 64-d embeddings.
    PmmScale(pmm_scale::Args),
}

/// Runs `enap bench ...`.
pub fn run(cmd: BenchCommand) -> Result<ExitCode, CliError> {
    match cmd {
        BenchCommand::Pmm(a) => pmm::run(a),
        BenchCommand::PmmScale(a) => pmm_scale::run(a),
    }
}
