//! `enap equiv`: are two models equivalent? If not, a shortest word that tells them apart.

use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde_json::json;

use super::CliError;
use crate::automata::ops::{find_separating_word, Separation};
use crate::automata::DetMachine;
use crate::io::{load_model, AnyModel};

/// Arguments of `enap equiv`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Both models must be deterministic and of the same kind (DFA, Mealy or Moore) with the same input
symbols (their order may differ). A missing transition counts as the output \"undefined\" (shown
as `-`), so a partial model differs from its completion.

Exit status: 0 equivalent, 1 they differ, 2 bad input (unreadable file, different kinds or inputs).

Examples:
  enap minimize examples/models/tcp_linux_client.dot -o tcp_min.dot
  enap equiv examples/models/tcp_linux_client.dot tcp_min.dot
  enap equiv --json learned.json examples/models/tcp_linux_client.dot")]
pub struct Args {
    /// The first model (.dot or .json).
    pub a: PathBuf,
    /// The second model (.dot or .json).
    pub b: PathBuf,
    /// Print one JSON object: `equivalent` (true/false) and, if they differ, the separating
    /// `word` with the outputs of each model on it, `output_a` and `output_b`.
    #[arg(long)]
    pub json: bool,
}

/// Runs `enap equiv`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let a = load_model(&args.a).map_err(CliError::bad_input)?;
    let b = load_model(&args.b).map_err(CliError::bad_input)?;
    let report = match (&a, &b) {
        (AnyModel::Dfa(x), AnyModel::Dfa(y)) => compare(x, y, &args),
        (AnyModel::Mealy(x), AnyModel::Mealy(y)) => compare(x, y, &args),
        (AnyModel::Moore(x), AnyModel::Moore(y)) => compare(x, y, &args),
        _ => {
            let pmm = if a.kind() == crate::automata::MachineKind::Pmm { &args.a } else { &args.b };
            if a.kind() == crate::automata::MachineKind::Pmm || b.kind() == crate::automata::MachineKind::Pmm {
                return Err(CliError::bad_input(format!(
                    "{}: is a probabilistic model; `enap equiv` compares deterministic DFA, Mealy and Moore models",
                    pmm.display()
                )));
            }
            return Err(CliError::bad_input(format!(
                "cannot compare {} (a {} model) with {} (a {} model): both must be of the same kind",
                args.a.display(),
                a.kind(),
                args.b.display(),
                b.kind()
            )));
        }
    }?;
    out!("{}", report.text);
    Ok(if report.equivalent { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

struct Report {
    equivalent: bool,
    text: String,
}

fn compare<M>(a: &M, b: &M, args: &Args) -> Result<Report, CliError>
where
    M: DetMachine,
    M::Input: Display,
    M::Output: Display,
{
    let sep = find_separating_word(a, b).map_err(|e| {
        CliError::bad_input(format!("cannot compare {} with {}: {e}", args.a.display(), args.b.display()))
    })?;
    let text = match (&sep, args.json) {
        (None, false) => "equivalent\n".to_string(),
        (None, true) => format!("{}\n", json!({ "equivalent": true })),
        (Some(s), false) => describe(s, &args.a, &args.b, a.kind() != crate::automata::MachineKind::Mealy),
        (Some(s), true) => {
            let outs =
                |o: &[Option<M::Output>]| o.iter().map(|x| x.as_ref().map(|x| x.to_string())).collect::<Vec<_>>();
            let word: Vec<String> = s.word.iter().map(|x| x.to_string()).collect();
            format!(
                "{}\n",
                json!({ "equivalent": false, "word": word, "output_a": outs(&s.output_a), "output_b": outs(&s.output_b) })
            )
        }
    };
    Ok(Report { equivalent: sep.is_none(), text })
}

/// The human-readable report of a difference.
fn describe<I: Display, O: Display>(s: &Separation<I, O>, a: &Path, b: &Path, moore_like: bool) -> String {
    let word = if s.word.is_empty() {
        "ε (the empty word)".to_string()
    } else {
        s.word.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" ")
    };
    let outs = |o: &[Option<O>]| {
        o.iter().map(|x| x.as_ref().map_or("-".to_string(), |x| x.to_string())).collect::<Vec<_>>().join(" ")
    };
    let (la, lb) = (format!("{}:", a.display()), format!("{}:", b.display()));
    let width = la.chars().count().max(lb.chars().count());
    let note = if moore_like { " (the first output is the initial state's)" } else { "" };
    format!(
        "not equivalent: shortest separating word (length {}): {word}\noutputs{note}:\n  {la:width$} {}\n  {lb:width$} {}\n",
        s.word.len(),
        outs(&s.output_a),
        outs(&s.output_b),
    )
}
