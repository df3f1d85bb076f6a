//! `enap minimize`: the minimal equivalent of a deterministic model.

use std::path::PathBuf;
use std::process::ExitCode;

use super::CliError;
use crate::automata::ops::minimize;
use crate::automata::DetMachine;
use crate::io::{load_model, to_dot_string, AnyModel};

/// Arguments of `enap minimize`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Removes unreachable states and merges equivalent ones (Hopcroft's partition refinement). The
result's states are numbered and named s0, s1, ... in breadth-first order from the initial
state, so equivalent models minimise to identical files. A missing transition stays missing.

Exit status: 0 minimised, 2 bad input (unreadable file, a probabilistic model, unknown output
extension), 3 the output file cannot be written.

Examples:
  enap minimize examples/models/tcp_linux_client.dot -o tcp_min.dot
  enap minimize examples/models/tcp_linux_client.dot | dot -Tsvg > tcp_min.svg")]
pub struct Args {
    /// The model to minimise (.dot or .json; DFA, Mealy or Moore).
    pub model: PathBuf,
    /// Where to write the result; the format follows the extension (.dot or .json).
    /// Without it, DOT goes to standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs `enap minimize`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    crate::cli::refuse_clobber(&[("MODEL", &args.model)], &[("-o", args.output.as_deref())])?;
    let model = load_model(&args.model).map_err(CliError::bad_input)?;
    let (before, min) = match &model {
        AnyModel::Dfa(m) => (m.num_states(), AnyModel::Dfa(minimize(m))),
        AnyModel::Mealy(m) => (m.num_states(), AnyModel::Mealy(minimize(m))),
        AnyModel::Moore(m) => (m.num_states(), AnyModel::Moore(minimize(m))),
        AnyModel::Pmm(_) => {
            return Err(CliError::bad_input(format!(
                "{}: is a probabilistic model; `enap minimize` works on DFA, Mealy and Moore models",
                args.model.display()
            )))
        }
    };
    let after = match &min {
        AnyModel::Dfa(m) => m.num_states(),
        AnyModel::Mealy(m) => m.num_states(),
        AnyModel::Moore(m) => m.num_states(),
        AnyModel::Pmm(m) => m.num_states(),
    };
    match &args.output {
        Some(path) => {
            crate::io::ModelFormat::from_path(path).map_err(CliError::bad_input)?;
            crate::cli::write_model(&min, path)?;
            eprintln!(
                "{}: {before} states; minimal: {after} states, written to {}",
                args.model.display(),
                path.display()
            );
        }
        None => {
            out!("{}", to_dot_string(&min));
        }
    }
    Ok(ExitCode::SUCCESS)
}
