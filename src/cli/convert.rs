//! `enap convert`: rewrite a model as DOT, JSON or PRISM.

use std::path::PathBuf;
use std::process::ExitCode;

use super::model_args::ModelInput;
use super::progress::Progress;
use super::CliError;
use crate::io::{to_format_string, ModelFormat};

const EXAMPLES: &str = "\
Exit status: 0 written, 2 bad input (unreadable model), 3 the output file cannot be written.

Examples:
  enap convert examples/models/tcp_linux_client.dot --to json -o tcp.json
  enap convert tcp.json --to dot | dot -Tsvg > tcp.svg
  enap convert examples/models/frozenlake.json --to prism -o frozenlake.prism
  storm --prism frozenlake.prism --prop 'Pmax=? [F s=9]'   # s=9: after the goal cell c15";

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
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub to: Target,
    /// Write to this file instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs `enap convert`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    crate::cli::refuse_clobber(&[("MODEL", &args.input.model)], &[("-o", args.output.as_deref())])?;
    let spinner = Progress::spinner(format!("reading {}", args.input.model.display()), false);
    let model = args.input.load()?;
    let format = match args.to {
        Target::Dot => ModelFormat::Dot,
        Target::Json => ModelFormat::Json,
        Target::Prism => ModelFormat::Prism,
    };
    spinner.set_message("converting");
    let text = to_format_string(&model, format);
    spinner.finish();
    match &args.output {
        Some(path) => crate::io::write_atomic(path, text)
            .map_err(|e| CliError::failure(format!("{}: cannot write the file: {e}", path.display())))?,
        None => out!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}
