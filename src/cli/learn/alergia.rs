//! `enap learn alergia`: the passive baseline (Alergia / IOAlergia, [`crate::learn::alergia`])
//! on a trajectory dataset read by [`crate::io::traces`].
//!
//! - Every step has an `output`: IOAlergia over the (input, output) pairs gives a stochastic
//!   Mealy machine (traces are treated as cut at arbitrary lengths: ends are not compared).
//! - No step has one: the observed symbol *is* what the model must predict, so Alergia runs on
//!   the symbol sequences (a Markov chain whose output is the observed symbol, episode ends
//!   compared, as an episode ends at its goal) and the result is written in the ENAP form of
//!   `learn pmm`: the symbol is the input, output null, δ = 1 per (state, symbol), and
//!   `count` holds how often the symbol was seen there.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::progress::Progress;
use crate::cli::CliError;
use crate::io::traces::read_discrete_episodes;
use crate::io::AnyModel;
use crate::learn::alergia::{learn_episodes, AlergiaConfig, TestKind};

/// Arguments of `enap learn alergia`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Learns from the discrete symbols only (each step's `action` is summarised per edge). When every
step has an `output`, IOAlergia learns a stochastic Mealy machine over (input, output); when none
has, Alergia learns a chain over the observed symbols, written in the ENAP form of `learn pmm`.
With --out, a one-line summary (states, edges, merges) is printed instead of the model.

Exit status: 0 learned, 2 bad input (unreadable dataset, with the episode and step; some steps
with an output and some without).

Example:
  enap learn alergia --data examples/data/frozenlake.jsonl --eps 0.05 --out fl-alergia.json")]
pub struct Args {
    /// The trajectory dataset (JSON Lines, one episode per line; or NumPy `.npz`).
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// The compatibility test's parameter: Hoeffding's eps, or the chi-squared significance
    /// level. Larger values keep more states apart.
    #[arg(long, default_value_t = 0.005, value_name = "F")]
    pub eps: f64,
    /// The compatibility test.
    #[arg(long, value_enum, default_value_t = TestArg::Hoeffding)]
    pub test: TestArg,
    /// Whether the frequency of episodes ending in a state is compared (default: compare for
    /// symbol traces, ignore for input/output traces).
    #[arg(long, value_enum)]
    pub ends: Option<EndsArg>,
    /// Where to write the learned PMM (`.json` or `.dot`); JSON on stdout when absent.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `--test`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TestArg {
    /// Hoeffding bound (Alergia's test).
    Hoeffding,
    /// Pearson chi-squared.
    Chi2,
}

/// `--ends`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EndsArg {
    /// Compare how often traces end in a state.
    Compare,
    /// Ignore where traces end.
    Ignore,
}

impl Args {
    /// The learner settings these arguments ask for.
    pub fn config(&self) -> AlergiaConfig {
        let test = match self.test {
            TestArg::Hoeffding => TestKind::Hoeffding,
            TestArg::Chi2 => TestKind::ChiSquared,
        };
        AlergiaConfig { eps: self.eps, test, compare_ends: self.ends.map(|e| e == EndsArg::Compare) }
    }
}

/// Runs `enap learn alergia`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    crate::cli::refuse_clobber(&[("--data", &args.data)], &[("--out", args.out.as_deref())])?;
    let spinner = Progress::spinner(format!("reading {}", args.data.display()), false);
    let episodes = read_discrete_episodes(&args.data).map_err(CliError::bad_input)?;
    spinner.set_message(format!("Alergia on {} episodes", episodes.len()));
    let learned = learn_episodes(&episodes, &args.config());
    spinner.finish();
    let (model, summary) = learned.map_err(|e| CliError::bad_input(format!("{}: {e}", args.data.display())))?;
    let model = AnyModel::Pmm(model);
    let text = match &args.out {
        Some(out) => {
            crate::cli::write_model(&model, out)?;
            format!("{summary}; written to {}", out.display())
        }
        None => crate::io::to_json_string(&model),
    };
    outln!("{text}");
    Ok(ExitCode::SUCCESS)
}
