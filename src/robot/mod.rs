//! The adapter layer for robot learning: from continuous features to symbols, and a learned PMM
//! used as a high-level reactive controller (a trained encoder and the residual policy are
//! later work).
//!
//! - `symbolizer` (cargo feature `robot`, on by default): when a dataset has `features`
//!   instead of `input` symbols, discover the alphabet with HDBSCAN (`symbolize_dataset`) and
//!   symbolize new steps with the fitted `Symbolizer`.
//! - [`PmmController`]: run a PMM learned by [`crate::learn::extended`] online: feed it the
//!   grounded input symbol of each time step; it returns the coarse action prior a_base and
//!   tracks the task phase.
//! - [`env`](mod@env): the [`Env`] / [`Policy`] seam (Gymnasium style) that recording and closed-loop
//!   evaluation use; plug your own environments and controllers in there.
//! - [`eval`]: closed-loop evaluation (success with a Wilson interval, phases reached,
//!   retries), recording expert demonstrations, and the PMM controller as a [`Policy`].
//! - [`metrics`]: the paper's six structural metrics of a PMM and structure recovery against a
//!   task's phase automaton.
//! - [`sim`]: a seeded point-gripper simulator with four tasks, scripted experts and their
//!   ground-truth phase automata.
//! - [`bc`] (feature `neural`): the behaviour-cloning baseline, an MLP or GRU from observation
//!   features to actions, on the small training layer [`nn`] (candle on the CPU).
//! - [`enap`](mod@enap) (features `neural` and `robot`): the ENAP policy, PMM a_base plus a
//!   residual network (Eq. 3c), trained end to end from demonstrations, saved in one file.
//! - [`em`] and [`feature_encoder`] (features `neural` and `robot`): EM co-training of a feature
//!   encoder φ_θ and the structure (the paper's Algorithm 2), used by `enap` when
//!   `EnapConfig::em` is set.
//! - [`bc_sweep`] (features `neural` and `robot`): the BC experiment of the book, success
//!   against the number of demonstrations.
//! - [`enap_sweep`] (features `neural` and `robot`): the ENAP against behaviour cloning
//!   experiment, with ablations, structural metrics and structure recovery.
//! - [`structure_study`] (features `neural` and `robot`): structure recovery stage by stage
//!   (oracle, phase symbols, HDBSCAN symbols, EM), to find which stage loses the task's phases.

#[cfg(feature = "neural")]
pub mod bc;
#[cfg(all(feature = "neural", feature = "robot"))]
pub mod bc_sweep;
pub mod controller;
#[cfg(all(feature = "neural", feature = "robot"))]
pub mod em;
#[cfg(all(feature = "neural", feature = "robot"))]
pub mod enap;
#[cfg(all(feature = "neural", feature = "robot"))]
pub mod enap_sweep;
pub mod env;
#[cfg(feature = "robot")]
pub mod eval;
#[cfg(all(feature = "neural", feature = "robot"))]
pub mod feature_encoder;
#[cfg(feature = "robot")]
mod hdbscan;
#[cfg(feature = "neural")]
pub mod history_rnn;
pub mod metrics;
#[cfg(feature = "robot")]
pub mod monitor;
#[cfg(feature = "neural")]
pub mod nn;
pub mod sim;
#[cfg(all(feature = "neural", feature = "robot"))]
pub mod structure_study;
#[cfg(feature = "robot")]
pub mod symbolizer;

pub use controller::{ControlStep, ControllerError, PmmController};
pub use env::{check_action, Env, EnvError, EnvSpec, Image, Observation, Policy, PolicyError, StepInfo, Transition};
#[cfg(feature = "robot")]
pub use symbolizer::{symbolize_dataset, NoisePolicy, Symbolization, SymbolizeError, Symbolizer, SymbolizerConfig};
