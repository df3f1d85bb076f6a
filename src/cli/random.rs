//! `enap random`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `enap random`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `enap random`.
pub fn run(_args: Args) -> Result<ExitCode, CliError> {
    Err(CliError::failure("`enap random` is not built yet"))
}
