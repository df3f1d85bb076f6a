//! A small, seeded, deterministic manipulation simulator with four tasks, their scripted noisy
//! experts and their ground-truth phase automata.
//!
//! Use it to record demonstrations (`enap sim record`), to roll policies out in closed loop
//! ([`crate::robot::eval`]) and to judge learned automata against the truth. Pure Rust, a step
//! takes well under a microsecond (see the `sim` benchmark).
//!
//! **The world** ([`world`]): a point gripper on a 1 m × 1 m table, moved by velocity actions
//! `[vx, vy, vz, grip]` (each clipped to ±1, ±1 = [`world::VMAX`] per step; `grip > 0` closes
//! the fingers), rigid coloured blocks, bins and goals (flat squares), a drawer that opens
//! towards −y, a button, a hole. Grasping, pressing and insertion are decided by distance
//! thresholds; a block let go falls onto the table (or into the open drawer).
//!
//! **Observations** ([`Task::feature_names`]): the gripper position, whether it is closed and
//! whether it holds something, then per object its position relative to the gripper, then
//! flags (colour one-hot, drawer opening, button pressed, peg contact). Continuous coordinates
//! carry Gaussian sensor noise of σ = [`SENSOR_NOISE`] drawn from the episode seed. Every
//! position is drawn anew per episode, so phases are not separable by position alone. With
//! [`SimEnv::with_render`] each observation also carries a 32 × 32 top-down RGB picture.
//!
//! **Phases**: every task names its phases ([`Task::phases`]); [`Env::phase`] reports the
//! phase of the current world state, computed from the world (not from the expert), so a
//! rollout of any policy is labelled. [`Task::automaton`] is the phase DFA of the task.

pub mod expert;
pub mod render;
pub mod task;
pub mod world;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

pub use expert::Expert;
pub use task::Task;

use crate::robot::env::{check_action, Env, EnvError, EnvSpec, Observation, StepInfo, Transition};
use task::TaskState;
use world::World;

/// The standard deviation of the sensor noise on continuous observation coordinates (metres).
pub const SENSOR_NOISE: f64 = 0.002;

/// A task of the simulator as an [`Env`].
#[derive(Clone, Debug)]
pub struct SimEnv {
    task: Task,
    spec: EnvSpec,
    world: World,
    state: TaskState,
    rng: ChaCha8Rng,
    steps: usize,
    running: bool,
    render: bool,
}

impl SimEnv {
    /// The environment of `task` (feature observations only).
    pub fn new(task: Task) -> Self {
        let spec = EnvSpec {
            name: task.name().to_string(),
            observation_dim: task.observation_dim(),
            action_dim: task.action_dim(),
            max_steps: task.max_steps(),
            phases: task.phases().iter().map(|s| s.to_string()).collect(),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let (world, state) = task::layout(task, &mut rng);
        Self { task, spec, world, state, rng, steps: 0, running: false, render: false }
    }

    /// The same environment, with (or without) a rendered picture in every observation.
    pub fn with_render(mut self, render: bool) -> Self {
        self.render = render;
        self
    }

    /// The task.
    pub fn task(&self) -> Task {
        self.task
    }

    /// The world as it is now (ground truth, for tests and pictures).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Retries (slips, failed insertions) so far in this episode.
    pub fn retries(&self) -> usize {
        self.state.retries
    }

    /// Pick-place only: whether the block is red, and where it is now: `Some(true)` in the
    /// bin of its colour, `Some(false)` in the other bin, `None` in neither.
    pub fn branch_outcome(&self) -> Option<(bool, Option<bool>)> {
        if self.task != Task::PickPlace {
            return None;
        }
        let b = self.world.block.as_ref()?;
        let red = b.colour == world::Colour::Red;
        let on_table = b.state == world::BlockState::Table;
        let in_bin = |i: usize| on_table && world::in_square(b.pos, self.state.bins[i], world::BIN_HALF);
        let (own, other) = if red { (0, 1) } else { (1, 0) };
        let place = if in_bin(own) {
            Some(true)
        } else if in_bin(other) {
            Some(false)
        } else {
            None
        };
        Some((red, place))
    }

    fn observe(&mut self) -> Observation {
        let mut features = Vec::with_capacity(self.spec.observation_dim);
        task::observe(self.task, &self.world, &self.state, &mut features);
        for r in task::noisy(self.task) {
            for x in &mut features[r.clone()] {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                *x += SENSOR_NOISE * n;
            }
        }
        let image = self.render.then(|| render::render(&self.world, &self.state));
        Observation { features, image }
    }
}

impl Env for SimEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> Observation {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        let (world, state) = task::layout(self.task, &mut self.rng);
        self.world = world;
        self.state = state;
        self.steps = 0;
        self.running = true;
        self.observe()
    }

    fn step(&mut self, action: &[f64]) -> Result<Transition, EnvError> {
        check_action(action, self.spec.action_dim)?;
        if !self.running {
            return Err(EnvError::NotRunning);
        }
        let ev = self.world.step(action);
        task::after_step(self.task, &mut self.world, &mut self.state, ev.grasped, &mut self.rng);
        self.steps += 1;
        let outcome = task::outcome(self.task, &self.world, &self.state);
        let success = outcome == Some(true);
        let done = outcome.is_some() || self.steps >= self.spec.max_steps;
        self.running = !done;
        let observation = self.observe();
        let info =
            StepInfo { phase: Some(task::phase(self.task, &self.world, &self.state)), retries: self.state.retries };
        Ok(Transition { observation, done, success, info })
    }

    fn phase(&self) -> Option<usize> {
        Some(task::phase(self.task, &self.world, &self.state))
    }

    fn renders(&self) -> bool {
        self.render
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::ops::equivalent;
    use crate::robot::env::Policy;

    /// Runs the expert for `episodes` seeded episodes; returns successes and every episode's
    /// phase word (one phase name per step).
    fn run_expert(task: Task, episodes: u64) -> (usize, Vec<Vec<String>>, usize) {
        let mut env = SimEnv::new(task);
        let mut expert = Expert::new(task);
        let (mut ok, mut words, mut retries) = (0, Vec::new(), 0);
        for e in 0..episodes {
            let mut obs = env.reset(1000 + e);
            expert.reset(5000 + e);
            let mut word = Vec::new();
            loop {
                word.push(task.phases()[env.phase().unwrap()].to_string());
                let a = expert.act(&obs).unwrap();
                let t = env.step(&a).unwrap();
                obs = t.observation;
                if t.done {
                    ok += t.success as usize;
                    retries += t.info.retries;
                    break;
                }
            }
            words.push(word);
        }
        (ok, words, retries)
    }

    fn check_task(task: Task, episodes: u64) -> usize {
        let (ok, words, retries) = run_expert(task, episodes);
        let rate = ok as f64 / episodes as f64;
        assert!(rate >= 0.98, "{}: expert success {ok}/{episodes}", task.name());
        let dfa = task.automaton();
        let mut seen = std::collections::BTreeSet::new();
        for w in &words {
            seen.extend(w.iter().cloned());
        }
        // Every phase occurs, and the automaton accepts the phase word of every successful
        // expert episode (a failed one may stop anywhere).
        assert_eq!(seen.len(), task.phases().len(), "{}: phases seen {seen:?}", task.name());
        let rejected: Vec<Vec<&String>> = words
            .iter()
            .filter(|w| !dfa.accepts(w).unwrap_or(false))
            .map(|w| {
                let mut c: Vec<&String> = w.iter().collect();
                c.dedup();
                c
            })
            .collect();
        assert_eq!(episodes as usize - rejected.len(), ok, "{}: rejected phase words {rejected:?}", task.name());
        retries
    }

    #[test]
    fn pick_place_expert_succeeds_and_takes_both_branches() {
        check_task(Task::PickPlace, 150);
        let (_, words, _) = run_expert(Task::PickPlace, 40);
        let red = words.iter().filter(|w| w.iter().any(|p| p == "carry-red")).count();
        assert!(red > 10 && red < 30, "red episodes: {red} of 40");
    }

    #[test]
    fn grasp_retry_expert_succeeds_and_retries() {
        let retries = check_task(Task::GraspRetry, 150);
        // Slips follow 30% of grasps: about 0.43 retries per episode.
        assert!(retries > 30, "retries: {retries}");
    }

    #[test]
    fn drawer_sequence_expert_succeeds() {
        check_task(Task::DrawerSequence, 100);
    }

    #[test]
    fn peg_insert_expert_succeeds_after_searching() {
        let retries = check_task(Task::PegInsert, 150);
        assert!(retries > 50, "retries: {retries}");
    }

    #[test]
    fn automata_are_minimal_and_distinct() {
        for t in Task::ALL {
            let d = t.automaton();
            let m = crate::automata::ops::minimize(&d);
            assert!(equivalent(&d, &m).unwrap());
            assert_eq!(crate::automata::DetMachine::num_states(&m), t.phases().len() + 1, "{}", t.name());
        }
    }

    #[test]
    fn same_seed_same_episode_and_bad_actions_are_refused() {
        let run = |seed| {
            let mut env = SimEnv::new(Task::GraspRetry);
            let mut ex = Expert::new(Task::GraspRetry);
            let mut obs = env.reset(seed);
            ex.reset(seed);
            let mut all = obs.features.clone();
            for _ in 0..50 {
                let t = env.step(&ex.act(&obs).unwrap()).unwrap();
                obs = t.observation;
                all.extend_from_slice(&obs.features);
                if t.done {
                    break;
                }
            }
            all
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
        let mut env = SimEnv::new(Task::PickPlace);
        assert_eq!(env.step(&[0.0; 4]), Err(EnvError::NotRunning));
        env.reset(1);
        assert!(matches!(env.step(&[0.0, f64::NAN, 0.0, 0.0]), Err(EnvError::NonFiniteAction { index: 1, .. })));
        assert!(matches!(env.step(&[0.0; 3]), Err(EnvError::ActionDim { expected: 4, got: 3 })));
    }
}
