//! `enap learn pmm`: the ENAP extended L* on a trajectory dataset.

use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::json;

use crate::cli::progress;
use crate::cli::symbolize::{summary_json, summary_line, SymbolizerArgs};
use crate::cli::CliError;
use crate::io::dataset::Dataset;
use crate::io::{to_json_string, AnyModel};
use crate::learn::extended::{
    ActionCheck, CexRows, Closedness, EncoderSpec, EqOrder, ExtendedConfig, LearnedPmm, NisScope, PipelineError,
    PmmPipeline, PruneRule, Rules, Support,
};

/// Arguments of `enap learn pmm`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
The dataset is JSON Lines (one episode per line: {\"id\": ..., \"steps\": [{\"input\": \"c0\",
\"action\": [..]}, ...]}) or NumPy .npz (actions, inputs, input_names, embeddings, episode_starts).
Steps with `features` and no `input` are symbolized first with HDBSCAN (options as in `enap
symbolize`; fitted on the training episodes when --holdout is given).

Encoders (how histories are compared): exact (identical histories only), window:K (the last K
symbols must agree; the last K actions are compared by cosine), random-rnn (a seeded untrained
tanh RNN, hidden 64, the paper's FrozenLake setting), embeddings (the dataset's own `embedding`
column).

Without --out the PMM is printed as JSON on stdout. --out FILE.dot writes DOT with edge labels
`input / mean action / probability / NIS`. --stats records the learning history too: the node
count of every round's hypothesis (`hypotheses`) and every counterexample as its input symbols
(`counterexamples`), with the reading switches used (`reading`).

Exit status: 0 learned (a warning on standard error if the final hypothesis still fails the
equivalence check), 2 bad input (unreadable dataset, with the episode and step).

Examples:
  enap learn pmm --data examples/data/frozenlake.jsonl --encoder window:1 --out frozenlake.json
  enap learn pmm --data examples/data/frozenlake.jsonl --encoder random-rnn --action-check mean \\
                 --out fl.dot --stats fl-stats.json
  enap learn pmm --data examples/data/frozenlake-paper.jsonl --rules paper --encoder random-rnn \\
                 --seed 13 --stats fl-paper.json   # the paper's walkthrough: 4 hypotheses")]
pub struct Args {
    /// Trajectory dataset (.jsonl or .npz).
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Cosine similarity at or above which two histories are the same state (τ_sim).
    #[arg(long, default_value_t = 0.6, value_name = "F")]
    pub tau_sim: f32,
    /// Equivalence check: the largest L2 distance (raw action space) at which an edge still
    /// explains a step's action.
    #[arg(long, default_value_t = 0.3, value_name = "F")]
    pub action_tol: f64,
    /// Which reading of the paper's Algorithm 1: `enap` (default), `paper` (reproduces the
    /// FrozenLake walkthrough of the appendix), `algorithm1` (the text taken literally). The
    /// options below override single switches of the set; the book's "Departures" page lists them.
    #[arg(long, default_value = "enap", hide_possible_values = true, value_name = "SET")]
    pub rules: Rules,
    /// Equivalence check: compare a step's action with the `nearest` action stored on the edge
    /// (the authors' code; enap, paper) or with the edge's `mean` action (the paper's text; algorithm1).
    #[arg(long, value_enum, hide_possible_values = true, value_name = "nearest|mean")]
    pub action_check: Option<ActionCheck>,
    /// Closedness examines `all` reachable histories (enap, algorithm1) or only the first step of
    /// each episode, `initial` (paper).
    #[arg(long, value_enum, hide_possible_values = true, value_name = "all|initial")]
    pub closedness: Option<Closedness>,
    /// The hypothesis is built from every step, leaving its `nearest` node (enap), or from the
    /// steps `similar` (cosine ≥ τ_sim) to a representative, as in Eq. 2 (paper, algorithm1).
    #[arg(long, value_enum, hide_possible_values = true, value_name = "nearest|similar")]
    pub support: Option<Support>,
    /// The counterexample is the `shortest` failing prefix over all episodes (enap) or that of the
    /// `first-episode` that fails (paper, algorithm1).
    #[arg(long, value_enum, hide_possible_values = true, value_name = "ORDER")]
    pub eq_order: Option<EqOrder>,
    /// A counterexample adds every `new` history (enap, algorithm1) or only those `dissimilar`
    /// (cosine < τ_sim) to every representative (paper; the authors' code).
    #[arg(long, value_enum, hide_possible_values = true, value_name = "new|dissimilar")]
    pub cex_rows: Option<CexRows>,
    /// An edge's next-input set: the inputs seen after that `edge` (enap) or those its target
    /// `node` accepts (paper, algorithm1).
    #[arg(long, value_enum, hide_possible_values = true, value_name = "edge|node")]
    pub nis: Option<NisScope>,
    /// Stable-phase pruning merges on a self-loop when both edges have NIS exactly {c}, `nis`
    /// (enap; the authors' code), or on any `self-loop` (paper, algorithm1).
    #[arg(long, value_enum, hide_possible_values = true, value_name = "nis|self-loop")]
    pub prune_rule: Option<PruneRule>,
    /// History encoder: exact, window:K, random-rnn or embeddings (see below). Default:
    /// embeddings when the dataset has them, window:1 otherwise.
    #[arg(long, value_name = "ENCODER")]
    pub encoder: Option<EncoderSpec>,
    /// Seed of the random-rnn encoder.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The most rounds of hypothesis and equivalence check (each failed check adds histories).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub max_rounds: usize,
    /// Skip stable-phase pruning, which merges q' into q when q loops on an input c and
    /// q -c-> q' (see --prune-rule for when).
    #[arg(long)]
    pub no_prune: bool,
    /// Write the PMM here (.json or .dot); without it, JSON goes to standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write the learning statistics here as one JSON object.
    #[arg(long, value_name = "FILE")]
    pub stats: Option<PathBuf>,
    /// Hold this fraction of the episodes out (drawn with --seed), learn from the rest, and
    /// report how many held-out episodes the learned PMM explains (the EQ's path search on
    /// episodes it never saw).
    #[arg(long, value_name = "FRACTION")]
    pub holdout: Option<f64>,
    /// Symbolize the `features` column with HDBSCAN even when the dataset has input symbols
    /// (a dataset with features and no inputs is always symbolized).
    #[arg(long)]
    pub symbolize: bool,
    /// HDBSCAN options, for datasets with `features` (see `enap symbolize`).
    #[command(flatten)]
    pub symbolizer: SymbolizerArgs,
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// The statistics object written by `--stats`.
pub fn stats_json(learned: &LearnedPmm, config: &ExtendedConfig) -> serde_json::Value {
    let (args_tau, args_tol) = (config.tau_sim, config.action_tol);
    let s = &learned.stats;
    let reading: serde_json::Map<String, serde_json::Value> =
        config.reading().iter().map(|(k, v)| (k.to_string(), json!(v))).collect();
    json!({
        "algorithm": "extended-lstar",
        "encoder": s.encoder,
        "tau_sim": args_tau.to_string().parse::<f64>().unwrap_or(args_tau as f64),
        "action_tol": args_tol,
        "episodes": s.episodes,
        "steps": s.steps,
        "reading": reading,
        "rounds": s.rounds,
        "hypotheses": s.hypotheses,
        "counterexamples": s.counterexamples,
        "representatives": s.representatives,
        "eq_passed": s.eq_passed,
        "stalled": s.stalled,
        "states_before_pruning": s.states_before_pruning,
        "merged_by_pruning": s.merged_by_pruning,
        "states": s.states,
        "transitions": s.transitions,
        "encode_seconds": s.encode_seconds,
        "learning_seconds": s.learn_seconds,
        "total_seconds": s.encode_seconds + s.learn_seconds,
    })
}

/// Runs `enap learn pmm`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    crate::cli::refuse_clobber(
        &[("--data", &args.data)],
        &[
            ("--out", args.out.as_deref()),
            ("--stats", args.stats.as_deref()),
            ("--save-symbolizer", args.symbolizer.save_symbolizer.as_deref()),
        ],
    )?;
    let data = progress::spin(format!("reading {}", args.data.display()), false, || Dataset::read(&args.data))
        .map_err(CliError::bad_input)?;
    let mut config = ExtendedConfig::with_rules(args.rules);
    config.tau_sim = args.tau_sim;
    config.action_tol = args.action_tol;
    config.max_rounds = args.max_rounds.max(1);
    config.prune = !args.no_prune;
    config.seed = args.seed;
    config.action_check = args.action_check.unwrap_or(config.action_check);
    config.closedness = args.closedness.unwrap_or(config.closedness);
    config.support = args.support.unwrap_or(config.support);
    config.eq_order = args.eq_order.unwrap_or(config.eq_order);
    config.cex_rows = args.cex_rows.unwrap_or(config.cex_rows);
    config.nis = args.nis.unwrap_or(config.nis);
    config.prune_rule = args.prune_rule.unwrap_or(config.prune_rule);
    let pipeline = PmmPipeline {
        holdout: args.holdout,
        seed: args.seed,
        symbolize: args.symbolize,
        symbolizer: args.symbolizer.config(),
        encoder: args.encoder,
        ..PmmPipeline::new(config)
    };
    let what = if pipeline.symbolize || data.symbols().is_none() { "symbolizing" } else { "preparing" };
    let mut prepared = progress::spin(format!("{what} {} steps", data.num_steps()), false, || pipeline.prepare(data))
        .map_err(|e| match e {
        PipelineError::HoldOut { fraction, source } => CliError::bad_input(format!("--holdout {fraction}: {source}")),
        e => CliError::bad_input(e),
    })?;
    let symbolizer_report = match &prepared.symbolization {
        Some(fit) => {
            eprintln!("{}", summary_line(fit));
            args.symbolizer.save(fit)?;
            Some(summary_json(fit, &pipeline.symbolizer))
        }
        None => None,
    };
    let encoder = prepared.config.encoder;
    let message = format!("extended L* on {} steps ({encoder})", prepared.train.num_steps());
    let learned = progress::spin(message, false, || prepared.learn()).map_err(CliError::bad_input)?;
    let model = AnyModel::Pmm(learned.pmm.clone());
    let s = &learned.stats;
    let summary = format!(
        "learned a PMM with {} state{} and {} edge{} from {} episodes ({} steps) in {} round{}",
        s.states,
        plural(s.states),
        s.transitions,
        plural(s.transitions),
        s.episodes,
        s.steps,
        s.rounds,
        plural(s.rounds)
    );
    match &args.out {
        Some(p) => {
            crate::cli::write_model(&model, p)?;
            outln!("{summary}; wrote {}", p.display());
        }
        // The model is standard output: the summary goes to standard error.
        None => {
            outln!("{}", to_json_string(&model));
            eprintln!("{summary}");
        }
    }
    let held_out_report = prepared.held_out_check(&learned).map(|report| {
        let (failures, ids) = (&report.failures, &report.ids);
        eprintln!(
            "held out {} of {} episodes (seed {}): {} explained by the learned PMM{}",
            report.episodes(),
            report.total,
            args.seed,
            report.explained(),
            if failures.is_empty() {
                String::new()
            } else {
                let list: Vec<String> =
                    failures.iter().map(|f| format!("{} at step {}", ids[f.episode], f.step)).collect();
                format!("; not explained: {}", list.join(", "))
            }
        );
        json!({
            "fraction": args.holdout,
            "seed": args.seed,
            "episodes": report.episodes(),
            "ids": ids,
            "explained": report.explained(),
            "failures": failures.iter().map(|f| json!({"episode": ids[f.episode], "step": f.step})).collect::<Vec<_>>(),
        })
    });
    if let Some(p) = &args.stats {
        let mut stats = stats_json(&learned, &prepared.config);
        if let Some(h) = held_out_report {
            stats["held_out"] = h;
        }
        if let Some(s) = symbolizer_report {
            stats["symbolizer"] = s;
        }
        let text = serde_json::to_string_pretty(&stats).expect("stats serialise");
        crate::io::write_atomic(p, text + "\n")
            .map_err(|e| CliError::failure(format!("{}: cannot write stats: {e}", p.display())))?;
    }
    if !learned.stats.eq_passed {
        eprintln!(
            "warning: the final hypothesis does not pass the EQ on every episode ({} rounds{})",
            learned.stats.rounds,
            if learned.stats.stalled { ", stalled: a counterexample added no new representative" } else { "" }
        );
    }
    Ok(ExitCode::SUCCESS)
}
