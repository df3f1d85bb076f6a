//! The trained history encoder of the ENAP paper (Eq. 1): an Elman tanh RNN over
//! x_t = [a_t ; Emb(c_t)] whose hidden state h_t is the embedding the extended L* compares.
//!
//! Use [`train_rnn_encoder`] to fit one on a symbolized dataset (`enap train encoder`), save it
//! with [`RnnEncoderFile::save`], and hand it to the learner as `--encoder rnn:FILE` (or let the
//! learner train one on its own data, `--encoder rnn:train`). The forward pass the learner runs
//! is [`ElmanEncoder`] (plain Rust, in the `learn` module); this module only trains and stores.
//!
//! **The network.** h_t = tanh(W_ih x_t + b_ih + W_hh h_{t-1} + b_hh), h_{-1} = 0, hidden 64;
//! the action is standardised with the training data's mean and spread, the symbol embedding is
//! 16-d. Two heads read h_t and are used only in training: a linear action head predicts
//! a_{t+1} (mean squared error of the standardised action, averaged over its dimensions) and a
//! linear state head predicts c_{t+1} (cross-entropy).
//!
//! **The loss** is L = L_act + L_state + λ·L_contrast over every pair of consecutive steps (t,
//! t+1) of an episode, each term the mean over the pairs of a minibatch. The phase-aware
//! contrastive term (the paper's §4.1, in the authors' form): with d = 1 − cos(h_t, h_{t+1}),
//! a pair inside a phase (c_t = c_{t+1}) costs d and a pair across a phase change costs
//! max(0, m − d), margin m = 0.5. The paper gives no λ; the default is 1.
//! [`RnnEncoderConfig::contrastive`] and [`RnnEncoderConfig::state_head`] switch the
//! contrastive term and the state head off (the paper's ablations).
//!
//! **Training**: Adam (lr 1e-3), minibatches of 16 whole episodes in a seeded order, unrolled
//! over the whole episode, 30 epochs; PyTorch's initialisation (uniform ±1/√H for the RNN and
//! ±1/√in for the heads, standard normal embedding) from the seed. The same data, settings and
//! seed give the same file, byte for byte.
//!
//! # The encoder file
//!
//! One JSON object, `"format": "enap.encoder.rnn"`, `"version": 1`, with `action_dim`,
//! `hidden`, `symbol_dim`, `symbols` (the embedding's rows, by name), `action` (the
//! standardisation), `training` and `weights` (base64 safetensors, PyTorch's names:
//! `embedding.weight`, `rnn.{weight_ih,weight_hh,bias_ih,bias_hh}_l0`, `action_head.*`,
//! `state_head.*`).

use std::path::{Path, PathBuf};

use candle_core::{DType, Device, Tensor, D};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde_json::{json, Value};

use crate::io::dataset::Dataset;
use crate::io::{IoError, Location};
use crate::learn::extended::{ElmanEncoder, ExtendedError, HistoryEmbeddings, HistoryEncoder, RnnSource};
use crate::robot::nn::file::{
    check_format, read_count, read_standardizer, read_weights, standardizer_json, weights_json, FieldError,
};
use crate::robot::nn::{
    safetensors_to_tensors, shuffled_batches, tensor_values, Adam, Dense, NnError, Optimizer as _, ParamStore,
    Standardizer,
};

/// The `format` field of an encoder file.
pub const ENCODER_FORMAT: &str = "enap.encoder.rnn";
/// The encoder file version this code writes and reads.
pub const ENCODER_VERSION: u64 = 1;

/// Settings of [`train_rnn_encoder`]; [`Default`] is the documented setting.
#[derive(Clone, Debug, PartialEq)]
pub struct RnnEncoderConfig {
    /// Hidden size H. Default 64 (the paper).
    pub hidden: usize,
    /// Width of the symbol embedding. Default 16 (the authors' code).
    pub symbol_dim: usize,
    /// Passes over the episodes. Default 30.
    pub epochs: usize,
    /// Episodes per minibatch. Default 16.
    pub batch_size: usize,
    /// The optimizer. Default: Adam, lr 1e-3.
    pub adam: Adam,
    /// Weight λ of the contrastive term. Default 1.
    pub lambda: f64,
    /// Margin of the contrastive term across a phase change. Default 0.5.
    pub margin: f64,
    /// Train with the contrastive term. Default true.
    pub contrastive: bool,
    /// Train the state head (the cross-entropy term). Default true.
    pub state_head: bool,
    /// Seed of the weights and of the minibatch order. Default 0.
    pub seed: u64,
}

impl Default for RnnEncoderConfig {
    fn default() -> Self {
        Self {
            hidden: 64,
            symbol_dim: 16,
            epochs: 30,
            batch_size: 16,
            adam: Adam::default(),
            lambda: 1.0,
            margin: 0.5,
            contrastive: true,
            state_head: true,
            seed: 0,
        }
    }
}

impl RnnEncoderConfig {
    fn validate(&self) -> Result<(), RnnEncoderError> {
        let bad = |m: String| Err(RnnEncoderError::Config(m));
        if self.hidden == 0 || self.symbol_dim == 0 || self.epochs == 0 || self.batch_size == 0 {
            return bad("the hidden size, symbol embedding width, epochs and batch size must each be at least 1".into());
        }
        if !(self.adam.lr > 0.0 && self.adam.lr.is_finite()) {
            return bad(format!("the learning rate must be a positive number, got {}", self.adam.lr));
        }
        if !(self.lambda >= 0.0 && self.lambda.is_finite()) {
            return bad(format!("λ must be a non-negative number, got {}", self.lambda));
        }
        if !(0.0..=2.0).contains(&self.margin) {
            return bad(format!("the margin must be in [0, 2] (a cosine distance), got {}", self.margin));
        }
        Ok(())
    }
}

/// Why training, reading or running an encoder failed.
#[derive(Debug, thiserror::Error)]
pub enum RnnEncoderError {
    /// The dataset cannot be trained on: the file and the place.
    #[error("{0}")]
    Data(IoError),
    /// An encoder file is not valid: the file and the place.
    #[error("{0}")]
    File(IoError),
    /// An option is out of range.
    #[error("{0}")]
    Config(String),
    /// The tensor library failed (a bug, not bad input).
    #[error("training failed: {0}")]
    Backend(String),
}

impl From<NnError> for RnnEncoderError {
    fn from(e: NnError) -> Self {
        RnnEncoderError::Backend(e.to_string())
    }
}

/// The mean losses of one epoch (over its pairs of consecutive steps).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpochLoss {
    /// L_act + L_state + λ·L_contrast (as trained: switched-off terms count 0).
    pub total: f64,
    /// Mean squared error of the next standardised action.
    pub action: f64,
    /// Cross-entropy of the next symbol (computed even when the state head is off).
    pub state: f64,
    /// The contrastive term (computed even when it is off).
    pub contrast: f64,
}

/// What [`train_rnn_encoder`] produced.
#[derive(Debug)]
pub struct RnnEncoderTraining {
    /// The trained encoder.
    pub encoder: RnnEncoderFile,
    /// Losses of every epoch.
    pub losses: Vec<EpochLoss>,
    /// Trainable scalars (RNN, embedding and both heads).
    pub parameters: usize,
}

/// A trained encoder as stored: the header and the safetensors weights.
#[derive(Clone, Debug, PartialEq)]
pub struct RnnEncoderFile {
    symbols: Vec<String>,
    action: Standardizer,
    hidden: usize,
    symbol_dim: usize,
    training: Value,
    weights: Vec<u8>,
    net: ElmanEncoder,
}

/// The training network (candle tensors of any float type, for the gradient check in f64).
struct Net {
    embedding: Tensor,
    weight_ih: Tensor,
    weight_hh: Tensor,
    bias_ih: Tensor,
    bias_hh: Tensor,
    action_head: Dense,
    state_head: Dense,
}

/// Tensor names, in creation order.
const NAMES: [&str; 9] = [
    "embedding.weight",
    "rnn.weight_ih_l0",
    "rnn.weight_hh_l0",
    "rnn.bias_ih_l0",
    "rnn.bias_hh_l0",
    "action_head.weight",
    "action_head.bias",
    "state_head.weight",
    "state_head.bias",
];

impl Net {
    /// PyTorch's initialisation, drawn from `rng`.
    fn init(
        params: &mut ParamStore,
        symbols: usize,
        action_dim: usize,
        cfg: &RnnEncoderConfig,
        rng: &mut ChaCha8Rng,
    ) -> Result<Self, NnError> {
        let (h, e) = (cfg.hidden, cfg.symbol_dim);
        let emb: Vec<f32> = (0..symbols * e).map(|_| StandardNormal.sample(rng)).collect();
        let embedding = params.push(NAMES[0], Tensor::from_vec(emb, (symbols, e), &Device::Cpu)?)?;
        let bound = 1.0 / (h as f64).sqrt();
        let weight_ih = params.uniform(NAMES[1], &[h, action_dim + e], bound, rng)?;
        let weight_hh = params.uniform(NAMES[2], &[h, h], bound, rng)?;
        let bias_ih = params.uniform(NAMES[3], &[h], bound, rng)?;
        let bias_hh = params.uniform(NAMES[4], &[h], bound, rng)?;
        let action_head = Dense::new(params, "action_head", h, action_dim, rng)?;
        let state_head = Dense::new(params, "state_head", h, symbols, rng)?;
        Ok(Self { embedding, weight_ih, weight_hh, bias_ih, bias_hh, action_head, state_head })
    }

    /// The network over the given tensors, in [`NAMES`] order.
    #[cfg(test)]
    fn from_tensors(t: &[Tensor]) -> Self {
        Self {
            embedding: t[0].clone(),
            weight_ih: t[1].clone(),
            weight_hh: t[2].clone(),
            bias_ih: t[3].clone(),
            bias_hh: t[4].clone(),
            action_head: Dense { weight: t[5].clone(), bias: t[6].clone() },
            state_head: Dense { weight: t[7].clone(), bias: t[8].clone() },
        }
    }

    /// The hidden states of every (padded) step, `[b·t, H]`, row `i·t + s` = episode i, step s.
    fn hidden_states(&self, batch: &Batch) -> Result<Tensor, NnError> {
        let h_dim = self.weight_hh.dims()[0];
        let e = self.embedding.index_select(&batch.symbols, 0)?;
        let x = Tensor::cat(&[&batch.actions, &e], 1)?;
        let gi = x.matmul(&self.weight_ih.t()?)?.broadcast_add(&self.bias_ih)?.reshape((batch.b, batch.t, h_dim))?;
        let w_hh = self.weight_hh.t()?;
        let mut h = Tensor::zeros((batch.b, h_dim), x.dtype(), &Device::Cpu)?;
        let mut all = Vec::with_capacity(batch.t);
        for s in 0..batch.t {
            let pre = (gi.narrow(1, s, 1)?.squeeze(1)? + h.matmul(&w_hh)?.broadcast_add(&self.bias_hh)?)?;
            h = pre.tanh()?;
            all.push(h.clone());
        }
        Tensor::stack(&all, 1)?.reshape((batch.b * batch.t, h_dim))
    }

    /// The loss to minimise and its three terms (L_act, L_state, L_contrast).
    fn loss(&self, batch: &Batch, cfg: &RnnEncoderConfig) -> Result<(Tensor, [Tensor; 3]), NnError> {
        let all = self.hidden_states(batch)?;
        let h0 = all.index_select(&batch.src, 0)?;
        let h1 = all.index_select(&batch.dst, 0)?;
        let act = (self.action_head.forward(&h0)? - &batch.next_action)?.sqr()?.mean_all()?;
        let logp = candle_nn::ops::log_softmax(&self.state_head.forward(&h0)?, D::Minus1)?;
        let state = logp.gather(&batch.next_symbol.unsqueeze(1)?, 1)?.mean_all()?.neg()?;
        let cos = ((&h0 * &h1)?.sum(1)? / (h0.sqr()?.sum(1)?.sqrt()? * h1.sqr()?.sum(1)?.sqrt()?)?)?;
        let d = cos.affine(-1.0, 1.0)?;
        let across = d.affine(-1.0, cfg.margin)?.relu()?;
        let contrast = ((&batch.same * &d)? + (batch.same.affine(-1.0, 1.0)? * across)?)?.mean_all()?;
        let mut total = act.clone();
        if cfg.state_head {
            total = (total + &state)?;
        }
        if cfg.contrastive {
            total = (total + contrast.affine(cfg.lambda, 0.0)?)?;
        }
        Ok((total, [act, state, contrast]))
    }
}

/// A minibatch of whole episodes, padded to the longest, and its pairs of consecutive steps.
struct Batch {
    b: usize,
    t: usize,
    /// `[b·t, d]` standardised actions (zero on padding).
    actions: Tensor,
    /// `[b·t]` embedding rows (0 on padding).
    symbols: Tensor,
    /// `[P]` rows of h_t and h_{t+1}.
    src: Tensor,
    dst: Tensor,
    /// `[P, d]` standardised a_{t+1}; `[P]` c_{t+1}; `[P]` 1 inside a phase, 0 across a change.
    next_action: Tensor,
    next_symbol: Tensor,
    same: Tensor,
    pairs: usize,
}

/// The dataset in training form: standardised actions and embedding rows per step.
struct Prepared<'a> {
    data: &'a Dataset,
    actions: Vec<f32>,
    symbols: Vec<u32>,
    d: usize,
}

impl Prepared<'_> {
    fn batch(&self, episodes: &[u32], dtype: DType) -> Result<Batch, NnError> {
        let d = self.d;
        let t = episodes.iter().map(|&e| self.data.episode_range(e as usize).len()).max().unwrap_or(0);
        let b = episodes.len();
        let mut actions = vec![0.0f32; b * t * d];
        let mut symbols = vec![0u32; b * t];
        let (mut src, mut dst, mut next_action, mut next_symbol, mut same) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (i, &e) in episodes.iter().enumerate() {
            let range = self.data.episode_range(e as usize);
            for (s, r) in range.clone().enumerate() {
                let row = i * t + s;
                actions[row * d..(row + 1) * d].copy_from_slice(&self.actions[r * d..(r + 1) * d]);
                symbols[row] = self.symbols[r];
                if r + 1 < range.end {
                    src.push(row as u32);
                    dst.push(row as u32 + 1);
                    next_action.extend_from_slice(&self.actions[(r + 1) * d..(r + 2) * d]);
                    next_symbol.push(self.symbols[r + 1]);
                    same.push(if self.symbols[r] == self.symbols[r + 1] { 1.0f32 } else { 0.0 });
                }
            }
        }
        let pairs = src.len();
        let cpu = &Device::Cpu;
        Ok(Batch {
            b,
            t,
            actions: Tensor::from_vec(actions, (b * t, d), cpu)?.to_dtype(dtype)?,
            symbols: Tensor::from_vec(symbols, b * t, cpu)?,
            src: Tensor::from_vec(src, pairs, cpu)?,
            dst: Tensor::from_vec(dst, pairs, cpu)?,
            next_action: Tensor::from_vec(next_action, (pairs, d), cpu)?.to_dtype(dtype)?,
            next_symbol: Tensor::from_vec(next_symbol, pairs, cpu)?,
            same: Tensor::from_vec(same, pairs, cpu)?.to_dtype(dtype)?,
            pairs,
        })
    }
}

/// Checks that `data` can train an encoder and puts it in training form.
fn prepare(data: &Dataset) -> Result<(Prepared<'_>, Standardizer), RnnEncoderError> {
    let no = |m: String| RnnEncoderError::Data(IoError::new(data.source(), Location::File, m));
    let symbols = data.symbols().ok_or_else(|| {
        no("the dataset has no input symbols: the encoder reads (action, symbol) histories; symbolize the \
            features first (`enap symbolize`)"
            .into())
    })?;
    let d = data.action_dim();
    if d == 0 {
        return Err(no("the dataset has no actions (every `action` is empty): the encoder reads actions".into()));
    }
    if data.episodes().all(|ep| ep.len() < 2) {
        return Err(no("every episode has a single step: there is no next step to predict".into()));
    }
    let action = Standardizer::fit(&data.actions().data, d);
    let actions = action.apply_rows(&data.actions().data);
    let symbols = symbols.iter().map(|s| s.index() as u32).collect();
    Ok((Prepared { data, actions, symbols, d }, action))
}

/// Trains the encoder on `data` (steps with an input symbol and an action).
///
/// # Errors
/// [`RnnEncoderError::Data`] for a dataset without symbols or actions or with no episode of two
/// steps; [`RnnEncoderError::Config`] for settings out of range.
pub fn train_rnn_encoder(data: &Dataset, config: &RnnEncoderConfig) -> Result<RnnEncoderTraining, RnnEncoderError> {
    config.validate()?;
    let (prepared, action) = prepare(data)?;
    let k = data.inputs().len();
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut params = ParamStore::new();
    let net = Net::init(&mut params, k, prepared.d, config, &mut rng)?;
    let mut opt = config.adam.build(params.vars())?;
    let mut losses = Vec::with_capacity(config.epochs);
    for _ in 0..config.epochs {
        let mut sum = [0.0f64; 4];
        let mut pairs = 0usize;
        for episodes in shuffled_batches(data.num_episodes(), config.batch_size, &mut rng) {
            let batch = prepared.batch(&episodes, DType::F32)?;
            if batch.pairs == 0 {
                continue;
            }
            let (total, parts) = net.loss(&batch, config)?;
            opt.backward_step(&total)?;
            let w = batch.pairs as f64;
            sum[0] += w * f64::from(total.to_scalar::<f32>()?);
            for (s, p) in sum[1..].iter_mut().zip(&parts) {
                *s += w * f64::from(p.to_scalar::<f32>()?);
            }
            pairs += batch.pairs;
        }
        let n = pairs.max(1) as f64;
        losses.push(EpochLoss { total: sum[0] / n, action: sum[1] / n, state: sum[2] / n, contrast: sum[3] / n });
    }
    let last = losses.last().copied().expect("at least one epoch");
    let training = json!({
        "data": data.source().display().to_string(),
        "episodes": data.num_episodes(),
        "steps": data.num_steps(),
        "seed": config.seed,
        "epochs": config.epochs,
        "batch_size": config.batch_size,
        "optimizer": {"name": "adam", "lr": config.adam.lr, "beta1": config.adam.beta1, "beta2": config.adam.beta2,
                      "eps": config.adam.eps, "weight_decay": config.adam.weight_decay},
        "loss": {"lambda": config.lambda, "margin": config.margin, "contrastive": config.contrastive,
                 "state_head": config.state_head},
        "final": {"total": last.total, "action": last.action, "state": last.state, "contrast": last.contrast},
    });
    let parameters = params.count();
    let encoder = RnnEncoderFile::from_parts(
        data.inputs().symbols().to_vec(),
        action,
        (config.hidden, config.symbol_dim),
        training,
        params.to_safetensors()?,
        Path::new("<trained>"),
    )?;
    Ok(RnnEncoderTraining { encoder, losses, parameters })
}

impl RnnEncoderFile {
    fn from_parts(
        symbols: Vec<String>,
        action: Standardizer,
        (hidden, symbol_dim): (usize, usize),
        training: Value,
        weights: Vec<u8>,
        path: &Path,
    ) -> Result<Self, RnnEncoderError> {
        let err = |m: String| RnnEncoderError::File(IoError::new(path, Location::JsonPath("$.weights.data".into()), m));
        let tensors = safetensors_to_tensors(&weights).map_err(|e| err(format!("not safetensors: {e}")))?;
        let (k, d, h, e) = (symbols.len(), action.dim(), hidden, symbol_dim);
        let get = |name: &str, shape: &[usize]| tensor_values(&tensors, name, shape).map_err(err);
        let embedding = get(NAMES[0], &[k, e])?;
        let weight_ih = get(NAMES[1], &[h, d + e])?;
        let weight_hh = get(NAMES[2], &[h, h])?;
        let b_ih = get(NAMES[3], &[h])?;
        let b_hh = get(NAMES[4], &[h])?;
        get(NAMES[5], &[d, h])?;
        get(NAMES[6], &[d])?;
        get(NAMES[7], &[k, h])?;
        get(NAMES[8], &[k])?;
        let net = ElmanEncoder {
            name: format!("rnn:{}", path.display()),
            source: path.display().to_string(),
            symbols: symbols.clone(),
            symbol_dim: e,
            embedding,
            action_mean: action.mean.clone(),
            action_std: action.std.clone(),
            hidden: h,
            weight_ih,
            weight_hh,
            bias: b_ih.iter().zip(&b_hh).map(|(a, b)| a + b).collect(),
        };
        Ok(Self { symbols, action, hidden, symbol_dim, training, weights, net })
    }

    /// The forward pass for the learner, named `name` (as on the command line).
    pub fn encoder(&self, name: impl Into<String>) -> ElmanEncoder {
        ElmanEncoder { name: name.into(), ..self.net.clone() }
    }

    /// The symbols the embedding has rows for.
    pub fn symbols(&self) -> &[String] {
        &self.symbols
    }

    /// Width of the actions read.
    pub fn action_dim(&self) -> usize {
        self.action.dim()
    }

    /// Hidden size.
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// The `training` object of the file.
    pub fn training(&self) -> &Value {
        &self.training
    }

    /// The file's text (deterministic: the same encoder gives the same bytes).
    pub fn to_json_string(&self) -> String {
        let v = json!({
            "format": ENCODER_FORMAT,
            "version": ENCODER_VERSION,
            "kind": "elman-tanh",
            "action_dim": self.action_dim(),
            "hidden": self.hidden,
            "symbol_dim": self.symbol_dim,
            "symbols": self.symbols,
            "action": standardizer_json(&self.action),
            "training": self.training,
            "weights": weights_json(&self.weights),
        });
        serde_json::to_string_pretty(&v).expect("an encoder serialises") + "\n"
    }

    /// Writes the file atomically (nothing is left behind on failure).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        let path = path.as_ref();
        crate::io::write_atomic(path, self.to_json_string())
            .map_err(|e| IoError::new(path, Location::File, format!("cannot write the encoder: {e}")))
    }

    /// Reads an encoder file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, RnnEncoderError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| RnnEncoderError::File(IoError::new(path, Location::File, format!("cannot read: {e}"))))?;
        Self::from_json_str(&text, path)
    }

    /// Parses an encoder file's text; `path` names it in errors.
    ///
    /// # Errors
    /// [`RnnEncoderError::File`] naming the file and the JSON path: not JSON, another format or
    /// version, widths that do not fit the weights, non-finite numbers or weights.
    pub fn from_json_str(text: &str, path: impl AsRef<Path>) -> Result<Self, RnnEncoderError> {
        let path: PathBuf = path.as_ref().to_path_buf();
        let at = |p: &str, m: String| RnnEncoderError::File(IoError::new(&path, Location::JsonPath(p.into()), m));
        let field = |e: FieldError| at(&e.path, e.message);
        let v: Value = serde_json::from_str(text).map_err(|e| {
            RnnEncoderError::File(IoError::new(
                &path,
                Location::Line { line: e.line(), column: e.column() },
                format!("not an encoder file: invalid JSON ({e})"),
            ))
        })?;
        check_format(&v, ENCODER_FORMAT, ENCODER_VERSION, "a history encoder", "encoder").map_err(field)?;
        if v.get("kind").and_then(Value::as_str) != Some("elman-tanh") {
            return Err(at(
                "$.kind",
                format!("expected \"elman-tanh\", got {}", crate::robot::nn::file::show(v.get("kind"))),
            ));
        }
        let d = read_count(&v, "$.action_dim").map_err(field)?;
        let hidden = read_count(&v, "$.hidden").map_err(field)?;
        let symbol_dim = read_count(&v, "$.symbol_dim").map_err(field)?;
        let names = v
            .get("symbols")
            .and_then(Value::as_array)
            .ok_or_else(|| at("$.symbols", "missing: expected an array of symbol names".into()))?;
        let mut symbols = Vec::with_capacity(names.len());
        for (i, s) in names.iter().enumerate() {
            let s = s.as_str().ok_or_else(|| at(&format!("$.symbols[{i}]"), format!("expected a string, got {s}")))?;
            if symbols.iter().any(|x: &String| x == s) {
                return Err(at(&format!("$.symbols[{i}]"), format!("symbol `{s}` appears twice")));
            }
            symbols.push(s.to_string());
        }
        let action = read_standardizer(&v, "$.action", d).map_err(field)?;
        let weights = read_weights(&v).map_err(field)?;
        let training = v.get("training").cloned().unwrap_or(Value::Null);
        Self::from_parts(symbols, action, (hidden, symbol_dim), training, weights, &path)
    }
}

/// The encoder of `--encoder rnn:…` (see [`crate::learn::extended::EncoderSpec::build`]).
pub fn build_encoder(source: &RnnSource, seed: u64) -> Box<dyn HistoryEncoder> {
    match source {
        RnnSource::File(path) => Box::new(FromFile(path.clone())),
        RnnSource::Train => Box::new(TrainOnData(RnnEncoderConfig { seed, ..RnnEncoderConfig::default() })),
    }
}

/// `rnn:FILE`: reads the file when asked to encode.
struct FromFile(PathBuf);

impl HistoryEncoder for FromFile {
    fn name(&self) -> String {
        format!("rnn:{}", self.0.display())
    }
    fn encode(&self, data: &Dataset) -> Result<HistoryEmbeddings, ExtendedError> {
        let file = RnnEncoderFile::load(&self.0).map_err(|e| ExtendedError::Encoder(e.to_string()))?;
        file.encoder(self.name()).encode(data)
    }
}

/// `rnn:train`: trains on the dataset it is asked to encode.
struct TrainOnData(RnnEncoderConfig);

impl HistoryEncoder for TrainOnData {
    fn name(&self) -> String {
        "rnn:train".into()
    }
    fn encode(&self, data: &Dataset) -> Result<HistoryEmbeddings, ExtendedError> {
        let run = train_rnn_encoder(data, &self.0).map_err(|e| ExtendedError::Encoder(e.to_string()))?;
        run.encoder.encoder(self.name()).encode(data)
    }
}

/// The loss of the f64 twin of a network, for the gradient check.
#[cfg(test)]
fn loss_f64(values: &[Tensor], prepared: &Prepared<'_>, episodes: &[u32], cfg: &RnnEncoderConfig) -> f64 {
    let net = Net::from_tensors(values);
    let batch = prepared.batch(episodes, DType::F64).unwrap();
    net.loss(&batch, cfg).unwrap().0.to_scalar::<f64>().unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::dataset::{Episode, Step};
    use candle_core::Var;

    fn step(input: &str, a: [f64; 2]) -> Step {
        Step { input: Some(input.into()), action: a.to_vec(), ..Step::default() }
    }

    /// Three symbols, phases of different lengths, actions that change inside a phase.
    fn tiny() -> Dataset {
        let ep = |id: &str, n: usize| Episode {
            id: id.into(),
            steps: (0..n)
                .map(|i| {
                    let c = ["a", "a", "b", "b", "b", "c"][i % 6];
                    step(c, [i as f64 * 0.3, (i as f64 * 0.7).sin()])
                })
                .collect(),
        };
        Dataset::from_episodes(vec![ep("e0", 6), ep("e1", 4), ep("e2", 5)], "tiny.jsonl").unwrap()
    }

    fn small(seed: u64) -> RnnEncoderConfig {
        RnnEncoderConfig { hidden: 5, symbol_dim: 3, epochs: 3, batch_size: 2, seed, ..RnnEncoderConfig::default() }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let data = tiny();
        let (prepared, _) = prepare(&data).unwrap();
        for cfg in [small(3), RnnEncoderConfig { contrastive: false, state_head: false, ..small(4) }] {
            let mut params = ParamStore::new();
            Net::init(&mut params, 3, 2, &cfg, &mut ChaCha8Rng::seed_from_u64(cfg.seed)).unwrap();
            let values: Vec<Tensor> =
                params.snapshot().unwrap().iter().map(|t| t.to_dtype(DType::F64).unwrap()).collect();
            let vars: Vec<Var> = values.iter().map(|t| Var::from_tensor(t).unwrap()).collect();
            let net = Net::from_tensors(&vars.iter().map(|v| v.as_tensor().clone()).collect::<Vec<_>>());
            let episodes = [0u32, 1, 2];
            let batch = prepared.batch(&episodes, DType::F64).unwrap();
            let grads = net.loss(&batch, &cfg).unwrap().0.backward().unwrap();
            let eps = 1e-6;
            let mut checked = 0;
            for (i, var) in vars.iter().enumerate() {
                // A head that is switched off gets no gradient at all.
                let g: Vec<f64> = match grads.get(var) {
                    Some(g) => g.flatten_all().unwrap().to_vec1().unwrap(),
                    None => vec![0.0; values[i].elem_count()],
                };
                let base: Vec<f64> = values[i].flatten_all().unwrap().to_vec1().unwrap();
                // Every other entry of every tensor: the embedding rows, both RNN matrices, biases, heads.
                for j in (0..base.len()).step_by(2) {
                    let at = |delta: f64| {
                        let mut v = base.clone();
                        v[j] += delta;
                        let mut moved = values.clone();
                        moved[i] = Tensor::from_vec(v, values[i].dims(), &Device::Cpu).unwrap();
                        loss_f64(&moved, &prepared, &episodes, &cfg)
                    };
                    let numeric = (at(eps) - at(-eps)) / (2.0 * eps);
                    let err = (numeric - g[j]).abs() / (1e-6 + numeric.abs() + g[j].abs());
                    assert!(err < 1e-5, "{} [{j}]: autograd {} vs finite differences {numeric}", NAMES[i], g[j]);
                    checked += 1;
                }
            }
            assert!(checked > 45, "{checked}");
        }
    }

    #[test]
    fn training_is_deterministic_lowers_the_loss_and_the_file_round_trips() {
        let data = tiny();
        let a = train_rnn_encoder(&data, &small(1)).unwrap();
        let b = train_rnn_encoder(&data, &small(1)).unwrap();
        let text = a.encoder.to_json_string();
        assert_eq!(text, b.encoder.to_json_string());
        assert_ne!(text, train_rnn_encoder(&data, &small(2)).unwrap().encoder.to_json_string());
        let many = train_rnn_encoder(&data, &RnnEncoderConfig { epochs: 40, ..small(1) }).unwrap();
        assert!(many.losses[39].total < many.losses[0].total, "{:?}", many.losses);
        let loaded = RnnEncoderFile::from_json_str(&text, "enc.json").unwrap();
        assert_eq!(loaded.to_json_string(), text);
        assert_eq!(
            (loaded.symbols(), loaded.action_dim(), loaded.hidden()),
            (&["a".to_string(), "b".into(), "c".into()][..], 2, 5)
        );
        // The plain-Rust forward pass gives candle's hidden states.
        let emb = loaded.encoder("rnn:enc.json").encode(&data).unwrap();
        let (prepared, _) = prepare(&data).unwrap();
        let mut params = ParamStore::new();
        let tensors = safetensors_to_tensors(&a.encoder.weights).unwrap();
        for name in NAMES {
            params.push(name, tensors[name].clone()).unwrap();
        }
        let net = Net::from_tensors(&params.snapshot().unwrap());
        let batch = prepared.batch(&[0], DType::F32).unwrap();
        let hs: Vec<Vec<f32>> = net.hidden_states(&batch).unwrap().to_vec2().unwrap();
        for (r, h) in hs.iter().enumerate() {
            let n = h.iter().map(|x| x * x).sum::<f32>().sqrt();
            for (x, y) in h.iter().zip(emb.vector(r)) {
                assert!((x / n - y).abs() < 1e-5, "row {r}: {x} vs {y}");
            }
        }
    }

    #[test]
    fn bad_data_and_bad_files_are_refused_with_the_place() {
        let no_actions = Dataset::from_episodes(
            vec![Episode { id: "e".into(), steps: vec![Step { input: Some("a".into()), ..Step::default() }; 3] }],
            "d.jsonl",
        )
        .unwrap();
        let err = train_rnn_encoder(&no_actions, &small(0)).unwrap_err().to_string();
        assert_eq!(err, "d.jsonl: the dataset has no actions (every `action` is empty): the encoder reads actions");
        let data = tiny();
        let text = train_rnn_encoder(&data, &small(0)).unwrap().encoder.to_json_string();
        let cases = [
            (
                "/format",
                json!("enap.policy.bc"),
                "e.json: at $.format: this is a `enap.policy.bc` file, not a history encoder (`enap.encoder.rnn`)",
            ),
            (
                "/hidden",
                json!(6),
                "e.json: at $.weights.data: tensor `rnn.weight_ih_l0` has shape [5, 5], expected [6, 5]",
            ),
            ("/action/std/1", json!(0.0), "e.json: at $.action.std[1]: expected a finite positive number, got 0.0"),
        ];
        for (pointer, value, want) in cases {
            let mut w: Value = serde_json::from_str(&text).unwrap();
            *w.pointer_mut(pointer).unwrap() = value;
            assert_eq!(RnnEncoderFile::from_json_str(&w.to_string(), "e.json").unwrap_err().to_string(), want);
        }
        // An encoder whose widths do not fit the dataset.
        let enc = RnnEncoderFile::from_json_str(&text, "e.json").unwrap().encoder("rnn:e.json");
        let one_d = Dataset::from_episodes(
            vec![Episode {
                id: "x".into(),
                steps: vec![Step { input: Some("a".into()), action: vec![1.0], ..Step::default() }],
            }],
            "one.jsonl",
        )
        .unwrap();
        assert_eq!(
            enc.encode(&one_d).unwrap_err().to_string(),
            "e.json: at $.action_dim: the encoder reads 2-d actions, one.jsonl has 1-d actions"
        );
        let other = Dataset::from_episodes(
            vec![Episode { id: "x".into(), steps: vec![step("a", [0.0, 0.0]), step("z", [0.0, 1.0])] }],
            "other.jsonl",
        )
        .unwrap();
        assert_eq!(
            enc.encode(&other).unwrap_err().to_string(),
            "e.json: at $.symbols: other.jsonl: episode x, step 1: symbol `z` is not one of the 3 symbols the encoder was trained on"
        );
    }
}

#[cfg(test)]
mod phase_tests {
    use super::*;
    use crate::io::dataset::{Episode, Step};
    use crate::learn::extended::{learn_pmm, learn_pmm_with, EncoderSpec, ExtendedConfig};

    /// a, b, a again, then c: the two `a` phases look alike step by step (same symbol, same
    /// action) and differ only in what came before.
    fn revisit() -> Dataset {
        let ep = |e: usize| {
            let (na, nb, na2, nc) = (3 + e % 2, 2 + e % 3, 3 + (e / 2) % 2, 2);
            let mut steps = Vec::new();
            let mut push = |c: &str, a: [f64; 2], n: usize| {
                for _ in 0..n {
                    steps.push(Step { input: Some(c.into()), action: a.to_vec(), ..Step::default() });
                }
            };
            push("a", [1.0, 0.0], na);
            push("b", [0.0, 1.0], nb);
            push("a", [1.0, 0.0], na2);
            push("c", [0.0, -1.0], nc);
            Episode { id: format!("e{e}"), steps }
        };
        Dataset::from_episodes((0..8).map(ep).collect(), "revisit.jsonl").unwrap()
    }

    #[test]
    fn the_trained_encoder_separates_a_revisited_phase_that_window_1_merges() {
        let data = revisit();
        let cfg = ExtendedConfig::default();
        // window:1: both `a` phases are one state that may go on with b or c.
        let w = learn_pmm(&data, &ExtendedConfig { encoder: EncoderSpec::Window(1), ..cfg.clone() }).unwrap();
        assert_eq!((w.stats.states, w.stats.transitions), (4, 7));
        let nis = |l: &crate::learn::extended::LearnedPmm| -> Vec<String> {
            let t = crate::learn::extended::pmm_table(&l.pmm);
            t.lines()
                .filter(|r| {
                    r.split_whitespace().nth(1) == Some("a")
                        && r.split_whitespace().next() == r.split_whitespace().nth(2)
                })
                .map(|r| r.split_whitespace().skip(7).collect::<Vec<_>>().join(" "))
                .collect()
        };
        assert_eq!(nis(&w), ["{a, b, c}"]);
        // The trained RNN (tiny: hidden 16, 60 epochs) remembers whether b has been seen: the
        // first `a` phase goes on with b only, the second with c only. Measured, seed 2: one
        // spurious edge remains (8 of the 28 first-phase steps enter the second phase's state).
        let rc = RnnEncoderConfig {
            hidden: 16,
            symbol_dim: 4,
            epochs: 60,
            batch_size: 4,
            seed: 2,
            ..RnnEncoderConfig::default()
        };
        let run = train_rnn_encoder(&data, &rc).unwrap();
        let l = learn_pmm_with(&data, &run.encoder.encoder("rnn:trained"), &cfg).unwrap();
        assert_eq!((l.stats.states, l.stats.transitions), (5, 9), "{}", crate::learn::extended::pmm_table(&l.pmm));
        assert_eq!(nis(&l), ["{a, b}", "{a, c}"]);
        assert_eq!(l.stats.encoder, "rnn:trained");
    }
}
