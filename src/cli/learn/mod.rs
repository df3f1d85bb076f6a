//! `enap learn`: active learning from a black box, extended L* and Alergia from trajectories.

use std::process::ExitCode;

use super::CliError;

pub mod alergia;

/// The learning commands.
#[derive(Debug, clap::Subcommand)]
pub enum LearnCommand {
    /// Alergia / IOAlergia: a passive state-merging baseline on discrete traces.
    Alergia(alergia::Args),
}

/// Runs `enap learn ...`.
pub fn run(cmd: LearnCommand) -> Result<ExitCode, CliError> {
    match cmd {
        LearnCommand::Alergia(a) => alergia::run(a),
    }
}
