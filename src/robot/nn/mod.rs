//! Small neural-network building blocks on candle (CPU), shared by the behaviour-cloning
//! baseline ([`crate::robot::bc`]) and the learned parts of the ENAP adapter.
//!
//! Use this module when a policy or an encoder is trained by gradient descent. It holds what
//! every such learner needs and nothing task-specific:
//!
//! - [`Standardizer`]: per-dimension z-scoring of inputs or targets, stored with the model.
//! - [`ParamStore`]: the trainable tensors of a network, created with a seeded initialisation
//!   (candle's own CPU random generator cannot be seeded), named as PyTorch names them, and
//!   written to / read from safetensors bytes.
//! - [`Dense`] and [`GruCell`]: layers for training (candle tensors with autograd); a
//!   [`DenseWeights`] / [`GruWeights`] twin evaluates one sample in plain Rust, because a policy
//!   step must take microseconds and candle's per-operation overhead on 1-row tensors does not.
//! - [`Adam`]: the optimizer settings (Adam, or AdamW with a weight decay), and
//!   [`shuffled_batches`] for seeded minibatches.
//!
//! Everything is `f32` on the CPU, single process; with the same seed and data a training run
//! gives the same weights bit for bit (the matrix kernels split work across threads by output
//! block, never inside a sum).

pub mod file;

/// The environment variable that sets how many threads candle's CPU backend splits element-wise
/// operations over (candle reads it once, at its first such operation).
pub const CANDLE_THREADS_VAR: &str = "CANDLE_NUM_THREADS";

/// Keeps candle's element-wise operations on the calling thread unless the user chose
/// otherwise: sets [`CANDLE_THREADS_VAR`] to `1` when it is unset. Matrix products still use
/// rayon's threads.
///
/// Why: candle 0.11 hands each element-wise operation to a pool of worker threads that wait at
/// a spinning barrier. On the tensors a policy trains on (batches of 256 × 256) the hand-off
/// costs more than the work, and when the cores are busy a spinning worker steals the time the
/// others need: a 3-epoch behaviour-cloning run took 0.4 s of CPU with one thread and 11.8 s
/// (60 s wall at load 12) with the default of one worker per core. The results are the same
/// bits either way (element-wise work is split by position, not inside a sum).
///
/// Call it first thing in `main`, before any thread starts: it changes the process
/// environment. The `enap` binary and the Python module do.
pub fn prefer_inline_elementwise() {
    if std::env::var_os(CANDLE_THREADS_VAR).is_none() {
        std::env::set_var(CANDLE_THREADS_VAR, "1");
    }
}

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor, Var};
pub use candle_nn::Optimizer;
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// An error inside the tensor library (shape mismatch, bad safetensors bytes).
pub type NnError = candle_core::Error;

/// Per-dimension standardisation `(x − mean) / std`, fitted on training data.
///
/// A dimension with (near-)zero spread gets `std = 1`, so a constant feature passes through as
/// `x − mean` (zero on the training data) instead of dividing by zero.
#[derive(Clone, Debug, PartialEq)]
pub struct Standardizer {
    /// Mean of each dimension.
    pub mean: Vec<f64>,
    /// Standard deviation of each dimension (population form; 1 for a constant dimension).
    pub std: Vec<f64>,
}

/// Spreads below this are treated as constant dimensions.
const MIN_STD: f64 = 1e-6;

impl Standardizer {
    /// Fits the mean and standard deviation of each of the `dim` columns of row-major `data`.
    pub fn fit(data: &[f64], dim: usize) -> Self {
        let rows = data.len().checked_div(dim).unwrap_or(0);
        let mut mean = vec![0.0; dim];
        for row in data.chunks_exact(dim.max(1)).take(rows) {
            for (m, x) in mean.iter_mut().zip(row) {
                *m += x;
            }
        }
        for m in &mut mean {
            *m /= rows.max(1) as f64;
        }
        let mut var = vec![0.0; dim];
        for row in data.chunks_exact(dim.max(1)).take(rows) {
            for ((v, x), m) in var.iter_mut().zip(row).zip(&mean) {
                *v += (x - m) * (x - m);
            }
        }
        let std = var
            .iter()
            .map(|v| {
                let s = (v / rows.max(1) as f64).sqrt();
                if s < MIN_STD {
                    1.0
                } else {
                    s
                }
            })
            .collect();
        Self { mean, std }
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Writes the standardised `x` into `out` (as `f32`).
    #[inline]
    pub fn apply_into(&self, x: &[f64], out: &mut [f32]) {
        for (((o, x), m), s) in out.iter_mut().zip(x).zip(&self.mean).zip(&self.std) {
            *o = ((x - m) / s) as f32;
        }
    }

    /// Standardises every row of row-major `data`.
    pub fn apply_rows(&self, data: &[f64]) -> Vec<f32> {
        let mut out = vec![0.0f32; data.len()];
        for (x, o) in data.chunks_exact(self.dim().max(1)).zip(out.chunks_exact_mut(self.dim().max(1))) {
            self.apply_into(x, o);
        }
        out
    }

    /// Maps a standardised `z` back: `z · std + mean`.
    #[inline]
    pub fn invert_into(&self, z: &[f32], out: &mut [f64]) {
        for (((o, z), m), s) in out.iter_mut().zip(z).zip(&self.mean).zip(&self.std) {
            *o = f64::from(*z) * s + m;
        }
    }
}

/// The trainable tensors of a network, in creation order, with their names.
///
/// Initialisation is seeded (uniform in ±`bound`, PyTorch's default for `Linear` and `GRU`), so
/// the same seed gives the same starting weights.
#[derive(Debug, Default)]
pub struct ParamStore {
    named: Vec<(String, Var)>,
}

impl ParamStore {
    /// An empty store.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a tensor of `shape` drawn uniformly from ±`bound` with `rng`.
    pub fn uniform(
        &mut self,
        name: &str,
        shape: &[usize],
        bound: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<Tensor, NnError> {
        let n: usize = shape.iter().product();
        let b = bound as f32;
        let data: Vec<f32> = (0..n).map(|_| rng.random_range(-b..=b)).collect();
        self.push(name, Tensor::from_vec(data, shape, &Device::Cpu)?)
    }

    /// Adds a tensor with the given values.
    pub fn push(&mut self, name: &str, value: Tensor) -> Result<Tensor, NnError> {
        let var = Var::from_tensor(&value)?;
        let t = var.as_tensor().clone();
        self.named.push((name.to_string(), var));
        Ok(t)
    }

    /// The variables, for an optimizer.
    pub fn vars(&self) -> Vec<Var> {
        self.named.iter().map(|(_, v)| v.clone()).collect()
    }

    /// A copy of the current values (e.g. the best weights so far under early stopping).
    pub fn snapshot(&self) -> Result<Vec<Tensor>, NnError> {
        self.named.iter().map(|(_, v)| v.as_tensor().copy()).collect()
    }

    /// Sets every variable to a value from [`ParamStore::snapshot`].
    pub fn restore(&self, values: &[Tensor]) -> Result<(), NnError> {
        for ((_, var), value) in self.named.iter().zip(values) {
            var.set(value)?;
        }
        Ok(())
    }

    /// Number of trainable scalars.
    pub fn count(&self) -> usize {
        self.named.iter().map(|(_, v)| v.elem_count()).sum()
    }

    /// The current values as safetensors bytes (deterministic: safetensors orders by name).
    pub fn to_safetensors(&self) -> Result<Vec<u8>, NnError> {
        tensors_to_safetensors(self.named.iter().map(|(n, v)| (n.clone(), v.as_tensor().clone())))
    }
}

/// Named tensors as safetensors bytes.
pub fn tensors_to_safetensors(tensors: impl IntoIterator<Item = (String, Tensor)>) -> Result<Vec<u8>, NnError> {
    let map: HashMap<String, Tensor> = tensors.into_iter().collect();
    safetensors::serialize(&map, None).map_err(|e| NnError::Msg(format!("cannot serialise the weights: {e}")))
}

/// Reads safetensors bytes into named `f32` tensors.
pub fn safetensors_to_tensors(bytes: &[u8]) -> Result<HashMap<String, Tensor>, NnError> {
    let map = candle_core::safetensors::load_buffer(bytes, &Device::Cpu)?;
    map.into_iter().map(|(k, t)| Ok((k, t.to_dtype(DType::F32)?))).collect()
}

/// A fully connected layer `y = x Wᵀ + b`, `W` of shape `[out, in]` (PyTorch's layout).
#[derive(Clone, Debug)]
pub struct Dense {
    /// Weight, `[out, in]`.
    pub weight: Tensor,
    /// Bias, `[out]`.
    pub bias: Tensor,
}

impl Dense {
    /// A new layer named `name` (`name.weight`, `name.bias`) in `params`, initialised like
    /// PyTorch's `Linear`: uniform in ±1/√in.
    pub fn new(
        params: &mut ParamStore,
        name: &str,
        input: usize,
        output: usize,
        rng: &mut ChaCha8Rng,
    ) -> Result<Self, NnError> {
        let bound = 1.0 / (input.max(1) as f64).sqrt();
        let weight = params.uniform(&format!("{name}.weight"), &[output, input], bound, rng)?;
        let bias = params.uniform(&format!("{name}.bias"), &[output], bound, rng)?;
        Ok(Self { weight, bias })
    }

    /// Applies the layer to a batch `[n, in]` → `[n, out]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor, NnError> {
        x.matmul(&self.weight.t()?)?.broadcast_add(&self.bias)
    }
}

/// A stack of [`Dense`] layers with ReLU between them (none after the last).
#[derive(Clone, Debug)]
pub struct Mlp {
    /// The layers, input first.
    pub layers: Vec<Dense>,
}

impl Mlp {
    /// An MLP with layer widths `widths` (`[in, h1, …, out]`), layers named `{name}.{i}`.
    pub fn new(params: &mut ParamStore, name: &str, widths: &[usize], rng: &mut ChaCha8Rng) -> Result<Self, NnError> {
        let layers = widths
            .windows(2)
            .enumerate()
            .map(|(i, w)| Dense::new(params, &format!("{name}.{i}"), w[0], w[1], rng))
            .collect::<Result<_, _>>()?;
        Ok(Self { layers })
    }

    /// Applies the MLP to a batch `[n, in]` → `[n, out]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor, NnError> {
        let mut h = x.clone();
        for (i, layer) in self.layers.iter().enumerate() {
            h = layer.forward(&h)?;
            if i + 1 < self.layers.len() {
                h = h.relu()?;
            }
        }
        Ok(h)
    }
}

/// A GRU cell with PyTorch's equations and parameter layout (gates in the order r, z, n):
///
/// r = σ(W_ir x + b_ir + W_hr h + b_hr), z = σ(W_iz x + b_iz + W_hz h + b_hz),
/// n = tanh(W_in x + b_in + r ⊙ (W_hn h + b_hn)), h' = (1 − z) ⊙ n + z ⊙ h.
#[derive(Clone, Debug)]
pub struct GruCell {
    /// Input weights `[3H, in]`.
    pub weight_ih: Tensor,
    /// Hidden weights `[3H, H]`.
    pub weight_hh: Tensor,
    /// Input bias `[3H]`.
    pub bias_ih: Tensor,
    /// Hidden bias `[3H]`.
    pub bias_hh: Tensor,
    /// Hidden size H.
    pub hidden: usize,
}

impl GruCell {
    /// A new cell named `name` in `params`, initialised like PyTorch's `GRU`: uniform in ±1/√H.
    pub fn new(
        params: &mut ParamStore,
        name: &str,
        input: usize,
        hidden: usize,
        rng: &mut ChaCha8Rng,
    ) -> Result<Self, NnError> {
        let bound = 1.0 / (hidden.max(1) as f64).sqrt();
        let weight_ih = params.uniform(&format!("{name}.weight_ih"), &[3 * hidden, input], bound, rng)?;
        let weight_hh = params.uniform(&format!("{name}.weight_hh"), &[3 * hidden, hidden], bound, rng)?;
        let bias_ih = params.uniform(&format!("{name}.bias_ih"), &[3 * hidden], bound, rng)?;
        let bias_hh = params.uniform(&format!("{name}.bias_hh"), &[3 * hidden], bound, rng)?;
        Ok(Self { weight_ih, weight_hh, bias_ih, bias_hh, hidden })
    }

    /// The input half of every gate for many steps at once: `[n, in]` → `[n, 3H]`. Computing it
    /// outside the time loop leaves one matrix product per step.
    pub fn input_gates(&self, x: &Tensor) -> Result<Tensor, NnError> {
        x.matmul(&self.weight_ih.t()?)?.broadcast_add(&self.bias_ih)
    }

    /// One step from precomputed input gates `gi` `[b, 3H]` and hidden state `h` `[b, H]`.
    pub fn step(&self, gi: &Tensor, h: &Tensor) -> Result<Tensor, NnError> {
        let hs = self.hidden;
        let gh = h.matmul(&self.weight_hh.t()?)?.broadcast_add(&self.bias_hh)?;
        let r = candle_nn::ops::sigmoid(&(gi.narrow(1, 0, hs)? + gh.narrow(1, 0, hs)?)?)?;
        let z = candle_nn::ops::sigmoid(&(gi.narrow(1, hs, hs)? + gh.narrow(1, hs, hs)?)?)?;
        let n = (gi.narrow(1, 2 * hs, hs)? + (r * gh.narrow(1, 2 * hs, hs)?)?)?.tanh()?;
        // (1 − z) n + z h = n + z (h − n)
        let dh = (h - &n)?;
        n + (z * dh)?
    }
}

/// Adam settings (AdamW when `weight_decay` > 0, decoupled as in Loshchilov & Hutter).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adam {
    /// Learning rate.
    pub lr: f64,
    /// First-moment decay.
    pub beta1: f64,
    /// Second-moment decay.
    pub beta2: f64,
    /// Denominator guard.
    pub eps: f64,
    /// Decoupled weight decay (0: plain Adam).
    pub weight_decay: f64,
}

impl Default for Adam {
    /// PyTorch's Adam defaults: lr 1e-3, betas (0.9, 0.999), eps 1e-8, no weight decay.
    fn default() -> Self {
        Self { lr: 1e-3, beta1: 0.9, beta2: 0.999, eps: 1e-8, weight_decay: 0.0 }
    }
}

impl Adam {
    /// The optimizer over `vars`.
    pub fn build(&self, vars: Vec<Var>) -> Result<candle_nn::AdamW, NnError> {
        candle_nn::AdamW::new(
            vars,
            candle_nn::ParamsAdamW {
                lr: self.lr,
                beta1: self.beta1,
                beta2: self.beta2,
                eps: self.eps,
                weight_decay: self.weight_decay,
            },
        )
    }
}

/// The indices `0..n` shuffled with `rng`, cut into batches of at most `batch` (the last one
/// may be shorter).
pub fn shuffled_batches(n: usize, batch: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<u32>> {
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.shuffle(rng);
    order.chunks(batch.max(1)).map(<[u32]>::to_vec).collect()
}

/// A [`Dense`] layer's values for evaluating one sample in plain Rust.
#[derive(Clone, Debug, PartialEq)]
pub struct DenseWeights {
    /// Input width.
    pub input: usize,
    /// Output width.
    pub output: usize,
    /// `[out, in]` row-major.
    pub weight: Vec<f32>,
    /// `[out]`.
    pub bias: Vec<f32>,
}

impl DenseWeights {
    /// Reads `name.weight` and `name.bias` from `tensors`, checking their shapes.
    pub fn from_tensors(tensors: &HashMap<String, Tensor>, name: &str) -> Result<Self, String> {
        let weight = get(tensors, &format!("{name}.weight"))?;
        let bias = get(tensors, &format!("{name}.bias"))?;
        let dims = weight.dims().to_vec();
        if dims.len() != 2 || bias.dims() != [dims[0]] {
            return Err(format!(
                "tensor `{name}`: weight {:?} and bias {:?} do not form a layer",
                weight.dims(),
                bias.dims()
            ));
        }
        Ok(Self { input: dims[1], output: dims[0], weight: flat(weight)?, bias: flat(bias)? })
    }

    /// `out = W x + b`.
    #[inline]
    pub fn apply(&self, x: &[f32], out: &mut [f32]) {
        for ((o, row), b) in out.iter_mut().zip(self.weight.chunks_exact(self.input)).zip(&self.bias) {
            *o = b + dot(row, x);
        }
    }
}

/// A [`GruCell`]'s values for stepping one sample in plain Rust.
#[derive(Clone, Debug, PartialEq)]
pub struct GruWeights {
    /// `weight_ih` as a layer (`[3H, in]` plus `bias_ih`).
    pub input: DenseWeights,
    /// `weight_hh` as a layer (`[3H, H]` plus `bias_hh`).
    pub recurrent: DenseWeights,
    /// Hidden size H.
    pub hidden: usize,
}

impl GruWeights {
    /// Reads `name.weight_ih`, `name.weight_hh`, `name.bias_ih`, `name.bias_hh`.
    pub fn from_tensors(tensors: &HashMap<String, Tensor>, name: &str) -> Result<Self, String> {
        let part = |w: &str, b: &str| -> Result<DenseWeights, String> {
            let weight = get(tensors, &format!("{name}.{w}"))?;
            let bias = get(tensors, &format!("{name}.{b}"))?;
            let dims = weight.dims().to_vec();
            if dims.len() != 2 || bias.dims() != [dims[0]] || dims[0] % 3 != 0 {
                return Err(format!(
                    "tensors `{name}.{w}` {:?} and `{name}.{b}` {:?} do not form a GRU",
                    dims,
                    bias.dims()
                ));
            }
            Ok(DenseWeights { input: dims[1], output: dims[0], weight: flat(weight)?, bias: flat(bias)? })
        };
        let input = part("weight_ih", "bias_ih")?;
        let recurrent = part("weight_hh", "bias_hh")?;
        let hidden = recurrent.input;
        if input.output != 3 * hidden || recurrent.output != 3 * hidden {
            return Err(format!(
                "GRU `{name}`: gate widths {} and {} are not 3 × {hidden}",
                input.output, recurrent.output
            ));
        }
        Ok(Self { input, recurrent, hidden })
    }

    /// One step: `h` is updated in place; `scratch` holds at least 6H values.
    pub fn step(&self, x: &[f32], h: &mut [f32], scratch: &mut Vec<f32>) {
        let hs = self.hidden;
        scratch.resize(6 * hs, 0.0);
        let (gi, gh) = scratch.split_at_mut(3 * hs);
        self.input.apply(x, gi);
        self.recurrent.apply(h, gh);
        for (j, hj) in h.iter_mut().enumerate().take(hs) {
            let r = sigmoid(gi[j] + gh[j]);
            let z = sigmoid(gi[hs + j] + gh[hs + j]);
            let n = (gi[2 * hs + j] + r * gh[2 * hs + j]).tanh();
            *hj = n + z * (*hj - n);
        }
    }
}

#[inline]
fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

#[inline]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    // Four accumulators let the compiler vectorise without reassociating a single sum.
    let mut acc = [0.0f32; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for ((s, p), q) in acc.iter_mut().zip(x).zip(y) {
            *s += p * q;
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (p, q) in ra.iter().zip(rb) {
        s += p * q;
    }
    s
}

/// The values of tensor `name` of `tensors`, which must have `shape` and finite values.
pub fn tensor_values(tensors: &HashMap<String, Tensor>, name: &str, shape: &[usize]) -> Result<Vec<f32>, String> {
    let t = get(tensors, name)?;
    if t.dims() != shape {
        return Err(format!("tensor `{name}` has shape {:?}, expected {shape:?}", t.dims()));
    }
    flat(t).map_err(|m| format!("tensor `{name}`: {m}"))
}

fn get<'a>(tensors: &'a HashMap<String, Tensor>, name: &str) -> Result<&'a Tensor, String> {
    tensors.get(name).ok_or_else(|| format!("the weights have no tensor `{name}`"))
}

fn flat(t: &Tensor) -> Result<Vec<f32>, String> {
    let v: Vec<f32> = t.flatten_all().and_then(|t| t.to_vec1()).map_err(|e| e.to_string())?;
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(format!("a weight is not a finite number (value {i} of a tensor of shape {:?})", t.dims()));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn standardizer_round_trips_and_keeps_constant_columns_finite() {
        let data = [1.0, 5.0, 3.0, 5.0, 5.0, 5.0];
        let s = Standardizer::fit(&data, 2);
        assert_eq!(s.mean, vec![3.0, 5.0]);
        assert!((s.std[0] - (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(s.std[1], 1.0);
        let z = s.apply_rows(&data);
        let mut back = [0.0; 2];
        s.invert_into(&z[0..2], &mut back);
        assert!((back[0] - 1.0).abs() < 1e-6 && (back[1] - 5.0).abs() < 1e-6);
    }

    #[test]
    fn plain_rust_layers_match_the_candle_layers() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut params = ParamStore::new();
        let mlp = Mlp::new(&mut params, "mlp", &[5, 9, 3], &mut rng).unwrap();
        let gru = GruCell::new(&mut params, "gru", 5, 6, &mut rng).unwrap();
        let x: Vec<f32> = (0..10).map(|i| (i as f32 * 0.37).sin()).collect();
        let xt = Tensor::from_vec(x.clone(), (2, 5), &Device::Cpu).unwrap();
        let tensors = safetensors_to_tensors(&params.to_safetensors().unwrap()).unwrap();

        let want: Vec<Vec<f32>> = mlp.forward(&xt).unwrap().to_vec2().unwrap();
        let l0 = DenseWeights::from_tensors(&tensors, "mlp.0").unwrap();
        let l1 = DenseWeights::from_tensors(&tensors, "mlp.1").unwrap();
        for (row, want) in x.chunks(5).zip(&want) {
            let mut h = vec![0.0; 9];
            l0.apply(row, &mut h);
            h.iter_mut().for_each(|v| *v = v.max(0.0));
            let mut y = vec![0.0; 3];
            l1.apply(&h, &mut y);
            for (a, b) in y.iter().zip(want) {
                assert!((a - b).abs() < 1e-5, "{a} vs {b}");
            }
        }

        // Two GRU steps from h = 0 on a batch of one.
        let g = GruWeights::from_tensors(&tensors, "gru").unwrap();
        let mut h_t = Tensor::zeros((1, 6), DType::F32, &Device::Cpu).unwrap();
        let mut h = vec![0.0f32; 6];
        let mut scratch = Vec::new();
        for row in x.chunks(5) {
            let xt = Tensor::from_vec(row.to_vec(), (1, 5), &Device::Cpu).unwrap();
            h_t = gru.step(&gru.input_gates(&xt).unwrap(), &h_t).unwrap();
            g.step(row, &mut h, &mut scratch);
        }
        let want: Vec<f32> = h_t.flatten_all().unwrap().to_vec1().unwrap();
        for (a, b) in h.iter().zip(&want) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
    }

    #[test]
    fn seeded_initialisation_is_reproducible() {
        let make = |seed| {
            let mut params = ParamStore::new();
            Mlp::new(&mut params, "mlp", &[3, 4, 2], &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
            params.to_safetensors().unwrap()
        };
        assert_eq!(make(1), make(1));
        assert_ne!(make(1), make(2));
    }
}
