//! Structure recovery stage by stage: which step of the ENAP pipeline loses the task's phase
//! structure (`enap bench structure`; the book's "Structure recovery, stage by stage").
//!
//! Use [`run_structure_study`] to learn PMMs from recorded demonstrations with more and more of
//! the pipeline put back, and ask of each whether its states are the task's phases
//! ([`crate::robot::metrics::run_structure`]):
//!
//! - [`Stage::Oracle`]: no learning, a PMM whose states are exactly the recorded phases (the
//!   best any learner can do on these demonstrations: the measure's ceiling);
//! - [`Stage::Phases`]: the ground-truth phases as the input symbols, then the extended L* with
//!   the configured history encoder (is the learner or its encoder at fault?);
//! - [`Stage::Enap`]: the symbolizer (HDBSCAN on the features) and the extended L*, as `enap
//!   train enap` extracts the structure without EM;
//! - [`Stage::Em`]: the same after EM co-training of the feature encoder (the structure of the
//!   last E-step, the one the policy keeps).
//!
//! Seed s records its own demonstrations (record seed s) and seeds training with s, so the seeds
//! are independent datasets. Deterministic: the same configuration gives the same report.

use rayon::prelude::*;
use serde::Serialize;

use super::em::EmConfig;
use super::enap::{extract, train_enap, EnapConfig, EnapError};
use super::eval::record;
use super::history_rnn::{train_rnn_encoder, RnnEncoderConfig};
use super::metrics::{adjusted_rand_index, data_structure, run_structure, LabelledRun, Structure};
use super::sim::Task;
use crate::automata::{Alphabet, StateId, SymbolIdx};
use crate::data::Dataset;
use crate::learn::extended::{learn_pmm, learn_pmm_with, EncoderSpec, ExtendedConfig, RnnSource};

/// One stage of the study (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// States = the recorded phases.
    Oracle,
    /// Ground-truth phase symbols into the extended L*.
    Phases,
    /// HDBSCAN symbols into the extended L* (no EM).
    Enap,
    /// After EM co-training.
    Em,
}

named_choices!("stage", Stage { Oracle => "oracle", Phases => "phases", Enap => "enap", Em => "em" });

impl Stage {
    /// Every stage, in pipeline order.
    pub const ALL: [Stage; 4] = [Stage::Oracle, Stage::Phases, Stage::Enap, Stage::Em];
}

/// What to run. [`Default`]: all four tasks and stages, seeds 0–4, 400 demonstrations, the
/// defaults of `enap train enap` (and of `EmConfig` for the EM stage).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct StudyConfig {
    /// Tasks.
    pub tasks: Vec<Task>,
    /// Seeds (each records its own demonstrations and seeds training).
    pub seeds: Vec<u64>,
    /// Demonstrations recorded per task and seed.
    pub demos: usize,
    /// Stages.
    pub stages: Vec<Stage>,
    /// The ENAP settings (symbolizer, extended L*, history encoder; EM for [`Stage::Em`], where
    /// `None` means [`EmConfig::default`]). Its seed is replaced by each run's.
    pub enap: EnapConfig,
}

impl Default for StudyConfig {
    fn default() -> Self {
        Self {
            tasks: Task::ALL.to_vec(),
            seeds: (0..5).collect(),
            demos: 400,
            stages: Stage::ALL.to_vec(),
            enap: EnapConfig::default(),
        }
    }
}

/// One learned structure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyRun {
    /// The task's name.
    pub task: String,
    /// The seed.
    pub seed: u64,
    /// The stage's name.
    pub stage: &'static str,
    /// Input symbols (the phases, or the symbolizer's).
    pub symbols: usize,
    /// Adjusted Rand index between the symbols and the phases (`None` for the oracle).
    pub ari: Option<f64>,
    /// Structure recovery on the demonstrations.
    pub structure: Structure,
}

/// The runs, in the order task, seed, stage.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyReport {
    /// Demonstrations per task and seed.
    pub demos: usize,
    /// Every run.
    pub runs: Vec<StudyRun>,
}

fn phase_indices(data: &Dataset, task: Task) -> Vec<usize> {
    let (names, phases) = data.phases().expect("recorded demonstrations carry phases");
    let index: Vec<usize> = names
        .symbols()
        .iter()
        .map(|n| task.phases().iter().position(|p| p == n).expect("a phase of the task"))
        .collect();
    phases.iter().map(|p| index[p.index()]).collect()
}

/// The demonstrations with their ground-truth phases as the input symbols (named as the task
/// names them).
pub fn phase_symbols(data: &Dataset, task: Task) -> Result<Dataset, EnapError> {
    let alphabet = Alphabet::new(task.phases().iter().map(|s| s.to_string()));
    let symbols = phase_indices(data, task).into_iter().map(|p| SymbolIdx(p as u32)).collect();
    data.clone().with_symbols(alphabet, symbols).map_err(EnapError::Data)
}

/// The runs of a PMM whose states are exactly the recorded phases.
pub fn oracle_runs(data: &Dataset, task: Task) -> Vec<LabelledRun> {
    let phases = phase_indices(data, task);
    data.episodes()
        .map(|ep| {
            let ps: Vec<usize> = ep.rows().map(|r| phases[r]).collect();
            LabelledRun {
                states: ps.iter().map(|&p| StateId(p as u32)).collect(),
                success: ps.last() == Some(&task.final_phase()),
                phases: ps,
            }
        })
        .collect()
}

fn learn_err(e: impl std::fmt::Display) -> EnapError {
    EnapError::Learn(e.to_string())
}

fn one(task: Task, seed: u64, stage: Stage, data: &Dataset, config: &StudyConfig) -> Result<StudyRun, EnapError> {
    let phases = phase_indices(data, task);
    let ari = |symbols: &[SymbolIdx]| {
        let s: Vec<usize> = symbols.iter().map(|s| s.index()).collect();
        Some(adjusted_rand_index(&s, &phases))
    };
    let enap = EnapConfig { seed, ..config.enap.clone() };
    let (symbols, ari, structure) = match stage {
        Stage::Oracle => {
            let p = task.phases().len();
            (p, None, run_structure(p, task, &oracle_runs(data, task)))
        }
        Stage::Phases => {
            let sd = phase_symbols(data, task)?;
            let pmm_config = ExtendedConfig { seed, ..enap.pmm.clone() };
            let learned = match &enap.encoder {
                Some(EncoderSpec::Rnn(RnnSource::Train)) => {
                    let rnn = RnnEncoderConfig { seed, ..enap.rnn.clone() };
                    let file = train_rnn_encoder(&sd, &rnn).map_err(learn_err)?.encoder;
                    learn_pmm_with(&sd, &file.encoder("rnn:train"), &pmm_config)
                }
                other => learn_pmm(
                    &sd,
                    &ExtendedConfig { encoder: other.clone().unwrap_or(EncoderSpec::Window(1)), ..pmm_config },
                ),
            }
            .map_err(learn_err)?;
            let s = data_structure(&learned.pmm, &sd, task).map_err(learn_err)?.expect("phases");
            (task.phases().len(), Some(1.0), s)
        }
        Stage::Enap => {
            let ex = extract(data, &enap)?;
            let s = data_structure(&ex.pmm, &ex.symbolized, task).map_err(learn_err)?.expect("phases");
            (ex.fit.symbolizer.inputs().len(), ari(&ex.fit.symbols), s)
        }
        Stage::Em => {
            let em = enap.em.clone().unwrap_or_default();
            let trained = train_enap(data, &EnapConfig { em: Some(EmConfig { task: Some(task), ..em }), ..enap })?;
            let report = trained.em.expect("EM was on");
            let last = report.rounds.last().expect("at least one round");
            (last.symbols, last.ari, last.structure.clone().expect("the task is given"))
        }
    };
    Ok(StudyRun { task: task.name().into(), seed, stage: stage.name(), symbols, ari, structure })
}

/// Runs the study: records the demonstrations of every task and seed, then every stage on them
/// (runs in parallel; the report does not depend on the thread count). `progress` is called
/// after each run with (run, done, total).
///
/// # Errors
/// The first failure of recording or learning (e.g. HDBSCAN finding no cluster).
pub fn run_structure_study(
    config: &StudyConfig,
    progress: impl Fn(&StudyRun, usize, usize) + Sync,
) -> Result<StudyReport, EnapError> {
    let jobs: Vec<(Task, u64, Stage)> = config
        .tasks
        .iter()
        .flat_map(|&t| config.seeds.iter().flat_map(move |&s| config.stages.iter().map(move |&g| (t, s, g))))
        .collect();
    let datasets: Vec<((Task, u64), Dataset)> = config
        .tasks
        .iter()
        .flat_map(|&t| config.seeds.iter().map(move |&s| (t, s)))
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|(t, s)| {
            record(t, config.demos, s, |_| {}).map(|(d, _)| ((t, s), d)).map_err(|e| EnapError::Learn(e.to_string()))
        })
        .collect::<Result<_, _>>()?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let runs = jobs
        .par_iter()
        .map(|&(t, s, g)| {
            let data = &datasets.iter().find(|(k, _)| *k == (t, s)).expect("recorded").1;
            let run = one(t, s, g, data, config)?;
            let n = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            progress(&run, n, jobs.len());
            Ok(run)
        })
        .collect::<Result<Vec<_>, EnapError>>()?;
    Ok(StudyReport { demos: config.demos, runs })
}

/// The report as a Markdown table: per task and stage, how many seeds' skeletons are
/// isomorphic to the task automaton, how many phase quotients are the task automaton and the
/// demonstrations' phase automaton, the mean PMM states and minimised skeleton states, and the
/// mean ARI of the symbols.
pub fn study_table(report: &StudyReport) -> String {
    let mut out = String::from(
        "| task | stage | seeds | isomorphic | quotient = task | quotient = demonstrated | PMM states | skeleton states | symbols | ARI |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut keys: Vec<(&str, &str)> = Vec::new();
    for r in &report.runs {
        if !keys.contains(&(r.task.as_str(), r.stage)) {
            keys.push((r.task.as_str(), r.stage));
        }
    }
    for (task, stage) in keys {
        let rs: Vec<&StudyRun> = report.runs.iter().filter(|r| r.task == task && r.stage == stage).collect();
        let n = rs.len();
        let count = |f: fn(&Structure) -> bool| rs.iter().filter(|r| f(&r.structure)).count();
        let mean = |f: &dyn Fn(&StudyRun) -> f64| rs.iter().map(|r| f(r)).sum::<f64>() / n as f64;
        let ari: Vec<f64> = rs.iter().filter_map(|r| r.ari).collect();
        out += &format!(
            "| {task} | {stage} | {n} | {}/{n} | {}/{n} | {}/{n} | {:.1} | {:.1} | {:.1} | {} |\n",
            count(|s| s.isomorphic),
            count(|s| s.quotient_isomorphic),
            count(|s| s.quotient_demonstrated),
            mean(&|r| r.structure.states as f64),
            mean(&|r| r.structure.skeleton_states as f64),
            mean(&|r| r.symbols as f64),
            if ari.is_empty() {
                "–".to_string()
            } else {
                format!("{:.3}", ari.iter().sum::<f64>() / ari.len() as f64)
            },
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_oracle_is_the_ceiling_and_phase_symbols_keep_the_phases() {
        let config = StudyConfig {
            tasks: vec![Task::DrawerSequence],
            seeds: vec![3],
            demos: 6,
            stages: vec![Stage::Oracle, Stage::Phases],
            ..StudyConfig::default()
        };
        let report = run_structure_study(&config, |_, _, _| {}).unwrap();
        let [oracle, phases] = &report.runs[..] else { panic!("{report:?}") };
        // The oracle's states are the phases: every reading recovers the linear task.
        assert_eq!(oracle.stage, "oracle");
        let s = &oracle.structure;
        assert!(s.isomorphic && s.quotient_isomorphic && s.quotient_demonstrated, "{s:?}");
        assert_eq!((s.states, s.skeleton_states, oracle.ari), (5, 6, None));
        // From the phases as symbols the extended L* gives each phase entry and exit states: the
        // quotient is the task, the strict skeleton is not.
        let s = &phases.structure;
        assert!(!s.isomorphic && s.quotient_isomorphic && s.quotient_demonstrated, "{s:?}");
        assert!(s.states > 5 && phases.ari == Some(1.0), "{phases:?}");
        // Same configuration, same report; the table counts per task and stage.
        assert_eq!(run_structure_study(&config, |_, _, _| {}).unwrap(), report);
        let table = study_table(&report);
        assert!(table.contains("| drawer-sequence | oracle | 1 | 1/1 | 1/1 | 1/1 | 5.0 | 6.0 | 5.0 | – |"), "{table}");
    }
}
