//! Behaviour cloning: the baseline policy of the closed-loop experiments, trained from
//! demonstrations by regressing the action on the observation features.
//!
//! Use it to answer "how well does plain imitation do on this task with this much data?", the
//! comparison the ENAP paper draws. Two architectures ([`BcArch`]):
//!
//! - **MLP**: standardised features → `layers` hidden ReLU layers of width `hidden` → action.
//!   Each step is a sample; minibatches of steps.
//! - **GRU**: standardised features → a GRU of width `hidden` (its state is the history since
//!   the episode began) → `layers` hidden ReLU layers → action. Minibatches of whole episodes,
//!   unrolled by truncated back-propagation through time in chunks of `chunk` steps (the state
//!   is carried across chunks, its gradient is not), starting from a zero state as
//!   [`Policy::reset`] does at run time.
//!
//! Both are trained with the mean squared error of the standardised action, Adam
//! ([`BcConfig`] lists the defaults), and early stopping on a held-out share of the episodes:
//! the weights of the epoch with the lowest held-out error are kept. Inputs and targets are
//! standardised with the training episodes' statistics, which are stored with the model.
//!
//! Training is seeded and deterministic: the same dataset, configuration and seed give the same
//! weights, and [`BcPolicy::to_json_string`] the same bytes.
//!
//! # The policy file
//!
//! One JSON object (`bc.policy`), so that `--policy FILE` is a single path:
//!
//! ```json
//! {"format": "enap.policy.bc", "version": 1, "kind": "mlp",
//!  "observation_dim": 12, "action_dim": 4, "hidden": 256, "layers": 2,
//!  "normalisation": {"observation": {"mean": [...], "std": [...]},
//!                    "action": {"mean": [...], "std": [...]}},
//!  "training": {"data": "demos.jsonl", "seed": 0, ...},
//!  "weights": {"encoding": "safetensors+base64", "data": "..."}}
//! ```
//!
//! `weights.data` is a safetensors file (base64, standard alphabet) with PyTorch's names and
//! layouts: `mlp.{i}.weight` `[out, in]` and `mlp.{i}.bias` for the MLP; `gru.weight_ih`,
//! `gru.weight_hh`, `gru.bias_ih`, `gru.bias_hh` (gates r, z, n) and `head.{i}.*` for the GRU.
//! In Python: `safetensors.torch.load(base64.b64decode(obj["weights"]["data"]))`. The policy
//! acts as `a = head(…)·std_a + mean_a` on `(o − mean_o) / std_o`.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use base64::Engine as _;
use candle_core::{DType, Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use crate::io::dataset::Dataset;
use crate::io::{IoError, Location};
use crate::robot::env::{Observation, Policy, PolicyError};
use crate::robot::nn::{
    safetensors_to_tensors, shuffled_batches, Adam, DenseWeights, GruCell, GruWeights, Mlp, NnError, Optimizer,
    ParamStore, Standardizer,
};

/// The `format` field of a behaviour-cloning policy file.
pub const POLICY_FORMAT: &str = "enap.policy.bc";
/// The newest policy file version this code writes and reads.
pub const POLICY_VERSION: u64 = 1;
/// The `weights.encoding` this code writes and reads.
const WEIGHTS_ENCODING: &str = "safetensors+base64";

/// The network that maps observations to actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BcArch {
    /// A feed-forward network on the current observation alone.
    Mlp,
    /// A GRU over the episode so far, with a feed-forward head.
    Gru,
}

impl BcArch {
    /// The name used on the command line and in the policy file (`mlp`, `gru`).
    pub fn name(self) -> &'static str {
        match self {
            BcArch::Mlp => "mlp",
            BcArch::Gru => "gru",
        }
    }
}

impl fmt::Display for BcArch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for BcArch {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "mlp" => Ok(BcArch::Mlp),
            "gru" => Ok(BcArch::Gru),
            _ => Err(format!("unknown architecture `{s}`: expected mlp or gru")),
        }
    }
}

/// Training settings. [`BcConfig::new`] gives the defaults for an architecture.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct BcConfig {
    /// The network.
    pub arch: BcArch,
    /// Width of the hidden layers and of the GRU state. Default 256 (MLP), 128 (GRU).
    pub hidden: usize,
    /// Hidden ReLU layers (MLP: between input and output; GRU: in the head after the GRU).
    /// Default 2 (MLP), 1 (GRU).
    pub layers: usize,
    /// Most passes over the training data. Default 100 (MLP), 60 (GRU).
    pub epochs: usize,
    /// Minibatch size: steps for the MLP (default 256), episodes for the GRU (default 16).
    pub batch_size: usize,
    /// GRU only: steps per truncated back-propagation chunk. Default 32.
    pub chunk: usize,
    /// The optimizer. Default: Adam, lr 1e-3, betas (0.9, 0.999), no weight decay.
    pub adam: Adam,
    /// Share of the episodes held out for early stopping (0 trains on all and keeps the last
    /// epoch's weights). Default 0.1; needs at least two episodes, else nothing is held out.
    pub held_out: f64,
    /// Stop after this many epochs without a better held-out error. Default 10.
    pub patience: usize,
    /// Seed of the initial weights, the held-out split and the minibatch order.
    pub seed: u64,
}

impl BcConfig {
    /// The defaults for `arch`.
    pub fn new(arch: BcArch) -> Self {
        let (hidden, layers, epochs, batch_size) = match arch {
            BcArch::Mlp => (256, 2, 100, 256),
            BcArch::Gru => (128, 1, 60, 16),
        };
        Self {
            arch,
            hidden,
            layers,
            epochs,
            batch_size,
            chunk: 32,
            adam: Adam::default(),
            held_out: 0.1,
            patience: 10,
            seed: 0,
        }
    }

    pub(crate) fn validate(&self) -> Result<(), BcError> {
        let bad = |m: String| Err(BcError::Config(m));
        if self.hidden == 0 {
            return bad("the hidden width must be at least 1".into());
        }
        if self.epochs == 0 {
            return bad("the number of epochs must be at least 1".into());
        }
        if self.batch_size == 0 {
            return bad("the batch size must be at least 1".into());
        }
        if self.arch == BcArch::Gru && self.chunk == 0 {
            return bad("the GRU chunk length must be at least 1".into());
        }
        if !(self.adam.lr > 0.0 && self.adam.lr.is_finite()) {
            return bad(format!("the learning rate must be a positive number, got {}", self.adam.lr));
        }
        if !(self.adam.weight_decay >= 0.0 && self.adam.weight_decay.is_finite()) {
            return bad(format!("the weight decay must be a non-negative number, got {}", self.adam.weight_decay));
        }
        if self.patience == 0 {
            return bad("the patience must be at least 1 epoch".into());
        }
        if !(0.0..1.0).contains(&self.held_out) {
            return bad(format!("the held-out share must be in [0, 1), got {}", self.held_out));
        }
        Ok(())
    }
}

/// Why training or loading failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BcError {
    /// The dataset cannot be trained on (no features, empty): the file and the place.
    #[error("{0}")]
    Data(IoError),
    /// A policy file is not a valid behaviour-cloning policy: the file and the place.
    #[error("{0}")]
    PolicyFile(IoError),
    /// An observation of the wrong width was given to a policy.
    #[error("the policy takes {expected}-d observations, got {found}")]
    ObservationWidth {
        /// The policy's observation width.
        expected: usize,
        /// The width given.
        found: usize,
    },
    /// An option is out of range.
    #[error("{0}")]
    Config(String),
    /// The tensor library failed (a bug, not bad input).
    #[error("training failed: {0}")]
    Backend(String),
}

impl From<NnError> for BcError {
    fn from(e: NnError) -> Self {
        BcError::Backend(e.to_string())
    }
}

/// One epoch's figures, for progress display.
#[derive(Clone, Debug, PartialEq)]
pub struct EpochReport {
    /// Epoch number, from 1.
    pub epoch: usize,
    /// The most epochs this run may take.
    pub epochs: usize,
    /// Mean squared error (standardised actions) over the training steps, during the epoch.
    pub train_loss: f64,
    /// The same on the held-out episodes after the epoch (`None` when nothing is held out).
    pub held_out_loss: Option<f64>,
}

/// What a training run produced.
#[derive(Debug)]
pub struct BcTraining {
    /// The trained policy (the best epoch's weights under early stopping).
    pub policy: BcPolicy,
    /// Every epoch run, in order.
    pub history: Vec<EpochReport>,
    /// The epoch whose weights were kept (from 1).
    pub best_epoch: usize,
    /// Episodes trained on.
    pub train_episodes: usize,
    /// Episodes held out.
    pub held_out_episodes: usize,
    /// Trainable scalars.
    pub parameters: usize,
}

impl BcTraining {
    /// Whether early stopping ended the run before `epochs`.
    pub fn stopped_early(&self, config: &BcConfig) -> bool {
        self.history.len() < config.epochs
    }
}

/// Standardised rows of one dataset part, with episode boundaries.
struct Part {
    x: Vec<f32>,
    y: Vec<f32>,
    offsets: Vec<usize>,
}

impl Part {
    fn new(data: &Dataset, obs: &Standardizer, act: &Standardizer) -> Self {
        let features = data.features().map(|f| f.data.as_slice()).unwrap_or(&[]);
        Self { x: obs.apply_rows(features), y: act.apply_rows(&data.actions().data), offsets: data.offsets().to_vec() }
    }
    fn steps(&self) -> usize {
        *self.offsets.last().unwrap_or(&0)
    }
    fn episodes(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
}

/// Trains a behaviour-cloning policy on `data`'s `features` → `action` pairs, calling
/// `on_epoch` after each epoch.
///
/// # Errors
/// [`BcError::Data`] when the dataset has no features; [`BcError::Config`] for options out of
/// range.
pub fn train_bc(
    data: &Dataset,
    config: &BcConfig,
    mut on_epoch: impl FnMut(&EpochReport),
) -> Result<BcTraining, BcError> {
    config.validate()?;
    let Some(features) = data.features() else {
        return Err(BcError::Data(IoError::new(
            data.source(),
            Location::File,
            "the dataset has no `features`: behaviour cloning maps observation features to actions \
             (record with `enap sim record`, or add a `features` array to every step)",
        )));
    };
    if features.dim == 0 || data.action_dim() == 0 {
        return Err(BcError::Data(IoError::new(
            data.source(),
            Location::File,
            format!(
                "features are {}-d and actions {}-d: both need at least one value",
                features.dim,
                data.action_dim()
            ),
        )));
    }
    let (train, held) = if config.held_out > 0.0 && data.num_episodes() >= 2 {
        let (t, h) = data.split_held_out(config.held_out, config.seed).map_err(|e| BcError::Config(e.to_string()))?;
        (t, Some(h))
    } else {
        (data.clone(), None)
    };
    let train_features = train.features().expect("features checked above");
    let obs = Standardizer::fit(&train_features.data, features.dim);
    let act = Standardizer::fit(&train.actions().data, data.action_dim());
    let train_part = Part::new(&train, &obs, &act);
    let held_part = held.as_ref().map(|h| Part::new(h, &obs, &act));

    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut params = ParamStore::new();
    let net = Net::new(&mut params, config, features.dim, data.action_dim(), &mut rng)?;
    let mut opt = config.adam.build(params.vars())?;

    let mut history = Vec::new();
    let mut best: Option<(f64, usize, Vec<Tensor>)> = None;
    for epoch in 1..=config.epochs {
        let train_loss = net.train_epoch(&train_part, config, &mut opt, &mut rng)?;
        let held_out_loss = match &held_part {
            Some(h) => Some(net.loss(h, config)?),
            None => None,
        };
        let report = EpochReport { epoch, epochs: config.epochs, train_loss, held_out_loss };
        on_epoch(&report);
        history.push(report);
        if let Some(loss) = held_out_loss {
            match &best {
                Some((b, _, _)) if loss >= *b => {}
                _ => best = Some((loss, epoch, params.snapshot()?)),
            }
            let best_epoch = best.as_ref().map_or(epoch, |b| b.1);
            if epoch - best_epoch >= config.patience {
                break;
            }
        }
    }
    let best_epoch = match &best {
        Some((_, e, values)) => {
            params.restore(values)?;
            *e
        }
        None => history.len(),
    };

    let last = &history[best_epoch - 1];
    let training = json!({
        "data": data.source().display().to_string(),
        "episodes": train_part.episodes(),
        "held_out_episodes": held_part.as_ref().map_or(0, Part::episodes),
        "steps": train_part.steps(),
        "seed": config.seed,
        "epochs": config.epochs,
        "epochs_run": history.len(),
        "best_epoch": best_epoch,
        "batch_size": config.batch_size,
        "chunk": if config.arch == BcArch::Gru { json!(config.chunk) } else { Value::Null },
        "optimizer": {"name": "adam", "lr": config.adam.lr, "beta1": config.adam.beta1, "beta2": config.adam.beta2,
                      "eps": config.adam.eps, "weight_decay": config.adam.weight_decay},
        "held_out": config.held_out,
        "patience": config.patience,
        "loss": "mse (standardised actions)",
        "train_loss": last.train_loss,
        "held_out_loss": last.held_out_loss,
    });
    let header = Header {
        kind: config.arch,
        observation_dim: features.dim,
        action_dim: data.action_dim(),
        hidden: config.hidden,
        layers: config.layers,
        observation: obs,
        action: act,
        training,
    };
    let policy = BcPolicy::from_parts(header, params.to_safetensors()?, Path::new("<trained>"))?;
    Ok(BcTraining {
        policy,
        history,
        best_epoch,
        train_episodes: train_part.episodes(),
        held_out_episodes: held_part.as_ref().map_or(0, Part::episodes),
        parameters: params.count(),
    })
}

/// The network under training.
enum Net {
    Mlp(Mlp),
    Gru { cell: GruCell, head: Mlp },
}

impl Net {
    fn new(
        params: &mut ParamStore,
        config: &BcConfig,
        obs_dim: usize,
        act_dim: usize,
        rng: &mut ChaCha8Rng,
    ) -> Result<Self, NnError> {
        let h = config.hidden;
        let mut widths = vec![h; config.layers + 1];
        widths.push(act_dim);
        Ok(match config.arch {
            BcArch::Mlp => {
                widths[0] = obs_dim;
                Net::Mlp(Mlp::new(params, "mlp", &widths, rng)?)
            }
            BcArch::Gru => {
                let cell = GruCell::new(params, "gru", obs_dim, h, rng)?;
                Net::Gru { cell, head: Mlp::new(params, "head", &widths, rng)? }
            }
        })
    }

    /// One pass over `part`; returns the mean training loss.
    fn train_epoch(
        &self,
        part: &Part,
        config: &BcConfig,
        opt: &mut candle_nn::AdamW,
        rng: &mut ChaCha8Rng,
    ) -> Result<f64, NnError> {
        let mut total = 0.0;
        match self {
            Net::Mlp(mlp) => {
                let (n, f, d) = dims(part);
                let x = Tensor::from_slice(&part.x, (n, f), &Device::Cpu)?;
                let y = Tensor::from_slice(&part.y, (n, d), &Device::Cpu)?;
                for batch in shuffled_batches(n, config.batch_size, rng) {
                    let idx = Tensor::from_slice(&batch, batch.len(), &Device::Cpu)?;
                    let pred = mlp.forward(&x.index_select(&idx, 0)?)?;
                    let loss = (pred - y.index_select(&idx, 0)?)?.sqr()?.mean_all()?;
                    opt.backward_step(&loss)?;
                    total += f64::from(loss.to_scalar::<f32>()?) * batch.len() as f64;
                }
                Ok(total / n as f64)
            }
            Net::Gru { .. } => {
                for batch in shuffled_batches(part.episodes(), config.batch_size, rng) {
                    total += self.unroll(part, &batch, config.chunk, Some(opt))?;
                }
                Ok(total / part.steps() as f64)
            }
        }
    }

    /// The mean loss on `part`, without training.
    fn loss(&self, part: &Part, config: &BcConfig) -> Result<f64, NnError> {
        match self {
            Net::Mlp(mlp) => {
                let (n, f, d) = dims(part);
                let x = Tensor::from_slice(&part.x, (n, f), &Device::Cpu)?;
                let y = Tensor::from_slice(&part.y, (n, d), &Device::Cpu)?;
                let loss = (mlp.forward(&x)?.detach() - y)?.sqr()?.mean_all()?;
                Ok(f64::from(loss.to_scalar::<f32>()?))
            }
            Net::Gru { .. } => {
                let all: Vec<u32> = (0..part.episodes() as u32).collect();
                let mut total = 0.0;
                for batch in all.chunks(config.batch_size.max(64)) {
                    total += self.unroll(part, batch, config.chunk, None)?;
                }
                Ok(total / part.steps() as f64)
            }
        }
    }

    /// Runs the GRU over the episodes `batch` of `part` chunk by chunk, taking an optimizer
    /// step per chunk when `opt` is given. Returns the summed squared error per action
    /// dimension (the loss times the number of valid steps).
    fn unroll(
        &self,
        part: &Part,
        batch: &[u32],
        chunk: usize,
        mut opt: Option<&mut candle_nn::AdamW>,
    ) -> Result<f64, NnError> {
        let Net::Gru { cell, head } = self else { unreachable!("unroll is only called on a GRU") };
        let (_, f, d) = dims(part);
        let b = batch.len();
        let spans: Vec<(usize, usize)> = batch
            .iter()
            .map(|&e| (part.offsets[e as usize], part.offsets[e as usize + 1] - part.offsets[e as usize]))
            .collect();
        let longest = spans.iter().map(|s| s.1).max().unwrap_or(0);
        let mut h = Tensor::zeros((b, cell.hidden), DType::F32, &Device::Cpu)?;
        let mut total = 0.0;
        for start in (0..longest).step_by(chunk) {
            let k = chunk.min(longest - start);
            // Rows in (episode, time) order, padded with zeros past an episode's end.
            let mut x = vec![0.0f32; b * k * f];
            let mut y = vec![0.0f32; b * k * d];
            let mut mask = vec![0.0f32; b * k];
            let mut valid = 0usize;
            for (i, &(first, len)) in spans.iter().enumerate() {
                for j in 0..k.min(len.saturating_sub(start)) {
                    let (row, at) = (first + start + j, i * k + j);
                    x[at * f..(at + 1) * f].copy_from_slice(&part.x[row * f..(row + 1) * f]);
                    y[at * d..(at + 1) * d].copy_from_slice(&part.y[row * d..(row + 1) * d]);
                    mask[at] = 1.0;
                    valid += 1;
                }
            }
            let gi =
                cell.input_gates(&Tensor::from_vec(x, (b * k, f), &Device::Cpu)?)?.reshape((b, k, 3 * cell.hidden))?;
            let mut states = Vec::with_capacity(k);
            for j in 0..k {
                h = cell.step(&gi.narrow(1, j, 1)?.squeeze(1)?, &h)?;
                states.push(h.clone());
            }
            let hs = Tensor::stack(&states, 1)?.reshape((b * k, cell.hidden))?;
            let err = (head.forward(&hs)? - Tensor::from_vec(y, (b * k, d), &Device::Cpu)?)?.sqr()?;
            let mask = Tensor::from_vec(mask, (b * k, 1), &Device::Cpu)?;
            let sum = err.broadcast_mul(&mask)?.sum_all()?;
            let loss = (sum / (valid * d) as f64)?;
            if let Some(opt) = opt.as_deref_mut() {
                opt.backward_step(&loss)?;
            }
            total += f64::from(loss.to_scalar::<f32>()?) * valid as f64;
            h = h.detach();
        }
        Ok(total)
    }
}

fn dims(part: &Part) -> (usize, usize, usize) {
    let n = part.steps();
    (n, part.x.len() / n.max(1), part.y.len() / n.max(1))
}

/// The description part of a policy file (everything but the weights).
#[derive(Clone, Debug, PartialEq)]
struct Header {
    kind: BcArch,
    observation_dim: usize,
    action_dim: usize,
    hidden: usize,
    layers: usize,
    observation: Standardizer,
    action: Standardizer,
    training: Value,
}

/// The network in evaluation form, with its recurrent state.
#[derive(Clone, Debug)]
enum Runner {
    Mlp { layers: Vec<DenseWeights> },
    Gru { cell: GruWeights, head: Vec<DenseWeights>, state: Vec<f32>, scratch: Vec<f32> },
}

/// A trained behaviour-cloning policy: maps an observation (and, for the GRU, the episode so
/// far) to an action.
///
/// Load one with [`BcPolicy::load`]; it is a [`Policy`]: call [`Policy::reset`] at the start of
/// every episode (it clears the GRU state; the MLP has none) and [`Policy::act`] at every step.
/// [`BcPolicy::act_into`] is the allocation-free step on a bare feature vector.
#[derive(Clone, Debug)]
pub struct BcPolicy {
    header: Header,
    weights: Vec<u8>,
    runner: Runner,
    input: Vec<f32>,
    buf: [Vec<f32>; 2],
}

impl BcPolicy {
    fn from_parts(header: Header, weights: Vec<u8>, path: &Path) -> Result<Self, BcError> {
        let bad = |at: &str, m: String| BcError::PolicyFile(IoError::new(path, Location::JsonPath(at.into()), m));
        let tensors = safetensors_to_tensors(&weights)
            .map_err(|e| bad("$.weights.data", format!("the weights are not a safetensors file: {e}")))?;
        let stack = |name: &str| -> Result<Vec<DenseWeights>, BcError> {
            (0..=header.layers)
                .map(|i| DenseWeights::from_tensors(&tensors, &format!("{name}.{i}")).map_err(|m| bad("$.weights", m)))
                .collect()
        };
        let (runner, first_in, chain) = match header.kind {
            BcArch::Mlp => {
                let layers = stack("mlp")?;
                let first = layers[0].input;
                (Runner::Mlp { layers: layers.clone() }, first, layers)
            }
            BcArch::Gru => {
                let cell = GruWeights::from_tensors(&tensors, "gru").map_err(|m| bad("$.weights", m))?;
                let head = stack("head")?;
                if head[0].input != cell.hidden {
                    return Err(bad(
                        "$.weights",
                        format!("the head takes {}-d input but the GRU state is {}-d", head[0].input, cell.hidden),
                    ));
                }
                let first = cell.input.input;
                let state = vec![0.0; cell.hidden];
                (Runner::Gru { cell, head: head.clone(), state, scratch: Vec::new() }, first, head)
            }
        };
        if first_in != header.observation_dim {
            return Err(bad(
                "$.observation_dim",
                format!("the weights take {first_in}-d observations, the header says {}", header.observation_dim),
            ));
        }
        for w in chain.windows(2) {
            if w[0].output != w[1].input {
                return Err(bad("$.weights", format!("a {}-d layer feeds a {}-d one", w[0].output, w[1].input)));
            }
        }
        let out = chain.last().map_or(0, |l| l.output);
        if out != header.action_dim {
            return Err(bad(
                "$.action_dim",
                format!("the weights give {out}-d actions, the header says {}", header.action_dim),
            ));
        }
        let widest = chain.iter().map(|l| l.output).max().unwrap_or(0);
        Ok(Self {
            input: vec![0.0; header.observation_dim],
            buf: [vec![0.0; widest], vec![0.0; widest]],
            header,
            weights,
            runner,
        })
    }

    /// The architecture.
    pub fn kind(&self) -> BcArch {
        self.header.kind
    }
    /// The observation width the policy takes.
    pub fn observation_dim(&self) -> usize {
        self.header.observation_dim
    }
    /// The action width the policy gives.
    pub fn action_dim(&self) -> usize {
        self.header.action_dim
    }
    /// The training summary stored in the file (data, seed, epochs, losses, optimizer).
    pub fn training(&self) -> &Value {
        &self.header.training
    }

    /// Starts a new episode: clears the GRU state (the MLP has none). [`Policy::reset`] calls
    /// it; the policy draws no random numbers, so the seed is not used.
    pub fn clear_state(&mut self) {
        if let Runner::Gru { state, .. } = &mut self.runner {
            state.iter_mut().for_each(|v| *v = 0.0);
        }
    }

    /// The action for `observation`, written into `action` (`action_dim()` values). The GRU
    /// advances its state by one step.
    ///
    /// # Errors
    /// [`BcError::ObservationWidth`] when `observation` is not `observation_dim()` wide (or
    /// `action` not `action_dim()`).
    pub fn act_into(&mut self, observation: &[f64], action: &mut [f64]) -> Result<(), BcError> {
        if observation.len() != self.header.observation_dim {
            return Err(BcError::ObservationWidth { expected: self.header.observation_dim, found: observation.len() });
        }
        if action.len() != self.header.action_dim {
            return Err(BcError::Config(format!(
                "the policy gives {}-d actions, {} values were asked for",
                self.header.action_dim,
                action.len()
            )));
        }
        self.header.observation.apply_into(observation, &mut self.input);
        let odd = self.layers_count() % 2 == 1;
        let [a, b] = &mut self.buf;
        let out_len = match &mut self.runner {
            Runner::Mlp { layers } => feed(layers, &self.input, a, b),
            Runner::Gru { cell, head, state, scratch } => {
                cell.step(&self.input, state, scratch);
                feed(head, state, a, b)
            }
        };
        let z = if odd { &*a } else { &*b };
        self.header.action.invert_into(&z[..out_len], action);
        Ok(())
    }

    /// The action for the feature vector `observation` (see [`BcPolicy::act_into`]).
    pub fn act_features(&mut self, observation: &[f64]) -> Result<Vec<f64>, BcError> {
        let mut action = vec![0.0; self.header.action_dim];
        self.act_into(observation, &mut action)?;
        Ok(action)
    }

    fn layers_count(&self) -> usize {
        match &self.runner {
            Runner::Mlp { layers } => layers.len(),
            Runner::Gru { head, .. } => head.len(),
        }
    }

    /// The policy file's text (deterministic: the same policy gives the same bytes).
    pub fn to_json_string(&self) -> String {
        let h = &self.header;
        let norm = |s: &Standardizer| json!({"mean": s.mean, "std": s.std});
        let value = json!({
            "format": POLICY_FORMAT,
            "version": POLICY_VERSION,
            "kind": h.kind.name(),
            "observation_dim": h.observation_dim,
            "action_dim": h.action_dim,
            "hidden": h.hidden,
            "layers": h.layers,
            "normalisation": {"observation": norm(&h.observation), "action": norm(&h.action)},
            "training": h.training,
            "weights": {
                "encoding": WEIGHTS_ENCODING,
                "data": base64::engine::general_purpose::STANDARD.encode(&self.weights),
            },
        });
        let mut text = serde_json::to_string_pretty(&value).expect("a JSON value always serialises");
        text.push('\n');
        text
    }

    /// Writes the policy file to `path` (through a temporary file in the same directory, so a
    /// failed write leaves no partial file).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        let path = path.as_ref();
        crate::io::write_atomic(path, self.to_json_string())
            .map_err(|e| IoError::new(path, Location::File, format!("cannot write the policy: {e}")))
    }

    /// Reads a policy file.
    ///
    /// # Errors
    /// [`BcError::PolicyFile`] naming the file and the place: unreadable, not JSON, another kind
    /// of file (a PMM, a policy of another format), a newer version, or weights that do not
    /// match the header.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, BcError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| BcError::PolicyFile(IoError::new(path, Location::File, format!("cannot read: {e}"))))?;
        Self::from_json_str(&text, path)
    }

    /// Parses a policy file's text; `path` names it in errors.
    pub fn from_json_str(text: &str, path: impl AsRef<Path>) -> Result<Self, BcError> {
        let path: PathBuf = path.as_ref().to_path_buf();
        let err = |loc: Location, m: String| BcError::PolicyFile(IoError::new(&path, loc, m));
        let at = |p: &str, m: String| err(Location::JsonPath(p.to_string()), m);
        let value: Value = serde_json::from_str(text).map_err(|e| {
            err(Location::Line { line: e.line(), column: e.column() }, format!("not a policy file: invalid JSON ({e})"))
        })?;
        let format = value.get("format").and_then(Value::as_str);
        match format {
            Some(POLICY_FORMAT) => {}
            Some(other) => {
                return Err(at(
                    "$.format",
                    format!("this is a `{other}` file, not a behaviour-cloning policy (`{POLICY_FORMAT}`)"),
                ))
            }
            None => {
                return Err(at(
                    "$.format",
                    format!(
                        "not a policy file: no \"format\" field (a behaviour-cloning policy has \"{POLICY_FORMAT}\")"
                    ),
                ))
            }
        }
        let version = value.get("version").and_then(Value::as_u64);
        if version != Some(POLICY_VERSION) {
            return Err(at(
                "$.version",
                format!(
                    "version {} is not supported (this enap reads version {POLICY_VERSION})",
                    show(value.get("version"))
                ),
            ));
        }
        let kind: BcArch = value
            .get("kind")
            .and_then(Value::as_str)
            .ok_or_else(|| at("$.kind", "missing `kind` (mlp or gru)".into()))?
            .parse()
            .map_err(|m| at("$.kind", m))?;
        let count = |key: &str| -> Result<usize, BcError> {
            value
                .get(key)
                .and_then(Value::as_u64)
                .map(|v| v as usize)
                .ok_or_else(|| at(&format!("$.{key}"), format!("missing or not a count: {}", show(value.get(key)))))
        };
        let (observation_dim, action_dim, hidden, layers) =
            (count("observation_dim")?, count("action_dim")?, count("hidden")?, count("layers")?);
        let norm = |which: &str, dim: usize| -> Result<Standardizer, BcError> {
            let vec = |field: &str| -> Result<Vec<f64>, BcError> {
                let p = format!("$.normalisation.{which}.{field}");
                let arr = value
                    .pointer(&format!("/normalisation/{which}/{field}"))
                    .and_then(Value::as_array)
                    .ok_or_else(|| at(&p, "missing: expected an array of numbers".into()))?;
                if arr.len() != dim {
                    return Err(at(&p, format!("{} values, expected {dim}", arr.len())));
                }
                arr.iter()
                    .enumerate()
                    .map(|(i, v)| {
                        v.as_f64().filter(|x| x.is_finite() && (field == "mean" || *x > 0.0)).ok_or_else(|| {
                            at(
                                &format!("{p}[{i}]"),
                                format!(
                                    "expected a finite{} number, got {v}",
                                    if field == "mean" { "" } else { " positive" }
                                ),
                            )
                        })
                    })
                    .collect()
            };
            Ok(Standardizer { mean: vec("mean")?, std: vec("std")? })
        };
        let observation = norm("observation", observation_dim)?;
        let action = norm("action", action_dim)?;
        let encoding = value.pointer("/weights/encoding").and_then(Value::as_str);
        if encoding != Some(WEIGHTS_ENCODING) {
            return Err(at(
                "$.weights.encoding",
                format!("expected \"{WEIGHTS_ENCODING}\", got {}", show(value.pointer("/weights/encoding"))),
            ));
        }
        let data = value
            .pointer("/weights/data")
            .and_then(Value::as_str)
            .ok_or_else(|| at("$.weights.data", "missing: expected a base64 string".into()))?;
        let weights = base64::engine::general_purpose::STANDARD
            .decode(data)
            .map_err(|e| at("$.weights.data", format!("not base64: {e}")))?;
        let training = value.get("training").cloned().unwrap_or(Value::Null);
        let header = Header { kind, observation_dim, action_dim, hidden, layers, observation, action, training };
        Self::from_parts(header, weights, &path)
    }
}

impl Policy for BcPolicy {
    fn name(&self) -> &str {
        match self.header.kind {
            BcArch::Mlp => "bc-mlp",
            BcArch::Gru => "bc-gru",
        }
    }

    fn reset(&mut self, _seed: u64) {
        self.clear_state();
    }

    fn act(&mut self, observation: &Observation) -> Result<Vec<f64>, PolicyError> {
        self.act_features(&observation.features).map_err(PolicyError::new)
    }
}

fn show(v: Option<&Value>) -> String {
    v.map_or_else(|| "nothing".to_string(), Value::to_string)
}

/// Feeds `x` through `layers` (ReLU between them), ping-ponging between `a` and `b`; the result
/// is in `a` after an odd number of layers, in `b` after an even one. Returns its length.
fn feed(layers: &[DenseWeights], x: &[f32], a: &mut [f32], b: &mut [f32]) -> usize {
    let last = layers.len() - 1;
    for (i, layer) in layers.iter().enumerate() {
        let out_len = layer.output;
        if i == 0 {
            layer.apply(x, &mut a[..out_len]);
        } else if i % 2 == 1 {
            layer.apply(&a[..layer.input], &mut b[..out_len]);
        } else {
            layer.apply(&b[..layer.input], &mut a[..out_len]);
        }
        if i < last {
            let o = if i % 2 == 0 { &mut a[..out_len] } else { &mut b[..out_len] };
            o.iter_mut().for_each(|v| *v = v.max(0.0));
        }
    }
    layers[last].output
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::dataset::{Episode, Step};
    use rand::Rng;

    /// Episodes whose action is the linear map `a = A x + c` of the features.
    fn linear_dataset(episodes: usize, steps: usize, seed: u64) -> Dataset {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let eps = (0..episodes)
            .map(|e| Episode {
                id: format!("ep{e}"),
                steps: (0..steps)
                    .map(|_| {
                        let x: Vec<f64> = (0..3).map(|_| rng.random_range(-1.0..1.0)).collect();
                        Step { action: linear_map(&x).to_vec(), features: Some(x), ..Step::default() }
                    })
                    .collect(),
            })
            .collect();
        Dataset::from_episodes(eps, "linear.jsonl").unwrap()
    }

    fn linear_map(x: &[f64]) -> [f64; 2] {
        [2.0 * x[0] - x[1] + 0.5, 0.3 * x[1] + 1.5 * x[2] - 1.0]
    }

    fn small_mlp(seed: u64) -> BcConfig {
        BcConfig { hidden: 32, epochs: 40, batch_size: 64, seed, ..BcConfig::new(BcArch::Mlp) }
    }

    #[test]
    fn mlp_learns_a_linear_map() {
        let data = linear_dataset(20, 50, 1);
        let run = train_bc(&data, &small_mlp(3), |_| {}).unwrap();
        let best = &run.history[run.best_epoch - 1];
        assert!(best.held_out_loss.unwrap() < 2e-3, "held-out MSE {:?}", best.held_out_loss);
        assert_eq!((run.train_episodes, run.held_out_episodes), (18, 2));
        let mut policy = run.policy;
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let x: Vec<f64> = (0..3).map(|_| rng.random_range(-0.9..0.9)).collect();
            let a = policy.act_features(&x).unwrap();
            for (got, want) in a.iter().zip(linear_map(&x)) {
                worst = worst.max((got - want).abs());
            }
        }
        // Actions span about ±3.5; the largest error stays below 6% of that (measured 0.114).
        assert!(worst < 0.2, "largest error {worst}");
    }

    #[test]
    fn the_same_seed_gives_the_same_bytes() {
        let data = linear_dataset(6, 30, 2);
        let config = BcConfig { epochs: 3, ..small_mlp(5) };
        let a = train_bc(&data, &config, |_| {}).unwrap().policy.to_json_string();
        let b = train_bc(&data, &config, |_| {}).unwrap().policy.to_json_string();
        assert_eq!(a, b);
        let c = train_bc(&data, &BcConfig { seed: 6, ..config }, |_| {}).unwrap().policy.to_json_string();
        assert_ne!(a, c);
    }

    #[test]
    fn a_saved_policy_loads_back_and_acts_the_same() {
        let data = linear_dataset(4, 20, 3);
        let config = BcConfig { epochs: 2, ..small_mlp(1) };
        let mut trained = train_bc(&data, &config, |_| {}).unwrap().policy;
        let text = trained.to_json_string();
        let mut loaded = BcPolicy::from_json_str(&text, "bc.policy").unwrap();
        assert_eq!(loaded.to_json_string(), text);
        assert_eq!((loaded.kind(), loaded.observation_dim(), loaded.action_dim()), (BcArch::Mlp, 3, 2));
        let x = [0.1, -0.4, 0.7];
        assert_eq!(loaded.act_features(&x).unwrap(), trained.act_features(&x).unwrap());
        let err = loaded.act_features(&[1.0, 2.0]).unwrap_err();
        assert_eq!(err.to_string(), "the policy takes 3-d observations, got 2");
    }

    #[test]
    fn files_of_another_kind_are_refused_with_the_place() {
        let cases = [
            (
                r#"{"format": "enap.pmm", "version": 1, "initial": 0}"#,
                "p.json: at $.format: this is a `enap.pmm` file, not a behaviour-cloning policy (`enap.policy.bc`)",
            ),
            (
                r#"{"steps": []}"#,
                "p.json: at $.format: not a policy file: no \"format\" field (a behaviour-cloning policy has \"enap.policy.bc\")",
            ),
            (
                r#"{"format": "enap.policy.bc", "version": 2}"#,
                "p.json: at $.version: version 2 is not supported (this enap reads version 1)",
            ),
            (
                r#"{"format": "enap.policy.bc", "version": 1, "kind": "lstm"}"#,
                "p.json: at $.kind: unknown architecture `lstm`: expected mlp or gru",
            ),
            ("{\"format\": ", "p.json:1:11: not a policy file: invalid JSON (EOF while parsing a value at line 1 column 11)"),
        ];
        for (text, want) in cases {
            let err = BcPolicy::from_json_str(text, "p.json").unwrap_err();
            assert_eq!(err.to_string(), want);
        }
        // A real policy with weights that no longer match its header.
        let data = linear_dataset(3, 10, 4);
        let policy = train_bc(&data, &BcConfig { epochs: 1, ..small_mlp(1) }, |_| {}).unwrap().policy;
        let text = policy.to_json_string().replace("\"observation_dim\": 3", "\"observation_dim\": 4");
        let err = BcPolicy::from_json_str(&text, "p.json").unwrap_err().to_string();
        assert!(err.starts_with("p.json: at $.normalisation.observation.mean: 3 values, expected 4"), "{err}");
    }

    #[test]
    fn a_dataset_without_features_is_refused() {
        let eps = vec![Episode {
            id: "e".into(),
            steps: vec![Step { input: Some("c0".into()), action: vec![1.0], ..Step::default() }],
        }];
        let data = Dataset::from_episodes(eps, "symbols.jsonl").unwrap();
        let err = train_bc(&data, &BcConfig::new(BcArch::Mlp), |_| {}).unwrap_err().to_string();
        assert!(err.starts_with("symbols.jsonl: the dataset has no `features`"), "{err}");
        let bad = BcConfig { epochs: 0, ..BcConfig::new(BcArch::Mlp) };
        assert_eq!(train_bc(&data, &bad, |_| {}).unwrap_err().to_string(), "the number of epochs must be at least 1");
    }

    /// Episodes where a cue shown only at step 0 (±1) must be repeated as the action at every
    /// step: only a policy with memory can do it.
    fn cue_dataset(episodes: usize, steps: usize) -> Dataset {
        let eps = (0..episodes)
            .map(|e| {
                let cue = if e % 2 == 0 { 1.0 } else { -1.0 };
                Episode {
                    id: format!("ep{e}"),
                    steps: (0..steps)
                        .map(|t| Step {
                            action: vec![cue],
                            features: Some(vec![if t == 0 { cue } else { 0.0 }, t as f64 / steps as f64]),
                            ..Step::default()
                        })
                        .collect(),
                }
            })
            .collect();
        Dataset::from_episodes(eps, "cue.jsonl").unwrap()
    }

    #[test]
    fn gru_remembers_the_cue_and_reset_clears_it() {
        let data = cue_dataset(32, 6);
        let config =
            BcConfig { hidden: 16, epochs: 60, batch_size: 8, chunk: 4, held_out: 0.0, ..BcConfig::new(BcArch::Gru) };
        let mut policy = train_bc(&data, &config, |_| {}).unwrap().policy;
        let run = |p: &mut BcPolicy, cue: f64| -> Vec<f64> {
            (0..6).map(|t| p.act_features(&[if t == 0 { cue } else { 0.0 }, t as f64 / 6.0]).unwrap()[0]).collect()
        };
        policy.reset(0);
        let plus = run(&mut policy, 1.0);
        policy.reset(0);
        let minus = run(&mut policy, -1.0);
        // Steps 4 and 5 lie past the first chunk: the state carried across chunks holds the cue.
        for (t, (p, m)) in plus.iter().zip(&minus).enumerate() {
            assert!(*p > 0.7 && *m < -0.7, "step {t}: {p} / {m}");
        }
        // Reset makes the episode replay bit for bit; without it the old state leaks in.
        policy.reset(0);
        assert_eq!(run(&mut policy, 1.0), plus);
        assert_ne!(run(&mut policy, 1.0), plus);
        // The policy file round-trips for the GRU too.
        let mut loaded = BcPolicy::from_json_str(&policy.to_json_string(), "gru.policy").unwrap();
        assert_eq!(loaded.kind(), BcArch::Gru);
        assert_eq!(run(&mut loaded, -1.0), minus);
    }
}
