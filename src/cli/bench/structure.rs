//! `enap bench structure`: structure recovery stage by stage ([`crate::robot::structure_study`]):
//! the Markdown table on standard output, every run as JSON to a file.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::progress::Progress;
use crate::cli::sim::task_arg;
use crate::cli::CliError;
use crate::learn::extended::EncoderSpec;
use crate::robot::em::EmConfig;
use crate::robot::enap::EnapConfig;
use crate::robot::structure_study::{run_structure_study, study_table, Stage, StudyConfig};

/// Arguments of `enap bench structure`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
For each task and seed the expert records --demos demonstrations (record seed = the seed), and
each stage learns a structure from them: `oracle` (a PMM whose states are the recorded phases:
the ceiling), `phases` (the phases as input symbols into the extended L*), `enap` (HDBSCAN
symbols into the extended L*, as `enap train enap` without EM), `em` (after --em-rounds of EM).
Prints, per task and stage, how many seeds' phase skeletons are isomorphic to the task automaton,
how many phase quotients are the task automaton and the demonstrations' own phase automaton, the
mean PMM and skeleton states, symbols and ARI against the phases. No rollouts. The same
arguments give the same bytes.

Examples:
  enap bench structure --json structure.json
  enap bench structure --tasks drawer-sequence --stages phases,enap --seeds 0 --demos 100")]
pub struct Args {
    /// Tasks, comma-separated [default: all four].
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub tasks: Vec<String>,
    /// Seeds, comma-separated (each records its own demonstrations).
    #[arg(long, value_delimiter = ',', default_value = "0,1,2,3,4", value_name = "S,...")]
    pub seeds: Vec<u64>,
    /// Demonstrations recorded per task and seed.
    #[arg(long, default_value_t = 400, value_name = "N")]
    pub demos: usize,
    /// Stages, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "oracle,phases,enap,em",
        value_name = "oracle|phases|enap|em,..."
    )]
    pub stages: Vec<Stage>,
    /// History encoder of the extended L* [default: window:1].
    #[arg(long, value_parser = |s: &str| s.parse::<EncoderSpec>(), value_name = "ENCODER")]
    pub encoder: Option<EncoderSpec>,
    /// τ_sim of the extended L*.
    #[arg(long, default_value_t = 0.6, value_name = "F")]
    pub tau_sim: f32,
    /// Re-cluster with K-means at HDBSCAN's cluster count.
    #[arg(long)]
    pub kmeans: bool,
    /// EM rounds (M-steps) of the `em` stage.
    #[arg(long, default_value_t = 3, value_name = "K")]
    pub em_rounds: usize,
    /// EM: passes over the training steps in each M-step.
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub em_epochs: usize,
    /// EM: weight λ of L_center.
    #[arg(long, default_value_t = 0.1, value_name = "F")]
    pub em_lambda: f64,
    /// Also write every run as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Print one line per finished run on standard error (instead of a progress bar).
    #[arg(long)]
    pub log: bool,
}

impl Args {
    /// The study these arguments ask for.
    pub fn config(&self) -> Result<StudyConfig, CliError> {
        let tasks = if self.tasks.is_empty() {
            crate::robot::sim::Task::ALL.to_vec()
        } else {
            self.tasks.iter().map(|t| task_arg(t)).collect::<Result<_, _>>()?
        };
        if self.demos == 0 || self.seeds.is_empty() || self.stages.is_empty() || self.em_rounds == 0 {
            return Err(CliError::bad_input("--demos, --seeds, --stages and --em-rounds must not be empty or 0"));
        }
        let d = EnapConfig::default();
        let em = EmConfig::default();
        let enap = EnapConfig {
            pmm: crate::learn::extended::ExtendedConfig { tau_sim: self.tau_sim, ..d.pmm.clone() },
            encoder: self.encoder.clone(),
            symbolizer: crate::robot::SymbolizerConfig { kmeans: self.kmeans, ..d.symbolizer.clone() },
            em: Some(EmConfig { rounds: self.em_rounds, epochs: self.em_epochs, lambda_center: self.em_lambda, ..em }),
            ..d
        };
        Ok(StudyConfig { tasks, seeds: self.seeds.clone(), demos: self.demos, stages: self.stages.clone(), enap })
    }
}

/// Runs `enap bench structure`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let config = args.config()?;
    let total = config.tasks.len() * config.seeds.len() * config.stages.len();
    let bar = Progress::bar(total as u64, "runs", args.log);
    let start = std::time::Instant::now();
    let report = run_structure_study(&config, |r, done, total| {
        bar.set_position(done as u64);
        if args.log {
            eprintln!(
                "[{done}/{total} {:.0}s] {} seed {} {}: {} states, skeleton {}{}, quotient {}/{}",
                start.elapsed().as_secs_f64(),
                r.task,
                r.seed,
                r.stage,
                r.structure.states,
                r.structure.skeleton_states,
                if r.structure.isomorphic { " iso" } else { "" },
                r.structure.quotient_isomorphic,
                r.structure.quotient_demonstrated
            );
        }
    })
    .map_err(CliError::bad_input)?;
    bar.finish();
    if let Some(p) = &args.json {
        let text = serde_json::to_string_pretty(&report).expect("serialisable") + "\n";
        crate::cli::write_report(p, text, "report")?;
    }
    out!("{}", study_table(&report));
    Ok(ExitCode::SUCCESS)
}
