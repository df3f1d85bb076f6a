//! DOT (Graphviz) reading and writing in the syntax of AALpy and the automata wiki.
//!
//! Use [`read_dot`] / [`read_dot_file`] to load the models of `aalpy-dotmodels` and similar
//! collections, and [`to_dot`] (or the per-type writers) to draw a model or hand it to AALpy.
//!
//! Conventions read (and written):
//! - start: an edge from a node whose id starts with `__start` (`__start0 -> s0`);
//! - DFA: accepting states have `shape=doublecircle`, edge labels are input symbols;
//! - Mealy: edge labels `input/output` (split at the first `/`, both sides trimmed), or HTML
//!   labels `<in1 | in2<br/>output>` (one edge for several inputs, as StateLearner writes);
//! - Moore: node labels `name|output` or `{ name | output }` (records), or a plain label that
//!   is the output (AALpy's `car_alarm`);
//! - MDP: node labels are the output seen on entering the state (its `__`-separated parts
//!   become the state's propositions), edge labels `input:probability`;
//! - stochastic Mealy: edge labels `input/output:probability`; in a file that declares its
//!   alphabets (below), an edge without an output is `input:probability` with
//!   `enap_input="input"`.
//!
//! The type is detected from these conventions; [`DotReadOptions::kind`] overrides it.
//! Alphabets are sorted in natural order (`2 < 10`), states keep the order of the file.
//!
//! Files enap writes read back exactly: a model that these conventions cannot describe
//! (symbols containing `/`, `:`, `|`, quotes, line breaks or nothing at all, an input no edge
//! uses, an alphabet not in natural order, a Mealy machine without transitions, …) is written
//! with graph attributes `enap_kind="mealy"; enap_inputs="[...]"; enap_outputs="[...]";`
//! (JSON arrays) that declare it; the reader then takes labels literally against those
//! alphabets. AALpy and Graphviz ignore the attributes. Writing what was read gives the same
//! bytes. The parser streams the text (no syntax tree), so reading takes memory in proportion
//! to the model, not to the file's syntax; `{ ... }` nests at most [`MAX_DOT_NESTING`] deep.

mod parse;
mod read;
mod text;
mod write;

use std::fmt::{self, Display};
use std::path::Path;
use std::str::FromStr;

pub use read::MAX_DOT_NESTING;
pub use write::{dfa_to_dot, mealy_to_dot, moore_to_dot, pmm_to_dot};

use super::{AnyModel, IoError, Location};
use crate::automata::{Dfa, Mealy, Moore, Pmm, StateId, Symbol, SymbolIdx};

/// The model types the DOT reader knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DotModelType {
    /// Deterministic finite automaton.
    Dfa,
    /// Mealy machine (`input/output` edges).
    Mealy,
    /// Moore machine (`name|output` states).
    Moore,
    /// Markov decision process (`input:probability` edges, outputs on states); read as a PMM.
    Mdp,
    /// Stochastic Mealy machine (`input/output:probability` edges); read as a PMM.
    Smm,
}

impl DotModelType {
    /// Lower-case name (`dfa`, `mealy`, `moore`, `mdp`, `smm`).
    pub fn name(self) -> &'static str {
        match self {
            DotModelType::Dfa => "dfa",
            DotModelType::Mealy => "mealy",
            DotModelType::Moore => "moore",
            DotModelType::Mdp => "mdp",
            DotModelType::Smm => "smm",
        }
    }
    fn long_name(self) -> &'static str {
        match self {
            DotModelType::Dfa => "DFA",
            DotModelType::Mealy => "Mealy machine",
            DotModelType::Moore => "Moore machine",
            DotModelType::Mdp => "MDP",
            DotModelType::Smm => "stochastic Mealy machine",
        }
    }
    fn label_syntax(self) -> &'static str {
        match self {
            DotModelType::Dfa | DotModelType::Moore => "`input`",
            DotModelType::Mealy => "`input/output`",
            DotModelType::Mdp => "`input:probability`",
            DotModelType::Smm => "`input/output:probability`",
        }
    }
}

impl fmt::Display for DotModelType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for DotModelType {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "dfa" => Ok(DotModelType::Dfa),
            "mealy" => Ok(DotModelType::Mealy),
            "moore" => Ok(DotModelType::Moore),
            "mdp" => Ok(DotModelType::Mdp),
            "smm" | "pmm" => Ok(DotModelType::Smm),
            _ => Err(format!("unknown model type `{s}`: expected dfa, mealy, moore, mdp or smm")),
        }
    }
}

/// Options of the DOT reader.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DotReadOptions {
    /// Read the file as this type instead of detecting it.
    pub kind: Option<DotModelType>,
    /// Divide the probabilities of each (state, input) by their sum instead of rejecting
    /// distributions that do not sum to 1 (AALpy samples such files that way; two of its
    /// Bluetooth `_stochastic` models sum to 2).
    pub normalize_probabilities: bool,
}

/// Options of the DOT writer.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DotOptions {
    /// Edges drawn red and bold: the transitions of (state, input), e.g. a counterexample path.
    pub highlight: Vec<(StateId, SymbolIdx)>,
}

impl DotOptions {
    /// Options that highlight the given (state, input) edges.
    pub fn highlighting(edges: impl IntoIterator<Item = (StateId, SymbolIdx)>) -> Self {
        Self { highlight: edges.into_iter().collect() }
    }
}

/// Reads a model from DOT text; `path` only names the source in errors.
pub fn read_dot(src: &str, path: &Path, opts: &DotReadOptions) -> Result<AnyModel, IoError> {
    // A UTF-8 byte-order mark (Windows editors write one) is not part of the text.
    let src = src.strip_prefix('\u{feff}').unwrap_or(src);
    read::read(src, path, opts)
}

/// Reads a model from a DOT file.
pub fn read_dot_file(path: &Path, opts: &DotReadOptions) -> Result<AnyModel, IoError> {
    // The text is freed before the model is built: the scan keeps what the model needs.
    let scanned = {
        let src = std::fs::read_to_string(path)
            .map_err(|e| IoError::new(path, Location::File, format!("cannot read the file: {e}")))?;
        read::scan(src.strip_prefix('\u{feff}').unwrap_or(&src), path)?
    };
    read::build(&scanned, opts)
}

/// Writes any model as DOT (see the per-type writers for the syntax).
pub fn to_dot(model: &AnyModel, opts: &DotOptions) -> String {
    match model {
        AnyModel::Dfa(m) => dfa_to_dot(m, opts),
        AnyModel::Mealy(m) => mealy_to_dot(m, opts),
        AnyModel::Moore(m) => moore_to_dot(m, opts),
        AnyModel::Pmm(m) => pmm_to_dot(m, opts),
    }
}

/// A model that can be written as DOT: every machine whose symbols are [`Display`]able (a
/// learned `Mealy<&str, u8>` as much as a loaded [`AnyModel`]).
pub trait ToDot {
    /// The model as DOT text, in AALpy's syntax.
    fn to_dot(&self, opts: &DotOptions) -> String;
}

impl ToDot for AnyModel {
    fn to_dot(&self, opts: &DotOptions) -> String {
        to_dot(self, opts)
    }
}

impl<I: Symbol + Display> ToDot for Dfa<I> {
    fn to_dot(&self, opts: &DotOptions) -> String {
        dfa_to_dot(self, opts)
    }
}

impl<I: Symbol + Display, O: Symbol + Display> ToDot for Mealy<I, O> {
    fn to_dot(&self, opts: &DotOptions) -> String {
        mealy_to_dot(self, opts)
    }
}

impl<I: Symbol + Display, O: Symbol + Display> ToDot for Moore<I, O> {
    fn to_dot(&self, opts: &DotOptions) -> String {
        moore_to_dot(self, opts)
    }
}

impl<I: Symbol + Display, O: Symbol + Display> ToDot for Pmm<I, O> {
    fn to_dot(&self, opts: &DotOptions) -> String {
        pmm_to_dot(self, opts)
    }
}
