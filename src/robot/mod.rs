//! The adapter layer for robot learning: a learned PMM used as a high-level reactive controller
//! (and, in later work, symbolizer, trained encoder and residual policy).
//!
//! Use [`PmmController`] to run a PMM learned by [`crate::learn::extended`] online: feed it the
//! grounded input symbol of each time step; it returns the coarse action prior a_base and tracks
//! the task phase.

pub mod controller;

pub use controller::{ControlStep, ControllerError, PmmController};
