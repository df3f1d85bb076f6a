//! The PMM recovery benchmark: sample episodes from random task PMMs ([`super::task`]), learn
//! them back, and score how often the learned PMM is isomorphic to the truth, the
//! total-variation error of δ and of the next-symbol frequencies on the matched states, and the
//! state-count error, as the episode count, action noise and symbol-flip rate vary (one axis
//! at a time around the base setting). `enap bench pmm` prints [`markdown`] of [`run_bench`].
//!
//! Learners ([`PmmLearner`]): Alergia on the observed symbols (the task data has no discrete
//! outputs, so IOAlergia reduces to it), and the extended L* (default thresholds) with each
//! encoder: `exact`, `window:1`, `window:2`, `random-rnn`, and `embeddings` fed the one-hot
//! true state (`ext-oracle`). Everything is seeded: the same sweep gives the same rows.

use std::fmt::Write as _;
use std::time::Instant;

use rayon::prelude::*;

use super::task::{random_task, SampleConfig, SampledEpisode, TaskClass, TaskConfig, TaskPmm};
use crate::automata::Pmm;
use crate::data::{Dataset, Episode, IoError, Step};
use crate::learn::alergia::{alergia_traces, AlergiaConfig, AlergiaError};
use crate::learn::compare::{delta_tv, input_frequencies, isomorphism, tv_distance};
use crate::learn::extended::{learn_pmm, EncoderSpec, ExtendedConfig, ExtendedError};

/// A learner of the benchmark (`--learners` of `enap bench pmm`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum PmmLearner {
    /// Alergia over the observed symbols.
    Alergia,
    /// Extended L* with the `exact` encoder.
    #[cfg_attr(feature = "cli", value(name = "ext-exact"))]
    ExtExact,
    /// Extended L* with `window:1`.
    #[cfg_attr(feature = "cli", value(name = "ext-window:1"))]
    ExtWindow1,
    /// Extended L* with `window:2`.
    #[cfg_attr(feature = "cli", value(name = "ext-window:2"))]
    ExtWindow2,
    /// Extended L* with the seeded random RNN.
    #[cfg_attr(feature = "cli", value(name = "ext-random-rnn"))]
    ExtRandomRnn,
    /// Extended L* with `embeddings` = one-hot of the true state (an oracle encoder: what the
    /// learner does when histories are perfectly summarised).
    #[cfg_attr(feature = "cli", value(name = "ext-oracle"))]
    ExtOracle,
}

impl PmmLearner {
    /// [`PmmLearner::ALL`] as `--learners` takes it (the default, shown comma-separated in `--help`).
    pub const ALL_NAMES: &'static str = "alergia,ext-exact,ext-window:1,ext-window:2,ext-random-rnn,ext-oracle";

    /// Every learner, in table order.
    pub const ALL: [PmmLearner; 6] = [
        PmmLearner::Alergia,
        PmmLearner::ExtExact,
        PmmLearner::ExtWindow1,
        PmmLearner::ExtWindow2,
        PmmLearner::ExtRandomRnn,
        PmmLearner::ExtOracle,
    ];

    /// Name in tables.
    pub fn name(self) -> &'static str {
        match self {
            PmmLearner::Alergia => "alergia",
            PmmLearner::ExtExact => "ext-exact",
            PmmLearner::ExtWindow1 => "ext-window:1",
            PmmLearner::ExtWindow2 => "ext-window:2",
            PmmLearner::ExtRandomRnn => "ext-random-rnn",
            PmmLearner::ExtOracle => "ext-oracle",
        }
    }

    /// The extended L* encoder (`None` for Alergia).
    pub fn encoder(self) -> Option<EncoderSpec> {
        match self {
            PmmLearner::Alergia => None,
            PmmLearner::ExtExact => Some(EncoderSpec::Exact),
            PmmLearner::ExtWindow1 => Some(EncoderSpec::Window(1)),
            PmmLearner::ExtWindow2 => Some(EncoderSpec::Window(2)),
            PmmLearner::ExtRandomRnn => Some(EncoderSpec::RandomRnn),
            PmmLearner::ExtOracle => Some(EncoderSpec::Embeddings),
        }
    }
}

/// The episodes as an extended-L* dataset (with the true state one-hot as `embedding` when
/// `oracle`).
pub fn to_dataset(truth: &TaskPmm, episodes: &[SampledEpisode], oracle: bool) -> Result<Dataset, IoError> {
    let n = truth.pmm.num_states();
    let eps = episodes
        .iter()
        .enumerate()
        .map(|(e, ep)| Episode {
            id: format!("ep{e}"),
            steps: (0..ep.symbols.len())
                .map(|t| Step {
                    input: Some(truth.pmm.inputs().symbol(ep.symbols[t]).clone()),
                    action: ep.actions[t].clone(),
                    features: None,
                    phase: None,
                    embedding: oracle.then(|| {
                        let mut v = vec![0.0f32; n];
                        v[ep.states[t].index()] = 1.0;
                        v
                    }),
                })
                .collect(),
        })
        .filter(|e| !e.steps.is_empty())
        .collect();
    Dataset::from_episodes(eps, "bench-pmm")
}

/// Why one learner failed on one sampled model of the benchmark.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BenchLearnError {
    /// Alergia refused the traces.
    #[error(transparent)]
    Alergia(#[from] AlergiaError),
    /// The sampled episodes did not form a dataset.
    #[error(transparent)]
    Dataset(#[from] IoError),
    /// The extended L* refused the dataset.
    #[error(transparent)]
    Extended(#[from] ExtendedError),
}

/// One point of the sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    /// Episodes sampled per model.
    pub episodes: usize,
    /// Action noise (standard deviation).
    pub noise: f64,
    /// Symbol-flip rate.
    pub flip: f64,
}

/// The scores of one learner on one model.
#[derive(Clone, Debug, PartialEq)]
pub struct Score {
    /// Learned state count.
    pub states: usize,
    /// Whether the learned PMM is isomorphic to the truth.
    pub isomorphic: bool,
    /// Mean TV error of δ over matched (state, symbol) pairs (isomorphic models only).
    pub delta_tv: Option<f64>,
    /// Mean TV error of the next-symbol frequencies over matched states (isomorphic only).
    pub input_tv: Option<f64>,
    /// Seconds spent learning.
    pub seconds: f64,
}

/// Learns one model with one learner.
///
/// `eps` is Alergia's Hoeffding parameter, `seed` the random RNN's seed.
pub fn learn(
    learner: PmmLearner,
    truth: &TaskPmm,
    episodes: &[SampledEpisode],
    eps: f64,
    seed: u64,
) -> Result<Pmm, BenchLearnError> {
    match learner {
        PmmLearner::Alergia => {
            let traces: Vec<_> = episodes.iter().map(|e| e.symbols.clone()).collect();
            let actions: Vec<_> = episodes.iter().map(|e| e.actions.clone()).collect();
            alergia_traces(truth.pmm.inputs(), &traces, &actions, &AlergiaConfig::with_eps(eps))
                .map(|r| r.model)
                .map_err(BenchLearnError::from)
        }
        ext => {
            let encoder = ext.encoder().expect("extended learners have an encoder");
            let data = to_dataset(truth, episodes, encoder == EncoderSpec::Embeddings)?;
            let config = ExtendedConfig { encoder, seed, ..ExtendedConfig::default() };
            Ok(learn_pmm(&data, &config)?.pmm)
        }
    }
}

/// Scores a learned PMM against the truth.
pub fn score(truth: &TaskPmm, learned: &Pmm, seconds: f64) -> Score {
    let map = isomorphism(learned, &truth.pmm);
    let (delta, input) = match &map {
        Some(m) => {
            let d = delta_tv(learned, &truth.pmm, m).map(|r| r.mean);
            let mut sum = 0.0;
            let mut n = 0usize;
            for q in learned.state_ids() {
                let t = &truth.input_dist[m.apply(q).index()];
                if t.is_empty() {
                    continue;
                }
                let l = input_frequencies(learned, q).into_iter().map(|(i, p)| (learned.inputs().symbol(i).clone(), p));
                let t = t.iter().map(|&(i, p)| (truth.pmm.inputs().symbol(i).clone(), p));
                sum += tv_distance(l, t);
                n += 1;
            }
            (d, (n > 0).then(|| sum / n as f64))
        }
        None => (None, None),
    };
    Score { states: learned.num_states(), isomorphic: map.is_some(), delta_tv: delta, input_tv: input, seconds }
}

/// A row of the result table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Task class.
    pub class: TaskClass,
    /// The sweep point.
    pub setting: Setting,
    /// Learner name.
    pub learner: &'static str,
    /// Models scored.
    pub models: usize,
    /// Isomorphic models.
    pub isomorphic: usize,
    /// Learning failures (errors), counted as not isomorphic.
    pub failures: usize,
    /// Mean |learned states − true states|.
    pub state_error: f64,
    /// Mean δ TV over isomorphic models.
    pub delta_tv: Option<f64>,
    /// Mean next-symbol TV over isomorphic models.
    pub input_tv: Option<f64>,
    /// Mean seconds per learning run.
    pub seconds: f64,
}

fn mix(a: u64, b: u64) -> u64 {
    // SplitMix64 finaliser over a combination: distinct, well-spread seeds per (a, b).
    let mut z = a.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(b).wrapping_add(0x632B_E59B_D9B4_E019);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn mean(xs: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// The benchmark's parameters (what `enap bench pmm` takes as arguments).
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// Seed of everything (task PMMs, episodes, learners).
    pub seed: u64,
    /// Random task PMMs per class and setting.
    pub models: usize,
    /// Task classes, in table order.
    pub classes: Vec<TaskClass>,
    /// Learners, in table order.
    pub learners: Vec<PmmLearner>,
    /// Episode count of the base setting.
    pub base_episodes: usize,
    /// Episode counts to sweep (noise-free).
    pub episodes: Vec<usize>,
    /// Action-noise standard deviations to sweep (with the base episode count).
    pub noise: Vec<f64>,
    /// Symbol-flip rates to sweep (with the base episode count).
    pub flip: Vec<f64>,
    /// Alergia's Hoeffding eps.
    pub eps: f64,
}

/// The sweep: the base setting, then each axis varied alone.
pub fn settings(args: &Sweep) -> Vec<Setting> {
    let base = Setting { episodes: args.base_episodes, noise: 0.0, flip: 0.0 };
    let mut out = vec![base];
    let mut push = |s: Setting| {
        if !out.contains(&s) {
            out.push(s);
        }
    };
    for &e in &args.episodes {
        push(Setting { episodes: e, ..base });
    }
    for &n in &args.noise {
        push(Setting { noise: n, ..base });
    }
    for &f in &args.flip {
        push(Setting { flip: f, ..base });
    }
    out
}

/// Runs the whole benchmark and returns its rows (in class, setting, learner order).
/// `progress` is called once per (class, setting, model) done, from any thread.
pub fn run_bench(args: &Sweep, progress: &(dyn Fn() + Sync)) -> Vec<Row> {
    let settings = settings(args);
    let mut rows = Vec::new();
    for (ci, &class) in args.classes.iter().enumerate() {
        let cfg = TaskConfig { class, ..TaskConfig::default() };
        let truths: Vec<TaskPmm> =
            (0..args.models).map(|j| random_task(&cfg, mix(mix(args.seed, ci as u64), j as u64))).collect();
        for (si, setting) in settings.iter().enumerate() {
            let sample = SampleConfig {
                episodes: setting.episodes,
                action_noise: setting.noise,
                flip_rate: setting.flip,
                max_len: 200,
            };
            let per_model: Vec<Vec<Result<Score, BenchLearnError>>> = truths
                .par_iter()
                .enumerate()
                .map(|(j, truth)| {
                    let data = truth.sample(&sample, mix(mix(args.seed ^ 0x5A5A, si as u64), j as u64));
                    let scores = args
                        .learners
                        .iter()
                        .map(|&l| {
                            let t0 = Instant::now();
                            let learned = learn(l, truth, &data, args.eps, args.seed)?;
                            Ok(score(truth, &learned, t0.elapsed().as_secs_f64()))
                        })
                        .collect();
                    progress();
                    scores
                })
                .collect();
            for (li, &learner) in args.learners.iter().enumerate() {
                let ok: Vec<&Score> = per_model.iter().filter_map(|s| s[li].as_ref().ok()).collect();
                let iso: Vec<&&Score> = ok.iter().filter(|s| s.isomorphic).collect();
                rows.push(Row {
                    class,
                    setting: *setting,
                    learner: learner.name(),
                    models: truths.len(),
                    isomorphic: iso.len(),
                    failures: truths.len() - ok.len(),
                    state_error: mean(
                        ok.iter().zip(&truths).map(|(s, t)| (s.states as f64 - t.pmm.num_states() as f64).abs()),
                    )
                    .unwrap_or(0.0),
                    delta_tv: mean(iso.iter().filter_map(|s| s.delta_tv)),
                    input_tv: mean(iso.iter().filter_map(|s| s.input_tv)),
                    seconds: mean(ok.iter().map(|s| s.seconds)).unwrap_or(0.0),
                });
            }
        }
    }
    rows
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".to_string(), |v| format!("{v:.4}"))
}

/// The rows as a Markdown table.
pub fn markdown(rows: &[Row], timing: bool) -> String {
    let mut s =
        String::from("| class | episodes | noise | flip | learner | isomorphic | state err | δ TV | P(σ|q) TV |");
    s.push_str(if timing { " seconds |\n" } else { "\n" });
    s.push_str("|---|---:|---:|---:|---|---:|---:|---:|---:|");
    s.push_str(if timing { "---:|\n" } else { "\n" });
    for r in rows {
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {}/{} ({:.0}%) | {:.2} | {} | {} |",
            r.class.name(),
            r.setting.episodes,
            r.setting.noise,
            r.setting.flip,
            r.learner,
            r.isomorphic,
            r.models,
            100.0 * r.isomorphic as f64 / r.models.max(1) as f64,
            r.state_error,
            opt(r.delta_tv),
            opt(r.input_tv)
        );
        if timing {
            let _ = write!(s, " {:.4} |", r.seconds);
        }
        s.push('\n');
    }
    s
}

/// The rows as CSV (one header line).
pub fn csv(rows: &[Row], timing: bool) -> String {
    let mut s =
        String::from("class,episodes,noise,flip,learner,models,isomorphic,failures,state_error,delta_tv,input_tv");
    s.push_str(if timing { ",seconds\n" } else { "\n" });
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{:.4},{},{}",
            r.class.name(),
            r.setting.episodes,
            r.setting.noise,
            r.setting.flip,
            r.learner,
            r.models,
            r.isomorphic,
            r.failures,
            r.state_error,
            r.delta_tv.map_or(String::new(), |v| format!("{v:.6}")),
            r.input_tv.map_or(String::new(), |v| format!("{v:.6}"))
        );
        if timing {
            let _ = write!(s, ",{:.6}", r.seconds);
        }
        s.push('\n');
    }
    s
}
