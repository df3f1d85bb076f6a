//! `enap run`: run a model on inputs.

use std::process::ExitCode;

use super::CliError;

/// What to run.
#[derive(Debug, clap::Subcommand)]
pub enum RunCommand {}

/// Runs `enap run ...`.
pub fn run(cmd: RunCommand) -> Result<ExitCode, CliError> {
    match cmd {}
}
