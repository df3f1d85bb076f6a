//! `enap bench pmm-scale`: how the extended L* scales with the number of steps.
//!
//! Generates (seeded) episodes of a hidden task process — `states` latent phases with geometric
//! dwell times, each phase emitting its own symbol, mean action and a fixed random direction in
//! embedding space — and gives every step the embedding "phase direction + Gaussian noise", as a
//! trained history encoder would. Then it learns a PMM with the `embeddings` encoder and reports,
//! per size, the seconds of the learner (normalising included; generating excluded), the states
//! found, and the process's peak resident memory so far (`VmHWM`, Linux). Optionally it also
//! times the naive closedness loop (every row against every representative in every round) on
//! the sizes up to `--naive-max`.

use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde_json::json;

use crate::automata::{Alphabet, SymbolIdx};
use crate::cli::CliError;
use crate::io::dataset::{Columns, Dataset};
use crate::learn::extended::{dot, learn_from_embeddings, ExtendedConfig, HistoryEmbeddings};

/// Arguments of `enap bench pmm-scale`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Example (release build; peak memory with /usr/bin/time -v):
  cargo build --release
  /usr/bin/time -v target/release/enap bench pmm-scale --steps 10000,100000,1000000")]
pub struct Args {
    /// Dataset sizes (total steps), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "10000,30000,100000,300000,1000000", value_name = "N,...")]
    pub steps: Vec<usize>,
    /// Embedding dimension.
    #[arg(long, default_value_t = 64, value_name = "D")]
    pub dim: usize,
    /// Latent phases of the generating process.
    #[arg(long, default_value_t = 12, value_name = "N")]
    pub states: usize,
    /// Steps per episode.
    #[arg(long, default_value_t = 500, value_name = "N")]
    pub episode_len: usize,
    /// Embedding noise (standard deviation per coordinate, relative to a unit direction).
    #[arg(long, default_value_t = 0.05, value_name = "SD")]
    pub noise: f32,
    /// Also time the naive closedness loop on sizes up to this many steps (0: never).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub naive_max: usize,
    /// Seed of the generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// One JSON object per size instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The generated dataset and the embeddings (kept apart so the learner can own them).
pub struct ScaleData {
    /// Steps with symbols and actions.
    pub data: Dataset,
    /// Embedding rows (dim × steps).
    pub embeddings: Columns<f32>,
}

/// Generates `steps` steps of the hidden process (see the module docs).
pub fn generate(steps: usize, dim: usize, states: usize, episode_len: usize, noise: f32, seed: u64) -> ScaleData {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let states = states.max(2);
    let std = Normal::new(0.0f32, 1.0).expect("valid normal");
    let directions: Vec<Vec<f32>> = (0..states)
        .map(|_| {
            let v: Vec<f32> = (0..dim).map(|_| std.sample(&mut rng)).collect();
            let n = dot(&v, &v).sqrt();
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

fn peak_rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Runs `enap bench pmm-scale`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if args.dim == 0 || args.steps.contains(&0) {
        return Err(CliError::bad_input("--dim and every --steps size must be positive"));
    }
    let tty = std::io::stdout().is_terminal() && !args.json;
    if !args.json {
        outln!(
            "{:>9} {:>9} {:>7} {:>7} {:>7} {:>10} {:>10} {:>10}",
            "steps",
            "episodes",
            "states",
            "reps",
            "rounds",
            "learn_s",
            "naive_s",
            "peak_MB"
        );
    }
    for &n in &args.steps {
        let gen = generate(n, args.dim, args.states, args.episode_len, args.noise, args.seed);
        let config = ExtendedConfig::default();
        let naive_seconds = (args.naive_max >= n).then(|| {
            let emb = HistoryEmbeddings::dense(gen.embeddings.dim, gen.embeddings.data.clone());
            let t0 = Instant::now();
            let reps = naive_closure(&emb, config.tau_sim);
            (t0.elapsed().as_secs_f64(), reps)
        });
        let ScaleData { data, embeddings } = gen;
        let t0 = Instant::now();
        let emb = HistoryEmbeddings::dense(embeddings.dim, embeddings.data);
        let learned = learn_from_embeddings(&data, emb, "embeddings", &config).map_err(CliError::bad_input)?;
        let secs = t0.elapsed().as_secs_f64();
        let s = &learned.stats;
        let peak = peak_rss_mb();
        if !args.json {
            eprintln!(
                "  phases: closure {:.3}s, hypothesis {:.3}s, eq {:.3}s, prune+pmm {:.3}s",
                s.closure_seconds, s.hypothesis_seconds, s.eq_seconds, s.prune_seconds
            );
        }
        if args.json {
            outln!(
                "{}",
                json!({"steps": n, "episodes": data.num_episodes(), "dim": args.dim, "states": s.states,
                       "representatives": s.representatives, "rounds": s.rounds, "eq_passed": s.eq_passed,
                       "learn_seconds": secs, "naive_closure_seconds": naive_seconds.map(|x| x.0),
                       "peak_rss_mb": peak})
            );
        } else {
            outln!(
                "{:>9} {:>9} {:>7} {:>7} {:>7} {:>10.3} {:>10} {:>10}",
                n,
                data.num_episodes(),
                s.states,
                s.representatives,
                s.rounds,
                secs,
                naive_seconds.map_or("-".to_string(), |x| format!("{:.3}", x.0)),
                peak.map_or("-".to_string(), |p| format!("{p:.0}")),
            );
        }
        if tty {
            use std::io::Write;
            let _ = std::io::stdout().flush();
        }
    }
    Ok(ExitCode::SUCCESS)
}
