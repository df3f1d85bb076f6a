//! Reading and writing models and datasets: DOT, JSON, PRISM, trajectory files.
//!
//! Readers report errors as [`IoError`], which names the file and the place in it (line and
//! column for DOT, a JSON path, or episode and step for datasets).

pub mod dataset;
pub mod traces;

pub use crate::automata::AnyModel;
pub use crate::data::{IoError, Location};

pub mod dot;
pub mod json;
mod model_file;
pub mod prism;

pub use model_file::{
    load_model, load_model_with, save_model, to_dot_string, to_format_string, to_json_string, to_prism_string,
    LoadOptions, ModelFormat,
};
