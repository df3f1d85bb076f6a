//! The behaviour-cloning baseline experiment: closed-loop success of BC-MLP and BC-GRU against
//! the number of demonstrations, per simulator task.
//!
//! Use [`run_sweep`] to regenerate the book's table and plot (`enap bench bc` writes them). For
//! each task the scripted expert records `demos` demonstrations once; for each data fraction
//! and seed, a seeded random subset of that many episodes trains each architecture with its
//! default [`BcConfig`] (the seed also seeds the training), and the policy is rolled out for
//! `rollouts` episodes with the same evaluation seed for every configuration (so all policies
//! face the same layouts, none of them a training layout). Runs are independent and go in
//! parallel; the report does not depend on the number of threads (same configuration, same
//! bytes).

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use crate::io::dataset::Dataset;
use crate::robot::bc::{train_bc, BcArch, BcConfig, BcError};
use crate::robot::eval::{evaluate_task, record, wilson, EvalError};
use crate::robot::sim::Task;

/// Mixed into a run's seed to draw its subset of demonstrations.
const SUBSET_SALT: u64 = 0x00DA_7A5E;

/// Demonstrations a share of `demos` trains on: `round(fraction · demos)`, at least 1.
pub(crate) fn demos_at(demos: usize, fraction: f64) -> usize {
    ((fraction * demos as f64).round() as usize).clamp(1, demos.max(1))
}

/// The demonstrations seed `seed` trains on at `fraction` of `data`'s `demos` episodes, in
/// recorded order. [`crate::robot::enap_sweep`] draws through it too, so both experiments
/// train on the same subsets.
pub(crate) fn training_subset(data: &Dataset, demos: usize, fraction: f64, seed: u64) -> Dataset {
    let mut order: Vec<usize> = (0..data.num_episodes()).collect();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed ^ SUBSET_SALT));
    let mut subset = order[..demos_at(demos, fraction)].to_vec();
    subset.sort_unstable();
    data.select(&subset)
}

/// What to run.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SweepConfig {
    /// The tasks.
    pub tasks: Vec<Task>,
    /// The architectures.
    pub archs: Vec<BcArch>,
    /// Demonstrations recorded per task (the 100% point).
    pub demos: usize,
    /// Shares of `demos` to train on, each in (0, 1].
    pub fractions: Vec<f64>,
    /// Training seeds (each also draws its own subset of demonstrations).
    pub seeds: Vec<u64>,
    /// Closed-loop episodes per trained policy.
    pub rollouts: usize,
    /// Seed of the recorded demonstrations.
    pub record_seed: u64,
    /// Seed of the evaluation episodes (the same for every policy).
    pub eval_seed: u64,
    /// Most epochs, instead of each architecture's default.
    pub epochs: Option<usize>,
    /// Hidden width, instead of each architecture's default.
    pub hidden: Option<usize>,
}

impl Default for SweepConfig {
    /// The book's experiment: every task, both architectures, 400 demonstrations, 10/25/50/100%,
    /// seeds 0–2, 100 rollouts each, the default training settings.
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
            epochs: None,
            hidden: None,
        }
    }
}

impl SweepConfig {
    /// The training settings of one run.
    pub fn bc_config(&self, arch: BcArch, seed: u64) -> BcConfig {
        let mut c = BcConfig { seed, ..BcConfig::new(arch) };
        if let Some(e) = self.epochs {
            c.epochs = e;
        }
        if let Some(h) = self.hidden {
            c.hidden = h;
        }
        c
    }

    /// Demonstrations a fraction trains on: `round(fraction · demos)`, at least 1.
    pub fn demos_at(&self, fraction: f64) -> usize {
        demos_at(self.demos, fraction)
    }

    fn validate(&self) -> Result<(), BcError> {
        let bad = |m: &str| Err(BcError::Config(m.to_string()));
        if self.tasks.is_empty() || self.archs.is_empty() || self.fractions.is_empty() || self.seeds.is_empty() {
            return bad("a sweep needs at least one task, architecture, fraction and seed");
        }
        if self.demos == 0 || self.rollouts == 0 {
            return bad("a sweep needs at least one demonstration and one rollout");
        }
        if let Some(f) = self.fractions.iter().find(|f| !(**f > 0.0 && **f <= 1.0)) {
            return Err(BcError::Config(format!("a data fraction must be in (0, 1], got {f}")));
        }
        // Settings out of range are refused before anything is recorded.
        for &arch in &self.archs {
            self.bc_config(arch, 0).validate()?;
        }
        Ok(())
    }
}

/// One trained and evaluated policy.
#[derive(Clone, Debug, PartialEq, Serialize)]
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
    /// Epochs run.
    pub epochs_run: usize,
    /// The epoch whose weights were kept.
    pub best_epoch: usize,
    /// Successful rollouts.
    pub successes: usize,
    /// Rollouts.
    pub rollouts: usize,
}

/// The runs of one (task, architecture, fraction) pooled over seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepCell {
    /// Task name.
    pub task: String,
    /// `mlp` or `gru`.
    pub arch: String,
    /// Share of the demonstrations.
    pub fraction: f64,
    /// Demonstrations trained on.
    pub demos: usize,
    /// Success rate of each seed, in seed order.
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

/// The expert's record on one task's demonstrations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExpertRecord {
    /// Task name.
    pub task: String,
    /// Successful demonstrations.
    pub successes: usize,
    /// Demonstrations recorded.
    pub episodes: usize,
}

/// Everything a sweep measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepReport {
    /// Demonstrations recorded per task.
    pub demos: usize,
    /// Rollouts per trained policy.
    pub rollouts: usize,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// Seed of the recordings.
    pub record_seed: u64,
    /// Seed of the evaluations.
    pub eval_seed: u64,
    /// The expert's successes among the recorded demonstrations, per task.
    pub expert: Vec<ExpertRecord>,
    /// Pooled per (task, architecture, fraction), in task, architecture, fraction order.
    pub cells: Vec<SweepCell>,
    /// Every run, in task, architecture, fraction, seed order.
    pub runs: Vec<SweepRun>,
}

/// Why a sweep stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// Training failed or an option is out of range.
    #[error("{0}")]
    Train(#[from] BcError),
    /// Recording or a rollout failed.
    #[error("{task}: {error}")]
    Eval {
        /// The task.
        task: String,
        /// What happened.
        error: EvalError,
    },
}

/// Runs the experiment; `progress(run, done, total)` is called after each trained and evaluated
/// policy (from the worker threads, in completion order).
///
/// # Errors
/// [`SweepError::Train`] for settings out of range (checked before any work), or a failure of
/// training or evaluation.
pub fn run_sweep(
    config: &SweepConfig,
    progress: impl Fn(&SweepRun, usize, usize) + Sync,
) -> Result<SweepReport, SweepError> {
    config.validate()?;
    let recorded: Vec<_> = config
        .tasks
        .par_iter()
        .map(|&t| {
            record(t, config.demos, config.record_seed, |_| {})
                .map(|r| (t, r))
                .map_err(|error| SweepError::Eval { task: t.name().into(), error })
        })
        .collect::<Result<_, _>>()?;
    let mut jobs = Vec::new();
    for ti in 0..recorded.len() {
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
        .with_max_len(1)
        .map(|&(ti, arch, fraction, seed)| {
            let (task, (data, _)) = &recorded[ti];
            let k = config.demos_at(fraction);
            let subset = training_subset(data, config.demos, fraction, seed);
            let trained = train_bc(&subset, &config.bc_config(arch, seed), |_| {})?;
            let mut policy = trained.policy;
            let report = evaluate_task(*task, &mut policy, config.rollouts, config.eval_seed, |_| {})
                .map_err(|error| SweepError::Eval { task: task.name().into(), error })?;
            let run = SweepRun {
                task: task.name().to_string(),
                arch: arch.name().to_string(),
                fraction,
                demos: k,
                seed,
                epochs_run: trained.history.len(),
                best_epoch: trained.best_epoch,
                successes: report.successes,
                rollouts: report.episodes,
            };
            progress(&run, done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1, total);
            Ok(run)
        })
        .collect::<Result<_, SweepError>>()?;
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
                    demos: config.demos_at(fraction),
                    per_seed: mine.iter().map(|r| r.successes as f64 / r.rollouts as f64).collect(),
                    successes,
                    rollouts,
                    rate: successes as f64 / rollouts as f64,
                    interval: wilson(successes, rollouts),
                });
            }
        }
    }
    let expert = recorded
        .iter()
        .map(|(t, (_, ok))| ExpertRecord { task: t.name().to_string(), successes: *ok, episodes: config.demos })
        .collect();
    Ok(SweepReport {
        demos: config.demos,
        rollouts: config.rollouts,
        seeds: config.seeds.clone(),
        record_seed: config.record_seed,
        eval_seed: config.eval_seed,
        expert,
        cells,
        runs,
    })
}

fn arch_label(arch: &str) -> String {
    format!("BC-{}", arch.to_uppercase())
}

pub(crate) fn distinct<'a>(items: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for s in items {
        if !out.contains(&s) {
            out.push(s);
        }
    }
    out
}

/// The pooled results as a Markdown table: one row per task and demonstration count, one
/// column pair per architecture (`rate [lo, hi]` over all seeds' rollouts, then the per-seed
/// rates).
pub fn markdown_table(report: &SweepReport) -> String {
    let archs = distinct(report.cells.iter().map(|c| c.arch.as_str()));
    let mut out = String::from("| task | demos |");
    for a in &archs {
        out.push_str(&format!(" {} success [95% CI] | per seed |", arch_label(a)));
    }
    out.push_str("\n|---|---:|");
    for _ in &archs {
        out.push_str("---|---|");
    }
    out.push('\n');
    let mut keys: Vec<(&str, f64, usize)> = Vec::new();
    for c in &report.cells {
        if !keys.iter().any(|k| k.0 == c.task && k.1 == c.fraction) {
            keys.push((&c.task, c.fraction, c.demos));
        }
    }
    for (task, fraction, demos) in keys {
        out.push_str(&format!("| {task} | {demos} ({}%) |", fraction * 100.0));
        for a in &archs {
            match report.cells.iter().find(|c| c.task == task && c.fraction == fraction && c.arch == *a) {
                Some(c) => {
                    let seeds: Vec<String> = c.per_seed.iter().map(|r| format!("{r:.2}")).collect();
                    out.push_str(&format!(
                        " {:.3} [{:.3}, {:.3}] | {} |",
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

/// The report as pretty JSON (with a final newline).
pub fn to_json(report: &SweepReport) -> String {
    let mut s = serde_json::to_string_pretty(report).expect("a sweep report serialises");
    s.push('\n');
    s
}

/// The plot of success against data fraction: one panel per task, one line per architecture,
/// the pooled rate with its 95% Wilson interval as an error bar. An SVG document.
#[cfg(feature = "plot")]
pub fn svg_plot(report: &SweepReport) -> String {
    use plotters::prelude::*;
    let points: Vec<PlotPoint> = report
        .cells
        .iter()
        .map(|c| PlotPoint { task: &c.task, line: &c.arch, fraction: c.fraction, rate: c.rate, interval: c.interval })
        .collect();
    let style = PlotStyle {
        panel: (420, 300),
        colours: &[RGBColor(0x1f, 0x77, 0xb4), RGBColor(0xd6, 0x27, 0x28), RGBColor(0x2c, 0xa0, 0x2c)],
        spread: 0.012,
        legend: SeriesLabelPosition::LowerRight,
    };
    success_svg(report.demos, &points, arch_label, &style)
}

/// One point of a success plot: its panel (the task), its line, the data share, the pooled
/// success rate and its interval.
#[cfg(feature = "plot")]
pub(crate) struct PlotPoint<'a> {
    pub task: &'a str,
    pub line: &'a str,
    pub fraction: f64,
    pub rate: f64,
    pub interval: [f64; 2],
}

/// How a success plot looks: panel size, line colours (cycled), how far apart the lines' error
/// bars are shifted, and where the legend goes.
#[cfg(feature = "plot")]
pub(crate) struct PlotStyle {
    pub panel: (u32, u32),
    pub colours: &'static [plotters::style::RGBColor],
    pub spread: f64,
    pub legend: plotters::chart::SeriesLabelPosition,
}

/// Success against data share as an SVG document: one panel per task (two columns), one line per
/// `line` name (labelled by `label`), each point with its interval as an error bar. Shared by
/// the BC and the ENAP-against-BC sweeps.
#[cfg(feature = "plot")]
pub(crate) fn success_svg(
    demos: usize,
    points: &[PlotPoint],
    label: impl Fn(&str) -> String,
    style: &PlotStyle,
) -> String {
    use plotters::prelude::*;
    let tasks = distinct(points.iter().map(|p| p.task));
    let lines = distinct(points.iter().map(|p| p.line));
    let cols = tasks.len().clamp(1, 2);
    let rows = tasks.len().div_ceil(cols);
    let (w, h) = (style.panel.0 * cols as u32, style.panel.1 * rows as u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).expect("drawing into a string");
        let panels = root.split_evenly((rows, cols));
        for (task, area) in tasks.iter().zip(panels.iter()) {
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{task} ({demos} demos = 100%)"), ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(32)
                .y_label_area_size(40)
                .build_cartesian_2d(0.0f64..1.05, 0.0f64..1.02)
                .expect("a chart");
            chart
                .configure_mesh()
                .x_desc("share of the demonstrations")
                .y_desc("success rate")
                .x_labels(6)
                .y_labels(6)
                .light_line_style(WHITE)
                .draw()
                .expect("a mesh");
            for (li, line_name) in lines.iter().enumerate() {
                let colour = style.colours[li % style.colours.len()];
                let mine: Vec<&PlotPoint> = points.iter().filter(|p| p.task == *task && p.line == *line_name).collect();
                let line: Vec<(f64, f64)> = mine.iter().map(|p| (p.fraction, p.rate)).collect();
                chart
                    .draw_series(std::iter::once(PathElement::new(line, colour.stroke_width(2))))
                    .expect("a line")
                    .label(label(line_name))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
                // Shift the lines' bars apart a little so all stay visible.
                let dx = (li as f64 - (lines.len() as f64 - 1.0) / 2.0) * style.spread;
                for p in &mine {
                    let x = p.fraction + dx;
                    let bar = vec![(x, p.interval[0]), (x, p.interval[1])];
                    chart.draw_series(std::iter::once(PathElement::new(bar, colour.stroke_width(1)))).expect("a bar");
                    chart.draw_series(std::iter::once(Circle::new((x, p.rate), 3, colour.filled()))).expect("a point");
                }
            }
            chart
                .configure_series_labels()
                .position(style.legend.clone())
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK.mix(0.3))
                .draw()
                .expect("a legend");
        }
        root.present().expect("drawing into a string");
    }
    svg.push('\n');
    svg
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> SweepConfig {
        SweepConfig {
            tasks: vec![Task::PegInsert],
            archs: vec![BcArch::Mlp],
            demos: 6,
            fractions: vec![0.5, 1.0],
            seeds: vec![0, 1],
            rollouts: 3,
            epochs: Some(2),
            hidden: Some(8),
            ..SweepConfig::default()
        }
    }

    #[test]
    fn a_tiny_sweep_is_pooled_per_cell_and_the_same_twice() {
        let config = tiny();
        let a = run_sweep(&config, |_, _, _| {}).unwrap();
        assert_eq!(a.runs.len(), 4);
        assert_eq!(a.cells.len(), 2);
        assert_eq!(a.expert, vec![ExpertRecord { task: "peg-insert".into(), successes: 6, episodes: 6 }]);
        for c in &a.cells {
            assert_eq!(c.rollouts, 6);
            assert_eq!(c.per_seed.len(), 2);
            assert_eq!(c.interval, wilson(c.successes, 6));
        }
        assert_eq!((a.cells[0].demos, a.cells[1].demos), (3, 6));
        assert_eq!(a.runs.iter().map(|r| (r.demos, r.seed)).collect::<Vec<_>>(), [(3, 0), (3, 1), (6, 0), (6, 1)]);
        let b = run_sweep(&config, |_, _, _| {}).unwrap();
        assert_eq!(to_json(&a), to_json(&b));
        assert_eq!(markdown_table(&a), markdown_table(&b));
        let table = markdown_table(&a);
        assert!(table.starts_with("| task | demos | BC-MLP success [95% CI] | per seed |\n|---|---:|---|---|\n"));
        assert!(table.contains("| peg-insert | 3 (50%) |"), "{table}");
        #[cfg(feature = "plot")]
        {
            let svg = svg_plot(&a);
            assert_eq!(svg, svg_plot(&b));
            assert!(svg.starts_with("<svg") && svg.contains("BC-MLP"), "{}", &svg[..200.min(svg.len())]);
        }
    }

    #[test]
    fn settings_out_of_range_are_refused_before_any_work() {
        let err = |c: SweepConfig| run_sweep(&c, |_, _, _| {}).unwrap_err().to_string();
        assert_eq!(err(SweepConfig { fractions: vec![0.0], ..tiny() }), "a data fraction must be in (0, 1], got 0");
        assert_eq!(
            err(SweepConfig { seeds: vec![], ..tiny() }),
            "a sweep needs at least one task, architecture, fraction and seed"
        );
        assert_eq!(err(SweepConfig { epochs: Some(0), ..tiny() }), "the number of epochs must be at least 1");
    }
}
