//! `enap convert`: rewrite a model as DOT, JSON or PRISM.

use std::path::PathBuf;
use std::process::ExitCode;

use super::model_args::ModelInput;
use super::CliError;
use crate::io::{to_format_string, ModelFormat};

const EXAMPLES: &str = "\
Examples:
  enap convert Angluin_Mealy.dot --to json -o angluin.json
  enap convert angluin.json --to dot | dot -Tsvg > angluin.svg
  enap convert MDPs/first_grid.dot --to prism -o grid.prism
  storm --prism grid.prism --prop 'Pmax=? [F<12 \"goal\"]'";

/// Output formats of `enap convert`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    /// Graphviz DOT in AALpy's syntax.
    Dot,
    /// enap JSON.
    Json,
    /// PRISM MDP (inputs become actions).
    Prism,
}

/// Arguments of `enap convert`.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// The model to convert.
    #[command(flatten)]
    pub input: ModelInput,
    /// The format to write.
    #[arg(long, value_enum)]
    pub to: Target,
    /// Write to this file instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs `enap convert`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let model = args.input.load()?;
    let format = match args.to {
        Target::Dot => ModelFormat::Dot,
        Target::Json => ModelFormat::Json,
        Target::Prism => ModelFormat::Prism,
    };
    let text = to_format_string(&model, format);
    match &args.output {
        Some(path) => std::fs::write(path, text)
            .map_err(|e| CliError::failure(format!("{}: cannot write the file: {e}", path.display())))?,
        None => print!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}
