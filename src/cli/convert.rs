//! `enap convert`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `enap convert`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `enap convert`.
pub fn run(_args: Args) -> Result<ExitCode, CliError> {
    Err(CliError::failure("`enap convert` is not built yet"))
}
