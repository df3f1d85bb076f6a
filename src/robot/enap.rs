//! The ENAP policy: the learned PMM's coarse action a_base plus a residual network that
//! corrects it from the observation (the paper's Eq. 3c, â_t = a_base(q_t, c_t) + π_ψ(q_t,
//! φ(o_t), a_base)).
//!
//! Use [`train_enap`] to run the whole pipeline on demonstrations with `features` and `action`
//! (symbolize with HDBSCAN → extended L* → residual by behaviour cloning), and [`EnapPolicy`] to
//! act with the result or to save and load it (`enap train enap`, `enap eval --policy enap:FILE`).
//!
//! **Residual inputs** ([`ResidualInputs`]): `paper` feeds the one-hot PMM state q_t, the
//! standardised features φ(o_t) = (o − mean) / std and the standardised a_base; `centroid` (the
//! ENAP authors' released code) feeds the features minus the centroid of their symbol, in the
//! symbolizer's projected space, and the standardised a_base.
//!
//! **Training data.** Each demonstration is replayed through the PMM controller exactly as it
//! runs online ([`PmmPolicy`]: the nearest-centroid symbol, a_base, the most probable successor),
//! so the residual learns on the states and priors it will see at run time. The target is the
//! demonstrated action minus a_base, divided per coordinate by the root mean square of that
//! difference over the training steps (no shift, so a zero output is a_base itself). The
//! network is Linear(→`hidden`) → ReLU → Linear(→action); its last layer starts uniform in
//! ±`init_scale` with a zero bias, so the untrained policy is the PMM controller. Loss
//! ([`ResidualLoss`]): mean squared error by default; `gaussian-nll` is the released code's
//! Gaussian negative log-likelihood with a learned log-std per action coordinate (state
//! independent, starting at 0), the policy acting with the mean. Adam; early stopping on the
//! held-out MSE for both losses, as for behaviour cloning. Seeded and deterministic: the same
//! data, settings and seed give the same policy file bytes.
//!
//! **Encoder.** With `rnn:train` the history encoder is trained here (settings
//! [`EnapConfig::rnn`]) on the symbolized demonstrations, with `rnn:FILE` it is read; either way
//! the encoder is kept in the policy file, although the controller does not need it at run time.
//!
//! # The policy file
//!
//! One JSON object, `"format": "enap.policy.enap"`, `"version": 1`, with `observation_dim`,
//! `action_dim`, `residual` (`inputs`, `hidden`, `input_dim`, `states`, the feature and action
//! standardisation, `scale`), `training`, the `symbolizer` (an `enap.symbolizer` object), the
//! `pmm` (an `enap.pmm` model object) and `weights` (`safetensors+base64`, tensors
//! `residual.0.{weight,bias}` and `residual.1.{weight,bias}` in PyTorch's layout, plus
//! `residual.log_std` with the Gaussian NLL). Optional parts (a file without them still loads):
//! `residual.loss` (`mse` when absent) and `encoder`, an `enap.encoder.rnn` object (the trained
//! history encoder). Other parts (e.g. a feature encoder) take keys of their own.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use candle_core::{Device, Tensor};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use crate::automata::{Pmm, SymbolIdx};
use crate::io::dataset::Dataset;
use crate::io::{AnyModel, IoError, Location};
use crate::learn::extended::{learn_pmm_with, EncoderSpec, ExtendedConfig, PmmPipeline, RnnSource};
use crate::robot::em::{EmConfig, EmReport};
use crate::robot::env::{Observation, Policy, PolicyError};
use crate::robot::eval::PmmPolicy;
use crate::robot::feature_encoder::{EncoderScratch, FeatureEncoder};
use crate::robot::history_rnn::{train_rnn_encoder, RnnEncoderConfig, RnnEncoderFile};
use crate::robot::nn::file::{
    check_format, read_count, read_numbers, read_standardizer, read_weights, show, standardizer_json, weights_json,
    FieldError,
};
use crate::robot::nn::{
    safetensors_to_tensors, shuffled_batches, Adam, Dense, DenseWeights, Mlp, NnError, Optimizer as _, ParamStore,
    Standardizer,
};
use crate::robot::{Symbolizer, SymbolizerConfig};

/// The `format` field of an ENAP policy file.
pub const POLICY_FORMAT: &str = "enap.policy.enap";
/// The policy file version this code writes for a policy without a feature encoder (and reads).
pub const POLICY_VERSION: u64 = 1;
/// The policy file version of a policy with a feature encoder (EM co-training), which adds the
/// `feature_encoder` object.
pub const POLICY_VERSION_ENCODER: u64 = 2;
/// Mixed into the seed to draw the held-out episodes.
const HELD_OUT_SALT: u64 = 0x4E1D_0000;

/// What the residual network sees besides a_base.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResidualInputs {
    /// The paper's Eq. 3c: one-hot PMM state, standardised features, standardised a_base.
    Paper,
    /// The released code: features − centroid of their symbol (projected space), standardised a_base.
    Centroid,
}

impl ResidualInputs {
    /// `paper` or `centroid`.
    pub fn name(self) -> &'static str {
        match self {
            ResidualInputs::Paper => "paper",
            ResidualInputs::Centroid => "centroid",
        }
    }
}

impl FromStr for ResidualInputs {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "paper" => Ok(ResidualInputs::Paper),
            "centroid" => Ok(ResidualInputs::Centroid),
            _ => Err(format!("unknown residual inputs `{s}`: expected paper or centroid")),
        }
    }
}

/// The residual's training loss.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResidualLoss {
    /// Mean squared error on the scaled residual (the default).
    Mse,
    /// Gaussian negative log-likelihood with a learned, state-independent log-std per action
    /// coordinate (the released code's choice); the policy acts with the mean.
    GaussianNll,
}

impl ResidualLoss {
    /// `mse` or `gaussian-nll`.
    pub fn name(self) -> &'static str {
        match self {
            ResidualLoss::Mse => "mse",
            ResidualLoss::GaussianNll => "gaussian-nll",
        }
    }
}

impl FromStr for ResidualLoss {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "mse" => Ok(ResidualLoss::Mse),
            "gaussian-nll" => Ok(ResidualLoss::GaussianNll),
            _ => Err(format!("unknown residual loss `{s}`: expected mse or gaussian-nll")),
        }
    }
}

/// Settings of [`train_enap`]. [`Default`] is the documented setting.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct EnapConfig {
    /// The extended L* settings (τ_sim, action tolerance, reading of the paper).
    pub pmm: ExtendedConfig,
    /// The history encoder; `None`: `window:1`, as `enap learn pmm` picks for features. With
    /// `rnn:train` or `rnn:FILE` the trained encoder is kept in the policy file.
    pub encoder: Option<EncoderSpec>,
    /// The settings of `rnn:train` (its seed is replaced by [`EnapConfig::seed`]). Default: the
    /// encoder's documented defaults.
    pub rnn: RnnEncoderConfig,
    /// The HDBSCAN symbolizer.
    pub symbolizer: SymbolizerConfig,
    /// The residual's inputs. Default: the paper's.
    pub inputs: ResidualInputs,
    /// Hidden width of the residual network. Default 256.
    pub hidden: usize,
    /// The training loss. Default: mean squared error.
    pub loss: ResidualLoss,
    /// Most epochs. Default 100.
    pub epochs: usize,
    /// Minibatch size in steps. Default 256.
    pub batch_size: usize,
    /// The optimizer. Default: Adam, lr 1e-3.
    pub adam: Adam,
    /// Share of the episodes held out for early stopping. Default 0.1 (nothing with one episode).
    pub held_out: f64,
    /// Stop after this many epochs without a better held-out error. Default 10.
    pub patience: usize,
    /// The last layer starts uniform in ± this, its bias at 0. Default 1e-4.
    pub init_scale: f64,
    /// Seed of the learner, the residual's weights, the held-out split and the batch order.
    pub seed: u64,
    /// EM structure–policy co-training ([`crate::robot::em`]); `None` (the default): off, the
    /// features are symbolized as they are.
    pub em: Option<EmConfig>,
}

impl Default for EnapConfig {
    fn default() -> Self {
        Self {
            pmm: ExtendedConfig::default(),
            encoder: None,
            rnn: RnnEncoderConfig::default(),
            symbolizer: SymbolizerConfig::default(),
            inputs: ResidualInputs::Paper,
            hidden: 256,
            loss: ResidualLoss::Mse,
            epochs: 100,
            batch_size: 256,
            adam: Adam::default(),
            held_out: 0.1,
            patience: 10,
            init_scale: 1e-4,
            seed: 0,
            em: None,
        }
    }
}

impl EnapConfig {
    fn validate(&self) -> Result<(), EnapError> {
        let bad = |m: String| Err(EnapError::Config(m));
        if self.hidden == 0 || self.epochs == 0 || self.batch_size == 0 || self.patience == 0 {
            return bad("the hidden width, epochs, batch size and patience must each be at least 1".into());
        }
        if !(self.adam.lr > 0.0 && self.adam.lr.is_finite()) {
            return bad(format!("the learning rate must be a positive number, got {}", self.adam.lr));
        }
        if !(0.0..1.0).contains(&self.held_out) {
            return bad(format!("the held-out share must be in [0, 1), got {}", self.held_out));
        }
        if !(self.init_scale >= 0.0 && self.init_scale.is_finite()) {
            return bad(format!("the initial scale must be a non-negative number, got {}", self.init_scale));
        }
        if let Some(em) = &self.em {
            em.validate().map_err(EnapError::Config)?;
        }
        Ok(())
    }
}

/// Why training or loading an ENAP policy failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnapError {
    /// The dataset cannot be trained on: the file and the place.
    #[error("{0}")]
    Data(IoError),
    /// The structure could not be learned (symbolizer, extended L*, controller).
    #[error("{0}")]
    Learn(String),
    /// A policy file is not a valid ENAP policy: the file and the place.
    #[error("{0}")]
    PolicyFile(IoError),
    /// An option is out of range.
    #[error("{0}")]
    Config(String),
    /// The tensor library failed (a bug, not bad input).
    #[error("training failed: {0}")]
    Backend(String),
}

impl From<NnError> for EnapError {
    fn from(e: NnError) -> Self {
        EnapError::Backend(e.to_string())
    }
}

/// What [`train_enap`] produced.
#[derive(Debug)]
pub struct EnapTraining {
    /// The policy (the best epoch's residual weights).
    pub policy: EnapPolicy,
    /// PMM states.
    pub states: usize,
    /// Symbols the symbolizer found.
    pub symbols: usize,
    /// Epochs run.
    pub epochs_run: usize,
    /// The epoch kept (from 1).
    pub best_epoch: usize,
    /// Mean squared error of the scaled residual on the training steps in the kept epoch.
    pub train_loss: f64,
    /// The same on the held-out episodes (`None` when nothing was held out).
    pub held_out_loss: Option<f64>,
    /// The held-out error of a zero residual (the PMM alone) in the same units, for comparison.
    pub held_out_loss_pmm: Option<f64>,
    /// Trainable scalars of the residual.
    pub parameters: usize,
    /// The EM rounds, when [`EnapConfig::em`] was set.
    pub em: Option<EmReport>,
}

/// The residual's input width.
fn input_dim(inputs: ResidualInputs, states: usize, obs_dim: usize, pca_dims: usize, act_dim: usize) -> usize {
    match inputs {
        ResidualInputs::Paper => states + obs_dim + act_dim,
        ResidualInputs::Centroid => pca_dims + act_dim,
    }
}

/// Everything the residual needs to build its input at one step, apart from the weights.
#[derive(Clone, Debug, PartialEq)]
struct Head {
    inputs: ResidualInputs,
    states: usize,
    observation: Standardizer,
    action: Standardizer,
    scale: Vec<f64>,
    loss: ResidualLoss,
}

impl Head {
    /// Writes the residual input of one step into `out`.
    fn input(
        &self,
        sym: &Symbolizer,
        (q, symbol): (usize, SymbolIdx),
        features: &[f64],
        a_base: &[f64],
        out: &mut Vec<f32>,
    ) -> Result<(), PolicyError> {
        out.clear();
        match self.inputs {
            ResidualInputs::Paper => {
                out.extend((0..self.states).map(|i| if i == q { 1.0f32 } else { 0.0 }));
                let at = out.len();
                out.resize(at + features.len(), 0.0);
                self.observation.apply_into(features, &mut out[at..]);
            }
            ResidualInputs::Centroid => {
                let p = sym.project(features).map_err(PolicyError::new)?;
                let c = sym.centroid(symbol);
                out.extend(p.iter().enumerate().map(|(i, x)| (x - c.map_or(0.0, |c| c[i])) as f32));
            }
        }
        let at = out.len();
        out.resize(at + a_base.len(), 0.0);
        self.action.apply_into(a_base, &mut out[at..]);
        Ok(())
    }
}

/// Runs the whole ENAP pipeline on `data` (steps with `features` and `action`): symbolize,
/// learn the PMM, train the residual. With [`EnapConfig::em`] set, the structure and a feature
/// encoder are co-trained first ([`crate::robot::em`], the paper's Algorithm 2).
///
/// # Errors
/// [`EnapError::Data`] for a dataset without features or actions; [`EnapError::Learn`] when no
/// structure can be learned (e.g. HDBSCAN finds no cluster); [`EnapError::Config`] for options out
/// of range.
pub fn train_enap(data: &Dataset, config: &EnapConfig) -> Result<EnapTraining, EnapError> {
    config.validate()?;
    if let Some(em) = &config.em {
        return crate::robot::em::train_em(data, config, em);
    }
    check_data(data)?;
    let extracted = extract(data, config)?;
    fit_residual(data, config, extracted, None)
}

/// The features of a trainable dataset, or why it is not one.
pub(crate) fn check_data(data: &Dataset) -> Result<&crate::data::Columns<f64>, EnapError> {
    let no = |m: String| EnapError::Data(IoError::new(data.source(), Location::File, m));
    let features = data.features().ok_or_else(|| {
        no("the dataset has no `features`: the ENAP policy symbolizes observation features \
            (record with `enap sim record`, or add a `features` array to every step)"
            .into())
    })?;
    if data.action_dim() == 0 {
        return Err(no("the dataset has no actions (every `action` is empty): there is nothing to imitate".into()));
    }
    Ok(features)
}

/// The structure half of ENAP on `data`'s features: the symbolization and the learned PMM.
pub(crate) struct Extracted {
    /// The fitted symbolizer and every step's symbol.
    pub fit: crate::robot::Symbolization,
    /// The PMM learned from the symbolized steps.
    pub pmm: Pmm,
    /// The symbolized dataset the PMM was learned from (same rows as the input).
    pub symbolized: Dataset,
    /// The trained RNN history encoder the PMM was learned with (`rnn:train` / `rnn:FILE`).
    pub history_encoder: Option<RnnEncoderFile>,
}

/// Symbolizes `data`'s features with HDBSCAN and learns the PMM (the E-step of EM).
pub(crate) fn extract(data: &Dataset, config: &EnapConfig) -> Result<Extracted, EnapError> {
    let pipeline = PmmPipeline {
        seed: config.seed,
        symbolize: true,
        symbolizer: config.symbolizer.clone(),
        encoder: config.encoder.clone(),
        ..PmmPipeline::new(ExtendedConfig { seed: config.seed, ..config.pmm.clone() })
    };
    let mut prepared = pipeline.prepare(data.clone()).map_err(|e| EnapError::Learn(e.to_string()))?;
    let fit =
        prepared.symbolization.take().ok_or_else(|| EnapError::Learn("the features were not symbolized".into()))?;
    // A trained RNN encoder is trained (or read) here rather than inside the learner, so that
    // the policy file can keep it.
    let history_encoder = match &config.encoder {
        Some(EncoderSpec::Rnn(RnnSource::Train)) => {
            let rnn = RnnEncoderConfig { seed: config.seed, ..config.rnn.clone() };
            Some(train_rnn_encoder(&prepared.train, &rnn).map_err(|e| EnapError::Learn(e.to_string()))?.encoder)
        }
        Some(EncoderSpec::Rnn(RnnSource::File(path))) => {
            Some(RnnEncoderFile::load(path).map_err(|e| EnapError::Learn(e.to_string()))?)
        }
        _ => None,
    };
    let learned = match &history_encoder {
        Some(file) => {
            let name = prepared.config.encoder.to_string();
            learn_pmm_with(&prepared.train, &file.encoder(name), &prepared.config)
        }
        None => prepared.learn(),
    }
    .map_err(|e| EnapError::Learn(e.to_string()))?;
    Ok(Extracted { fit, pmm: learned.pmm, symbolized: prepared.train, history_encoder })
}

/// The PMM state (index) and the symbol a step was taken in.
pub(crate) type Visit = (usize, SymbolIdx);

/// Replays every demonstration through the PMM controller as it runs online: each step's
/// a_base (row-major, `act_dim` per step) and the (state, symbol) it was taken in.
pub(crate) fn replay_controller(
    data: &Dataset,
    features: &crate::data::Columns<f64>,
    ex: &Extracted,
) -> Result<(Vec<f64>, Vec<Visit>), EnapError> {
    let act_dim = data.action_dim();
    let mut base = PmmPolicy::new(ex.pmm.clone(), ex.fit.symbolizer.clone(), act_dim)
        .map_err(|e| EnapError::Learn(e.to_string()))?;
    let n = data.num_steps();
    let mut a_base = vec![0.0f64; n * act_dim];
    let mut replay: Vec<Visit> = Vec::with_capacity(n);
    for e in 0..data.num_episodes() {
        base.reset(0);
        for row in data.episode_range(e) {
            let obs = Observation { features: features.row(row).to_vec(), image: None };
            let a = base.act(&obs).map_err(|err| {
                EnapError::Data(IoError::new(
                    data.source(),
                    Location::Episode {
                        line: None,
                        episode: data.episode_ids()[e].clone(),
                        step: Some(row - data.episode_range(e).start),
                    },
                    format!("the PMM controller cannot act: {err}"),
                ))
            })?;
            a_base[row * act_dim..(row + 1) * act_dim].copy_from_slice(&a);
            replay.push((base.visits().last().map_or(0, |q| q.index()), base.last_symbol()));
        }
    }
    Ok((a_base, replay))
}

/// Which episodes are held out for early stopping (drawn with the seed).
pub(crate) fn held_out_episodes(data: &Dataset, config: &EnapConfig) -> Vec<bool> {
    let episodes = data.num_episodes();
    let mut held = vec![false; episodes];
    if config.held_out > 0.0 && episodes >= 2 {
        let count = ((config.held_out * episodes as f64).round() as usize).clamp(1, episodes - 1);
        let mut order: Vec<usize> = (0..episodes).collect();
        order.shuffle(&mut ChaCha8Rng::seed_from_u64(config.seed ^ HELD_OUT_SALT));
        order[..count].iter().for_each(|&e| held[e] = true);
    }
    held
}

/// Per action coordinate, the root mean square of (action − a_base) over `rows` (1 where it
/// is 0 or undefined): the residual's target unit.
pub(crate) fn residual_scale(rows: &[usize], actions: &[f64], a_base: &[f64], act_dim: usize) -> Vec<f64> {
    let mut scale = vec![0.0f64; act_dim];
    for &r in rows {
        for (k, s) in scale.iter_mut().enumerate() {
            let d = actions[r * act_dim + k] - a_base[r * act_dim + k];
            *s += d * d;
        }
    }
    for s in &mut scale {
        *s = (*s / rows.len().max(1) as f64).sqrt();
        if s.is_nan() || *s <= 1e-9 {
            *s = 1.0;
        }
    }
    scale
}

/// Trains the residual on `data` (whose features are what the symbolizer saw) for the
/// structure `ex`, and bundles the policy (with the feature encoder that made those features).
pub(crate) fn fit_residual(
    data: &Dataset,
    config: &EnapConfig,
    ex: Extracted,
    encoder: Option<(FeatureEncoder, Value)>,
) -> Result<EnapTraining, EnapError> {
    let features = check_data(data)?;
    let (obs_dim, act_dim) = (features.dim, data.action_dim());
    let (a_base, replay) = replay_controller(data, features, &ex)?;
    let Extracted { fit, pmm, history_encoder, .. } = ex;
    let symbols = fit.symbolizer.inputs().len();

    // Held-out episodes.
    let episodes = data.num_episodes();
    let held = held_out_episodes(data, config);
    let rows_of = |want: bool| -> Vec<usize> {
        (0..episodes).filter(|&e| held[e] == want).flat_map(|e| data.episode_range(e)).collect()
    };
    let (train_rows, held_rows) = (rows_of(false), rows_of(true));
    let gather = |rows: &[usize], src: &[f64], dim: usize| -> Vec<f64> {
        rows.iter().flat_map(|&r| src[r * dim..(r + 1) * dim].iter().copied()).collect()
    };
    let actions = &data.actions().data;
    let observation = Standardizer::fit(&gather(&train_rows, &features.data, obs_dim), obs_dim);
    let action = Standardizer::fit(&gather(&train_rows, actions, act_dim), act_dim);
    let scale = residual_scale(&train_rows, actions, &a_base, act_dim);
    let states = pmm.num_states();
    let head = Head { inputs: config.inputs, states, observation, action, scale, loss: config.loss };
    let in_dim = input_dim(config.inputs, states, obs_dim, fit.symbolizer.pca_dims(), act_dim);
    let build = |rows: &[usize]| -> Result<(Vec<f32>, Vec<f32>), EnapError> {
        let mut x = Vec::with_capacity(rows.len() * in_dim);
        let mut y = Vec::with_capacity(rows.len() * act_dim);
        let mut buf = Vec::new();
        for &r in rows {
            head.input(&fit.symbolizer, replay[r], features.row(r), &a_base[r * act_dim..(r + 1) * act_dim], &mut buf)
                .map_err(|e| EnapError::Learn(e.to_string()))?;
            x.extend_from_slice(&buf);
            for k in 0..act_dim {
                y.push(((actions[r * act_dim + k] - a_base[r * act_dim + k]) / head.scale[k]) as f32);
            }
        }
        Ok((x, y))
    };
    let (tx, ty) = build(&train_rows)?;
    let held_part = if held_rows.is_empty() { None } else { Some(build(&held_rows)?) };

    // The residual network.
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut params = ParamStore::new();
    let first = Dense::new(&mut params, "residual.0", in_dim, config.hidden, &mut rng)?;
    let last = Dense {
        weight: params.uniform("residual.1.weight", &[act_dim, config.hidden], config.init_scale, &mut rng)?,
        bias: params.push("residual.1.bias", Tensor::zeros(act_dim, candle_core::DType::F32, &Device::Cpu)?)?,
    };
    let net = Mlp { layers: vec![first, last] };
    // Gaussian NLL: a learned log-std per action coordinate, starting at 0 (σ = 1 in the
    // scaled units, the residual's root mean square).
    let log_std = match config.loss {
        ResidualLoss::GaussianNll => {
            Some(params.push("residual.log_std", Tensor::zeros(act_dim, candle_core::DType::F32, &Device::Cpu)?)?)
        }
        ResidualLoss::Mse => None,
    };
    let mut opt = config.adam.build(params.vars())?;
    let tensor = |v: &[f32], rows: usize, cols: usize| Tensor::from_slice(v, (rows, cols), &Device::Cpu);
    let nt = train_rows.len();
    let (x, y) = (tensor(&tx, nt, in_dim)?, tensor(&ty, nt, act_dim)?);
    let held_t = match &held_part {
        Some((hx, hy)) => Some((tensor(hx, held_rows.len(), in_dim)?, tensor(hy, held_rows.len(), act_dim)?)),
        None => None,
    };
    let mse = |pred: Tensor, target: &Tensor| -> Result<f64, NnError> {
        Ok(f64::from((pred - target)?.sqr()?.mean_all()?.to_scalar::<f32>()?))
    };
    let held_out_loss_pmm = match &held_t {
        Some((_, hy)) => Some(f64::from(hy.sqr()?.mean_all()?.to_scalar::<f32>()?)),
        None => None,
    };
    let mut history: Vec<(f64, Option<f64>)> = Vec::new();
    let mut best: Option<(f64, usize, Vec<Tensor>)> = None;
    for epoch in 1..=config.epochs {
        let mut total = 0.0;
        for batch in shuffled_batches(nt, config.batch_size, &mut rng) {
            let idx = Tensor::from_slice(&batch, batch.len(), &Device::Cpu)?;
            let pred = net.forward(&x.index_select(&idx, 0)?)?;
            let sq = (pred - y.index_select(&idx, 0)?)?.sqr()?;
            let mse = sq.mean_all()?;
            let loss = match &log_std {
                // ½ (y − μ)² / σ² + log σ, averaged (the constant ½ log 2π left out).
                Some(ls) => {
                    let inv_var = ls.affine(-2.0, 0.0)?.exp()?;
                    (sq.broadcast_mul(&inv_var)?.affine(0.5, 0.0)?.broadcast_add(ls))?.mean_all()?
                }
                None => mse.clone(),
            };
            opt.backward_step(&loss)?;
            total += f64::from(mse.to_scalar::<f32>()?) * batch.len() as f64;
        }
        let held_loss = match &held_t {
            Some((hx, hy)) => Some(mse(net.forward(hx)?.detach(), hy)?),
            None => None,
        };
        history.push((total / nt.max(1) as f64, held_loss));
        if let Some(loss) = held_loss {
            match &best {
                Some((b, _, _)) if loss >= *b => {}
                _ => best = Some((loss, epoch, params.snapshot()?)),
            }
            if epoch - best.as_ref().map_or(epoch, |b| b.1) >= config.patience {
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
    let (train_loss, held_out_loss) = history[best_epoch - 1];
    let mut training = json!({
        "data": data.source().display().to_string(),
        "episodes": episodes - held.iter().filter(|h| **h).count(),
        "held_out_episodes": held.iter().filter(|h| **h).count(),
        "steps": nt,
        "seed": config.seed,
        "symbols": symbols,
        "tau_sim": f64::from(config.pmm.tau_sim),
        "action_tol": config.pmm.action_tol,
        "epochs": config.epochs,
        "epochs_run": history.len(),
        "best_epoch": best_epoch,
        "batch_size": config.batch_size,
        "optimizer": {"name": "adam", "lr": config.adam.lr, "beta1": config.adam.beta1, "beta2": config.adam.beta2,
                      "eps": config.adam.eps, "weight_decay": config.adam.weight_decay},
        "held_out": config.held_out,
        "patience": config.patience,
        "init_scale": config.init_scale,
        "loss": match config.loss {
            ResidualLoss::Mse => "mse ((action - a_base) / scale)",
            ResidualLoss::GaussianNll => "gaussian-nll ((action - a_base) / scale, learned log-std; losses reported as mse)",
        },
        "train_loss": train_loss,
        "held_out_loss": held_out_loss,
        "held_out_loss_pmm": held_out_loss_pmm,
    });
    let parameters = params.count();
    let feature_encoder = encoder.map(|(enc, em)| {
        training["em"] = em;
        enc
    });
    let policy = EnapPolicy::from_parts(
        pmm,
        fit.symbolizer,
        (feature_encoder, history_encoder),
        head,
        training,
        params.to_safetensors()?,
        Path::new("<trained>"),
    )?;
    Ok(EnapTraining {
        policy,
        states,
        symbols,
        epochs_run: history.len(),
        best_epoch,
        train_loss,
        held_out_loss,
        held_out_loss_pmm,
        parameters,
        em: None,
    })
}

/// An ENAP policy: the PMM controller's a_base plus the residual network's correction.
///
/// A [`Policy`]: [`Policy::reset`] at the start of every episode puts the PMM back in its
/// initial state. [`EnapPolicy::base`] is the PMM controller alone (the "PMM only" ablation).
#[derive(Clone, Debug)]
pub struct EnapPolicy {
    base: PmmPolicy,
    encoder: Option<FeatureEncoder>,
    head: Head,
    history_encoder: Option<RnnEncoderFile>,
    layers: [DenseWeights; 2],
    training: Value,
    weights: Vec<u8>,
    input: Vec<f32>,
    hidden: Vec<f32>,
    out: Vec<f32>,
    phi: Observation,
    scratch: EncoderScratch,
}

impl EnapPolicy {
    fn from_parts(
        pmm: Pmm,
        symbolizer: Symbolizer,
        // The feature encoder (EM) and the history encoder (`rnn:…`), each optional.
        (encoder, history_encoder): (Option<FeatureEncoder>, Option<RnnEncoderFile>),
        head: Head,
        training: Value,
        weights: Vec<u8>,
        path: &Path,
    ) -> Result<Self, EnapError> {
        let err = |m: String| EnapError::PolicyFile(IoError::new(path, Location::JsonPath("$.weights.data".into()), m));
        let act_dim = head.action.dim();
        let obs_dim = symbolizer.feature_dim();
        let want_in = input_dim(head.inputs, head.states, obs_dim, symbolizer.pca_dims(), act_dim);
        let tensors = safetensors_to_tensors(&weights).map_err(|e| err(format!("not safetensors: {e}")))?;
        let l0 = DenseWeights::from_tensors(&tensors, "residual.0").map_err(err)?;
        let l1 = DenseWeights::from_tensors(&tensors, "residual.1").map_err(err)?;
        if head.loss == ResidualLoss::GaussianNll {
            match tensors.get("residual.log_std") {
                Some(t) if t.dims() == [act_dim] => {}
                Some(t) => return Err(err(format!("residual.log_std has shape {:?}, expected [{act_dim}]", t.dims()))),
                None => return Err(err("a gaussian-nll residual needs the tensor residual.log_std".into())),
            }
        }
        if l0.input != want_in || l1.input != l0.output || l1.output != act_dim {
            return Err(err(format!(
                "the residual layers are {}→{}→{}, the header needs {want_in}→hidden→{act_dim}",
                l0.input, l0.output, l1.output
            )));
        }
        let base = PmmPolicy::new(pmm, symbolizer, act_dim).map_err(|m| {
            EnapError::PolicyFile(IoError::new(path, Location::JsonPath("$.pmm".into()), m.to_string()))
        })?;
        let hidden = vec![0.0; l0.output];
        if let Some(enc) = &encoder {
            if enc.dim() != obs_dim {
                return Err(EnapError::PolicyFile(IoError::new(
                    path,
                    Location::JsonPath("$.feature_encoder".into()),
                    format!("the feature encoder takes {}-d observations, the symbolizer {obs_dim}-d", enc.dim()),
                )));
            }
        }
        Ok(Self {
            base,
            encoder,
            head,
            history_encoder,
            layers: [l0, l1],
            training,
            weights,
            input: Vec::with_capacity(want_in),
            hidden,
            out: vec![0.0; act_dim],
            phi: Observation { features: vec![0.0; obs_dim], image: None },
            scratch: EncoderScratch::default(),
        })
    }

    /// The PMM controller alone (a_base of each step).
    pub fn base(&self) -> &PmmPolicy {
        &self.base
    }

    /// The controller, mutably (for [`crate::robot::eval::evaluate_pmm`]-style tracking).
    pub fn base_mut(&mut self) -> &mut PmmPolicy {
        &mut self.base
    }

    /// The residual's inputs.
    pub fn inputs(&self) -> ResidualInputs {
        self.head.inputs
    }

    /// Width of the observations.
    pub fn observation_dim(&self) -> usize {
        self.head.observation.dim()
    }

    /// Width of the actions.
    pub fn action_dim(&self) -> usize {
        self.head.action.dim()
    }

    /// The trained history encoder the PMM was learned with (`rnn:train` or `rnn:FILE`), if any.
    /// The controller does not need it at run time (it tracks its state through the PMM); it is
    /// kept so that the policy file says how its structure was found.
    pub fn history_encoder(&self) -> Option<&RnnEncoderFile> {
        self.history_encoder.as_ref()
    }

    /// The trained feature encoder φ_θ (EM co-training), if the policy has one.
    pub fn feature_encoder(&self) -> Option<&FeatureEncoder> {
        self.encoder.as_ref()
    }

    /// `data` symbolized as the policy symbolizes online: its features through the feature
    /// encoder φ_θ when the policy has one (EM), then the symbolizer's nearest centroid. Use it
    /// (not `base().symbolizer()` alone, which would see raw features) to replay demonstrations
    /// through the PMM of a policy trained with EM.
    ///
    /// # Errors
    /// A dataset without features, or features of the wrong width or not finite.
    pub fn symbolize(&self, data: Dataset) -> Result<Dataset, crate::robot::SymbolizeError> {
        let data = match (&self.encoder, data.features()) {
            (Some(enc), Some(f)) => {
                if f.dim != enc.dim() {
                    return Err(crate::robot::SymbolizeError::BadFeatures(format!(
                        "the policy takes {}-d features, the dataset has {}",
                        enc.dim(),
                        f.dim
                    )));
                }
                let phi = enc.encode_rows(f);
                let mut d = data;
                d.features = Some(phi);
                d
            }
            _ => data,
        };
        self.base.symbolizer().symbolize(data)
    }

    /// Replaces the `training.em` object (EM knows its last round's loss only after training).
    pub(crate) fn set_em_json(&mut self, em: Value) {
        self.training["em"] = em;
    }

    /// The `training` object of the file.
    pub fn training(&self) -> &Value {
        &self.training
    }

    /// The policy file's text (deterministic: the same policy gives the same bytes).
    pub fn to_json_string(&self) -> String {
        let std = standardizer_json;
        let pmm = crate::io::json::to_json_value(&AnyModel::Pmm(self.base.pmm().clone()));
        let sym: Value =
            serde_json::from_str(&self.base.symbolizer().to_json_string()).expect("a symbolizer writes JSON");
        let mut v = json!({
            "format": POLICY_FORMAT,
            "version": if self.encoder.is_some() { POLICY_VERSION_ENCODER } else { POLICY_VERSION },
            "observation_dim": self.observation_dim(),
            "action_dim": self.action_dim(),
            "residual": {
                "inputs": self.head.inputs.name(),
                "hidden": self.layers[0].output,
                "input_dim": self.layers[0].input,
                "states": self.head.states,
                "observation": std(&self.head.observation),
                "action": std(&self.head.action),
                "scale": self.head.scale,
                "loss": self.head.loss.name(),
            },
            "training": self.training,
            "symbolizer": sym,
            "pmm": pmm,
            "weights": weights_json(&self.weights),
        });
        if let Some(enc) = &self.encoder {
            v["feature_encoder"] = enc.to_json();
        }
        if let Some(e) = &self.history_encoder {
            v["encoder"] = serde_json::from_str(&e.to_json_string()).expect("an encoder writes JSON");
        }
        serde_json::to_string_pretty(&v).expect("a policy serialises") + "\n"
    }

    /// Writes the policy file atomically (nothing is left behind on failure).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        let path = path.as_ref();
        crate::io::write_atomic(path, self.to_json_string())
            .map_err(|e| IoError::new(path, Location::File, format!("cannot write the policy: {e}")))
    }

    /// Reads a policy file.
    ///
    /// # Errors
    /// [`EnapError::PolicyFile`] naming the file and the JSON path: not JSON, another format or
    /// version, parts that do not fit together, non-finite numbers or weights.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, EnapError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| EnapError::PolicyFile(IoError::new(path, Location::File, format!("cannot read: {e}"))))?;
        Self::from_json_str(&text, path)
    }

    /// Parses a policy file's text; `path` names it in errors.
    pub fn from_json_str(text: &str, path: impl AsRef<Path>) -> Result<Self, EnapError> {
        let path: PathBuf = path.as_ref().to_path_buf();
        let at = |p: &str, m: String| EnapError::PolicyFile(IoError::new(&path, Location::JsonPath(p.into()), m));
        let v: Value = serde_json::from_str(text).map_err(|e| {
            EnapError::PolicyFile(IoError::new(
                &path,
                Location::Line { line: e.line(), column: e.column() },
                format!("not a policy file: invalid JSON ({e})"),
            ))
        })?;
        let field = |e: FieldError| at(&e.path, e.message);
        // Version 2 adds the feature encoder; version 1 files (no encoder) still load.
        let version = if v.get("version").and_then(Value::as_u64) == Some(POLICY_VERSION_ENCODER) {
            POLICY_VERSION_ENCODER
        } else {
            POLICY_VERSION
        };
        check_format(&v, POLICY_FORMAT, version, "an ENAP policy", "policy").map_err(|e| {
            if e.path == "$.version" {
                at(
                    "$.version",
                    format!(
                        "version {} is not supported (this enap reads versions {POLICY_VERSION} and \
                         {POLICY_VERSION_ENCODER})",
                        show(v.get("version"))
                    ),
                )
            } else {
                field(e)
            }
        })?;
        let obs_dim = read_count(&v, "$.observation_dim").map_err(field)?;
        let act_dim = read_count(&v, "$.action_dim").map_err(field)?;
        let r = v.get("residual").ok_or_else(|| at("$.residual", "missing".into()))?;
        let inputs: ResidualInputs = r
            .get("inputs")
            .and_then(Value::as_str)
            .ok_or_else(|| at("$.residual.inputs", "missing (paper or centroid)".into()))?
            .parse()
            .map_err(|m| at("$.residual.inputs", m))?;
        let states = read_count(&v, "$.residual.states").map_err(field)?;
        let observation = read_standardizer(&v, "$.residual.observation", obs_dim).map_err(field)?;
        let action = read_standardizer(&v, "$.residual.action", act_dim).map_err(field)?;
        let scale = read_numbers(&v, "$.residual.scale", act_dim, true).map_err(field)?;
        let sym_value = v.get("symbolizer").ok_or_else(|| at("$.symbolizer", "missing".into()))?;
        let symbolizer =
            Symbolizer::from_json_str(&sym_value.to_string()).map_err(|e| at("$.symbolizer", e.to_string()))?;
        if symbolizer.feature_dim() != obs_dim {
            return Err(at(
                "$.symbolizer",
                format!(
                    "the symbolizer takes {}-d features, the policy {obs_dim}-d observations",
                    symbolizer.feature_dim()
                ),
            ));
        }
        let pmm_value = v.get("pmm").ok_or_else(|| at("$.pmm", "missing".into()))?;
        let pmm = match crate::io::json::read_json(&pmm_value.to_string(), &path) {
            Ok(AnyModel::Pmm(p)) => p,
            Ok(other) => return Err(at("$.pmm", format!("expected a PMM, found a {}", other.kind()))),
            Err(e) => return Err(at("$.pmm", e.to_string())),
        };
        if pmm.num_states() != states {
            return Err(at("$.residual.states", format!("{states} states, the PMM has {}", pmm.num_states())));
        }
        let weights = read_weights(&v).map_err(field)?;
        let training = v.get("training").cloned().unwrap_or(Value::Null);
        // Optional: files trained with a window encoder (and files from before) have none.
        let history_encoder = match v.get("encoder") {
            None => None,
            Some(e) => {
                Some(RnnEncoderFile::from_json_str(&e.to_string(), &path).map_err(|e| at("$.encoder", e.to_string()))?)
            }
        };
        let loss = match r.get("loss") {
            // Files written before the option have no `loss`: they were trained with MSE.
            None => ResidualLoss::Mse,
            Some(l) => l
                .as_str()
                .ok_or_else(|| at("$.residual.loss", "expected mse or gaussian-nll".into()))?
                .parse()
                .map_err(|m| at("$.residual.loss", m))?,
        };
        let head = Head { inputs, states, observation, action, scale, loss };
        let encoder = match (version, v.get("feature_encoder")) {
            (POLICY_VERSION_ENCODER, Some(e)) => {
                Some(FeatureEncoder::from_json(e, "$.feature_encoder", obs_dim).map_err(field)?)
            }
            (POLICY_VERSION_ENCODER, None) => {
                return Err(at("$.feature_encoder", format!("missing (a version {version} policy has one)")))
            }
            (_, Some(_)) => {
                return Err(at(
                    "$.feature_encoder",
                    format!("a version {version} policy has no feature encoder (version {POLICY_VERSION_ENCODER} has)"),
                ))
            }
            (_, None) => None,
        };
        Self::from_parts(pmm, symbolizer, (encoder, history_encoder), head, training, weights, &path)
    }
}

impl Policy for EnapPolicy {
    fn name(&self) -> &str {
        "enap"
    }

    fn reset(&mut self, seed: u64) {
        self.base.reset(seed);
    }

    fn act(&mut self, observation: &Observation) -> Result<Vec<f64>, PolicyError> {
        if observation.features.len() != self.observation_dim() {
            return Err(PolicyError::new(format!(
                "the policy takes {}-d observations, got {}",
                self.observation_dim(),
                observation.features.len()
            )));
        }
        // With a feature encoder the symbolizer and the residual see φ_θ(o), not o.
        let observation = match &self.encoder {
            Some(enc) => {
                if let Some(i) = observation.features.iter().position(|x| !x.is_finite()) {
                    return Err(PolicyError::new(format!("feature {i} is not finite")));
                }
                enc.encode_into(&observation.features, &mut self.phi.features, &mut self.scratch);
                &self.phi
            }
            None => observation,
        };
        let mut a = self.base.act(observation)?;
        let at = (self.base.visits().last().map_or(0, |q| q.index()), self.base.last_symbol());
        self.head.input(self.base.symbolizer(), at, &observation.features, &a, &mut self.input)?;
        let [l0, l1] = &self.layers;
        l0.apply(&self.input, &mut self.hidden);
        self.hidden.iter_mut().for_each(|h| *h = h.max(0.0));
        l1.apply(&self.hidden, &mut self.out);
        for ((a, o), s) in a.iter_mut().zip(&self.out).zip(&self.head.scale) {
            *a += f64::from(*o) * s;
        }
        Ok(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::eval::record;
    use crate::robot::sim::Task;
    use base64::Engine as _;

    fn tiny(inputs: ResidualInputs, seed: u64) -> EnapConfig {
        EnapConfig { inputs, hidden: 16, epochs: 3, seed, ..EnapConfig::default() }
    }

    #[test]
    fn training_is_deterministic_and_the_file_round_trips() {
        let (data, _) = record(Task::PegInsert, 12, 4, |_| {}).unwrap();
        for inputs in [ResidualInputs::Paper, ResidualInputs::Centroid] {
            let a = train_enap(&data, &tiny(inputs, 1)).unwrap();
            let b = train_enap(&data, &tiny(inputs, 1)).unwrap();
            let text = a.policy.to_json_string();
            assert_eq!(text, b.policy.to_json_string());
            assert_ne!(text, train_enap(&data, &tiny(inputs, 2)).unwrap().policy.to_json_string());
            let mut loaded = EnapPolicy::from_json_str(&text, "p.enap").unwrap();
            assert_eq!(loaded.to_json_string(), text);
            assert_eq!((loaded.inputs(), loaded.observation_dim(), loaded.action_dim()), (inputs, 9, 4));
            // The loaded policy acts exactly as the trained one, step for step.
            let mut trained = a.policy.clone();
            let eps = data.to_episodes();
            trained.reset(0);
            loaded.reset(0);
            for s in &eps[0].steps {
                let obs = Observation { features: s.features.clone().unwrap(), image: None };
                assert_eq!(trained.act(&obs).unwrap(), loaded.act(&obs).unwrap());
            }
            // The residual starts near zero, so training lowers the held-out error below the PMM's.
            assert!(a.held_out_loss.unwrap() < a.held_out_loss_pmm.unwrap(), "{:?}", a.held_out_loss);
        }
    }

    #[test]
    fn gaussian_nll_and_a_trained_encoder_are_kept_in_the_file_and_old_files_still_load() {
        let (data, _) = record(Task::PegInsert, 12, 4, |_| {}).unwrap();
        let mut c = tiny(ResidualInputs::Paper, 1);
        c.loss = ResidualLoss::GaussianNll;
        c.encoder = Some(EncoderSpec::Rnn(RnnSource::Train));
        c.rnn = RnnEncoderConfig { hidden: 6, symbol_dim: 3, epochs: 2, ..RnnEncoderConfig::default() };
        let a = train_enap(&data, &c).unwrap();
        let text = a.policy.to_json_string();
        assert_eq!(text, train_enap(&data, &c).unwrap().policy.to_json_string(), "deterministic");
        // The learned log-std adds one scalar per action coordinate.
        assert_eq!(a.parameters, (a.states + 9 + 4) * 16 + 16 + 16 * 4 + 4 + 4);
        assert!(a.held_out_loss.unwrap() < a.held_out_loss_pmm.unwrap(), "{:?}", a.held_out_loss);
        let v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["residual"]["loss"], "gaussian-nll");
        assert_eq!(v["encoder"]["format"], "enap.encoder.rnn");
        assert_eq!(v["encoder"]["hidden"], 6);
        let loaded = EnapPolicy::from_json_str(&text, "p.enap").unwrap();
        assert_eq!(loaded.history_encoder().map(|e| e.hidden()), Some(6));
        assert_eq!(loaded.to_json_string(), text);
        // The encoder in the file is the one the PMM was learned with: learning again with it
        // as `rnn:FILE` gives the same PMM.
        let dir = std::env::temp_dir().join(format!("enap-encoder-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let enc = dir.join("enc.json");
        loaded.history_encoder().unwrap().save(&enc).unwrap();
        let mut f = c.clone();
        f.encoder = Some(EncoderSpec::Rnn(RnnSource::File(enc)));
        let b = train_enap(&data, &f);
        std::fs::remove_dir_all(&dir).unwrap();
        let b = b.unwrap();
        assert_eq!(b.policy.base().pmm(), a.policy.base().pmm());
        assert_eq!(
            b.policy.history_encoder().unwrap().to_json_string(),
            a.policy.history_encoder().unwrap().to_json_string()
        );
        // A file without `encoder` and `residual.loss` (as written before both) is an MSE policy.
        let old = tiny(ResidualInputs::Paper, 1);
        let mut w: Value = serde_json::from_str(&train_enap(&data, &old).unwrap().policy.to_json_string()).unwrap();
        assert!(w.get("encoder").is_none());
        w["residual"].as_object_mut().unwrap().remove("loss");
        let p = EnapPolicy::from_json_str(&w.to_string(), "old.enap").unwrap();
        assert!(p.history_encoder().is_none());
        assert!(p.to_json_string().contains("\"loss\": \"mse\""));
        // A gaussian-nll header without its log-std tensor is refused.
        let mut m: Value = serde_json::from_str(&p.to_json_string()).unwrap();
        m["residual"]["loss"] = json!("gaussian-nll");
        assert_eq!(
            EnapPolicy::from_json_str(&m.to_string(), "p.enap").unwrap_err().to_string(),
            "p.enap: at $.weights.data: a gaussian-nll residual needs the tensor residual.log_std"
        );
    }

    #[test]
    fn datasets_and_files_that_cannot_work_are_refused_with_the_place() {
        use crate::io::dataset::{Episode, Step};
        let symbols = vec![Episode {
            id: "e".into(),
            steps: vec![Step { input: Some("c0".into()), action: vec![1.0], ..Step::default() }],
        }];
        let data = Dataset::from_episodes(symbols, "symbols.jsonl").unwrap();
        let err = train_enap(&data, &EnapConfig::default()).unwrap_err().to_string();
        assert!(err.starts_with("symbols.jsonl: the dataset has no `features`"), "{err}");
        let bad = EnapConfig { hidden: 0, ..EnapConfig::default() };
        assert!(train_enap(&data, &bad).unwrap_err().to_string().contains("must each be at least 1"));

        let (data, _) = record(Task::PegInsert, 8, 4, |_| {}).unwrap();
        let text = train_enap(&data, &tiny(ResidualInputs::Paper, 0)).unwrap().policy.to_json_string();
        let mut v: Value = serde_json::from_str(&text).unwrap();
        let weights = base64::engine::general_purpose::STANDARD.decode(v["weights"]["data"].as_str().unwrap()).unwrap();
        let mut nan = weights.clone();
        let n = nan.len();
        nan[n - 4..].copy_from_slice(&f32::NAN.to_le_bytes());
        v["weights"]["data"] = json!(base64::engine::general_purpose::STANDARD.encode(&nan));
        let err = EnapPolicy::from_json_str(&v.to_string(), "p.enap").unwrap_err().to_string();
        assert_eq!(
            err,
            "p.enap: at $.weights.data: a weight is not a finite number (value 63 of a tensor of shape [4, 16])"
        );
        let cases = [
            (
                "/format",
                json!("enap.policy.bc"),
                "p.enap: at $.format: this is a `enap.policy.bc` file, not an ENAP policy (`enap.policy.enap`)",
            ),
            (
                "/version",
                json!(3),
                "p.enap: at $.version: version 3 is not supported (this enap reads versions 1 and 2)",
            ),
            ("/version", json!(2), "p.enap: at $.feature_encoder: missing (a version 2 policy has one)"),
            (
                "/residual/inputs",
                json!("both"),
                "p.enap: at $.residual.inputs: unknown residual inputs `both`: expected paper or centroid",
            ),
            (
                "/residual/scale",
                json!([1.0, 1.0, 0.0, 1.0]),
                "p.enap: at $.residual.scale[2]: expected a finite positive number, got 0.0",
            ),
            ("/observation_dim", json!(10), "p.enap: at $.residual.observation.mean: 9 values, expected 10"),
        ];
        for (pointer, value, want) in cases {
            let mut w: Value = serde_json::from_str(&text).unwrap();
            *w.pointer_mut(pointer).unwrap() = value;
            assert_eq!(EnapPolicy::from_json_str(&w.to_string(), "p.enap").unwrap_err().to_string(), want);
        }
    }
}
