//! `enap check MODEL (--spec FILE | --ltl F | --ltlf F | --prob Q)... [--json]`.
//!
//! Prints one line (or, with `--json`, one JSON object) per property. Exit code 0 when every
//! property holds, 1 when one is violated, 2 on bad input (model, formula, unknown
//! proposition, trace file). Properties whose verdict is `unknown` do not change the exit code;
//! a note goes to stderr.

use std::path::PathBuf;
use std::process::ExitCode;

use enap_check::{CheckOptions, Checker, PropertyReport, Verdict};

use super::progress::Progress;
use super::CliError;
use crate::check::counterexample;
use crate::check::ltlf::RunEnd;
use crate::check::report as enap_check;
use crate::check::spec::{parse_spec_file, Property, PropertyKind};
use crate::io::traces::read_traces;

/// The checking engine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Engine {
    /// Explicit-state: Büchi/DFA products (and the probabilistic engine for `prob`).
    Explicit,
    /// Bounded model checking with Z3 (build with `--features smt`).
    Smt,
}

/// Per-transition confidence intervals for `--confidence`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Interval {
    /// Hoeffding's inequality.
    Hoeffding,
    /// Clopper–Pearson exact binomial intervals.
    ClopperPearson,
}

/// Arguments of `enap check`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Give at least one property; all of them are checked, in the order given (--spec files first).
Propositions: `in = SYMBOL`, `out = SYMBOL`, `state = NAME` and the model's state propositions
(`\"goal\"`; `accepting` for a DFA); the book's Specifications chapter has the grammar.

Exit status: 0 every property holds, 1 at least one is violated, 2 bad input (unreadable model,
syntax error, unknown proposition). A property whose result is `unknown` does not change the exit
status; a note goes to standard error.

Examples:
  enap check examples/models/tcp_linux_client.dot --spec specs/tcp_linux_client.spec
  enap check examples/models/tcp_linux_client.dot --dot cex.dot \\
             --ltl 'G (in = CONNECT -> F out = \"SYN(FRESH,ZERO,0)\")'   # violated: exit 1
  enap check examples/models/frozenlake.json --prob 'Pmax=? [ F in = c15 ]' --json
  enap check examples/models/req_ack_chain.json --spec specs/req_ack_chain.spec --exact")]
pub struct Args {
    /// The model (.dot or .json).
    #[arg(value_name = "MODEL")]
    pub model: PathBuf,
    /// A specification file: one property a line, `[NAME:] ltl|ltlf|prob: ...`, `#` comments
    /// (repeatable).
    #[arg(long, value_name = "FILE")]
    pub spec: Vec<PathBuf>,
    /// An LTL formula over infinite runs (repeatable).
    #[arg(long, value_name = "FORMULA")]
    pub ltl: Vec<String>,
    /// An LTLf formula over finite runs (repeatable).
    #[arg(long, value_name = "FORMULA")]
    pub ltlf: Vec<String>,
    /// A probabilistic query such as 'P<=0.01 [ F "unsafe" ]' or 'Pmax=? [ F<=10 "goal" ]'
    /// (repeatable).
    #[arg(long, value_name = "QUERY")]
    pub prob: Vec<String>,
    /// The engine for LTL/LTLf properties (probabilistic queries always use the probabilistic
    /// engine).
    #[arg(long, value_enum, default_value = "explicit")]
    pub engine: Engine,
    /// With --engine smt: the unrolling depth (runs of up to K steps are searched).
    #[arg(long, default_value_t = 20, value_name = "K")]
    pub bound: usize,
    /// Probabilistic queries: a JSON input distribution ({"format": "enap.input-dist", ...}),
    /// so the PMM becomes a Markov chain (`P=?`). Without it inputs are chosen by an adversary
    /// (`Pmax`/`Pmin`).
    #[arg(long, value_name = "FILE")]
    pub input_dist: Option<PathBuf>,
    /// Probabilistic queries: solve exactly with rational arithmetic (models up to 200 states).
    #[arg(long)]
    pub exact: bool,
    /// Probabilistic queries on a learned PMM: bound the answer with this simultaneous
    /// confidence level (e.g. 0.95), from per-transition intervals around the learned counts.
    #[arg(long, value_name = "LEVEL")]
    pub confidence: Option<f64>,
    /// The per-transition interval used with --confidence.
    #[arg(long, value_enum, default_value = "clopper-pearson", requires = "confidence")]
    pub interval: Interval,
    /// Probabilistic queries: explain every answer with a witness, not only violated thresholds —
    /// the optimal scheduler (the input the adversary picks in each state it visits), its own
    /// probability solved on the Markov chain it induces (must match the optimum), and the most
    /// probable path as a step table with each step's probability and the demonstrations behind
    /// its edge. With --json: a `witness` object with `scheduler` (state → input) and `path`.
    #[arg(long)]
    pub witness: bool,
    /// Monitor LTLf properties over these traces (JSON Lines episodes) instead of all runs.
    #[arg(long, value_name = "FILE")]
    pub traces: Option<PathBuf>,
    /// LTLf: only finite runs that end in a state with this proposition.
    #[arg(long, value_name = "PROP", conflicts_with = "maximal")]
    pub ends_in: Option<String>,
    /// LTLf: only maximal finite runs (ending where no input is enabled). Without --ends-in or
    /// --maximal every finite run counts.
    #[arg(long)]
    pub maximal: bool,
    /// Write the model as DOT with the first counterexample's path highlighted (an LTL/LTLf
    /// counterexample, or the witness path of a violated probabilistic query).
    #[arg(long, value_name = "FILE")]
    pub dot: Option<PathBuf>,
    /// Print one JSON object per property.
    #[arg(long)]
    pub json: bool,
}

/// Runs `enap check`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let mut inputs: Vec<(&str, &std::path::Path)> = vec![("MODEL", &args.model)];
    inputs.extend(args.spec.iter().map(|p| ("--spec", p.as_path())));
    inputs.extend(args.input_dist.iter().map(|p| ("--input-dist", p.as_path())));
    inputs.extend(args.traces.iter().map(|p| ("--traces", p.as_path())));
    crate::cli::refuse_clobber(&inputs, &[("--dot", args.dot.as_deref())])?;
    // One spinner for the whole command: loading, building the system, each property.
    let spinner = Progress::spinner(format!("reading {}", args.model.display()), args.json);
    let model = crate::io::load_model(&args.model).map_err(CliError::bad_input)?;
    let mut properties: Vec<Property> = Vec::new();
    for path in &args.spec {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::bad_input(format!("{}: cannot read the specification: {e}", path.display())))?;
        properties.extend(parse_spec_file(&path.display().to_string(), &text).map_err(CliError::bad_input)?);
    }
    for (kind, list) in
        [(PropertyKind::Ltl, &args.ltl), (PropertyKind::Ltlf, &args.ltlf), (PropertyKind::Prob, &args.prob)]
    {
        for text in list {
            properties.push(Property::from_option(kind, text).map_err(CliError::bad_input)?);
        }
    }
    if properties.is_empty() {
        return Err(CliError::bad_input("nothing to check: give --spec FILE, --ltl, --ltlf or --prob"));
    }
    let ends = match (&args.ends_in, args.maximal) {
        (Some(p), _) => RunEnd::Prop(p.clone()),
        (None, true) => RunEnd::Deadlock,
        (None, false) => RunEnd::Any,
    };
    let traces = match &args.traces {
        Some(p) => Some((p.clone(), read_traces(p).map_err(CliError::bad_input)?)),
        None => None,
    };
    let mut prob = crate::check::prob::ProbOptions::default();
    if let Some(p) = &args.input_dist {
        prob.input_dist = Some(crate::io::input_dist::read_input_dist(p).map_err(CliError::bad_input)?);
    }
    prob.exact = args.exact;
    if args.witness {
        prob.witness = crate::check::prob::WitnessWhen::Always;
    }
    if let Some(level) = args.confidence {
        if !(level > 0.0 && level < 1.0) {
            return Err(CliError::bad_input(format!(
                "--confidence {level}: expected a confidence level strictly between 0 and 1, such as 0.95"
            )));
        }
        let method = match args.interval {
            Interval::Hoeffding => crate::check::prob::IntervalMethod::Hoeffding,
            Interval::ClopperPearson => crate::check::prob::IntervalMethod::ClopperPearson,
        };
        prob.confidence = Some(crate::check::prob::Confidence { level, method });
    }
    let options = CheckOptions { prob, ends, traces };
    spinner.set_message("building the transition system");
    let checker = Checker::new(&model);
    for p in &properties {
        checker.validate(p, &options).map_err(CliError::bad_input)?;
    }
    let mut reports: Vec<PropertyReport> = Vec::new();
    let mut first_cex = None;
    for (n, p) in properties.iter().enumerate() {
        if spinner.is_shown() {
            spinner.set_message(format!("checking property {} of {}", n + 1, properties.len()));
        }
        let report = match (p.kind, args.engine) {
            (PropertyKind::Ltl | PropertyKind::Ltlf, Engine::Smt) => smt_report(&checker, p, &args, &options)?,
            _ => {
                let (report, run) = checker.check(p, &options).map_err(CliError::bad_input)?;
                if first_cex.is_none() {
                    first_cex = run;
                }
                report
            }
        };
        if args.json {
            outln!("{}", report.to_json());
        } else {
            spinner.suspend(|| outln!("{report}"));
        }
        reports.push(report);
    }
    spinner.finish();
    if let (Some(path), Some(run)) = (&args.dot, &first_cex) {
        let dot = counterexample::to_dot(&checker.system, run, 200);
        crate::io::write_atomic(path, dot)
            .map_err(|e| CliError::failure(format!("{}: cannot write: {e}", path.display())))?;
    }
    let unknown = reports.iter().filter(|r| r.result == Verdict::Unknown).count();
    if unknown > 0 {
        eprintln!("note: {unknown} propert{} undecided (unknown)", if unknown == 1 { "y is" } else { "ies are" });
    }
    Ok(if reports.iter().any(|r| r.result == Verdict::Violated) { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

#[cfg(feature = "smt")]
fn smt_report(
    checker: &Checker<'_>,
    p: &Property,
    args: &Args,
    options: &CheckOptions,
) -> Result<PropertyReport, CliError> {
    if p.kind == PropertyKind::Ltlf && options.traces.is_some() {
        return Err(CliError::bad_input("--traces monitors with the explicit engine; drop --engine smt"));
    }
    checker.check_temporal_smt(p, options, args.bound).map_err(CliError::bad_input)
}

#[cfg(not(feature = "smt"))]
fn smt_report(_: &Checker<'_>, _: &Property, _: &Args, _: &CheckOptions) -> Result<PropertyReport, CliError> {
    Err(CliError::bad_input("--engine smt needs enap built with `--features smt` (Z3)"))
}
