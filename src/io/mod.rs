//! Reading and writing models and datasets: DOT, JSON, PRISM, trajectory files.
//!
//! Readers report errors as [`IoError`], which names the file and the place in it (line and
//! column for DOT, a JSON path, or episode and step for datasets).

use std::fmt;
use std::path::{Path, PathBuf};

use crate::automata::{Dfa, MachineKind, Mealy, Moore, Pmm};

mod atomic;
pub mod dataset;

pub use atomic::{same_file, write_atomic, write_atomic_with};

/// A model of any kind, as read from a file.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyModel {
    /// A DFA.
    Dfa(Dfa),
    /// A Mealy machine.
    Mealy(Mealy),
    /// A Moore machine.
    Moore(Moore),
    /// A probabilistic Mealy machine (also MDPs and stochastic Mealy machines).
    Pmm(Pmm),
}

impl AnyModel {
    /// Which kind of model this is.
    pub fn kind(&self) -> MachineKind {
        match self {
            AnyModel::Dfa(_) => MachineKind::Dfa,
            AnyModel::Mealy(_) => MachineKind::Mealy,
            AnyModel::Moore(_) => MachineKind::Moore,
            AnyModel::Pmm(_) => MachineKind::Pmm,
        }
    }
}

/// The most (state, input) cells a model table may have beyond [`TABLE_CELLS_PER_TRANSITION`]
/// per transition the file lists: models are stored as dense tables, so a file that declares
/// many states and inputs but lists few transitions must not allocate states × inputs cells.
pub const MAX_SPARSE_TABLE_CELLS: usize = 1 << 24;

/// See [`MAX_SPARSE_TABLE_CELLS`].
pub const TABLE_CELLS_PER_TRANSITION: usize = 16;

/// Checks that a table of `states` × `inputs` cells is justified by the `transitions` the file
/// lists (see [`MAX_SPARSE_TABLE_CELLS`]); the error says why not.
pub(crate) fn check_table_size(states: usize, inputs: usize, transitions: usize) -> Result<(), String> {
    let cells = states.checked_mul(inputs);
    let allowed = MAX_SPARSE_TABLE_CELLS.max(transitions.saturating_mul(TABLE_CELLS_PER_TRANSITION));
    match cells {
        Some(c) if c <= allowed => Ok(()),
        _ => Err(format!(
            "{states} states × {inputs} inputs is a table of {} (state, input) cells, but the file lists only \
             {transitions} transitions; enap stores every cell, and refuses more than {allowed} for this file \
             (at most {MAX_SPARSE_TABLE_CELLS}, or {TABLE_CELLS_PER_TRANSITION} per transition listed)",
            cells.map_or_else(|| "more than 2^64".to_string(), |c| c.to_string())
        )),
    }
}

/// Where in a file an error is.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Location {
    /// Nowhere in particular (the whole file).
    File,
    /// A line and column (1-based; column 0 when unknown).
    Line {
        /// Line, 1-based.
        line: usize,
        /// Column, 1-based (0 when unknown).
        column: usize,
    },
    /// A JSON path such as `$.transitions[3].prob`.
    JsonPath(String),
    /// An episode and (optionally) a step of a trajectory dataset.
    Episode {
        /// Episode index (0-based) or id.
        episode: String,
        /// Step index within the episode (0-based).
        step: Option<usize>,
    },
}

/// A file could not be read or written: which file, where, and what was expected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IoError {
    path: PathBuf,
    location: Location,
    message: String,
}

impl IoError {
    /// An error in `path` at `location`.
    pub fn new(path: impl AsRef<Path>, location: Location, message: impl Into<String>) -> Self {
        Self { path: path.as_ref().to_path_buf(), location, message: message.into() }
    }
    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }
    /// Where in the file.
    pub fn location(&self) -> &Location {
        &self.location
    }
    /// What went wrong.
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl fmt::Display for IoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.path.display();
        match &self.location {
            Location::File => write!(f, "{p}: {}", self.message),
            Location::Line { line, column: 0 } => write!(f, "{p}:{line}: {}", self.message),
            Location::Line { line, column } => write!(f, "{p}:{line}:{column}: {}", self.message),
            Location::JsonPath(jp) => write!(f, "{p}: at {jp}: {}", self.message),
            Location::Episode { episode, step: None } => write!(f, "{p}: episode {episode}: {}", self.message),
            Location::Episode { episode, step: Some(s) } => {
                write!(f, "{p}: episode {episode}, step {s}: {}", self.message)
            }
        }
    }
}

impl std::error::Error for IoError {}

pub mod dot;
pub mod json;
mod model_file;
pub mod prism;

pub use model_file::{
    load_model, load_model_with, save_model, to_dot_string, to_format_string, to_json_string, to_prism_string,
    LoadOptions, ModelFormat,
};
