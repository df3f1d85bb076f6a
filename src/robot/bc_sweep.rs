//! The behaviour-cloning baseline experiment: closed-loop success of BC-MLP and BC-GRU against
//! the number of demonstrations, per simulator task.
//!
//! Use [`run_sweep`] to regenerate the book's table (`cargo bench --bench bc_sweep` writes it
//! and the plot). For each task the scripted expert records `demos` demonstrations once; for
//! each data fraction and seed, a seeded random subset of that many episodes trains each
//! architecture with its default [`BcConfig`] (the seed also seeds the training), and the
//! policy is rolled out for `rollouts` episodes with the same evaluation seed for every
//! configuration (so all policies face the same layouts, none of them a training layout).
//! Runs are independent and go in parallel.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::robot::bc::{train_bc, BcArch, BcConfig, BcError};
use crate::robot::eval::{evaluate_task, record, wilson};
use crate::robot::sim::Task;

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepConfig {
    /// The tasks.
    pub tasks: Vec<Task>,
    /// The architectures.
    pub archs: Vec<BcArch>,
    /// Demonstrations recorded per task (the 100% point).
    pub demos: usize,
    /// Shares of `demos` to train on.
    pub fractions: Vec<f64>,
    /// Training seeds (each also draws its own subset of demonstrations).
    pub seeds: Vec<u64>,
    /// Closed-loop episodes per trained policy.
    pub rollouts: usize,
    /// Seed of the recorded demonstrations.
    pub record_seed: u64,
    /// Seed of the evaluation episodes (the same for every policy).
    pub eval_seed: u64,
    /// Changes to the default training settings (applied to each architecture's defaults).
    pub tweak: fn(&mut BcConfig),
}

impl Default for SweepConfig {
    /// The book's experiment: every task, both architectures, 400 demonstrations, 10/25/50/100%,
    /// seeds 0–2, 100 rollouts each.
    fn default() -> Self {
        Self {
            tasks: Task::ALL.to_vec(),
            archs: vec![BcArch::Mlp, BcArch::Gru],
            demos: 400,
            fractions: vec![0.1, 0.25, 0.5, 1.0],
            seeds: vec![0, 1, 2],
            rollouts: 100,
            record_seed: 0,
            eval_seed: 1_000_003,
            tweak: |_| {},
        }
    }
}

/// One trained and evaluated policy.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SweepRun {
    /// Task name.
    pub task: String,
    /// `mlp` or `gru`.
    pub arch: String,
    /// Share of the demonstrations.
    pub fraction: f64,
    /// Demonstrations trained on (train + held out).
    pub demos: usize,
    /// Training seed.
    pub seed: u64,
    /// Epochs run and the epoch kept.
    pub epochs_run: usize,
    /// The epoch whose weights were kept.
    pub best_epoch: usize,
    /// Successful rollouts.
    pub successes: usize,
    /// Rollouts.
    pub rollouts: usize,
}

/// The runs of one (task, architecture, fraction) pooled over seeds.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SweepCell {
    /// Task name.
    pub task: String,
    /// `mlp` or `gru`.
    pub arch: String,
    /// Share of the demonstrations.
    pub fraction: f64,
    /// Demonstrations trained on.
    pub demos: usize,
    /// Success rate of each seed.
    pub per_seed: Vec<f64>,
    /// Successes over all seeds' rollouts.
    pub successes: usize,
    /// Rollouts over all seeds.
    pub rollouts: usize,
    /// `successes / rollouts`.
    pub rate: f64,
    /// 95% Wilson interval of the pooled rate.
    pub interval: [f64; 2],
}

/// Everything a sweep measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SweepReport {
    /// Every run.
    pub runs: Vec<SweepRun>,
    /// Pooled per (task, architecture, fraction), in task, architecture, fraction order.
    pub cells: Vec<SweepCell>,
    /// The expert's successes among the recorded demonstrations, per task.
    pub expert: Vec<(String, usize, usize)>,
}

/// Runs the experiment; `progress(done, total)` is called after each trained policy.
pub fn run_sweep(config: &SweepConfig, progress: impl Fn(usize, usize) + Sync) -> Result<SweepReport, BcError> {
    let fail = |e: crate::robot::eval::EvalError| BcError::Backend(e.to_string());
    let recorded: Vec<_> = config
        .tasks
        .par_iter()
        .map(|&t| record(t, config.demos, config.record_seed, |_| {}).map(|r| (t, r)))
        .collect::<Result<_, _>>()
        .map_err(fail)?;
    let mut jobs = Vec::new();
    for (ti, _) in recorded.iter().enumerate() {
        for &arch in &config.archs {
            for &fraction in &config.fractions {
                for &seed in &config.seeds {
                    jobs.push((ti, arch, fraction, seed));
                }
            }
        }
    }
    let total = jobs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let runs: Vec<SweepRun> = jobs
        .par_iter()
        .map(|&(ti, arch, fraction, seed)| {
            let (task, (data, _)) = &recorded[ti];
            let k = ((fraction * config.demos as f64).round() as usize).clamp(1, config.demos);
            let mut order: Vec<usize> = (0..data.num_episodes()).collect();
            order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed ^ 0x00DA_7A5E));
            let mut subset = order[..k].to_vec();
            subset.sort_unstable();
            let mut bc = BcConfig { seed, ..BcConfig::new(arch) };
            (config.tweak)(&mut bc);
            let trained = train_bc(&data.select(&subset), &bc, |_| {})?;
            let mut policy = trained.policy;
            let report = evaluate_task(*task, &mut policy, config.rollouts, config.eval_seed, |_| {}).map_err(fail)?;
            progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1, total);
            Ok(SweepRun {
                task: task.name().to_string(),
                arch: arch.name().to_string(),
                fraction,
                demos: k,
                seed,
                epochs_run: trained.history.len(),
                best_epoch: trained.best_epoch,
                successes: report.successes,
                rollouts: report.episodes,
            })
        })
        .collect::<Result<_, BcError>>()?;
    let mut cells = Vec::new();
    for (task, _) in &recorded {
        for &arch in &config.archs {
            for &fraction in &config.fractions {
                let mine: Vec<&SweepRun> = runs
                    .iter()
                    .filter(|r| r.task == task.name() && r.arch == arch.name() && r.fraction == fraction)
                    .collect();
                let successes = mine.iter().map(|r| r.successes).sum();
                let rollouts = mine.iter().map(|r| r.rollouts).sum();
                cells.push(SweepCell {
                    task: task.name().to_string(),
                    arch: arch.name().to_string(),
                    fraction,
                    demos: mine.first().map_or(0, |r| r.demos),
                    per_seed: mine.iter().map(|r| r.successes as f64 / r.rollouts.max(1) as f64).collect(),
                    successes,
                    rollouts,
                    rate: successes as f64 / rollouts.max(1) as f64,
                    interval: wilson(successes, rollouts),
                });
            }
        }
    }
    let expert = recorded.iter().map(|(t, (_, ok))| (t.name().to_string(), *ok, config.demos)).collect();
    Ok(SweepReport { runs, cells, expert })
}

/// The pooled results as a Markdown table: one row per task and demonstration count, one
/// column per architecture (`rate [lo, hi]` over all seeds' rollouts, then the per-seed rates).
pub fn markdown_table(report: &SweepReport) -> String {
    let mut archs: Vec<&str> = Vec::new();
    for c in &report.cells {
        if !archs.contains(&c.arch.as_str()) {
            archs.push(&c.arch);
        }
    }
    let mut out = String::from("| task | demos |");
    for a in &archs {
        out.push_str(&format!(" BC-{} success [95% CI] | per seed |", a.to_uppercase()));
    }
    out.push_str("\n|---|---:|");
    for _ in &archs {
        out.push_str("---|---|");
    }
    out.push('\n');
    let mut keys: Vec<(String, f64, usize)> = Vec::new();
    for c in &report.cells {
        if !keys.iter().any(|k| k.0 == c.task && k.1 == c.fraction) {
            keys.push((c.task.clone(), c.fraction, c.demos));
        }
    }
    for (task, fraction, demos) in keys {
        out.push_str(&format!("| {task} | {demos} ({:.0}%) |", fraction * 100.0));
        for a in &archs {
            match report.cells.iter().find(|c| c.task == task && c.fraction == fraction && c.arch == *a) {
                Some(c) => {
                    let seeds: Vec<String> = c.per_seed.iter().map(|r| format!("{:.2}", r)).collect();
                    out.push_str(&format!(
                        " {:.2} [{:.2}, {:.2}] | {} |",
                        c.rate,
                        c.interval[0],
                        c.interval[1],
                        seeds.join(" / ")
                    ));
                }
                None => out.push_str(" – | – |"),
            }
        }
        out.push('\n');
    }
    out
}
