//! `enap run pmm`: a learned PMM as a reactive controller on a sequence of input symbols.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde_json::json;

use crate::automata::SymbolIdx;
use crate::cli::CliError;
use crate::io::dataset::Dataset;
use crate::io::{load_model, AnyModel};
use crate::robot::{PmmController, SymbolizeError, Symbolizer};

/// Arguments of `enap run pmm`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Runs the predict-act-update cycle: at each step the action prior a_base of (state, input), then
the successor whose edge was followed by the next input in the data (ties: the more probable).
An input not enabled in the current state re-localises to the state with the most demonstration
steps on that input (marked `fallback`).

Instead of --inputs, --features FILE --symbolizer S.json feeds the steps of one episode of a
dataset with `features` (the first, or --episode ID), each symbolized with the saved symbolizer
(`learn pmm --save-symbolizer`): the nearest cluster centroid, as a robot would online.

Exit status: 0 run, 2 bad input (not a PMM, an unknown input symbol, a symbolizer that does not
fit the features or the PMM).

Examples:
  enap run pmm examples/models/frozenlake.json --inputs c0,c4,c8,c9,c10,c14,c15
  enap learn pmm --data examples/data/pick-place-features.jsonl --out pp.json --save-symbolizer s.json
  enap run pmm pp.json --features examples/data/pick-place-features.jsonl --symbolizer s.json --episode ep07")]
pub struct Args {
    /// The PMM (.json or .dot).
    pub model: PathBuf,
    /// The input symbols to feed, comma-separated (the model's input alphabet, e.g. c0,c4).
    #[arg(
        long,
        value_delimiter = ',',
        required_unless_present = "features",
        conflicts_with = "features",
        value_name = "SYMBOLS"
    )]
    pub inputs: Vec<String>,
    /// A dataset with `features`: feed one of its episodes, symbolized by --symbolizer.
    #[arg(long, value_name = "FILE", requires = "symbolizer")]
    pub features: Option<PathBuf>,
    /// The symbolizer saved by `learn pmm --save-symbolizer` (or `symbolize --save-symbolizer`).
    #[arg(long, value_name = "FILE", requires = "features")]
    pub symbolizer: Option<PathBuf>,
    /// With --features: the id of the episode to feed (default: the first).
    #[arg(long, value_name = "ID", requires = "features")]
    pub episode: Option<String>,
    /// Print one JSON object per step instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn fmt_action(a: &Option<Vec<f64>>) -> String {
    match a {
        None => "-".into(),
        Some(v) => format!("[{}]", v.iter().map(|&x| fmt_number(x)).collect::<Vec<_>>().join(", ")),
    }
}

/// `x` with three decimals; a value that rounds to zero is `0.000`, never `-0.000`.
fn fmt_number(x: f64) -> String {
    let s = format!("{x:.3}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

/// Rows as columns two spaces apart, each as wide as its widest cell (the last one unpadded).
fn aligned(rows: &[Vec<String>]) -> String {
    let columns = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..columns)
        .map(|c| rows.iter().filter_map(|r| r.get(c)).map(|s| s.chars().count()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for row in rows {
        let mut line = String::new();
        for (c, cell) in row.iter().enumerate() {
            line.push_str(cell);
            line.push_str(&" ".repeat(widths[c] - cell.chars().count() + 2));
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// The symbols of one episode of the dataset `features`, by the symbolizer saved in `symbolizer`.
fn symbolized_episode(features: &Path, symbolizer: &Path, episode: Option<&str>) -> Result<Vec<String>, CliError> {
    let text = std::fs::read_to_string(symbolizer)
        .map_err(|e| CliError::bad_input(format!("{}: cannot read: {e}", symbolizer.display())))?;
    let s =
        Symbolizer::from_json_str(&text).map_err(|e| CliError::bad_input(format!("{}: {e}", symbolizer.display())))?;
    let data = Dataset::read(features).map_err(CliError::bad_input)?;
    let e = match episode {
        None => 0,
        Some(id) => data.episode_ids().iter().position(|x| x == id).ok_or_else(|| {
            CliError::bad_input(format!(
                "{}: no episode `{id}` (it has {} episodes)",
                features.display(),
                data.num_episodes()
            ))
        })?,
    };
    let Some(cols) = data.features() else {
        return Err(CliError::bad_input(format!("{}: {}", features.display(), SymbolizeError::NoFeatures)));
    };
    data.episode_range(e)
        .enumerate()
        .map(|(t, r)| {
            s.assign(cols.row(r)).map(|i| s.inputs().symbol(i).clone()).map_err(|err| {
                CliError::bad_input(format!(
                    "{}: episode {}, step {t}: {err} (symbolizer {})",
                    features.display(),
                    data.episode_ids()[e],
                    symbolizer.display()
                ))
            })
        })
        .collect()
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
    let names = match (&args.features, &args.symbolizer) {
        (Some(f), Some(s)) => symbolized_episode(f, s, args.episode.as_deref())?,
        _ => args.inputs.clone(),
    };
    let inputs: Vec<SymbolIdx> = names
        .iter()
        .map(|s| {
            pmm.inputs().index_of(s).ok_or_else(|| {
                CliError::bad_input(format!(
                    "{}: `{s}` is not an input of {} (inputs: {})",
                    if args.features.is_some() { "--symbolizer" } else { "--inputs" },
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
            outln!("{line}");
        }
    } else {
        let header = ["t", "state", "input", "a_base", "next", ""].map(String::from).to_vec();
        let rows = trace.iter().enumerate().map(|(t, s)| {
            vec![
                t.to_string(),
                label(s.state),
                pmm.inputs().symbol(s.input).to_string(),
                fmt_action(&s.a_base),
                label(s.next),
                if s.fallback { "fallback (unseen state/input: re-localised)".into() } else { String::new() },
            ]
        });
        out!("{}", aligned(&std::iter::once(header).chain(rows).collect::<Vec<_>>()));
    }
    Ok(ExitCode::SUCCESS)
}
