//! The model-file arguments shared by commands that read one model (`info`, `convert`).

use std::path::PathBuf;

use super::CliError;
use crate::io::dot::DotModelType;
use crate::io::{load_model_with, AnyModel, LoadOptions};

/// A model file and how to read it.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelInput {
    /// The model file: .dot/.gv (AALpy DOT), .json (enap JSON), .drn (Storm DRN) or .tra (PRISM
    /// explicit, with its .lab and optional .sta beside it).
    #[arg(value_name = "MODEL")]
    pub model: PathBuf,
    /// DOT only: read the file as this type instead of detecting it from its labels: dfa, mealy,
    /// moore, mdp or smm (stochastic Mealy).
    #[arg(long = "type", value_name = "TYPE", value_parser = clap::value_parser!(DotModelTypeArg))]
    pub dot_type: Option<DotModelTypeArg>,
    /// DOT, DRN and .tra: divide each (state, input) distribution by its sum instead of
    /// rejecting sums other than 1 (Storm writes 6 significant digits by default).
    #[arg(long)]
    pub normalize: bool,
}

/// `--type` values, parsed with [`DotModelType`]'s `FromStr`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DotModelTypeArg(pub DotModelType);

impl std::str::FromStr for DotModelTypeArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        s.parse().map(DotModelTypeArg)
    }
}

impl ModelInput {
    /// Loads the model; a bad file is a bad-input error (exit 2).
    pub fn load(&self) -> Result<AnyModel, CliError> {
        let opts = LoadOptions { dot_type: self.dot_type.map(|t| t.0), normalize_probabilities: self.normalize };
        load_model_with(&self.model, &opts).map_err(CliError::bad_input)
    }
}
