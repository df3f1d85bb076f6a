//! The clap front end of the `enap` binary. No logic lives here: each command parses its
//! arguments, calls the library, and prints.
//!
//! Exit codes: [`EXIT_STATUS`], the one table the README, `enap --help` and the book show.

use std::fmt;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod bench;
pub mod check;
pub mod convert;
pub mod equiv;
pub mod info;
pub mod learn;
pub mod minimize;
pub mod model_args;
pub mod random;
pub mod run;
pub mod run_pmm;
pub mod symbolize;

// One literal for the constant and for clap's `after_help` (`concat!` takes literals only).
macro_rules! exit_status {
    () => {
        "\
Exit status (every command):
  0  success: the command did its work; every property holds; the models are equivalent; the
     learned model is equivalent to the target
  1  a negative answer: a property is violated (check); the models differ (equiv); the learned
     model is not equivalent to the target (learn active)
  2  bad input: an unreadable or malformed file, a bad argument; the message names the file and
     the place (line and column, JSON path, or episode and step)
  3  an output file cannot be written"
    };
}

/// enap: learn automata and prove things about them.
// Help wraps to the terminal, at most `HELP_WIDTH` columns: in a wide terminal or a pipe,
// `--help` prints exactly the text of the book's CLI reference (`book/src/cli.md`).
#[derive(Debug, Parser)]
#[command(name = "enap", version, about, long_about = None, propagate_version = true)]
#[command(max_term_width = HELP_WIDTH)]
#[command(after_help = concat!(exit_status!(), "\n\n`enap COMMAND --help` shows a command's options and examples."))]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The exit status of every command, as `enap --help` prints it and the README and the book
/// show it (`tests/book_commands.rs` keeps them the same).
pub const EXIT_STATUS: &str = exit_status!();

/// The widest `--help` text, in columns (`book/src/cli.md` is rendered at this width).
pub const HELP_WIDTH: usize = 100;

/// The top-level commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Learn a model (active: from a black box; pmm/alergia: from trajectories).
    #[command(subcommand)]
    Learn(learn::LearnCommand),
    /// Check LTL, LTLf and probabilistic properties of a model.
    Check(Box<check::Args>),
    /// Convert a model between DOT, JSON and PRISM.
    Convert(convert::Args),
    /// Print what a model is: type, states, inputs, outputs, minimal, complete, deterministic.
    Info(info::Args),
    /// Decide whether two models are equivalent; print a shortest separating word if not.
    Equiv(equiv::Args),
    /// Minimise a DFA, Mealy or Moore model, with canonical state numbering.
    Minimize(minimize::Args),
    /// Generate a seeded random model.
    Random(random::Args),
    /// Turn a dataset's continuous features into input symbols (HDBSCAN).
    Symbolize(symbolize::Args),
    /// Run a model on an input word (e.g. a PMM as a reactive controller).
    #[command(subcommand)]
    Run(run::RunCommand),
    /// Benchmarks: learning suites, PMM recovery and scaling, probabilistic and LTL engines.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<ExitCode, CliError> {
    match cli.command {
        Command::Learn(c) => learn::run(c),
        Command::Check(a) => check::run(*a),
        Command::Convert(a) => convert::run(a),
        Command::Info(a) => info::run(a),
        Command::Equiv(a) => equiv::run(a),
        Command::Minimize(a) => minimize::run(a),
        Command::Random(a) => random::run(a),
        Command::Symbolize(a) => symbolize::run(a),
        Command::Run(c) => run::run(c),
        Command::Bench(c) => bench::run(c),
    }
}

/// An error that ends a command, with the exit code it maps to.
#[derive(Debug)]
pub struct CliError {
    message: String,
    code: u8,
}

impl CliError {
    /// Bad input (file, syntax, arguments): exit code 2.
    pub fn bad_input(message: impl fmt::Display) -> Self {
        Self { message: message.to_string(), code: 2 }
    }

    /// A failure that is not the user's input (I/O while writing, internal): exit code 3.
    pub fn failure(message: impl fmt::Display) -> Self {
        Self { message: message.to_string(), code: 3 }
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        self.code
    }
}

/// Writes `model` to `path` in the format its extension names. An extension enap does not know
/// is bad input (exit 2); a write that fails is a failure (exit 3).
pub(crate) fn write_model(model: &crate::io::AnyModel, path: &std::path::Path) -> Result<(), CliError> {
    crate::io::ModelFormat::from_path(path).map_err(CliError::bad_input)?;
    crate::io::save_model(model, path).map_err(CliError::failure)
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for CliError {}
