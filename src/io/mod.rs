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
