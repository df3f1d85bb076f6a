//! `enap learn`: active learning from a black box, extended L* and Alergia from trajectories.

use std::process::ExitCode;

use super::CliError;

pub mod active;
pub mod alergia;
pub mod pmm;

/// The learning commands.
#[derive(Debug, clap::Subcommand)]
pub enum LearnCommand {
    /// Learn a DFA, Mealy or Moore machine from a model used as a black box (L*, KV, L#).
    Active(active::Args),
    /// Alergia / IOAlergia: a passive state-merging baseline on discrete traces.
    Alergia(alergia::Args),
    /// Learn a PMM from trajectories with the ENAP extended L*.
    Pmm(pmm::Args),
}

/// Runs `enap learn ...`.
pub fn run(cmd: LearnCommand) -> Result<ExitCode, CliError> {
    match cmd {
        LearnCommand::Active(a) => active::run(a),
        LearnCommand::Alergia(a) => alergia::run(a),
        LearnCommand::Pmm(a) => pmm::run(a),
    }
}
