//! Errors raised when a model is built or run.

use std::fmt;

/// A model could not be built because it breaks a rule of its kind.
///
/// The message names the state and input involved and the rule that was broken.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError {
    kind: ModelErrorKind,
}

/// What went wrong, for callers that must branch on it.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ModelErrorKind {
    /// No initial state was given, or it does not exist.
    NoInitial,
    /// A transition points at a state that does not exist.
    DanglingState {
        /// Source state name.
        from: String,
        /// Input symbol (debug form).
        input: String,
        /// The missing target index.
        to: u32,
    },
    /// A deterministic model has two transitions for one (state, input).
    NonDeterministic {
        /// State name.
        state: String,
        /// Input symbol (debug form).
        input: String,
    },
    /// A distribution of a probabilistic model does not sum to 1.
    DistributionSum {
        /// State name.
        state: String,
        /// Input symbol (debug form).
        input: String,
        /// The sum found.
        sum: f64,
    },
    /// A probability is NaN, infinite, or outside (0, 1].
    BadProbability {
        /// State name.
        state: String,
        /// Input symbol (debug form).
        input: String,
        /// The offending value.
        prob: f64,
    },
    /// A symbol index is out of range of its alphabet.
    UnknownSymbol {
        /// Which alphabet (`input` or `output`).
        alphabet: &'static str,
        /// The offending index.
        index: u32,
    },
    /// Table sizes do not match the number of states and inputs.
    SizeMismatch {
        /// What was expected.
        expected: usize,
        /// What was found.
        found: usize,
        /// Which table.
        what: &'static str,
    },
    /// Anything else, with a message.
    Other(String),
}

impl ModelError {
    pub(crate) fn new(kind: ModelErrorKind) -> Self {
        Self { kind }
    }

    /// A free-form error (for readers that check rules of their own).
    pub fn other(msg: impl Into<String>) -> Self {
        Self { kind: ModelErrorKind::Other(msg.into()) }
    }

    /// What went wrong.
    pub fn kind(&self) -> &ModelErrorKind {
        &self.kind
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use ModelErrorKind::*;
        match &self.kind {
            NoInitial => write!(f, "no initial state: mark one (in DOT: `__start0 -> s0`)"),
            DanglingState { from, input, to } => {
                write!(f, "transition from state {from} on input {input} goes to state #{to}, which does not exist")
            }
            NonDeterministic { state, input } => write!(
                f,
                "state {state} has more than one transition on input {input}, but the model must be deterministic"
            ),
            DistributionSum { state, input, sum } => {
                write!(f, "probabilities of state {state} on input {input} sum to {sum}, expected 1 (within 1e-9)")
            }
            BadProbability { state, input, prob } => {
                write!(f, "probability {prob} on state {state}, input {input} is not a number in (0, 1]")
            }
            UnknownSymbol { alphabet, index } => {
                write!(f, "{alphabet} symbol #{index} is not in the {alphabet} alphabet")
            }
            SizeMismatch { expected, found, what } => {
                write!(f, "{what} has {found} entries, expected {expected}")
            }
            Other(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for ModelError {}

/// A word could not be run on a machine.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum RunError {
    /// The symbol at `position` is not in the machine's input alphabet.
    UnknownSymbol {
        /// Position in the word (0-based).
        position: usize,
        /// The symbol (debug form).
        symbol: String,
    },
    /// The machine has no transition for the symbol at `position` (it is not input-complete).
    Undefined {
        /// Position in the word (0-based).
        position: usize,
        /// The state name where the run stopped.
        state: String,
        /// The symbol (debug form).
        symbol: String,
    },
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::UnknownSymbol { position, symbol } => {
                write!(f, "symbol {symbol} at position {position} is not in the input alphabet")
            }
            RunError::Undefined { position, state, symbol } => write!(
                f,
                "state {state} has no transition on {symbol} (position {position}); complete the machine first"
            ),
        }
    }
}

impl std::error::Error for RunError {}
