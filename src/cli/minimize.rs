//! `enap minimize`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `enap minimize`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `enap minimize`.
pub fn run(_args: Args) -> Result<ExitCode, CliError> {
    Err(CliError::failure("`enap minimize` is not built yet"))
}
