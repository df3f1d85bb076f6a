//! `enap info`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `enap info`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `enap info`.
pub fn run(_args: Args) -> Result<ExitCode, CliError> {
    Err(CliError::failure("`enap info` is not built yet"))
}
