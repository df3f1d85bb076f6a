//! `enap learn pmm`: the ENAP extended L* on a trajectory dataset.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::json;

use crate::cli::symbolize::{summary_json, summary_line, SymbolizerArgs};
use crate::cli::CliError;
use crate::io::dataset::Dataset;
use crate::io::{to_json_string, AnyModel};
use crate::learn::extended::{ActionCheck, EncoderSpec, ExtendedConfig, LearnedPmm, PipelineError, PmmPipeline};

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
`input / mean action / probability / NIS`.

Exit status: 0 learned (a warning on standard error if the final hypothesis still fails the
equivalence check), 2 bad input (unreadable dataset, with the episode and step).

Examples:
  enap learn pmm --data examples/data/frozenlake.jsonl --encoder window:1 --out frozenlake.json
  enap learn pmm --data examples/data/frozenlake.jsonl --encoder random-rnn --action-check mean \\
                 --out fl.dot --stats fl-stats.json")]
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
    /// Equivalence check: compare a step's action with the `nearest` action stored on the edge
    /// (the authors' code) or with the edge's `mean` action (the paper's text).
    #[arg(long, default_value = "nearest", value_parser = parse_check, value_name = "nearest|mean")]
    pub action_check: ActionCheck,
    /// History encoder: exact, window:K, random-rnn or embeddings (see below). Default:
    /// embeddings when the dataset has them, window:1 otherwise.
    #[arg(long, value_parser = parse_encoder, value_name = "ENCODER")]
    pub encoder: Option<EncoderSpec>,
    /// Seed of the random-rnn encoder.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The most rounds of hypothesis and equivalence check (each failed check adds histories).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub max_rounds: usize,
    /// Skip stable-phase pruning, which merges q' into q when q loops on an input c, q -c-> q',
    /// and only c is ever seen after either edge.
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

fn parse_encoder(s: &str) -> Result<EncoderSpec, String> {
    s.parse()
}

fn parse_check(s: &str) -> Result<ActionCheck, String> {
    match s {
        "nearest" => Ok(ActionCheck::Nearest),
        "mean" => Ok(ActionCheck::Mean),
        _ => Err(format!("unknown action check `{s}`: expected nearest or mean")),
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// The statistics object written by `--stats`.
pub fn stats_json(learned: &LearnedPmm, args_tau: f32, args_tol: f64) -> serde_json::Value {
    let s = &learned.stats;
    json!({
        "algorithm": "extended-lstar",
        "encoder": s.encoder,
        "tau_sim": args_tau.to_string().parse::<f64>().unwrap_or(args_tau as f64),
        "action_tol": args_tol,
        "episodes": s.episodes,
        "steps": s.steps,
        "rounds": s.rounds,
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
    let data = Dataset::read(&args.data).map_err(CliError::bad_input)?;
    let pipeline = PmmPipeline {
        holdout: args.holdout,
        seed: args.seed,
        symbolize: args.symbolize,
        symbolizer: args.symbolizer.config(),
        encoder: args.encoder,
        ..PmmPipeline::new(ExtendedConfig {
            tau_sim: args.tau_sim,
            action_tol: args.action_tol,
            action_check: args.action_check,
            max_rounds: args.max_rounds.max(1),
            prune: !args.no_prune,
            record_iterations: false,
            encoder: EncoderSpec::Window(1),
            seed: args.seed,
        })
    };
    let mut prepared = pipeline.prepare(data).map_err(|e| match e {
        PipelineError::HoldOut { fraction, message } => CliError::bad_input(format!("--holdout {fraction}: {message}")),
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
    let spinner = std::io::stderr().is_terminal().then(|| {
        let pb = indicatif::ProgressBar::new_spinner();
        pb.set_message(format!("extended L* on {} steps ({encoder})", prepared.train.num_steps()));
        pb.enable_steady_tick(std::time::Duration::from_millis(120));
        pb
    });
    let learned = prepared.learn().map_err(CliError::bad_input);
    if let Some(pb) = spinner {
        pb.finish_and_clear();
    }
    let learned = learned?;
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
        let mut stats = stats_json(&learned, args.tau_sim, args.action_tol);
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
