//! The seam between environments and policies, in the spirit of Gymnasium: an [`Env`] is reset
//! with a seed and stepped with continuous actions; a [`Policy`] maps observations to actions.
//!
//! Use these traits to plug your own environment or controller into enap's recording and
//! closed-loop evaluation: the built-in simulator tasks implement
//! [`Env`], and every controller enap can evaluate (the scripted experts, the PMM controller,
//! behaviour-cloning networks) implements [`Policy`]. Evaluation talks to both through these
//! traits only.
//!
//! **Value types.** Observations and actions are flat `f64` vectors, the same element type as
//! the dataset's `features` and `action` columns ([`crate::io::dataset`]), so a recorded step is
//! written without conversion. An [`Observation`] carries the feature vector and, when the
//! environment renders, a small RGB [`Image`]. An action is a `&[f64]` of length
//! [`EnvSpec::action_dim`]. The meaning of each coordinate is the environment's (the simulator
//! documents its layout per task).

use std::fmt;

/// What an environment is: its name, the sizes of its observations and actions, its episode
/// limit and the names of its phases (if it knows them).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvSpec {
    /// The environment's (task's) name.
    pub name: String,
    /// Length of [`Observation::features`].
    pub observation_dim: usize,
    /// Length of an action.
    pub action_dim: usize,
    /// The episode ends (unsuccessfully, `done` with `success = false`) after this many steps.
    pub max_steps: usize,
    /// The names of the task's ground-truth phases, indexed by [`StepInfo::phase`] (empty when
    /// the environment does not know its phases).
    pub phases: Vec<String>,
}

/// A top-down RGB picture, row-major, 3 bytes per pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height * 3` bytes, row 0 first, each pixel R, G, B.
    pub rgb: Vec<u8>,
}

/// What a policy sees at one time step.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Observation {
    /// The continuous feature vector, of length [`EnvSpec::observation_dim`].
    pub features: Vec<f64>,
    /// A rendered picture, when the environment was asked to render.
    pub image: Option<Image>,
}

/// Side information about a step, for metrics and tests. A policy that is judged must never
/// read it (it holds the ground truth).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct StepInfo {
    /// The ground-truth phase the world is in after the step (an index into
    /// [`EnvSpec::phases`]), `None` when the environment does not know its phases.
    pub phase: Option<usize>,
    /// How many retries (a failed attempt followed by a new one: a slipped grasp, a missed
    /// insertion) the episode has seen so far.
    pub retries: usize,
}

/// The result of [`Env::step`].
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// The observation after the step.
    pub observation: Observation,
    /// Whether the episode is over (success, failure, or the step limit).
    pub done: bool,
    /// Whether the task was achieved (only ever `true` together with `done`).
    pub success: bool,
    /// Ground truth about the step (never for the policy).
    pub info: StepInfo,
}

/// Why a step could not be taken.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum EnvError {
    /// The action has the wrong number of coordinates.
    ActionDim {
        /// [`EnvSpec::action_dim`].
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A coordinate of the action is NaN or infinite.
    NonFiniteAction {
        /// The coordinate.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// `step` was called before `reset` or after the episode was done.
    NotRunning,
}

impl fmt::Display for EnvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EnvError::ActionDim { expected, got } => {
                write!(f, "the action has {got} coordinates, the environment takes {expected}")
            }
            EnvError::NonFiniteAction { index, value } => {
                write!(f, "action coordinate {index} is {value} (actions must be finite)")
            }
            EnvError::NotRunning => f.write_str("step called before reset or after the episode ended"),
        }
    }
}

impl std::error::Error for EnvError {}

/// Checks an action against an environment's action size and for finite values (the check every
/// [`Env::step`] of enap's own environments makes first).
pub fn check_action(action: &[f64], action_dim: usize) -> Result<(), EnvError> {
    if action.len() != action_dim {
        return Err(EnvError::ActionDim { expected: action_dim, got: action.len() });
    }
    match action.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(EnvError::NonFiniteAction { index, value: action[index] }),
        None => Ok(()),
    }
}

/// An environment: reset with a seed, then stepped until `done`.
///
/// Implementations are deterministic: the same seed and the same actions give the same
/// observations, bit for bit.
pub trait Env {
    /// What this environment is.
    fn spec(&self) -> &EnvSpec;

    /// Starts a new episode (object positions, sensor noise: everything random is drawn from
    /// `seed`) and returns the first observation.
    fn reset(&mut self, seed: u64) -> Observation;

    /// Applies one action and advances the world by one time step.
    fn step(&mut self, action: &[f64]) -> Result<Transition, EnvError>;

    /// The ground-truth phase of the current world state (an index into [`EnvSpec::phases`]):
    /// the phase a policy acting on the latest observation is in. `None` (the default) when the
    /// environment does not know its phases. Recording labels each step with it; a policy that
    /// is judged never reads it.
    fn phase(&self) -> Option<usize> {
        None
    }

    /// Whether observations carry an [`Image`] (the default: no).
    fn renders(&self) -> bool {
        false
    }
}

/// Why a policy could not act.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PolicyError {
    /// What went wrong, in a sentence.
    pub message: String,
}

impl PolicyError {
    /// An error with this message.
    pub fn new(message: impl fmt::Display) -> Self {
        Self { message: message.to_string() }
    }
}

impl fmt::Display for PolicyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for PolicyError {}

/// A controller: observation in, action out, with whatever memory it keeps between steps.
///
/// A stochastic policy draws its randomness from the seed given to [`Policy::reset`], so a
/// rollout is reproducible. The action must have the environment's [`EnvSpec::action_dim`]
/// coordinates; evaluation stops with an error naming the step when an action is not finite.
pub trait Policy {
    /// A short name for reports (e.g. `expert`, `pmm`, `bc-mlp`).
    fn name(&self) -> &str;

    /// Forgets the previous episode (history, phase) before a new one; `seed` seeds any
    /// randomness of the policy for that episode.
    fn reset(&mut self, seed: u64);

    /// The action for this observation.
    fn act(&mut self, observation: &Observation) -> Result<Vec<f64>, PolicyError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_are_checked_for_size_and_finiteness() {
        assert_eq!(check_action(&[0.0, 1.0], 2), Ok(()));
        assert_eq!(check_action(&[0.0], 2), Err(EnvError::ActionDim { expected: 2, got: 1 }));
        let e = check_action(&[0.0, f64::NAN], 2).unwrap_err();
        assert!(matches!(e, EnvError::NonFiniteAction { index: 1, .. }), "{e:?}");
        assert_eq!(e.to_string(), "action coordinate 1 is NaN (actions must be finite)");
    }
}
