//! The adapter layer for robot learning: from continuous features to symbols, and a learned PMM
//! used as a high-level reactive controller (a trained encoder and the residual policy are
//! later work).
//!
//! - [`symbolizer`]: when a dataset has `features` instead of `input` symbols, discover the
//!   alphabet with HDBSCAN ([`symbolize_dataset`]) and symbolize new steps with the fitted
//!   [`Symbolizer`].
//! - [`PmmController`]: run a PMM learned by [`crate::learn::extended`] online: feed it the
//!   grounded input symbol of each time step; it returns the coarse action prior a_base and
//!   tracks the task phase.
//! - [`env`](mod@env): the [`Env`] / [`Policy`] seam (Gymnasium style) that recording and closed-loop
//!   evaluation use; plug your own environments and controllers in there.

pub mod controller;
pub mod env;
pub mod symbolizer;

pub use controller::{ControlStep, ControllerError, PmmController};
pub use env::{check_action, Env, EnvError, EnvSpec, Image, Observation, Policy, PolicyError, StepInfo, Transition};
pub use symbolizer::{symbolize_dataset, NoisePolicy, Symbolization, SymbolizeError, Symbolizer, SymbolizerConfig};
