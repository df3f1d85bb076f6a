//! `enap convert`: rewrite a model as DOT, JSON, PRISM, Storm's DRN or PRISM's explicit files.

use std::path::PathBuf;
use std::process::ExitCode;

use super::model_args::ModelInput;
use super::progress::Progress;
use super::CliError;
use crate::io::{save_model_as, to_format_string, ModelFormat};

const EXAMPLES: &str = "\
Exit status: 0 written, 2 bad input (unreadable model), 3 the output file cannot be written.

Examples:
  enap convert examples/models/tcp_linux_client.dot --to json -o tcp.json
  enap convert tcp.json --to dot | dot -Tsvg > tcp.svg
  enap convert examples/models/frozenlake.json --to prism -o frozenlake.prism
  storm --prism frozenlake.prism --prop 'Pmax=? [F s=9]'   # s=9: after the goal cell c15
  enap convert examples/models/frozenlake.json -o frozenlake.drn   # format from the extension
  storm --explicit-drn frozenlake.drn --prop 'Pmax=? [F \"goal\"]'
  enap convert model.drn -o model.tra    # PRISM explicit: writes model.tra and model.lab";

/// Output formats of `enap convert`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    /// Graphviz DOT in AALpy's syntax.
    Dot,
    /// enap JSON.
    Json,
    /// PRISM MDP (inputs become actions).
    Prism,
    /// Storm's explicit DRN (a DTMC or MDP; inputs become actions).
    Drn,
    /// PRISM's explicit files: MODEL.tra and MODEL.lab beside it (needs -o).
    #[value(name = "prism-explicit", alias = "tra")]
    PrismExplicit,
}

/// Arguments of `enap convert`.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// The model to convert.
    #[command(flatten)]
    pub input: ModelInput,
    /// The format to write (default: from the extension of -o).
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub to: Option<Target>,
    /// Write to this file instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs `enap convert`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    crate::cli::refuse_clobber(&[("MODEL", &args.input.model)], &[("-o", args.output.as_deref())])?;
    let format = match (args.to, &args.output) {
        (Some(Target::Dot), _) => ModelFormat::Dot,
        (Some(Target::Json), _) => ModelFormat::Json,
        (Some(Target::Prism), _) => ModelFormat::Prism,
        (Some(Target::Drn), _) => ModelFormat::Drn,
        (Some(Target::PrismExplicit), _) => ModelFormat::PrismExplicit,
        (None, Some(path)) => ModelFormat::from_path(path).map_err(CliError::bad_input)?,
        (None, None) => return Err(CliError::bad_input("give --to FORMAT, or -o FILE with a model extension")),
    };
    if format == ModelFormat::PrismExplicit {
        let Some(out) = &args.output else {
            return Err(CliError::bad_input("--to prism-explicit writes MODEL.tra and MODEL.lab: give -o MODEL.tra"));
        };
        let (lab, _) = crate::io::prism::explicit::companions(out);
        crate::cli::refuse_clobber(&[("MODEL", &args.input.model)], &[("-o (its .lab)", Some(lab.as_path()))])?;
    }
    let spinner = Progress::spinner(format!("reading {}", args.input.model.display()), false);
    let model = args.input.load()?;
    spinner.set_message("converting");
    match &args.output {
        Some(path) => save_model_as(&model, path, format).map_err(|e| {
            if e.message().starts_with("cannot write") {
                CliError::failure(e)
            } else {
                CliError::bad_input(e)
            }
        })?,
        None => {
            let text = to_format_string(&model, format).map_err(CliError::bad_input)?;
            spinner.finish();
            out!("{text}");
            return Ok(ExitCode::SUCCESS);
        }
    }
    spinner.finish();
    Ok(ExitCode::SUCCESS)
}
