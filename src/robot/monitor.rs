//! Runtime monitoring of closed-loop rollouts: the LTLf properties of a spec file evaluated on
//! every rollout's trace, with the violations counted per property (`enap eval --monitor`).
//!
//! Use it to ask of a policy in closed loop what `enap check` asks of a model: "does every run
//! keep this safety property?" A rollout's trace has one position per step; at a position the
//! proposition named by the task's phase of that step holds (`"carry-red"`, `reach`; the ground
//! truth the simulator reports, so the expert, BC and ENAP policies are monitored alike), and
//! `"success"` holds at the last position of a successful episode. Properties are `ltlf:` lines
//! of a spec file (the finite-trace semantics of [`crate::check::ltlf`]); other kinds and other
//! atoms are refused with the line they are on.

use std::collections::BTreeSet;

use serde::Serialize;

use crate::check::ltlf::eval_on_trace;
use crate::check::spec::{Atom, Formula, Property, PropertyBody, PropertyKind, SpecError};

/// The proposition that holds at the last position of a successful rollout.
pub const SUCCESS: &str = "success";

/// One property under monitoring.
#[derive(Clone, Debug)]
struct Monitored {
    name: String,
    formula: Formula,
    atoms: Vec<Atom>,
}

/// The properties of a spec file, ready to be evaluated on rollouts of one task.
#[derive(Clone, Debug)]
pub struct RolloutMonitor {
    properties: Vec<Monitored>,
    phases: Vec<String>,
}

/// How often one property was violated.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PropertyCount {
    /// The property's name (or its formula when it has none).
    pub property: String,
    /// Rollouts that violate it.
    pub violations: usize,
    /// The first violating episode (0-based), if any.
    pub first_episode: Option<usize>,
}

impl RolloutMonitor {
    /// Monitors `properties` on rollouts of a task with these phase names.
    ///
    /// # Errors
    /// A property that is not `ltlf:`, or an atom other than a phase name or `"success"`, with
    /// its place in the spec file.
    pub fn new(properties: &[Property], phases: &[String]) -> Result<Self, SpecError> {
        let known: BTreeSet<&str> = phases.iter().map(String::as_str).chain([SUCCESS]).collect();
        let mut out = Vec::with_capacity(properties.len());
        for p in properties {
            let here = |m: String| p.origin.place(SpecError::at(p.text(), 0, p.text().len(), m));
            let formula = match (&p.kind, &p.body) {
                (PropertyKind::Ltlf, PropertyBody::Temporal(f)) => f,
                _ => {
                    return Err(here(format!(
                        "the rollout monitor checks `ltlf:` properties (rollouts are finite), not `{}:`",
                        p.kind.keyword()
                    )))
                }
            };
            let atoms = formula.formula.atoms();
            for a in &atoms {
                match a {
                    Atom::Prop(x) if known.contains(x.as_str()) => {}
                    other => {
                        return Err(here(format!(
                            "`{other}`: a rollout's positions hold the task's phases ({}) and \"{SUCCESS}\"",
                            phases.join(", ")
                        )))
                    }
                }
            }
            if atoms.len() > 64 {
                return Err(here(format!("{} atoms: the monitor takes at most 64 per property", atoms.len())));
            }
            let name = p.name.clone().unwrap_or_else(|| p.text().trim().to_string());
            out.push(Monitored { name, formula: formula.formula.clone(), atoms });
        }
        Ok(Self { properties: out, phases: phases.to_vec() })
    }

    /// The properties' names, in file order.
    pub fn names(&self) -> Vec<String> {
        self.properties.iter().map(|p| p.name.clone()).collect()
    }

    /// Which properties the rollout violates (in file order): `phases[t]` is the phase index of
    /// step t (`None`: unknown, no phase holds), `success` whether the episode succeeded.
    pub fn violated(&self, phases: &[Option<usize>], success: bool) -> Vec<bool> {
        self.properties
            .iter()
            .map(|p| {
                let bit_of = |a: &Atom| p.atoms.iter().position(|b| b == a).expect("an atom of the formula") as u32;
                let letters: Vec<u64> = phases
                    .iter()
                    .enumerate()
                    .map(|(t, ph)| {
                        p.atoms.iter().enumerate().fold(0u64, |bits, (i, a)| {
                            let holds = match a {
                                Atom::Prop(x) if x == SUCCESS => success && t + 1 == phases.len(),
                                Atom::Prop(x) => ph.and_then(|k| self.phases.get(k)).is_some_and(|n| n == x),
                                _ => false,
                            };
                            bits | (u64::from(holds) << i)
                        })
                    })
                    .collect();
                !eval_on_trace(&p.formula, &bit_of, &letters)
            })
            .collect()
    }
}

/// Counts violations over many rollouts.
#[derive(Clone, Debug)]
pub struct MonitorTally {
    monitor: RolloutMonitor,
    counts: Vec<PropertyCount>,
    episodes: usize,
}

impl MonitorTally {
    /// An empty tally for `monitor`.
    pub fn new(monitor: RolloutMonitor) -> Self {
        let counts = monitor
            .names()
            .into_iter()
            .map(|property| PropertyCount { property, violations: 0, first_episode: None })
            .collect();
        Self { monitor, counts, episodes: 0 }
    }

    /// Monitors the next rollout.
    pub fn add(&mut self, phases: &[Option<usize>], success: bool) {
        for (c, v) in self.counts.iter_mut().zip(self.monitor.violated(phases, success)) {
            if v {
                c.violations += 1;
                c.first_episode.get_or_insert(self.episodes);
            }
        }
        self.episodes += 1;
    }

    /// The counts, in file order.
    pub fn counts(&self) -> &[PropertyCount] {
        &self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::spec::parse_spec_file;
    use crate::robot::env::{Observation, Policy, PolicyError};
    use crate::robot::eval::{episode_seed, evaluate_task_monitored, rollout};
    use crate::robot::sim::{Expert, SimEnv, Task};

    fn monitor(task: Task, origin: &str, text: &str) -> MonitorTally {
        let props = parse_spec_file(origin, text).unwrap();
        let phases: Vec<String> = task.phases().iter().map(|s| s.to_string()).collect();
        MonitorTally::new(RolloutMonitor::new(&props, &phases).unwrap())
    }

    const SPECS: [(Task, &str, &str); 4] = [
        (Task::PickPlace, "pick_place_rollouts.spec", include_str!("../../specs/pick_place_rollouts.spec")),
        (Task::GraspRetry, "grasp_retry_rollouts.spec", include_str!("../../specs/grasp_retry_rollouts.spec")),
        (
            Task::DrawerSequence,
            "drawer_sequence_rollouts.spec",
            include_str!("../../specs/drawer_sequence_rollouts.spec"),
        ),
        (Task::PegInsert, "peg_insert_rollouts.spec", include_str!("../../specs/peg_insert_rollouts.spec")),
    ];

    /// Always still: never leaves the first phase.
    struct Idle;
    impl Policy for Idle {
        fn name(&self) -> &str {
            "idle"
        }
        fn reset(&mut self, _: u64) {}
        fn act(&mut self, _: &Observation) -> Result<Vec<f64>, PolicyError> {
            Ok(vec![0.0; 4])
        }
    }

    #[test]
    fn the_expert_keeps_every_safety_property_and_false_ones_are_counted() {
        let n = 20;
        for (task, origin, text) in SPECS {
            let mut tally = monitor(task, origin, text);
            let report = evaluate_task_monitored(task, &mut Expert::new(task), n, 3, |_| {}, Some(&mut tally)).unwrap();
            assert_eq!(report.successes, n, "{task:?}");
            for c in tally.counts() {
                let want = if c.property == "never_slips_to_reach" {
                    // Counted independently: the expert's episodes in which a lift is later
                    // followed by a reach (the same rollouts: same seeds).
                    let mut env = SimEnv::new(task);
                    let mut expert = Expert::new(task);
                    let (lift, reach) = (2, 0);
                    (0..n)
                        .filter(|&e| {
                            let s = episode_seed(3, e as u64);
                            let r = rollout(&mut env, &mut expert, s, s ^ crate::robot::eval::POLICY_SALT, e, false)
                                .unwrap();
                            let first_lift = r.phases.iter().position(|p| *p == Some(lift));
                            first_lift.is_some_and(|i| r.phases[i..].contains(&Some(reach)))
                        })
                        .count()
                } else {
                    0
                };
                assert_eq!(c.violations, want, "{task:?} {}", c.property);
            }
        }
    }

    #[test]
    fn a_policy_that_never_moves_violates_what_needs_progress() {
        let spec = "reaches_grasp: ltlf: F grasp\nsucceeds: ltlf: F success\nno_carry: ltlf: G !carry\n";
        let mut tally = monitor(Task::GraspRetry, "inline", spec);
        evaluate_task_monitored(Task::GraspRetry, &mut Idle, 3, 0, |_| {}, Some(&mut tally)).unwrap();
        let counts: Vec<(usize, Option<usize>)> =
            tally.counts().iter().map(|c| (c.violations, c.first_episode)).collect();
        assert_eq!(counts, [(3, Some(0)), (3, Some(0)), (0, None)]);
    }

    #[test]
    fn specs_the_monitor_cannot_check_are_refused_with_the_line() {
        let phases: Vec<String> = Task::PegInsert.phases().iter().map(|s| s.to_string()).collect();
        let cases = [
            ("ok: ltlf: G insert\nbad: ltl: G insert\n", "s.spec:2:"),
            ("x: ltlf: G (in = c3)\n", "`in = c3`: a rollout's positions hold the task's phases (approach, descend, search, insert) and \"success\""),
            ("x: ltlf: F lifted\n", "`\"lifted\"`"),
        ];
        for (text, want) in cases {
            let props = parse_spec_file("s.spec", text).unwrap();
            let err = RolloutMonitor::new(&props, &phases).unwrap_err().to_string();
            assert!(err.contains(want), "{err}");
        }
    }
}
