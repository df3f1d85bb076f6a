//! `enap metrics`: the ENAP paper's six structural metrics of a learned PMM.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::progress::Progress;
use crate::cli::sim::task_arg;
use crate::cli::CliError;
use crate::io::dataset::Dataset;
use crate::io::{load_model, save_model, AnyModel};
use crate::robot::eval::{evaluate_pmm, load_pmm_policy};
use crate::robot::metrics::{data_structure, label_phases, structural_metrics};
use crate::robot::Symbolizer;

/// Arguments of `enap metrics`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
SR (closed-loop success rate), SRN = SR / states, APF (MSE of a_base against the demonstrated
actions), LVR (self-loops / edges), CSS (cluster semantic separability, read without CLIP: see the
book's \"Tasks and closed-loop evaluation\"), ASD (mean distance between edges' mean actions).
SR and SRN need rollouts: give --task (and --symbolizer); without them they are null.

The demonstrations are replayed through the PMM: with `features` they are symbolized by
--symbolizer first. With --task and demonstrations that carry ground-truth phases (`enap sim
record`), `structure` reports whether the PMM's phase skeleton is isomorphic to the task's
automaton, and whether its phase quotient is the task's automaton or the runs' own phase automaton
(on the demonstrations, and on the rollouts).

--label-phases FILE writes the PMM with each state labelled by the proposition `phase_<name>` of
the ground-truth phase most demonstration steps taken from it carry (the replay above), so that
properties over the task's phases can be checked on the learned PMM with `enap check` (see the
specs/*_learned.spec files). The demonstrations must carry phases (`enap sim record`).

Examples:
  enap metrics --model pp.json --data demos.jsonl --symbolizer s.json --json
  enap metrics --model pp.json --data demos.jsonl --symbolizer s.json --task pick-place --episodes 100
  enap metrics --model pp.json --data demos.jsonl --symbolizer s.json --task pick-place --label-phases pp-phases.json")]
pub struct Args {
    /// The learned PMM.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// The demonstrations (.jsonl or .npz), with input symbols or with features.
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// The saved symbolizer (needed for features and for rollouts).
    #[arg(long, value_name = "FILE")]
    pub symbolizer: Option<PathBuf>,
    /// Roll the PMM controller out on this task for SR (and compare with its automaton).
    #[arg(long, value_name = "NAME")]
    pub task: Option<String>,
    /// Rollouts for SR.
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub episodes: usize,
    /// The seed of the rollouts.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Write the PMM with every state labelled by its majority ground-truth phase to this file.
    #[arg(long, value_name = "FILE")]
    pub label_phases: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `enap metrics`.
pub fn run(a: Args) -> Result<ExitCode, CliError> {
    crate::cli::refuse_clobber(
        &[("--model", &a.model), ("--data", &a.data)],
        &[("--label-phases", a.label_phases.as_deref())],
    )?;
    let task = a.task.as_deref().map(task_arg).transpose()?;
    let AnyModel::Pmm(pmm) = load_model(&a.model).map_err(CliError::bad_input)? else {
        return Err(CliError::bad_input(format!("{}: not a PMM", a.model.display())));
    };
    let mut data = Dataset::read(&a.data).map_err(CliError::bad_input)?;
    if data.symbols().is_none() {
        let path = a.symbolizer.as_ref().ok_or_else(|| {
            CliError::bad_input(format!(
                "{}: the steps have features, not symbols: give --symbolizer",
                a.data.display()
            ))
        })?;
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::bad_input(format!("{}: cannot read: {e}", path.display())))?;
        let s =
            Symbolizer::from_json_str(&text).map_err(|e| CliError::bad_input(format!("{}: {e}", path.display())))?;
        data = s.symbolize(data).map_err(|e| CliError::bad_input(format!("{}: {e}", a.data.display())))?;
    }
    let mut rollouts = None;
    if let Some(t) = task {
        if a.episodes == 0 {
            return Err(CliError::bad_input("--episodes 0: roll out at least one episode"));
        }
        let sym = a
            .symbolizer
            .as_ref()
            .ok_or_else(|| CliError::bad_input("--task needs --symbolizer (the PMM acts on symbolized features)"))?;
        let mut p = load_pmm_policy(t, &a.model, sym).map_err(CliError::bad_input)?;
        let bar = Progress::bar(a.episodes as u64, "rollouts", a.json);
        let r =
            evaluate_pmm(t, &mut p, a.episodes, a.seed, |n| bar.set_position(n as u64)).map_err(CliError::bad_input)?;
        bar.finish();
        rollouts = Some(r);
    }
    if let Some(out) = &a.label_phases {
        let own: Vec<String>;
        let phases: Vec<&str> = match task {
            Some(t) => t.phases().to_vec(),
            None => {
                own = data.phases().map(|(n, _)| n.symbols().to_vec()).unwrap_or_default();
                own.iter().map(String::as_str).collect()
            }
        };
        let labelled = label_phases(&pmm, &data, &phases)
            .map_err(|e| CliError::bad_input(format!("{}: {e}", a.data.display())))?
            .ok_or_else(|| {
                CliError::bad_input(format!(
                    "{}: --label-phases needs demonstrations with ground-truth phases (`enap sim record`)",
                    a.data.display()
                ))
            })?;
        save_model(&AnyModel::Pmm(labelled.0), out).map_err(CliError::failure)?;
    }
    let m = structural_metrics(&pmm, &data, rollouts.as_ref().map(|(r, _)| r.success_rate))
        .map_err(|e| CliError::bad_input(format!("{}: {e}", a.data.display())))?;
    let on_data = match task {
        Some(t) => {
            data_structure(&pmm, &data, t).map_err(|e| CliError::bad_input(format!("{}: {e}", a.data.display())))?
        }
        None => None,
    };
    if a.json {
        let mut v = serde_json::to_value(&m).expect("JSON");
        v["states"] = pmm.num_states().into();
        if let Some(s) = &on_data {
            v["structure"] = serde_json::to_value(s).expect("JSON");
        }
        if let Some((_, s)) = &rollouts {
            v["structure_rollouts"] = serde_json::to_value(s).expect("JSON");
        }
        outln!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
    } else {
        let f = |x: Option<f64>| x.map_or("null".to_string(), |v| format!("{v:.4}"));
        outln!("PMM {} ({} states) on {}", a.model.display(), pmm.num_states(), a.data.display());
        outln!(
            "SR  {}\nSRN {}\nAPF {}\nLVR {}\nCSS {}\nASD {}",
            f(m.SR),
            f(m.SRN),
            f(m.APF),
            f(m.LVR),
            f(m.CSS),
            f(m.ASD)
        );
        for (what, s) in [("demonstrations", on_data.as_ref()), ("rollouts", rollouts.as_ref().map(|(_, s)| s))] {
            if let Some(s) = s {
                outln!(
                    "structure on the {what}: skeleton {} states (truth {}), isomorphic: {}, phase quotient = task: {}, \
                     = the {what}' own: {}",
                    s.skeleton_states,
                    s.truth_states,
                    s.isomorphic,
                    s.quotient_isomorphic,
                    s.quotient_demonstrated
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
