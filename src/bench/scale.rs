//! The extended L* scaling workload: seeded episodes of a hidden task process, `states` latent
//! phases with geometric dwell times, each phase emitting its own symbol, mean action and a
//! fixed random direction in embedding space; every step's embedding is "phase direction +
//! Gaussian noise", as a trained history encoder would give. `enap bench pmm-scale` learns
//! them with the `embeddings` encoder at growing sizes; [`naive_closure`] is the baseline
//! closedness loop it is compared with.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::automata::{Alphabet, SymbolIdx};
use crate::data::{Columns, Dataset};
use crate::learn::extended::{dot_product, HistoryEmbeddings};

/// The generated dataset and the embeddings (kept apart so the learner can own them).
pub struct ScaleData {
    /// Steps with symbols and actions.
    pub data: Dataset,
    /// Embedding rows (dim × steps).
    pub embeddings: Columns<f32>,
}

/// Generates `steps` steps of the hidden process (see the module docs): `dim`-dimensional
/// embeddings, `states` phases (at least 2), episodes of `episode_len` steps, embedding noise
/// of standard deviation `noise`.
pub fn generate(steps: usize, dim: usize, states: usize, episode_len: usize, noise: f32, seed: u64) -> ScaleData {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let states = states.max(2);
    let std = Normal::new(0.0f32, 1.0).expect("valid normal");
    let directions: Vec<Vec<f32>> = (0..states)
        .map(|_| {
            let v: Vec<f32> = (0..dim).map(|_| std.sample(&mut rng)).collect();
            let n = dot_product(&v, &v).sqrt();
            v.into_iter().map(|x| x / n).collect()
        })
        .collect();
    let action_dim = 4;
    let means: Vec<Vec<f64>> =
        (0..states).map(|_| (0..action_dim).map(|_| rng.random_range(-1.0..1.0)).collect()).collect();
    // Each phase continues with probability 0.8 and otherwise moves to one of two successors.
    let succ: Vec<[usize; 2]> = (0..states).map(|s| [(s + 1) % states, rng.random_range(0..states)]).collect();
    let inputs = Alphabet::new((0..states).map(|s| format!("c{s}")));
    let episode_len = episode_len.max(1);
    let episodes = steps.div_ceil(episode_len).max(1);
    let mut offsets = vec![0];
    let mut ids = Vec::with_capacity(episodes);
    let mut symbols = Vec::with_capacity(steps);
    let mut actions = Vec::with_capacity(steps * action_dim);
    let mut emb = Vec::with_capacity(steps * dim);
    let noise_dist = Normal::new(0.0f32, noise.max(0.0)).expect("valid noise");
    let action_noise = Normal::new(0.0f64, 0.02).expect("valid noise");
    for e in 0..episodes {
        let len = episode_len.min(steps - (offsets[e]).min(steps)).max(1);
        ids.push(format!("ep{e}"));
        let mut s = 0usize;
        for _ in 0..len {
            symbols.push(SymbolIdx(s as u32));
            actions.extend(means[s].iter().map(|m| m + action_noise.sample(&mut rng)));
            emb.extend(directions[s].iter().map(|x| x + noise_dist.sample(&mut rng)));
            if rng.random_bool(0.2) {
                s = succ[s][rng.random_range(0..2)];
            }
        }
        offsets.push(offsets[e] + len);
    }
    let data = Dataset::from_columns(
        "generated",
        inputs,
        ids,
        offsets,
        Columns { dim: action_dim, data: actions },
        Some(symbols),
        None,
        None,
    )
    .expect("generated data is valid");
    ScaleData { data, embeddings: Columns { dim, data: emb } }
}

/// The naive closedness loop: every round scans every row against every representative (the
/// nearest match of each row is recomputed from scratch) and adds the first row that matches
/// none; repeats until a round adds nothing. Returns |𝒰|.
pub fn naive_closure(emb: &HistoryEmbeddings, tau: f32) -> usize {
    let mut reps: Vec<usize> = Vec::new();
    loop {
        let mut first_unmatched = None;
        for r in 0..emb.len() {
            let best = reps.iter().map(|&u| emb.cosine(r, u)).fold(f32::NEG_INFINITY, f32::max);
            if best < tau && first_unmatched.is_none() {
                first_unmatched = Some(r);
            }
        }
        match first_unmatched {
            Some(r) => reps.push(r),
            None => return reps.len(),
        }
    }
}
