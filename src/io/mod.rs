//! Reading and writing models and datasets: DOT, JSON, PRISM, trajectory files.
//!
//! Readers report errors as [`IoError`], which names the file and the place in it (line and
//! column for DOT, a JSON path, or episode and step for datasets).

mod atomic;
pub mod dataset;
pub mod input_dist;
pub mod jsonl;
pub mod traces;

pub use atomic::{same_file, write_atomic, write_atomic_with};

pub use crate::automata::AnyModel;
pub use crate::data::{IoError, Location};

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

pub mod dot;
pub mod drn;
pub mod explicit;
pub mod json;
mod model_file;
pub mod prism;

pub use model_file::{
    load_model, load_model_with, save_model, save_model_as, to_dot_string, to_format_string, to_json_string,
    to_prism_string, LoadOptions, ModelFormat,
};
