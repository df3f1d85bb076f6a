//! The trainable feature encoder φ_θ of EM co-training (the paper's Algorithm 2): the map from
//! a step's observation features to the space the symbolizer clusters in.
//!
//! Use it through [`crate::robot::em`] (which trains it) and [`crate::robot::enap::EnapPolicy`]
//! (which applies it before symbolizing at run time); it is saved inside the ENAP policy file.
//!
//! **Form.** φ_θ(o) = o + s ⊙ MLP_θ((o − m) / s), with m, s the per-dimension mean and standard
//! deviation of the training features and MLP_θ = Linear(d→`hidden`) → ReLU → Linear(→d). Its
//! last layer starts at exactly zero, so the untrained encoder is the identity and the first EM
//! round symbolizes the raw features bit for bit as training without EM does. The paper
//! fine-tunes a pretrained image encoder (DINO); on state features there is nothing pretrained,
//! and the identity plus a learned correction is the closest start. In standardised units the
//! encoder is f = (φ − m) / s = z + MLP_θ(z), which is what the M-step's losses see.
//!
//! The evaluation here is plain Rust in `f32` (as every network of [`crate::robot::nn`] at run
//! time), and the EM E-steps use this same code, so the features the symbolizer was fitted on
//! are exactly those a running policy computes.

use std::collections::HashMap;

use candle_core::Tensor;
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::data::Columns;
use crate::robot::nn::file::{read_count, read_standardizer, standardizer_json, weights_json, FieldError};
use crate::robot::nn::{safetensors_to_tensors, DenseWeights, Standardizer};

/// The tensor-name prefix of the encoder's layers (`encoder.0.weight`, …, PyTorch's layout).
pub const ENCODER_TENSORS: &str = "encoder";

/// A feature encoder φ_θ: the identity plus a standardised MLP correction.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureEncoder {
    input: Standardizer,
    layers: [DenseWeights; 2],
    weights: Vec<u8>,
}

/// Buffers for [`FeatureEncoder::encode_into`] (so a policy step does not allocate).
#[derive(Clone, Debug, Default)]
pub struct EncoderScratch {
    z: Vec<f32>,
    hidden: Vec<f32>,
    out: Vec<f32>,
}

impl FeatureEncoder {
    /// An encoder from its input standardisation and its weights (safetensors bytes with the
    /// tensors `encoder.0.{weight,bias}`, `encoder.1.{weight,bias}`).
    ///
    /// # Errors
    /// A message naming the tensor for missing tensors, wrong shapes or non-finite weights.
    pub fn from_parts(input: Standardizer, weights: Vec<u8>) -> Result<Self, String> {
        let d = input.dim();
        let tensors: HashMap<String, Tensor> =
            safetensors_to_tensors(&weights).map_err(|e| format!("not safetensors: {e}"))?;
        let layer = |i: usize| {
            let name = format!("{ENCODER_TENSORS}.{i}");
            DenseWeights::from_tensors(&tensors, &name).map_err(|m| format!("tensor `{name}`: {m}"))
        };
        let (l0, l1) = (layer(0)?, layer(1)?);
        if l0.input != d || l1.input != l0.output || l1.output != d {
            return Err(format!(
                "the encoder layers are {}→{}→{}, the features need {d}→hidden→{d}",
                l0.input, l0.output, l1.output
            ));
        }
        Ok(Self { input, layers: [l0, l1], weights })
    }

    /// Width of the features in and out.
    pub fn dim(&self) -> usize {
        self.input.dim()
    }

    /// Width of the hidden layer.
    pub fn hidden(&self) -> usize {
        self.layers[0].output
    }

    /// The input standardisation (m, s).
    pub fn input(&self) -> &Standardizer {
        &self.input
    }

    /// The weights as safetensors bytes.
    pub fn weights(&self) -> &[u8] {
        &self.weights
    }

    /// φ_θ(o) into `out` (the caller checks that `o` has [`FeatureEncoder::dim`] finite values).
    pub fn encode_into(&self, o: &[f64], out: &mut [f64], scratch: &mut EncoderScratch) {
        let [l0, l1] = &self.layers;
        scratch.z.resize(o.len(), 0.0);
        self.input.apply_into(o, &mut scratch.z);
        scratch.hidden.resize(l0.output, 0.0);
        l0.apply(&scratch.z, &mut scratch.hidden);
        scratch.hidden.iter_mut().for_each(|h| *h = h.max(0.0));
        scratch.out.resize(l1.output, 0.0);
        l1.apply(&scratch.hidden, &mut scratch.out);
        for (((y, x), u), s) in out.iter_mut().zip(o).zip(&scratch.out).zip(&self.input.std) {
            *y = x + s * f64::from(*u);
        }
    }

    /// φ_θ of every row (rows in parallel; each row's arithmetic is the same as
    /// [`FeatureEncoder::encode_into`], so the result does not depend on the thread count).
    pub fn encode_rows(&self, features: &Columns<f64>) -> Columns<f64> {
        let d = features.dim;
        let mut data = vec![0.0; features.data.len()];
        data.par_chunks_mut(d.max(1))
            .zip(features.data.par_chunks(d.max(1)))
            .for_each_init(EncoderScratch::default, |scratch, (out, row)| self.encode_into(row, out, scratch));
        Columns { dim: d, data }
    }

    /// The `feature_encoder` object of a policy file.
    pub fn to_json(&self) -> Value {
        json!({
            "form": "o + std * mlp((o - mean) / std)",
            "dim": self.dim(),
            "hidden": self.hidden(),
            "input": standardizer_json(&self.input),
            "weights": weights_json(&self.weights),
        })
    }

    /// Reads a `feature_encoder` object found at JSON path `path` (errors name the path below it).
    ///
    /// # Errors
    /// A [`FieldError`] with the JSON path and what is wrong (sizes, non-finite numbers or
    /// weights, a missing tensor).
    pub fn from_json(v: &Value, path: &str, dim: usize) -> Result<Self, FieldError> {
        let wrap = |e: FieldError| FieldError::new(format!("{path}{}", e.path.trim_start_matches('$')), e.message);
        let d = read_count(v, "$.dim").map_err(wrap)?;
        if d != dim {
            return Err(FieldError::new(format!("{path}.dim"), format!("{d}, the policy's observations are {dim}-d")));
        }
        let input = read_standardizer(v, "$.input", dim).map_err(wrap)?;
        let weights = crate::robot::nn::file::read_weights(v).map_err(wrap)?;
        Self::from_parts(input, weights).map_err(|m| FieldError::new(format!("{path}.weights.data"), m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::nn::tensors_to_safetensors;
    use candle_core::Device;

    fn encoder(w1: Vec<f32>) -> FeatureEncoder {
        // d = 2, hidden = 2: layer 0 = identity, layer 1 = w1, biases 0.
        let t = |v: Vec<f32>, shape: &[usize]| Tensor::from_vec(v, shape, &Device::Cpu).unwrap();
        let bytes = tensors_to_safetensors([
            ("encoder.0.weight".to_string(), t(vec![1.0, 0.0, 0.0, 1.0], &[2, 2])),
            ("encoder.0.bias".to_string(), t(vec![0.0, 0.0], &[2])),
            ("encoder.1.weight".to_string(), t(w1, &[2, 2])),
            ("encoder.1.bias".to_string(), t(vec![0.0, 0.0], &[2])),
        ])
        .unwrap();
        FeatureEncoder::from_parts(Standardizer { mean: vec![1.0, 0.0], std: vec![2.0, 1.0] }, bytes).unwrap()
    }

    #[test]
    fn a_zero_last_layer_is_the_identity_and_the_correction_is_in_feature_units() {
        let mut s = EncoderScratch::default();
        let mut out = [0.0; 2];
        encoder(vec![0.0; 4]).encode_into(&[3.0, -2.0], &mut out, &mut s);
        assert_eq!(out, [3.0, -2.0]);
        // z = [(3 − 1) / 2, −2] = [1, −2]; ReLU → [1, 0]; u = W1 [1, 0] = [0.5, 1];
        // φ = o + s ⊙ u = [3 + 2 · 0.5, −2 + 1 · 1].
        encoder(vec![0.5, 0.0, 1.0, 0.0]).encode_into(&[3.0, -2.0], &mut out, &mut s);
        assert_eq!(out, [4.0, -1.0]);
        let rows = encoder(vec![0.5, 0.0, 1.0, 0.0]).encode_rows(&Columns { dim: 2, data: vec![3.0, -2.0, 1.0, 0.0] });
        assert_eq!(rows.data, vec![4.0, -1.0, 1.0, 0.0]);
    }

    #[test]
    fn the_json_round_trips_and_bad_weights_name_the_place() {
        let e = encoder(vec![0.5, 0.0, 1.0, 0.0]);
        let v = e.to_json();
        assert_eq!(FeatureEncoder::from_json(&v, "$.feature_encoder", 2).unwrap(), e);
        let err = FeatureEncoder::from_json(&v, "$.feature_encoder", 3).unwrap_err();
        assert_eq!(err.path, "$.feature_encoder.dim");
        let mut w = v.clone();
        w["input"]["std"][1] = json!(0.0);
        let err = FeatureEncoder::from_json(&w, "$.feature_encoder", 2).unwrap_err();
        assert_eq!(
            (err.path.as_str(), err.message.as_str()),
            ("$.feature_encoder.input.std[1]", "expected a finite positive number, got 0.0")
        );
    }
}
