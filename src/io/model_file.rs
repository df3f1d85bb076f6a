//! Loading and saving models by file extension: `.dot`/`.gv` (DOT), `.json` (JSON), `.drn`
//! (Storm's DRN), `.tra` (PRISM's explicit files, with `.lab` and `.sta` beside it),
//! `.prism`/`.nm`/`.pm` (PRISM model language, write only).
//!
//! This is the entry point the CLI and the other modules use; reach for [`crate::io::dot`] or
//! [`crate::io::json`] directly only when you need their options.

use std::path::Path;

use super::dot::{self, DotModelType, DotOptions, DotReadOptions};
use super::{drn, json, prism, AnyModel, IoError, Location};

/// The file formats enap reads and writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ModelFormat {
    /// Graphviz DOT (AALpy syntax).
    Dot,
    /// enap's JSON.
    Json,
    /// PRISM model language (write only).
    Prism,
    /// Storm's explicit DRN format.
    Drn,
    /// PRISM's explicit `.tra` file with its `.lab` (and `.sta`) beside it.
    PrismExplicit,
}

impl ModelFormat {
    /// The format of `path`, from its extension.
    pub fn from_path(path: &Path) -> Result<Self, IoError> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("dot" | "gv") => Ok(ModelFormat::Dot),
            Some("json") => Ok(ModelFormat::Json),
            Some("prism" | "nm" | "pm") => Ok(ModelFormat::Prism),
            Some("drn") => Ok(ModelFormat::Drn),
            Some("tra") => Ok(ModelFormat::PrismExplicit),
            _ => Err(IoError::new(
                path,
                Location::File,
                "unknown file extension: expected .dot or .gv (DOT), .json (JSON), .drn (Storm DRN), .tra (PRISM \
                 explicit, with .lab beside it), or .prism/.nm/.pm (PRISM)",
            )),
        }
    }
}

/// How to load a model (the defaults detect everything).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// DOT only: read as this type instead of detecting it.
    pub dot_type: Option<DotModelType>,
    /// DOT, DRN and `.tra` only: divide each distribution by its sum instead of rejecting sums
    /// other than 1.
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
        ModelFormat::Drn => drn::read_drn_file(path, opts.normalize_probabilities),
        ModelFormat::PrismExplicit => prism::explicit::read_prism_explicit_file(path, opts.normalize_probabilities),
        ModelFormat::Prism => Err(IoError::new(
            path,
            Location::File,
            "enap writes PRISM model files but does not read them; load the .dot, .json, .drn or .tra model instead",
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

/// The model in `format`, or why that format cannot hold it. PRISM's explicit format is several
/// files: write it with [`save_model`].
pub fn to_format_string(model: &AnyModel, format: ModelFormat) -> Result<String, String> {
    match format {
        ModelFormat::Dot => Ok(to_dot_string(model)),
        ModelFormat::Json => Ok(to_json_string(model)),
        ModelFormat::Prism => Ok(to_prism_string(model)),
        ModelFormat::Drn => {
            let mut out = Vec::new();
            drn::write_drn(model, &mut out).map_err(|e| e.to_string())?;
            Ok(String::from_utf8(out).expect("the DRN writer writes UTF-8"))
        }
        ModelFormat::PrismExplicit => {
            Err("PRISM's explicit format is a .tra and a .lab file: give the output file (-o MODEL.tra)".into())
        }
    }
}

/// Saves a model; the format follows the extension of `path`. JSON and DRN stream to the file;
/// `.tra` also writes the `.lab` beside it.
pub fn save_model(model: &AnyModel, path: &Path) -> Result<(), IoError> {
    save_model_as(model, path, ModelFormat::from_path(path)?)
}

/// Saves a model in `format`, whatever the extension of `path`.
pub fn save_model_as(model: &AnyModel, path: &Path, format: ModelFormat) -> Result<(), IoError> {
    let fail = |e: std::io::Error| {
        let what =
            if e.kind() == std::io::ErrorKind::InvalidInput { String::new() } else { "cannot write the file: ".into() };
        IoError::new(path, Location::File, format!("{what}{e}"))
    };
    match format {
        ModelFormat::Json => crate::io::write_atomic_with(path, |w| json::write_json(model, w)).map_err(fail),
        ModelFormat::Drn => {
            // Check that DRN holds the model before a file is created.
            super::explicit::explicit_view(model, "DRN").map_err(|m| IoError::new(path, Location::File, m))?;
            crate::io::write_atomic_with(path, |w| drn::write_drn(model, w)).map_err(fail)
        }
        ModelFormat::PrismExplicit => prism::explicit::write_prism_explicit_files(model, path).map_err(fail),
        ModelFormat::Dot | ModelFormat::Prism => {
            let text = to_format_string(model, format).map_err(|m| IoError::new(path, Location::File, m))?;
            crate::io::write_atomic(path, text).map_err(fail)
        }
    }
}
