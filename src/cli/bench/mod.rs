//! `enap bench`: measured benchmarks (learning suites, PMM recovery, probabilistic engines).

use std::process::ExitCode;

use super::CliError;

pub mod ltl;
pub mod pmm;

/// The benchmarks.
#[derive(Debug, clap::Subcommand)]
pub enum BenchCommand {
    /// PMM recovery: learn random task PMMs back from sampled episodes (Alergia, extended L*).
    Pmm(pmm::Args),
    /// LTL model checking on a large random Mealy machine (default 100,000 states).
    Ltl(ltl::Args),
}

/// Runs `enap bench ...`.
pub fn run(cmd: BenchCommand) -> Result<ExitCode, CliError> {
    match cmd {
        BenchCommand::Pmm(a) => pmm::run(a),
        BenchCommand::Ltl(a) => ltl::run(a),
    }
}
