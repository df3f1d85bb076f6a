//! `enap run`: run a model on inputs.

use std::process::ExitCode;

use super::CliError;

/// What to run.
#[derive(Debug, clap::Subcommand)]
pub enum RunCommand {
    /// A learned PMM as a reactive controller: prints the state/action trace of an input sequence.
    Pmm(super::run_pmm::Args),
}

/// Runs `enap run ...`.
pub fn run(cmd: RunCommand) -> Result<ExitCode, CliError> {
    match cmd {
        RunCommand::Pmm(a) => super::run_pmm::run(a),
    }
}
