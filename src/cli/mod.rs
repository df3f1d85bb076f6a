//! The clap front end of the `enap` binary. No logic lives here: each command parses its
//! arguments, calls the library, and prints.
//!
//! Exit codes: [`EXIT_STATUS`], the one table the README, `enap --help` and the book show.

use std::fmt;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// `outln!` for the CLI: standard output through [`stdout_write`], so a closed pipe or a full
/// device never panics.
macro_rules! outln {
    () => {
        $crate::cli::stdout_write(b"\n")
    };
    ($($arg:tt)*) => {
        $crate::cli::stdout_write(format!("{}\n", format_args!($($arg)*)).as_bytes())
    };
}

/// `out!` for the CLI (see [`outln!`]).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::stdout_write(format!($($arg)*).as_bytes())
    };
}

pub mod bench;
pub mod check;
pub mod convert;
pub mod equiv;
pub mod eval;
pub mod info;
pub mod learn;
pub mod metrics;
pub mod minimize;
pub mod model_args;
pub mod progress;
pub mod random;
pub mod run;
pub mod run_pmm;
pub mod sim;
pub mod symbolize;
pub mod train;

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
    /// Convert a model between DOT, JSON, PRISM, Storm DRN and PRISM explicit files.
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
    /// The built-in simulator: list its tasks, record expert demonstrations.
    #[command(subcommand)]
    Sim(sim::SimCommand),
    /// Roll a policy (expert, pmm:FILE, a saved policy) out on a simulator task and score it.
    Eval(eval::Args),
    /// The paper's six structural metrics of a learned PMM on demonstrations.
    Metrics(metrics::Args),
    /// Train a policy from demonstrations (behaviour cloning).
    #[command(subcommand)]
    Train(train::TrainCommand),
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
        Command::Train(c) => train::run(c),
        Command::Bench(c) => bench::run(c),
        Command::Sim(c) => sim::run(c),
        Command::Eval(a) => eval::run(a),
        Command::Metrics(a) => metrics::run(a),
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

/// Writes `bytes` to standard output and flushes. Every command prints through here (the
/// `outln!`/`out!` macros): a reader that went away (`| head -1`, a broken pipe) ends the
/// process quietly with exit 0, as Unix tools do; any other write error (`> /dev/full`) ends it
/// with exit 3 and a message. Nothing is half-written to a file meanwhile: files go through
/// [`crate::io::write_atomic`].
pub fn stdout_write(bytes: &[u8]) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(bytes).and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        // Standard error may be closed too: nothing more to report then.
        let _ = writeln!(std::io::stderr(), "error: cannot write to standard output: {e}");
        std::process::exit(3);
    }
}

/// Refuses (bad input, exit 2) a command whose output file is one of its inputs, or the same
/// file as another of its outputs: writing it would destroy the input before (or while) it is
/// read. `inputs` and `outputs` pair each path with the option that gave it; paths are compared
/// after resolving links and `..` ([`crate::io::same_file`]).
pub(crate) fn refuse_clobber(
    inputs: &[(&str, &std::path::Path)],
    outputs: &[(&str, Option<&std::path::Path>)],
) -> Result<(), CliError> {
    let outs: Vec<(&str, &std::path::Path)> = outputs.iter().filter_map(|(o, p)| p.map(|p| (*o, p))).collect();
    for (i, (opt, out)) in outs.iter().enumerate() {
        if let Some((iopt, _)) = inputs.iter().find(|(_, p)| crate::io::same_file(p, out)) {
            return Err(CliError::bad_input(format!(
                "{opt} {}: this file is also the input ({iopt}); enap does not overwrite an input of the same \
                 command, choose another output file",
                out.display()
            )));
        }
        if let Some((o2, _)) = outs[..i].iter().find(|(_, p)| crate::io::same_file(p, out)) {
            return Err(CliError::bad_input(format!(
                "{opt} {}: {o2} writes the same file; give each output its own file",
                out.display()
            )));
        }
    }
    Ok(())
}

/// Writes one of a command's report files (`what` names it in the error) atomically; a write
/// that fails is a failure (exit 3).
pub(crate) fn write_report(path: &std::path::Path, text: impl AsRef<[u8]>, what: &str) -> Result<(), CliError> {
    crate::io::write_atomic(path, text)
        .map_err(|e| CliError::failure(format!("{}: cannot write the {what}: {e}", path.display())))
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
