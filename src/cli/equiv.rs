//! `enap equiv`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `enap equiv`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `enap equiv`.
pub fn run(_args: Args) -> Result<ExitCode, CliError> {
    Err(CliError::failure("`enap equiv` is not built yet"))
}
