//! Reading and writing models and datasets: DOT, JSON, PRISM, trajectory files.
//!
//! Readers report errors as [`IoError`], which names the file and the place in it (line and
//! column for DOT, a JSON path, or episode and step for datasets).

use std::fmt;
use std::path::{Path, PathBuf};

use crate::automata::{Dfa, MachineKind, Mealy, Moore, Pmm};

pub mod dataset;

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

/// Writes `bytes` to `path` through a temporary file in the same directory that is renamed into
/// place, so that a failed write never leaves a partial `path` behind (and an existing `path`
/// is replaced only by a complete file).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
