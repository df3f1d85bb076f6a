//! `enap train`: train a policy from demonstrations (`enap train bc`).

use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::json;

use crate::cli::progress::{self, Progress};
use crate::cli::CliError;
use crate::io::dataset::Dataset;
use crate::learn::extended::EncoderSpec;
use crate::robot::bc::{train_bc, BcArch, BcConfig, BcError};
use crate::robot::em::EmConfig;
use crate::robot::enap::{train_enap, EnapConfig, EnapError, ResidualInputs, ResidualLoss};
use crate::robot::history_rnn::{train_rnn_encoder, RnnEncoderConfig, RnnEncoderError};

/// The training commands.
#[derive(Debug, clap::Subcommand)]
pub enum TrainCommand {
    /// Behaviour cloning: an MLP (or a GRU over the history) from observation features to action.
    Bc(BcArgs),
    /// The ENAP policy: symbolize, learn the PMM (extended L*), train the residual network.
    Enap(EnapArgs),
    /// The history encoder of the extended L* (the paper's Eq. 1): a tanh RNN over (action, symbol).
    Encoder(EncoderArgs),
}

/// Runs `enap train ...`.
pub fn run(cmd: TrainCommand) -> Result<ExitCode, CliError> {
    match cmd {
        TrainCommand::Bc(a) => run_bc(a),
        TrainCommand::Enap(a) => run_enap(a),
        TrainCommand::Encoder(a) => run_encoder(a),
    }
}

/// Arguments of `enap train bc`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Regresses each step's `action` on its `features` (mean squared error of the standardised action,
Adam), on the CPU. The MLP sees the current observation; the GRU the episode so far (trained on
whole episodes, unrolled in chunks of --chunk steps). A share of the episodes (--held-out) is kept
back for early stopping: the weights of the epoch with the lowest held-out error are saved.
Defaults (MLP / GRU): hidden 256 / 128, layers 2 / 1, epochs 100 / 60, batch 256 steps / 16
episodes, lr 1e-3, held-out 0.1, patience 10.

The policy file is JSON (\"format\": \"enap.policy.bc\", the normalisation, the training
settings, and the weights as base64 safetensors); `enap eval --policy FILE` runs it. The same
data, options and seed give the same policy bytes (--json adds the wall-clock `train_seconds`).

Exit status: 0 written, 2 bad input (no features, non-finite values, bad options), 3 the output
cannot be written.

Examples:
  enap train bc --data demos.jsonl --out bc.policy
  enap train bc --data demos.npz --arch gru --epochs 40 --seed 1 --out gru.policy --json")]
pub struct BcArgs {
    /// Demonstrations (.jsonl or .npz) with `features` and `action` on every step.
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Where to write the policy file.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// The network: an MLP on the current observation, or a GRU over the history.
    #[arg(long, default_value = "mlp", value_name = "mlp|gru")]
    pub arch: BcArch,
    /// Most passes over the training data [default: 100 (mlp), 60 (gru)].
    #[arg(long, value_name = "N")]
    pub epochs: Option<usize>,
    /// Seed of the initial weights, the held-out split and the batch order.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Width of the hidden layers (and of the GRU state) [default: 256 (mlp), 128 (gru)].
    #[arg(long, value_name = "H")]
    pub hidden: Option<usize>,
    /// Hidden ReLU layers (the GRU's are in its head) [default: 2 (mlp), 1 (gru)].
    #[arg(long, value_name = "N")]
    pub layers: Option<usize>,
    /// Minibatch: steps for the MLP, episodes for the GRU [default: 256 (mlp), 16 (gru)].
    #[arg(long, value_name = "N")]
    pub batch: Option<usize>,
    /// GRU: steps per truncated back-propagation chunk.
    #[arg(long, default_value_t = 32, value_name = "N")]
    pub chunk: usize,
    /// Adam's learning rate.
    #[arg(long, default_value_t = 1e-3, value_name = "F")]
    pub lr: f64,
    /// Decoupled weight decay (AdamW); 0 is plain Adam.
    #[arg(long, default_value_t = 0.0, value_name = "F")]
    pub weight_decay: f64,
    /// Share of the episodes held out for early stopping; 0 trains on all and keeps the last epoch.
    #[arg(long, default_value_t = 0.1, value_name = "F")]
    pub held_out: f64,
    /// Stop after this many epochs without a better held-out error.
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub patience: usize,
    /// Print a JSON summary of the run on standard output.
    #[arg(long)]
    pub json: bool,
}

impl BcArgs {
    /// The library configuration these options describe.
    pub fn config(&self) -> BcConfig {
        let d = BcConfig::new(self.arch);
        BcConfig {
            hidden: self.hidden.unwrap_or(d.hidden),
            layers: self.layers.unwrap_or(d.layers),
            epochs: self.epochs.unwrap_or(d.epochs),
            batch_size: self.batch.unwrap_or(d.batch_size),
            chunk: self.chunk,
            adam: crate::robot::nn::Adam { lr: self.lr, weight_decay: self.weight_decay, ..d.adam },
            held_out: self.held_out,
            patience: self.patience,
            seed: self.seed,
            ..d
        }
    }
}

fn run_bc(args: BcArgs) -> Result<ExitCode, CliError> {
    let config = args.config();
    let data = Dataset::read(&args.data).map_err(CliError::bad_input)?;
    let bar = Progress::bar(config.epochs as u64, "epochs", args.json);
    let started = std::time::Instant::now();
    let result = train_bc(&data, &config, |r| {
        bar.set_position(r.epoch as u64);
        if bar.is_shown() {
            bar.set_message(match r.held_out_loss {
                Some(h) => format!("epochs: train {:.4}, held-out {h:.4}", r.train_loss),
                None => format!("epochs: train {:.4}", r.train_loss),
            });
        }
    });
    let train_seconds = started.elapsed().as_secs_f64();
    bar.finish();
    let run = result.map_err(|e| match e {
        BcError::Backend(_) => CliError::failure(e),
        _ => CliError::bad_input(e),
    })?;
    run.policy.save(&args.out).map_err(CliError::failure)?;
    let best = &run.history[run.best_epoch - 1];
    if args.json {
        let summary = json!({
            "policy": args.out.display().to_string(),
            "kind": config.arch.name(),
            "observation_dim": run.policy.observation_dim(),
            "action_dim": run.policy.action_dim(),
            "parameters": run.parameters,
            "train_episodes": run.train_episodes,
            "held_out_episodes": run.held_out_episodes,
            "epochs_run": run.history.len(),
            "best_epoch": run.best_epoch,
            "train_loss": best.train_loss,
            "held_out_loss": best.held_out_loss,
            "train_seconds": train_seconds,
        });
        outln!("{}", serde_json::to_string_pretty(&summary).expect("summary serialises"));
    } else {
        eprintln!(
            "trained BC-{} ({} parameters) on {} episodes ({} held out): {} epochs{}, kept epoch {} \
             (train MSE {:.4}{}); wrote {}",
            config.arch,
            run.parameters,
            run.train_episodes,
            run.held_out_episodes,
            run.history.len(),
            if run.stopped_early(&config) { " (stopped early)" } else { "" },
            run.best_epoch,
            best.train_loss,
            best.held_out_loss.map_or(String::new(), |h| format!(", held-out MSE {h:.4}")),
            args.out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Arguments of `enap train enap`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
The whole ENAP pipeline on demonstrations with `features` and `action` on every step: HDBSCAN
symbols (as `enap symbolize`), the extended L* (as `enap learn pmm`, encoder window:1 unless
--encoder), then the residual network of Eq. 3c trained by behaviour cloning on the demonstrations
replayed through the PMM controller: action = a_base(q, c) + residual(q, features, a_base).
Residual: Linear(->hidden) -> ReLU -> Linear(->action), last layer initialised near zero (so it
starts as the PMM controller), MSE, Adam, early stopping on --held-out episodes.
--inputs centroid uses the released code's inputs instead: [features - centroid(symbol), a_base].
--loss gaussian-nll trains with the released code's Gaussian NLL (learned log-std per action
coordinate; the policy acts with the mean; early stopping still on the held-out MSE).
With --encoder rnn:train or rnn:FILE the trained history encoder is kept in the policy file.

--em-rounds K first co-trains a feature encoder phi(o) = o + std * mlp((o - mean) / std) with the
structure (the paper's Algorithm 2): each round symbolizes phi(o), learns the PMM, then trains phi
and a fresh residual on the BC loss + --em-lambda * L_center (M-step); it stops after K M-steps or
when two rounds give the same structure (--em-stop-ari). The residual is then trained on the last
round's structure; the policy file (version 2) keeps phi, and `enap eval` applies it. A per-round
table (symbols, PMM states, ARI against the recorded phases, structure recovery, BC loss) goes to
standard error, and under \"em\" in --json.

The policy file (\"format\": \"enap.policy.enap\") holds the symbolizer, the PMM and the residual
weights; `enap eval --policy enap:FILE` runs it. The same data, options and seed give the same
bytes (--json adds the wall-clock `train_seconds`).

Exit status: 0 written, 2 bad input (no features or actions, no cluster found, bad options), 3 the
output cannot be written.

Examples:
  enap train enap --data demos.jsonl --out enap.policy
  enap train enap --data demos.jsonl --inputs centroid --epochs 50 --seed 1 --out enap.policy --json
  enap train enap --data demos.jsonl --em-rounds 3 --out enap-em.policy")]
pub struct EnapArgs {
    /// Demonstrations (.jsonl or .npz) with `features` and `action` on every step.
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Where to write the policy file.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// The residual's inputs: `paper` (one-hot state, features, a_base) or `centroid`.
    #[arg(long, default_value = "paper", value_name = "paper|centroid")]
    pub inputs: ResidualInputs,
    /// The residual's training loss.
    #[arg(long, default_value = "mse", value_name = "mse|gaussian-nll")]
    pub loss: ResidualLoss,
    /// Cosine similarity at or above which two histories are the same state (τ_sim).
    #[arg(long, default_value_t = 0.6, value_name = "F")]
    pub tau_sim: f32,
    /// The extended L* equivalence check's action tolerance (L2, raw action space).
    #[arg(long, default_value_t = 0.3, value_name = "F")]
    pub action_tol: f64,
    /// History encoder of the extended L* (exact, window:K, random-rnn, rnn:FILE, rnn:train) [default: window:1].
    #[arg(long, value_parser = |s: &str| s.parse::<EncoderSpec>(), value_name = "ENCODER")]
    pub encoder: Option<EncoderSpec>,
    /// HDBSCAN's smallest cluster [default: max(10, 3.5% of the steps)].
    #[arg(long, value_name = "N")]
    pub min_cluster_size: Option<usize>,
    /// Width of the residual's hidden layer.
    #[arg(long, default_value_t = 256, value_name = "H")]
    pub hidden: usize,
    /// Most passes over the training steps.
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub epochs: usize,
    /// Minibatch size in steps.
    #[arg(long, default_value_t = 256, value_name = "N")]
    pub batch: usize,
    /// Adam's learning rate.
    #[arg(long, default_value_t = 1e-3, value_name = "F")]
    pub lr: f64,
    /// Share of the episodes held out for early stopping; 0 trains on all and keeps the last epoch.
    #[arg(long, default_value_t = 0.1, value_name = "F")]
    pub held_out: f64,
    /// Stop after this many epochs without a better held-out error.
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub patience: usize,
    /// Seed of everything (held-out split, residual weights, batch order, learner).
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Re-cluster with K-means at the number of clusters HDBSCAN found (no noise symbol).
    #[arg(long)]
    pub kmeans: bool,
    /// EM co-training of a feature encoder and the structure (Algorithm 2): at most K M-steps;
    /// 0 is off.
    #[arg(long, default_value_t = 0, value_name = "K")]
    pub em_rounds: usize,
    /// EM: weight λ of the centre regulariser L_center.
    #[arg(long, default_value_t = 0.1, value_name = "F")]
    pub em_lambda: f64,
    /// EM: passes over the training steps in each M-step.
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub em_epochs: usize,
    /// EM: hidden width of the feature encoder's MLP.
    #[arg(long, default_value_t = 64, value_name = "H")]
    pub em_hidden: usize,
    /// EM: stop when two rounds' symbols agree at least this well (adjusted Rand index) with the
    /// same symbol and state counts; above 1 runs every round.
    #[arg(long, default_value_t = 0.99, value_name = "F")]
    pub em_stop_ari: f64,
    /// Print a JSON summary of the run on standard output.
    #[arg(long)]
    pub json: bool,
}

impl EnapArgs {
    /// The library configuration these options describe.
    pub fn config(&self) -> EnapConfig {
        let d = EnapConfig::default();
        EnapConfig {
            pmm: crate::learn::extended::ExtendedConfig {
                tau_sim: self.tau_sim,
                action_tol: self.action_tol,
                ..d.pmm.clone()
            },
            encoder: self.encoder.clone(),
            symbolizer: crate::robot::SymbolizerConfig {
                min_cluster_size: self.min_cluster_size,
                kmeans: self.kmeans,
                ..d.symbolizer.clone()
            },
            inputs: self.inputs,
            loss: self.loss,
            hidden: self.hidden,
            epochs: self.epochs,
            batch_size: self.batch,
            adam: crate::robot::nn::Adam { lr: self.lr, ..d.adam },
            held_out: self.held_out,
            patience: self.patience,
            seed: self.seed,
            em: (self.em_rounds > 0).then(|| {
                let e = EmConfig::default();
                EmConfig {
                    rounds: self.em_rounds,
                    hidden: self.em_hidden,
                    lambda_center: self.em_lambda,
                    epochs: self.em_epochs,
                    stop_ari: self.em_stop_ari,
                    adam: crate::robot::nn::Adam { lr: self.lr, ..e.adam },
                    ..e
                }
            }),
            ..d
        }
    }
}

fn run_enap(args: EnapArgs) -> Result<ExitCode, CliError> {
    crate::cli::refuse_clobber(&[("--data", &args.data)], &[("--out", Some(args.out.as_path()))])?;
    let config = args.config();
    let data = Dataset::read(&args.data).map_err(CliError::bad_input)?;
    let started = std::time::Instant::now();
    let run = progress::spin(format!("training ENAP on {} steps", data.num_steps()), args.json, || {
        train_enap(&data, &config)
    })
    .map_err(|e| match e {
        EnapError::Backend(_) => CliError::failure(e),
        _ => CliError::bad_input(e),
    })?;
    let train_seconds = started.elapsed().as_secs_f64();
    run.policy.save(&args.out).map_err(CliError::failure)?;
    if args.json {
        let summary = json!({
            "policy": args.out.display().to_string(),
            "inputs": config.inputs.name(),
            "loss": config.loss.name(),
            "observation_dim": run.policy.observation_dim(),
            "action_dim": run.policy.action_dim(),
            "symbols": run.symbols,
            "states": run.states,
            "parameters": run.parameters,
            "epochs_run": run.epochs_run,
            "best_epoch": run.best_epoch,
            "train_loss": run.train_loss,
            "held_out_loss": run.held_out_loss,
            "held_out_loss_pmm": run.held_out_loss_pmm,
            "train_seconds": train_seconds,
        });
        let mut summary = summary;
        if let (Some(r), Some(c)) = (&run.em, &config.em) {
            summary["em"] = r.to_json(c);
        }
        outln!("{}", serde_json::to_string_pretty(&summary).expect("summary serialises"));
    } else {
        if let Some(r) = &run.em {
            for line in r.table().lines() {
                eprintln!("{line}");
            }
        }
        eprintln!(
            "trained ENAP ({} symbols, {} PMM states, residual {} parameters, {} inputs): {} epochs, kept epoch {} \
             (train MSE {:.4}{}); wrote {}",
            run.symbols,
            run.states,
            run.parameters,
            config.inputs.name(),
            run.epochs_run,
            run.best_epoch,
            run.train_loss,
            match (run.held_out_loss, run.held_out_loss_pmm) {
                (Some(h), Some(p)) => format!(", held-out MSE {h:.4} against {p:.4} for the PMM alone"),
                _ => String::new(),
            },
            args.out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Arguments of `enap train encoder`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Trains the extended L*'s history encoder (the paper's Eq. 1): an Elman tanh RNN over each step's
standardised action and a learned embedding of its input symbol, with heads that predict the next
action (MSE) and the next symbol (cross-entropy), plus the phase-aware contrastive term (d = 1 -
cos(h_t, h_t+1): d inside a phase, max(0, margin - d) across a symbol change), weighted by
--lambda. Adam, whole episodes per minibatch, on the CPU; the same data, options and seed give
the same file bytes.

The dataset needs input symbols; steps with only `features` are symbolized first with the default
HDBSCAN settings (as `enap learn pmm` does). Use the file with `enap learn pmm --encoder rnn:FILE`
on data with the same symbol names (symbolize once with `enap symbolize`, then train and learn on
its output). The file is JSON (\"format\": \"enap.encoder.rnn\", the symbols, the action
standardisation, the training settings and the weights as base64 safetensors).

Exit status: 0 written, 2 bad input (no symbols or actions, bad options), 3 the output cannot be
written.

Examples:
  enap train encoder --data demos.jsonl --out enc.json
  enap learn pmm --data demos.jsonl --encoder rnn:enc.json --out pmm.json
  enap train encoder --data demos.jsonl --no-contrastive --seed 1 --out enc-nc.json --json")]
pub struct EncoderArgs {
    /// Trajectory dataset (.jsonl or .npz) with an `action` and an input symbol (or `features`) per step.
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Where to write the encoder file.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Hidden size of the RNN.
    #[arg(long, default_value_t = 64, value_name = "H")]
    pub hidden: usize,
    /// Width of the symbol embedding.
    #[arg(long, default_value_t = 16, value_name = "N")]
    pub symbol_dim: usize,
    /// Passes over the episodes.
    #[arg(long, default_value_t = 30, value_name = "N")]
    pub epochs: usize,
    /// Episodes per minibatch.
    #[arg(long, default_value_t = 16, value_name = "N")]
    pub batch: usize,
    /// Adam's learning rate.
    #[arg(long, default_value_t = 1e-3, value_name = "F")]
    pub lr: f64,
    /// Weight λ of the contrastive term.
    #[arg(long, default_value_t = 1.0, value_name = "F")]
    pub lambda: f64,
    /// Margin of the contrastive term across a symbol change (a cosine distance).
    #[arg(long, default_value_t = 0.5, value_name = "F")]
    pub margin: f64,
    /// Train without the contrastive term (ablation).
    #[arg(long)]
    pub no_contrastive: bool,
    /// Train without the state head's cross-entropy (ablation).
    #[arg(long)]
    pub no_state_head: bool,
    /// Seed of the weights and the minibatch order.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Print a JSON summary of the run on standard output.
    #[arg(long)]
    pub json: bool,
}

impl EncoderArgs {
    /// The library configuration these options describe.
    pub fn config(&self) -> RnnEncoderConfig {
        let d = RnnEncoderConfig::default();
        RnnEncoderConfig {
            hidden: self.hidden,
            symbol_dim: self.symbol_dim,
            epochs: self.epochs,
            batch_size: self.batch,
            adam: crate::robot::nn::Adam { lr: self.lr, ..d.adam },
            lambda: self.lambda,
            margin: self.margin,
            contrastive: !self.no_contrastive,
            state_head: !self.no_state_head,
            seed: self.seed,
        }
    }
}

fn run_encoder(args: EncoderArgs) -> Result<ExitCode, CliError> {
    crate::cli::refuse_clobber(&[("--data", &args.data)], &[("--out", Some(args.out.as_path()))])?;
    let config = args.config();
    let data = Dataset::read(&args.data).map_err(CliError::bad_input)?;
    // Symbolize features as `enap learn pmm` does.
    let pipeline = crate::learn::extended::PmmPipeline::new(crate::learn::extended::ExtendedConfig::default());
    let prepared = pipeline.prepare(data).map_err(CliError::bad_input)?;
    let started = std::time::Instant::now();
    let message = format!("training the history encoder on {} steps", prepared.train.num_steps());
    let run =
        progress::spin(message, args.json, || train_rnn_encoder(&prepared.train, &config)).map_err(|e| match e {
            RnnEncoderError::Backend(_) => CliError::failure(e),
            _ => CliError::bad_input(e),
        })?;
    let train_seconds = started.elapsed().as_secs_f64();
    run.encoder.save(&args.out).map_err(CliError::failure)?;
    let last = run.losses.last().expect("at least one epoch");
    if args.json {
        let summary = json!({
            "encoder": args.out.display().to_string(),
            "symbols": run.encoder.symbols().len(),
            "action_dim": run.encoder.action_dim(),
            "hidden": run.encoder.hidden(),
            "parameters": run.parameters,
            "epochs": run.losses.len(),
            "loss": {"total": last.total, "action": last.action, "state": last.state, "contrast": last.contrast},
            "first_epoch_loss": run.losses[0].total,
            "train_seconds": train_seconds,
        });
        outln!("{}", serde_json::to_string_pretty(&summary).expect("summary serialises"));
    } else {
        eprintln!(
            "trained the history encoder ({} parameters, {} symbols) on {} episodes: {} epochs, loss {:.4} \
             (action {:.4}, state {:.4}, contrast {:.4}; first epoch {:.4}); wrote {}",
            run.parameters,
            run.encoder.symbols().len(),
            prepared.train.num_episodes(),
            run.losses.len(),
            last.total,
            last.action,
            last.state,
            last.contrast,
            run.losses[0].total,
            args.out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
