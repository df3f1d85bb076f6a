//! `enap bench pmm-scale`: how the extended L* scales with the number of steps, on the
//! workload of [`crate::bench::scale`]. Reports, per size, the seconds of the learner
//! (normalising included; generating excluded), the states found, and the process's peak
//! resident memory so far (`VmHWM`, Linux). Optionally it also times the naive closedness loop
//! on the sizes up to `--naive-max`.

use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::Instant;

use serde_json::json;

use crate::bench::scale::{generate, naive_closure, ScaleData};
use crate::cli::CliError;
use crate::learn::extended::{learn_from_embeddings, ExtendedConfig, HistoryEmbeddings};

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
