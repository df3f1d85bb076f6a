//! The data enap learns from and reports about, beside the data model of [`crate::automata`]:
//! trajectory [`Dataset`]s and the located errors ([`IoError`], [`Location`]) that every reader
//! and every validation of data reports. Reading and writing files is [`crate::io`]'s job.

pub mod dataset;
mod located;

pub use dataset::{Columns, Dataset, Episode, EpisodeRef, SplitError, Step};
pub use located::{IoError, Location};
