//! Loading and saving models by file extension: `.dot`/`.gv` (DOT), `.json` (JSON),
//! `.prism`/`.nm`/`.pm` (PRISM, write only).
//!
//! This is the entry point the CLI and the other modules use; reach for [`crate::io::dot`] or
//! [`crate::io::json`] directly only when you need their options.

use std::path::Path;

use super::dot::{self, DotModelType, DotOptions, DotReadOptions};
use super::{json, prism, AnyModel, IoError, Location};

/// The file formats enap reads and writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ModelFormat {
    /// Graphviz DOT (AALpy syntax).
    Dot,
    /// enap's JSON.
    Json,
    /// PRISM model language (write only).
    Prism,
}

impl ModelFormat {
    /// The format of `path`, from its extension.
    pub fn from_path(path: &Path) -> Result<Self, IoError> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("dot" | "gv") => Ok(ModelFormat::Dot),
            Some("json") => Ok(ModelFormat::Json),
            Some("prism" | "nm" | "pm") => Ok(ModelFormat::Prism),
            _ => Err(IoError::new(
                path,
                Location::File,
                "unknown file extension: expected .dot or .gv (DOT), .json (JSON), or .prism/.nm/.pm (PRISM)",
            )),
        }
    }
}

/// How to load a model (the defaults detect everything).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// DOT only: read as this type instead of detecting it.
    pub dot_type: Option<DotModelType>,
    /// DOT only: divide each distribution by its sum instead of rejecting sums other than 1.
    pub normalize_probabilities: bool,
}

/// Loads a model from a `.dot`/`.gv` or `.json` file, detecting its type.
pub fn load_model(path: &Path) -> Result<AnyModel, IoError> {
    load_model_with(path, &LoadOptions::default())
}

/// Loads a model with explicit options (type override, normalisation).
pub fn load_model_with(path: &Path, opts: &LoadOptions) -> Result<AnyModel, IoError> {
    match ModelFormat::from_path(path)? {
        ModelFormat::Dot => dot::read_dot_file(
            path,
            &DotReadOptions { kind: opts.dot_type, normalize_probabilities: opts.normalize_probabilities },
        ),
        ModelFormat::Json => json::read_json_file(path),
        ModelFormat::Prism => Err(IoError::new(
            path,
            Location::File,
            "enap writes PRISM files but does not read them; load the .dot or .json model instead",
        )),
    }
}

/// The model as DOT text (AALpy syntax, deterministic): any [`dot::ToDot`] model, a loaded
/// [`AnyModel`] or a learned machine with displayable symbols.
pub fn to_dot_string(model: &impl dot::ToDot) -> String {
    model.to_dot(&DotOptions::default())
}

/// The model as JSON text.
pub fn to_json_string(model: &AnyModel) -> String {
    json::to_json_string(model)
}

/// The model as a PRISM MDP.
pub fn to_prism_string(model: &AnyModel) -> String {
    prism::to_prism(model)
}

/// The model in `format`.
pub fn to_format_string(model: &AnyModel, format: ModelFormat) -> String {
    match format {
        ModelFormat::Dot => to_dot_string(model),
        ModelFormat::Json => to_json_string(model),
        ModelFormat::Prism => to_prism_string(model),
    }
}

/// Saves a model; the format follows the extension of `path`.
pub fn save_model(model: &AnyModel, path: &Path) -> Result<(), IoError> {
    let text = to_format_string(model, ModelFormat::from_path(path)?);
    crate::io::write_atomic(path, text)
        .map_err(|e| IoError::new(path, Location::File, format!("cannot write the file: {e}")))
}
