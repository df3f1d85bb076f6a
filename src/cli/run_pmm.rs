//! `enap run pmm`: a learned PMM as a reactive controller on a sequence of input symbols.

use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::json;

use crate::automata::SymbolIdx;
use crate::cli::CliError;
use crate::io::{load_model, AnyModel};
use crate::robot::PmmController;

/// Arguments of `enap run pmm`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Runs the predict-act-update cycle: at each step the action prior a_base of (state, input), then
the successor whose edge was followed by the next input in the data (ties: the more probable).
An input not enabled in the current state re-localises to the state with the most demonstration
steps on that input (marked `fallback`).

Exit status: 0 run, 2 bad input (not a PMM, an unknown input symbol).

Example:
  enap run pmm examples/models/frozenlake.json --inputs c0,c4,c8,c9,c10,c14,c15")]
pub struct Args {
    /// The PMM (.json or .dot).
    pub model: PathBuf,
    /// The input symbols to feed, comma-separated (the model's input alphabet, e.g. c0,c4).
    #[arg(long, value_delimiter = ',', required = true, value_name = "SYMBOLS")]
    pub inputs: Vec<String>,
    /// Print one JSON object per step instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn fmt_action(a: &Option<Vec<f64>>) -> String {
    match a {
        None => "-".into(),
        Some(v) => format!("[{}]", v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", ")),
    }
}

/// Runs `enap run pmm`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let model = load_model(&args.model).map_err(CliError::bad_input)?;
    let AnyModel::Pmm(pmm) = model else {
        return Err(CliError::bad_input(format!(
            "{}: is a {} model; `enap run pmm` needs a PMM",
            args.model.display(),
            model.kind()
        )));
    };
    let inputs: Vec<SymbolIdx> = args
        .inputs
        .iter()
        .map(|s| {
            pmm.inputs().index_of(s).ok_or_else(|| {
                CliError::bad_input(format!(
                    "--inputs: `{s}` is not an input of {} (inputs: {})",
                    args.model.display(),
                    pmm.inputs().symbols().join(", ")
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let mut ctl = PmmController::new(&pmm);
    let trace = ctl.run(&inputs).map_err(|e| CliError::bad_input(format!("{}: {e}", args.model.display())))?;
    let label = |q: crate::automata::StateId| pmm.state(q).label.clone();
    if args.json {
        for (t, s) in trace.iter().enumerate() {
            let line = json!({
                "t": t,
                "state": label(s.state),
                "input": pmm.inputs().symbol(s.input),
                "a_base": s.a_base,
                "next": label(s.next),
                "fallback": s.fallback,
            });
            println!("{line}");
        }
    } else {
        println!("{:<4} {:<6} {:<8} {:<28} {:<6}", "t", "state", "input", "a_base", "next");
        for (t, s) in trace.iter().enumerate() {
            println!(
                "{:<4} {:<6} {:<8} {:<28} {:<6}{}",
                t,
                label(s.state),
                pmm.inputs().symbol(s.input),
                fmt_action(&s.a_base),
                label(s.next),
                if s.fallback { " fallback (unseen state/input: re-localised)" } else { "" }
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
