//! JSON for every model type, the format other tools (Python notebooks, web viewers) read.
//!
//! Every document starts with `"format"` (`enap.dfa`, `enap.mealy`, `enap.moore`, `enap.pmm`)
//! and `"version"` (currently 1), then `initial`, the alphabets, `states` and `transitions`,
//! always in this field order. The PMM schema is the one in the book's *Models and file formats* chapter; learned edges add
//! `count`, `action_mean`, `action_var`, `nis` and `provenance` (`[[episode, step], ...]`).
//! Transitions refer to states by their `id`; ids need not be `0..n`, but the writer uses that.
//!
//! The reader validates everything and names the offending place as a JSON path such as
//! `$.transitions[3].prob` (with the line and column). Reader and writer both stream: the reader
//! builds the model while serde_json parses ([`read_json_file`] reads the file through a buffer,
//! never whole), the writer serialises field by field, so neither builds a `Value` tree.

use serde_json::Value;

use super::AnyModel;

mod read;
mod write;

pub use read::{read_json, read_json_file};

/// The version written in the `"version"` field, and the only one the reader accepts.
pub const FORMAT_VERSION: u64 = 1;

/// Any model as a JSON value.
pub fn to_json_value(model: &AnyModel) -> Value {
    serde_json::to_value(write::Document(model)).expect("a model always serialises")
}

/// Writes any model as pretty-printed JSON (ending in a newline) to `w`, streaming.
///
/// # Errors
/// The I/O error of `w`.
pub fn write_json(model: &AnyModel, w: &mut impl std::io::Write) -> std::io::Result<()> {
    serde_json::to_writer_pretty(&mut *w, &write::Document(model)).map_err(std::io::Error::from)?;
    w.write_all(b"\n")
}

/// Any model as pretty-printed JSON text (ending in a newline).
pub fn to_json_string(model: &AnyModel) -> String {
    let mut out = Vec::new();
    write_json(model, &mut out).expect("writing to memory cannot fail");
    String::from_utf8(out).expect("serde_json writes UTF-8")
}
