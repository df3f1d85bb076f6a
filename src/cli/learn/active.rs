//! `enap learn active`: learn a DFA, Mealy or Moore machine from a model used as a black box.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::automata::{ops, DetMachine, MachineKind, Mealy, Moore, SymbolIdx};
use crate::cli::progress::Progress;
use crate::cli::CliError;
use crate::io::{load_model, to_dot_string, AnyModel};
use crate::learn::algorithm::{DEFAULT_RANDOM_WP_TESTS_PER_STATE, DEFAULT_WP_BUDGET, DEFAULT_WP_MAX_EXTRA_STATES};
use crate::learn::hypothesis::with_output_indices;
use crate::learn::{
    Algorithm, CexProcessing, Experiment, LStarConfig, LearnedMachine, LearnerConfig, LearningStats, MachineOracle,
    NumberedMachine, OracleSpec,
};

/// Arguments of `enap learn active`.
#[derive(Debug, clap::Args)]
#[command(after_help = format!(
    "Without --oracle, each hypothesis is checked by {DEFAULT_RANDOM_WP_TESTS_PER_STATE} random Wp tests per state, then by \
     the Wp-method with as many extra states (0 to {DEFAULT_WP_MAX_EXTRA_STATES}) as fit in about {DEFAULT_WP_BUDGET} \
     tests. This default learns every deterministic model of the AALpy benchmark suite exactly; `perfect` compares \
     with the target directly (white box) and asks no test queries.\n\n\
     Examples:\n  \
     enap learn active --target examples/models/tcp_linux_client.dot --type mealy --algorithm lsharp \\\n                    \
     --out learned.dot --stats stats.json\n  \
     enap learn active --target examples/models/tcp_linux_client.dot --type mealy --algorithm lstar \\\n                    \
     --oracle wp:2 --show-table\n\n\
     Exit status: 0 when the learned model is equivalent to the target, 1 when it is not (the \
     equivalence oracle missed a difference; the model is still written), 2 on bad input, 3 when \
     an output file cannot be written."
))]
pub struct Args {
    /// The model to learn, used as a black box (DOT or JSON).
    #[arg(long, value_name = "M.dot")]
    pub target: PathBuf,
    /// The kind of machine to learn: dfa, mealy or moore (must match the target).
    #[arg(long = "type", value_name = "dfa|mealy|moore")]
    pub kind: String,
    /// The learning algorithm: lstar, kv or lsharp.
    #[arg(long, value_name = "lstar|kv|lsharp")]
    pub algorithm: String,
    /// Counterexample processing (L*): rs (Rivest–Schapire), angluin, maler-pnueli or longest-prefix.
    #[arg(long, value_name = "rs|angluin|maler-pnueli|longest-prefix", default_value = "rs")]
    pub cex: String,
    /// Equivalence oracle: perfect, w:K, wp:K (K: extra states), random-wp:N, random-walk:N,
    /// random-words:N or state-prefix:N (N: tests, or steps, per query). Default: random Wp,
    /// then Wp with a bound derived from the hypothesis (see below).
    #[arg(long, value_name = "ORACLE")]
    pub oracle: Option<String>,
    /// Seed of the random equivalence oracles (random-*, state-prefix and the default).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the learned model here (.dot or .json); without it the model is printed as DOT.
    #[arg(long, value_name = "FILE.json|FILE.dot")]
    pub out: Option<PathBuf>,
    /// Write the learning statistics here as one JSON object (queries, symbols, rounds, seconds,
    /// equivalent_to_target).
    #[arg(long, value_name = "FILE.json")]
    pub stats: Option<PathBuf>,
    /// Print the learner's observation table (or tree) after each round.
    #[arg(long)]
    pub show_table: bool,
}

/// Everything a run needs besides the target.
struct Plan {
    target_name: String,
    algorithm: Algorithm,
    config: LearnerConfig,
    oracle: OracleSpec,
    seed: u64,
    show_table: bool,
}

/// Runs `enap learn active`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let kind = match args.kind.as_str() {
        "dfa" => MachineKind::Dfa,
        "mealy" => MachineKind::Mealy,
        "moore" => MachineKind::Moore,
        other => return Err(CliError::bad_input(format!("unknown --type `{other}`: expected dfa, mealy or moore"))),
    };
    let algorithm: Algorithm = args.algorithm.parse().map_err(|e| CliError::bad_input(format!("--algorithm: {e}")))?;
    let cex: CexProcessing = args.cex.parse().map_err(|e| CliError::bad_input(format!("--cex: {e}")))?;
    let oracle = match &args.oracle {
        None => OracleSpec::Default,
        Some(s) => s.parse().map_err(|e| CliError::bad_input(format!("--oracle: {e}")))?,
    };
    crate::cli::refuse_clobber(
        &[("--target", &args.target)],
        &[("--stats", args.stats.as_deref()), ("--out", args.out.as_deref())],
    )?;
    let model = load_model(&args.target).map_err(CliError::bad_input)?;
    if model.kind() != kind {
        return Err(CliError::bad_input(format!(
            "{}: the model is a {} machine, but --type {} was given",
            args.target.display(),
            model.kind(),
            kind
        )));
    }
    let plan = Plan {
        target_name: args.target.display().to_string(),
        algorithm,
        config: LearnerConfig { lstar: LStarConfig::default().with_cex(cex), ..Default::default() },
        oracle,
        seed: args.seed,
        show_table: args.show_table,
    };
    let spinner = Progress::spinner(format!("learning {} with {}", plan.target_name, plan.algorithm), false);
    let (learned, stats) = match &model {
        AnyModel::Dfa(m) => learn_symbols(m, &plan, &spinner, AnyModel::Dfa)?,
        // Tables print output symbols: learn on the symbols.
        AnyModel::Mealy(m) if plan.show_table => learn_symbols(m, &plan, &spinner, AnyModel::Mealy)?,
        AnyModel::Moore(m) if plan.show_table => learn_symbols(m, &plan, &spinner, AnyModel::Moore)?,
        AnyModel::Mealy(m) => learn_numbered::<Mealy<String, SymbolIdx>>(m, &plan, AnyModel::Mealy)?,
        AnyModel::Moore(m) => learn_numbered::<Moore<String, SymbolIdx>>(m, &plan, AnyModel::Moore)?,
        AnyModel::Pmm(_) => unreachable!("the kind was checked above"),
    };
    spinner.finish();
    let what = match kind {
        MachineKind::Dfa => "DFA",
        MachineKind::Mealy => "Mealy machine",
        _ => "Moore machine",
    };
    outln!(
        "learned a {what} with {} state{} in {} rounds ({} membership queries, {} equivalence queries, {} test \
         queries); equivalent to the target: {}",
        stats.states,
        if stats.states == 1 { "" } else { "s" },
        stats.learning_rounds,
        stats.membership_queries,
        stats.equivalence_queries,
        stats.eq_oracle_queries,
        stats.equivalent_to_target.map_or("unknown", |e| if e { "yes" } else { "no" })
    );
    if let Some(path) = &args.stats {
        let text = serde_json::to_string_pretty(&stats).expect("statistics serialise");
        crate::cli::write_report(path, text + "\n", "statistics")?;
    }
    match &args.out {
        Some(path) => crate::cli::write_model(&learned, path)?,
        None => out!("{}", to_dot_string(&learned)),
    }
    if stats.equivalent_to_target == Some(false) {
        eprintln!(
            "the learned model is not equivalent to the target: the equivalence oracle missed a difference \
             (try a stronger --oracle, e.g. the default or wp with more extra states)"
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// Learns `target` through its tables with the learner on its output symbols (a DFA's
/// `bool`s; Mealy and Moore machines when `--show-table` prints them), and checks the result
/// against it.
fn learn_symbols<H>(
    target: &H,
    plan: &Plan,
    spinner: &Progress,
    wrap: fn(H) -> AnyModel,
) -> Result<(AnyModel, LearningStats), CliError>
where
    H: LearnedMachine<Input = String> + ops::Quotient + Clone + 'static,
{
    let learner = plan.algorithm.learner::<H>(target.inputs().clone(), &plan.config);
    let oracle = plan.oracle.build::<H, H>(target, plan.seed);
    let show = plan.show_table;
    let outcome = Experiment::builder(learner, oracle)
        .run_observed(MachineOracle::symbols(target), |l, round| {
            if show {
                spinner.suspend(|| outln!("round {round}:\n{}", l.show_table()));
            }
        })
        .map_err(|e| CliError::bad_input(format!("{}: learning failed: {e}", plan.target_name)))?;
    let mut stats = outcome.stats;
    stats.equivalent_to_target = Some(ops::equivalent(&outcome.hypothesis, target).unwrap_or(false));
    Ok((wrap(outcome.hypothesis), stats))
}

/// Learns a Mealy or Moore `target` with its outputs numbered once, before learning (the
/// learner, cache and oracles compare numbers, not strings), then names the learned machine's
/// outputs and checks it against `target`. The queries are those of [`learn_symbols`].
fn learn_numbered<N>(
    target: &N::Symbols,
    plan: &Plan,
    wrap: fn(N::Symbols) -> AnyModel,
) -> Result<(AnyModel, LearningStats), CliError>
where
    N: NumberedMachine<String, Input = String> + Clone + 'static,
    N::Symbols: ops::Quotient,
{
    let numbered: N = with_output_indices(target);
    let learner = plan.algorithm.learner::<N>(numbered.inputs().clone(), &plan.config);
    let oracle = plan.oracle.build::<N, N>(&numbered, plan.seed);
    let outcome = Experiment::builder(learner, oracle)
        .run(MachineOracle::symbols(&numbered))
        .map_err(|e| CliError::bad_input(format!("{}: learning failed: {e}", plan.target_name)))?;
    let learned = outcome.hypothesis.with_symbols(target.outputs().symbols());
    let mut stats = outcome.stats;
    stats.equivalent_to_target = Some(ops::equivalent(&learned, target).unwrap_or(false));
    Ok((wrap(learned), stats))
}
