//! `enap check`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `enap check`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `enap check`.
pub fn run(_args: Args) -> Result<ExitCode, CliError> {
    Err(CliError::failure("`enap check` is not built yet"))
}
