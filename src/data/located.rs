//! Errors that name the source (a file) and the place in it: one location format for every
//! reader and every validation of data.

use std::fmt;
use std::path::{Path, PathBuf};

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
    /// An episode and (optionally) a step of a trajectory dataset, with the file's line when
    /// it was read from text.
    Episode {
        /// The 1-based line the episode is on (JSON Lines), when there is one.
        line: Option<usize>,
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
            Location::Episode { line, episode, step } => {
                write!(f, "{p}")?;
                if let Some(l) = line {
                    write!(f, ":{l}")?;
                }
                write!(f, ": episode {episode}")?;
                if let Some(s) = step {
                    write!(f, ", step {s}")?;
                }
                write!(f, ": {}", self.message)
            }
        }
    }
}

impl std::error::Error for IoError {}
