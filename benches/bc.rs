//! Benchmarks of the behaviour-cloning baseline: `cargo bench --bench bc`.
//!
//! - `act_*`: one policy step (standardise, forward, un-standardise) of the default-sized MLP
//!   (20 → 256 → 256 → 4) and GRU (20 → GRU 128 → 128 → 4); the budget is 50 µs.
//! - `act_enap_em`: one step of an ENAP policy with EM's feature encoder (φ_θ, the nearest
//!   centroid, the PMM controller, the 256-wide residual) trained on 30 recorded pick-place
//!   demonstrations; the budget is 50 µs too.
//! - `train_mlp_epoch`: one epoch of the default MLP over 40,000 steps (400 demonstrations of
//!   100 steps), batch 256 — the figure `scripts/bc_torch_compare.py` sets beside PyTorch's.

use divan::Bencher;
use enap::io::dataset::Dataset;
use enap::io::dataset::{Episode, Step};
use enap::robot::bc::{train_bc, BcArch, BcConfig, BcPolicy};
use rand::{Rng, SeedableRng};

fn main() {
    divan::main();
}

const OBS: usize = 20;
const ACT: usize = 4;

fn synthetic(episodes: usize, steps: usize) -> Dataset {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let eps = (0..episodes)
        .map(|e| Episode {
            id: format!("ep{e}"),
            steps: (0..steps)
                .map(|_| {
                    let x: Vec<f64> = (0..OBS).map(|_| rng.random_range(-1.0..1.0)).collect();
                    let a: Vec<f64> = (0..ACT).map(|k| (x[k] - 0.5 * x[k + ACT]).tanh()).collect();
                    Step { action: a, features: Some(x), ..Step::default() }
                })
                .collect(),
        })
        .collect();
    Dataset::from_episodes(eps, "synthetic").unwrap()
}

fn policy(arch: BcArch) -> BcPolicy {
    let mut config = BcConfig::new(arch);
    config.epochs = 1;
    config.held_out = 0.0;
    train_bc(&synthetic(4, 20), &config, |_| {}).unwrap().policy
}

#[divan::bench(args = [BcArch::Mlp, BcArch::Gru])]
fn act(bencher: Bencher, arch: BcArch) {
    let mut p = policy(arch);
    let obs: Vec<f64> = (0..OBS).map(|i| (i as f64 * 0.3).sin()).collect();
    let mut action = vec![0.0; ACT];
    bencher.bench_local(|| {
        p.act_into(divan::black_box(&obs), &mut action).unwrap();
        divan::black_box(&action);
    });
}

/// An ENAP policy with a feature encoder: EM with one M-step, short trainings (the step's cost
/// does not depend on how long the networks were trained).
fn enap_em_policy() -> (enap::robot::enap::EnapPolicy, Vec<Vec<f64>>) {
    use enap::robot::em::EmConfig;
    use enap::robot::enap::{train_enap, EnapConfig};
    use enap::robot::sim::Task;
    let (data, _) = enap::robot::eval::record(Task::PickPlace, 30, 0, |_| {}).unwrap();
    let mut em = EmConfig::default();
    em.rounds = 1;
    em.epochs = 2;
    let mut config = EnapConfig::default();
    config.epochs = 2;
    config.em = Some(em);
    let policy = train_enap(&data, &config).unwrap().policy;
    assert!(policy.feature_encoder().is_some());
    let obs = (0..200).map(|r| data.features().unwrap().row(r).to_vec()).collect();
    (policy, obs)
}

#[divan::bench]
fn act_enap_em(bencher: Bencher) {
    use enap::robot::{Observation, Policy};
    let (mut p, rows) = enap_em_policy();
    let obs: Vec<Observation> = rows.into_iter().map(|features| Observation { features, image: None }).collect();
    let mut i = 0;
    bencher.bench_local(|| {
        // Whole episodes' worth of steps, then a new episode (the controller keeps its visits).
        if i % obs.len() == 0 {
            p.reset(0);
        }
        let a = p.act(divan::black_box(&obs[i % obs.len()])).unwrap();
        i += 1;
        divan::black_box(a)
    });
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn train_mlp_epoch(bencher: Bencher) {
    let data = synthetic(400, 100);
    let mut config = BcConfig::new(BcArch::Mlp);
    config.epochs = 1;
    config.held_out = 0.0;
    bencher.bench(|| train_bc(&data, &config, |_| {}).unwrap());
}
