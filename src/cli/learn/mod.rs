//! `enap learn`: active learning from a black box, extended L* and Alergia from trajectories.

use std::process::ExitCode;

use super::CliError;

/// The learning commands.
#[derive(Debug, clap::Subcommand)]
pub enum LearnCommand {}

/// Runs `enap learn ...`.
pub fn run(cmd: LearnCommand) -> Result<ExitCode, CliError> {
    match cmd {}
}
