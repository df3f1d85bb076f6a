//! History encoders: a history (c_0, a_0, …, c_t, a_t) of one episode → an embedding h_t.
//!
//! The extended L* compares histories only through the cosine of their embeddings, so the
//! encoder decides what "the same task phase" means. Pick one with [`EncoderSpec`]:
//!
//! - `exact`: two histories are similar iff they are identical (same symbols, bit-identical
//!   actions): cosine 1 or 0. Classical L* on the prefix tree; every distinct history is a state.
//! - `window:K`: histories whose last K symbols agree are compared by their last K actions
//!   (cosine of `[1, a_{t-K+1}, …, a_t]`); histories with different last K symbols are orthogonal.
//!   "The state is the recent past."
//! - `random-rnn`: a seeded, *untrained* one-layer tanh RNN (hidden 64, input = action ++ a
//!   16-d symbol embedding), the setting of the paper's FrozenLake appendix.
//! - `embeddings`: the `embedding` column of the dataset (from the user's own network).
//! - `rnn:FILE`, `rnn:train`: the paper's *trained* tanh RNN (Eq. 1), read from a file written by
//!   `enap train encoder` or trained on the dataset being learned. Training needs candle (the
//!   `neural` feature, `enap::robot::history_rnn`); this module only runs the trained weights
//!   ([`ElmanEncoder`]), so the learner itself stays free of the tensor library.
//!
//! A new encoder implements [`HistoryEncoder`]: it batch-encodes every episode of a dataset into
//! one [`HistoryEmbeddings`] table.
//!
//! **Row convention.** Row `r` of the table is the history *through* global step `r` (including
//! its symbol and action), i.e. the state after step `r`. The empty history is not a row: the
//! learner gives it the initial state.
//!
//! **Groups.** An embedding is stored as a *group id* plus a unit dense vector; rows of different
//! groups have cosine 0 (as if the vector were one-hot(group) ⊗ dense). This keeps `exact` and
//! `window:K` exact without huge vectors, and lets the learner compare a row only with
//! representatives of its own group. Dense encoders use one group.

use std::collections::HashMap;
use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use super::ExtendedError;
use crate::data::{Dataset, IoError, Location};

/// Per-row history embeddings: a group id and a unit-norm dense vector per row.
#[derive(Clone, Debug, PartialEq)]
pub struct HistoryEmbeddings {
    groups: Vec<u32>,
    dim: usize,
    data: Vec<f32>,
}

impl HistoryEmbeddings {
    /// Dense embeddings (one group), `data.len() == rows * dim`; rows are normalised here.
    /// All-zero rows form their own class (cosine 1 with each other, 0 with the rest).
    pub fn dense(dim: usize, data: Vec<f32>) -> Self {
        let rows = data.len().checked_div(dim).unwrap_or(0);
        Self::grouped(vec![0; rows], dim, data)
    }

    /// Grouped embeddings: rows of different groups are orthogonal. Rows are normalised here;
    /// an all-zero row moves to a group of its own kind (zero rows of one group are alike).
    pub fn grouped(mut groups: Vec<u32>, dim: usize, mut data: Vec<f32>) -> Self {
        let (dim, data) = if dim == 0 {
            (1, vec![1.0; groups.len()])
        } else {
            assert_eq!(data.len(), groups.len() * dim, "embedding table size");
            let zero: Vec<bool> = data
                .par_chunks_mut(dim)
                .map(|row| {
                    let n = dot_product(row, row).sqrt();
                    if n > 0.0 && n.is_finite() {
                        let inv = 1.0 / n;
                        row.iter_mut().for_each(|x| *x *= inv);
                        false
                    } else {
                        row.iter_mut().for_each(|x| *x = 0.0);
                        row[0] = 1.0;
                        true
                    }
                })
                .collect();
            if zero.iter().any(|&z| z) {
                let shift = groups.iter().copied().max().unwrap_or(0) + 1;
                for (g, z) in groups.iter_mut().zip(zero) {
                    if z {
                        *g += shift;
                    }
                }
            }
            (dim, data)
        };
        Self { groups, dim, data }
    }

    /// Number of rows (steps).
    pub fn len(&self) -> usize {
        self.groups.len()
    }
    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.groups.is_empty()
    }
    /// Dense dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Group of row `r`.
    #[inline]
    pub fn group(&self, r: usize) -> u32 {
        self.groups[r]
    }
    /// All groups.
    pub fn groups(&self) -> &[u32] {
        &self.groups
    }
    /// Unit dense vector of row `r`.
    #[inline]
    pub fn vector(&self, r: usize) -> &[f32] {
        &self.data[r * self.dim..(r + 1) * self.dim]
    }
    /// Cosine similarity of rows `a` and `b`.
    pub fn cosine(&self, a: usize, b: usize) -> f32 {
        if self.groups[a] != self.groups[b] {
            0.0
        } else {
            dot_product(self.vector(a), self.vector(b))
        }
    }
    /// Splits into (groups, dim, data).
    pub fn into_parts(self) -> (Vec<u32>, usize, Vec<f32>) {
        (self.groups, self.dim, self.data)
    }
}

/// Dot product with eight independent accumulators (vectorises; fixed order, so deterministic).
#[inline]
pub fn dot_product(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        let x: &[f32; 8] = x.try_into().expect("chunks of 8");
        let y: &[f32; 8] = y.try_into().expect("chunks of 8");
        for i in 0..8 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (acc[0] + acc[4]) + (acc[1] + acc[5]) + (acc[2] + acc[6]) + (acc[3] + acc[7]) + tail
}

/// Maps every history of a dataset to an embedding (see the module docs for the row convention).
pub trait HistoryEncoder: Send + Sync {
    /// Short name (`exact`, `window:2`, …), as on the command line.
    fn name(&self) -> String;
    /// Encodes every step of every episode.
    fn encode(&self, data: &Dataset) -> Result<HistoryEmbeddings, ExtendedError>;
}

fn symbols_of(data: &Dataset) -> Result<&[crate::automata::SymbolIdx], ExtendedError> {
    data.symbols().ok_or_else(|| ExtendedError::NoSymbols { file: data.source().display().to_string() })
}

/// Identical histories coincide, distinct ones are orthogonal (one group per distinct history).
#[derive(Clone, Copy, Debug, Default)]
pub struct ExactEncoder;

impl HistoryEncoder for ExactEncoder {
    fn name(&self) -> String {
        "exact".into()
    }
    fn encode(&self, data: &Dataset) -> Result<HistoryEmbeddings, ExtendedError> {
        let symbols = symbols_of(data)?;
        // A prefix tree: (parent history id, symbol, action bits) -> history id, ids in row order.
        let mut ids: HashMap<Vec<u64>, u32> = HashMap::new();
        let mut groups = Vec::with_capacity(data.num_steps());
        let mut key = Vec::new();
        for ep in data.episodes() {
            let mut parent = u32::MAX;
            for r in ep.rows() {
                key.clear();
                key.push(parent as u64);
                key.push(symbols[r].0 as u64);
                key.extend(data.action(r).iter().map(|x| x.to_bits()));
                let next = ids.len() as u32;
                let id = *ids.entry(key.clone()).or_insert(next);
                groups.push(id);
                parent = id;
            }
        }
        Ok(HistoryEmbeddings::grouped(groups, 0, Vec::new()))
    }
}

/// The last `k` symbols pick the group; the last `k` actions (with a constant 1) the vector.
#[derive(Clone, Copy, Debug)]
pub struct WindowEncoder {
    /// Window length (≥ 1).
    pub k: usize,
}

impl HistoryEncoder for WindowEncoder {
    fn name(&self) -> String {
        format!("window:{}", self.k)
    }
    fn encode(&self, data: &Dataset) -> Result<HistoryEmbeddings, ExtendedError> {
        let symbols = symbols_of(data)?;
        // Slots before an episode's start stay zero, so a window longer than the longest
        // episode encodes exactly what that episode's length does (cosines are unchanged).
        let longest = data.episodes().map(|ep| ep.rows().len()).max().unwrap_or(1);
        let k = self.k.clamp(1, longest.max(1));
        let d = data.action_dim();
        let dim = k
            .checked_mul(d)
            .and_then(|x| x.checked_add(1))
            .filter(|&dim| dim.checked_mul(data.num_steps()).is_some_and(|c| c <= MAX_WINDOW_FLOATS))
            .ok_or_else(|| {
                ExtendedError::BadConfig(format!(
                    "encoder window:{}: {} steps × {k} actions of {d} dimensions is more than {MAX_WINDOW_FLOATS} \
                     numbers; use a shorter window",
                    self.k,
                    data.num_steps()
                ))
            })?;
        let mut ids: HashMap<Vec<u32>, u32> = HashMap::new();
        let mut groups = Vec::with_capacity(data.num_steps());
        let mut vecs = vec![0.0f32; data.num_steps() * dim];
        for ep in data.episodes() {
            let rows = ep.rows();
            for r in rows.clone() {
                let from = r.saturating_sub(k - 1).max(rows.start);
                let key: Vec<u32> = symbols[from..=r].iter().map(|s| s.0).collect();
                let next = ids.len() as u32;
                groups.push(*ids.entry(key).or_insert(next));
                let v = &mut vecs[r * dim..(r + 1) * dim];
                v[0] = 1.0;
                // Oldest action first; slots before the episode start stay zero.
                for slot in 0..k {
                    let back = k - 1 - slot;
                    if r >= rows.start + back {
                        let a = data.action(r - back);
                        for (j, x) in a.iter().enumerate() {
                            v[1 + slot * d + j] = *x as f32;
                        }
                    }
                }
            }
        }
        Ok(HistoryEmbeddings::grouped(groups, dim, vecs))
    }
}

/// The most numbers (steps × (1 + window × action dimension)) the window encoder builds.
pub const MAX_WINDOW_FLOATS: usize = 1 << 28;

/// Shape and seed of the untrained RNN encoder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RandomRnnConfig {
    /// Hidden size (64 in the paper).
    pub hidden: usize,
    /// Size of the learned-in-principle symbol embedding (16 in the authors' code).
    pub symbol_dim: usize,
    /// Seed of the weights.
    pub seed: u64,
}

impl Default for RandomRnnConfig {
    fn default() -> Self {
        Self { hidden: 64, symbol_dim: 16, seed: 0 }
    }
}

/// A seeded, untrained one-layer tanh RNN: h_t = tanh(W_x [a_t ; E c_t] + W_h h_{t-1} + b),
/// h_{-1} = 0. Weights and biases are uniform in ±1/√hidden and the symbol embedding `E` is
/// standard normal (PyTorch's default initialisation of `nn.RNN` and `nn.Embedding`).
#[derive(Clone, Debug)]
pub struct RandomRnnEncoder {
    config: RandomRnnConfig,
}

impl RandomRnnEncoder {
    /// An encoder with the given shape and seed.
    pub fn new(config: RandomRnnConfig) -> Self {
        Self { config }
    }
}

impl HistoryEncoder for RandomRnnEncoder {
    fn name(&self) -> String {
        "random-rnn".into()
    }
    fn encode(&self, data: &Dataset) -> Result<HistoryEmbeddings, ExtendedError> {
        // Refuse a dataset without symbols before drawing any weights.
        symbols_of(data)?;
        let RandomRnnConfig { hidden: h, symbol_dim: e, seed } = self.config;
        let d = data.action_dim();
        let x_dim = d + e;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let bound = 1.0 / (h as f32).sqrt();
        let mut uniform = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-bound..=bound)).collect() };
        let w_x = uniform(h * x_dim);
        let w_h = uniform(h * h);
        let b: Vec<f32> = uniform(h).into_iter().zip(uniform(h)).map(|(a, c)| a + c).collect();
        let k = data.inputs().len();
        let embedding: Vec<f32> = (0..k * e).map(|_| StandardNormal.sample(&mut rng)).collect();
        let net = ElmanEncoder {
            name: self.name(),
            source: String::new(),
            symbols: data.inputs().symbols().to_vec(),
            symbol_dim: e,
            embedding,
            action_mean: vec![0.0; d],
            action_std: vec![1.0; d],
            hidden: h,
            weight_ih: w_x,
            weight_hh: w_h,
            bias: b,
        };
        net.encode(data)
    }
}

/// An Elman tanh RNN in plain Rust: h_t = tanh(W_ih x_t + W_hh h_{t-1} + b), h_{-1} = 0, with
/// x_t = [(a_t − mean) / std ; E(c_t)]. The embedding of history t is h_t.
///
/// This is the forward pass of both the untrained `random-rnn` and the trained `rnn:…`
/// encoders (whose weights come from `enap::robot::history_rnn`). Symbols are matched by
/// name, so a dataset may list its symbols in another order than the one trained on.
#[derive(Clone, Debug, PartialEq)]
pub struct ElmanEncoder {
    /// Name on the command line (`random-rnn`, `rnn:enc.json`).
    pub name: String,
    /// The weights file, for messages (empty when there is none).
    pub source: String,
    /// The symbols the embedding has rows for, in row order.
    pub symbols: Vec<String>,
    /// Width of a symbol's embedding.
    pub symbol_dim: usize,
    /// `symbols.len() × symbol_dim`, row-major.
    pub embedding: Vec<f32>,
    /// Mean of each action dimension (subtracted before the RNN).
    pub action_mean: Vec<f64>,
    /// Spread of each action dimension (divided by).
    pub action_std: Vec<f64>,
    /// Hidden size H.
    pub hidden: usize,
    /// `H × (action_dim + symbol_dim)`, row-major (PyTorch's `weight_ih_l0`).
    pub weight_ih: Vec<f32>,
    /// `H × H` (PyTorch's `weight_hh_l0`).
    pub weight_hh: Vec<f32>,
    /// `H`: `bias_ih_l0 + bias_hh_l0`.
    pub bias: Vec<f32>,
}

impl ElmanEncoder {
    /// Width of the actions the RNN reads.
    pub fn action_dim(&self) -> usize {
        self.action_mean.len()
    }

    fn refuse(&self, path: &str, message: String) -> ExtendedError {
        ExtendedError::Encoder(IoError::new(&self.source, Location::JsonPath(path.into()), message).to_string())
    }

    /// The embedding row of every dataset symbol, or which symbol the RNN does not know.
    fn symbol_rows(&self, data: &Dataset, symbols: &[crate::automata::SymbolIdx]) -> Result<Vec<usize>, ExtendedError> {
        let known: HashMap<&str, usize> = self.symbols.iter().enumerate().map(|(i, s)| (s.as_str(), i)).collect();
        let mut rows = vec![usize::MAX; data.inputs().len()];
        for (i, name) in data.inputs().iter() {
            if let Some(&r) = known.get(name.as_str()) {
                rows[i.index()] = r;
            }
        }
        if let Some(r) = symbols.iter().position(|s| rows[s.index()] == usize::MAX) {
            let (e, t) = data.locate(r);
            return Err(self.refuse(
                "$.symbols",
                format!(
                    "{}: episode {}, step {t}: symbol `{}` is not one of the {} symbols the encoder was trained on",
                    data.source().display(),
                    data.episode_ids()[e],
                    data.inputs().symbol(symbols[r]),
                    self.symbols.len()
                ),
            ));
        }
        Ok(rows)
    }
}

impl HistoryEncoder for ElmanEncoder {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn encode(&self, data: &Dataset) -> Result<HistoryEmbeddings, ExtendedError> {
        let symbols = symbols_of(data)?;
        let (h, e, d) = (self.hidden, self.symbol_dim, self.action_dim());
        if data.action_dim() != d {
            return Err(self.refuse(
                "$.action_dim",
                format!(
                    "the encoder reads {d}-d actions, {} has {}-d actions",
                    data.source().display(),
                    data.action_dim()
                ),
            ));
        }
        let rows = self.symbol_rows(data, symbols)?;
        let x_dim = d + e;
        let (w_x, w_h, b, emb) = (&self.weight_ih, &self.weight_hh, &self.bias, &self.embedding);
        let mut out = vec![0.0f32; data.num_steps() * h];
        let mut slices = Vec::with_capacity(data.num_episodes());
        let mut rest: &mut [f32] = &mut out;
        for ep in data.episodes() {
            let (head, tail) = rest.split_at_mut(ep.len() * h);
            slices.push((ep.rows(), head));
            rest = tail;
        }
        slices.into_par_iter().for_each(|(range, dst)| {
            let mut prev = vec![0.0f32; h];
            let mut x = vec![0.0f32; x_dim];
            for (i, r) in range.enumerate() {
                for (((xi, a), m), s) in x.iter_mut().zip(data.action(r)).zip(&self.action_mean).zip(&self.action_std) {
                    *xi = ((a - m) / s) as f32;
                }
                let s = rows[symbols[r].index()];
                x[d..].copy_from_slice(&emb[s * e..(s + 1) * e]);
                let cur = &mut dst[i * h..(i + 1) * h];
                for j in 0..h {
                    let z = b[j]
                        + dot_product(&w_x[j * x_dim..(j + 1) * x_dim], &x)
                        + dot_product(&w_h[j * h..(j + 1) * h], &prev);
                    cur[j] = z.tanh();
                }
                prev.copy_from_slice(cur);
            }
        });
        Ok(HistoryEmbeddings::dense(h, out))
    }
}

/// Takes the dataset's `embedding` column.
#[derive(Clone, Copy, Debug, Default)]
pub struct DatasetEmbeddings;

impl HistoryEncoder for DatasetEmbeddings {
    fn name(&self) -> String {
        "embeddings".into()
    }
    fn encode(&self, data: &Dataset) -> Result<HistoryEmbeddings, ExtendedError> {
        let cols = data
            .embeddings()
            .ok_or_else(|| ExtendedError::NoEmbeddings { file: data.source().display().to_string() })?;
        Ok(HistoryEmbeddings::dense(cols.dim, cols.data.clone()))
    }
}

/// Where the trained RNN of `rnn:…` comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RnnSource {
    /// `rnn:FILE`: an encoder file written by `enap train encoder`.
    File(PathBuf),
    /// `rnn:train`: trained on the dataset being learned (default settings, the learner's seed).
    Train,
}

/// Which encoder to use, as written on the command line: `exact`, `window:K`, `random-rnn`,
/// `embeddings`, `rnn:FILE`, `rnn:train`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EncoderSpec {
    /// [`ExactEncoder`].
    Exact,
    /// [`WindowEncoder`] with this K.
    Window(usize),
    /// [`RandomRnnEncoder`] (seeded by the learner's seed).
    RandomRnn,
    /// [`DatasetEmbeddings`].
    Embeddings,
    /// The trained RNN of Eq. 1 (needs the `neural` feature; `enap::robot::history_rnn`).
    Rnn(RnnSource),
}

impl EncoderSpec {
    /// The encoder, with `seed` for the random RNN and for training `rnn:train`. A file of
    /// `rnn:FILE` is read, and `rnn:train` trains, when the encoder first encodes a dataset.
    pub fn build(&self, seed: u64) -> Box<dyn HistoryEncoder> {
        match self {
            EncoderSpec::Exact => Box::new(ExactEncoder),
            EncoderSpec::Window(k) => Box::new(WindowEncoder { k: *k }),
            EncoderSpec::RandomRnn => Box::new(RandomRnnEncoder::new(RandomRnnConfig { seed, ..Default::default() })),
            EncoderSpec::Embeddings => Box::new(DatasetEmbeddings),
            #[cfg(feature = "neural")]
            EncoderSpec::Rnn(source) => crate::robot::history_rnn::build_encoder(source, seed),
            #[cfg(not(feature = "neural"))]
            EncoderSpec::Rnn(_) => Box::new(NeedsNeural(self.to_string())),
        }
    }
}

/// `rnn:…` in a build without the tensor library: refuses to encode.
#[cfg(not(feature = "neural"))]
struct NeedsNeural(String);

#[cfg(not(feature = "neural"))]
impl HistoryEncoder for NeedsNeural {
    fn name(&self) -> String {
        self.0.clone()
    }
    fn encode(&self, _: &Dataset) -> Result<HistoryEmbeddings, ExtendedError> {
        Err(ExtendedError::BadConfig(format!(
            "encoder {}: this build of enap has no trained RNN encoder (cargo feature `neural`)",
            self.0
        )))
    }
}

impl fmt::Display for EncoderSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EncoderSpec::Exact => f.write_str("exact"),
            EncoderSpec::Window(k) => write!(f, "window:{k}"),
            EncoderSpec::RandomRnn => f.write_str("random-rnn"),
            EncoderSpec::Embeddings => f.write_str("embeddings"),
            EncoderSpec::Rnn(RnnSource::Train) => f.write_str("rnn:train"),
            EncoderSpec::Rnn(RnnSource::File(p)) => write!(f, "rnn:{}", p.display()),
        }
    }
}

impl FromStr for EncoderSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "exact" => Ok(EncoderSpec::Exact),
            "random-rnn" => Ok(EncoderSpec::RandomRnn),
            "embeddings" => Ok(EncoderSpec::Embeddings),
            "rnn:train" => Ok(EncoderSpec::Rnn(RnnSource::Train)),
            _ => match (s.strip_prefix("window:").map(str::parse::<usize>), s.strip_prefix("rnn:")) {
                (Some(Ok(k)), _) if k >= 1 => Ok(EncoderSpec::Window(k)),
                (_, Some(file)) if !file.is_empty() => Ok(EncoderSpec::Rnn(RnnSource::File(file.into()))),
                _ => Err(format!(
                    "unknown encoder `{s}`: expected exact, window:K (K ≥ 1), random-rnn, embeddings, rnn:FILE or rnn:train"
                )),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{Episode, Step};

    fn ep(id: &str, steps: &[(&str, f64)]) -> Episode {
        Episode {
            id: id.into(),
            steps: steps
                .iter()
                .map(|&(s, a)| Step { input: Some(s.into()), action: vec![a, 1.0 - a], ..Default::default() })
                .collect(),
        }
    }

    fn data() -> Dataset {
        Dataset::from_episodes(
            vec![ep("a", &[("x", 0.0), ("y", 1.0), ("z", 0.0)]), ep("b", &[("x", 0.0), ("w", 1.0), ("z", 0.0)])],
            "mem",
        )
        .unwrap()
    }

    #[test]
    fn exact_cosine_is_one_iff_same_history() {
        let h = ExactEncoder.encode(&data()).unwrap();
        assert_eq!(h.cosine(0, 3), 1.0); // both "x/0"
        assert_eq!(h.cosine(1, 4), 0.0); // x y vs x w
        assert_eq!(h.cosine(2, 5), 0.0); // same last step, different past
        assert_eq!(h.cosine(2, 2), 1.0);
    }

    #[test]
    fn window_one_makes_shared_recent_past_coincide() {
        let h = WindowEncoder { k: 1 }.encode(&data()).unwrap();
        assert!((h.cosine(2, 5) - 1.0).abs() < 1e-6);
        assert_eq!(h.cosine(1, 4), 0.0);
        let h2 = WindowEncoder { k: 2 }.encode(&data()).unwrap();
        assert_eq!(h2.cosine(2, 5), 0.0);
        assert!((h2.cosine(0, 3) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn window_compares_actions_within_a_symbol_window() {
        let d = Dataset::from_episodes(vec![ep("a", &[("x", 0.0)]), ep("b", &[("x", 1.0)])], "mem").unwrap();
        let h = WindowEncoder { k: 1 }.encode(&d).unwrap();
        // [1, 0, 1] vs [1, 1, 0]: cosine 1/2.
        assert!((h.cosine(0, 1) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn random_rnn_is_seeded_and_saturates_nowhere_near_zero() {
        let a = RandomRnnEncoder::new(RandomRnnConfig { seed: 7, ..Default::default() }).encode(&data()).unwrap();
        let b = RandomRnnEncoder::new(RandomRnnConfig { seed: 7, ..Default::default() }).encode(&data()).unwrap();
        let c = RandomRnnEncoder::new(RandomRnnConfig { seed: 8, ..Default::default() }).encode(&data()).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(a.dim(), 64);
        // Same history in both episodes (row 0 and row 3): identical embeddings.
        assert!((a.cosine(0, 3) - 1.0).abs() < 1e-6);
        assert!(a.cosine(1, 4) < 0.999_9);
    }

    #[test]
    fn zero_rows_are_their_own_class() {
        let h = HistoryEmbeddings::dense(2, vec![0.0, 0.0, 3.0, 4.0, 0.0, 0.0]);
        assert_eq!(h.cosine(0, 2), 1.0);
        assert_eq!(h.cosine(0, 1), 0.0);
        assert!((h.vector(1)[1] - 0.8).abs() < 1e-6);
    }

    #[test]
    fn specs_parse_and_print() {
        for s in ["exact", "window:3", "random-rnn", "embeddings", "rnn:train", "rnn:enc.json"] {
            assert_eq!(s.parse::<EncoderSpec>().unwrap().to_string(), s);
        }
        assert_eq!("rnn:a/b.json".parse::<EncoderSpec>(), Ok(EncoderSpec::Rnn(RnnSource::File("a/b.json".into()))));
        assert!("window:0".parse::<EncoderSpec>().is_err());
        assert!("rnn".parse::<EncoderSpec>().is_err());
        assert!("rnn:".parse::<EncoderSpec>().is_err());
    }
}
