//! `enap random`: a seeded random model.

use std::path::PathBuf;
use std::process::ExitCode;

use super::CliError;
use crate::automata::ops::{random_dfa, random_mealy, random_moore, random_pmm, RandomPmmConfig};
use crate::io::{to_dot_string, AnyModel, ModelFormat};

/// Which kind of model `enap random` draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RandomKind {
    /// A minimal, complete DFA.
    Dfa,
    /// A minimal, complete Mealy machine.
    Mealy,
    /// A minimal, complete Moore machine.
    Moore,
    /// A probabilistic Mealy machine.
    Pmm,
}

/// Arguments of `enap random`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
DFA, Mealy and Moore models are minimal, complete, and every state is reachable. Inputs are named
a, b, c, ... (i0, i1, ... beyond 26), outputs o0, o1, ...; states s0, s1, ... (q0, ... for a PMM),
state 0 initial. The same arguments and seed give the same bytes.

Exit status: 0 written, 2 bad input (impossible sizes, unknown output extension), 3 the output file
cannot be written.

Examples:
  enap random --type mealy --states 1000 --inputs 5 --outputs 3 --seed 7 -o m1000.dot
  enap random --type pmm --states 5 --inputs 2 --outputs 2 --branching 2 --self-loop 0.8 \\
              --seed 1 -o p.json")]
pub struct Args {
    /// Kind of model.
    #[arg(long = "type", value_enum, value_name = "TYPE")]
    pub kind: RandomKind,
    /// Number of states.
    #[arg(long, value_name = "N")]
    pub states: usize,
    /// Number of input symbols.
    #[arg(long, default_value_t = 2, value_name = "K")]
    pub inputs: usize,
    /// Number of output symbols (ignored for a DFA, whose outputs are accept/reject; PMM: 0 for
    /// no discrete outputs).
    #[arg(long, default_value_t = 2, value_name = "M")]
    pub outputs: usize,
    /// Seed of the random generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// PMM only: outcomes (output, next state) per (state, input), besides the self-loop.
    #[arg(long, default_value_t = 2, value_name = "B")]
    pub branching: usize,
    /// PMM only: probability, in [0, 1), of an extra self-loop on every (state, input), so the
    /// time spent in a state is geometric with mean 1/(1-P). Without it: no self-loops.
    #[arg(long, value_name = "P")]
    pub self_loop: Option<f64>,
    /// PMM only: dimension of the Gaussian per-edge action statistics (0: none).
    #[arg(long, default_value_t = 0, value_name = "D")]
    pub action_dim: usize,
    /// Where to write the model; the format follows the extension (.dot or .json). Without
    /// it, DOT goes to standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs `enap random`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if let Some(path) = &args.output {
        ModelFormat::from_path(path).map_err(CliError::bad_input)?;
    }
    let (n, k, m, seed) = (args.states, args.inputs, args.outputs, args.seed);
    let model = match args.kind {
        RandomKind::Dfa => random_dfa(n, k, seed).map(AnyModel::Dfa),
        RandomKind::Mealy => random_mealy(n, k, m, seed).map(AnyModel::Mealy),
        RandomKind::Moore => random_moore(n, k, m, seed).map(AnyModel::Moore),
        RandomKind::Pmm => random_pmm(&RandomPmmConfig {
            states: n,
            inputs: k,
            outputs: m,
            branching: args.branching,
            self_loop: args.self_loop,
            action_dim: args.action_dim,
            seed,
            ..RandomPmmConfig::default()
        })
        .map(AnyModel::Pmm),
    }
    .map_err(CliError::bad_input)?;
    match &args.output {
        Some(path) => crate::cli::write_model(&model, path)?,
        None => out!("{}", to_dot_string(&model)),
    }
    Ok(ExitCode::SUCCESS)
}
