//! Decorators around membership oracles, and the chain of equivalence oracles.
//!
//! Stack them like this (what the experiment loop and `enap learn active` do):
//!
//! ```text
//! learner / equivalence oracle
//!     -> CachedOracle      answers repeated words and prefixes of known traces; detects non-determinism
//!     -> CountingOracle    counts the queries and symbols that really reach the system
//!     -> SulOracle / MachineOracle   the system
//! ```
//!
//! The counter sits *below* the cache, so it counts what reached the system; the experiment
//! loop reads it before and after each phase to tell learning queries from equivalence queries.

mod cache;
mod chain;
mod counter;

pub use cache::CachedOracle;
pub use chain::OracleChain;
pub use counter::{CountingOracle, QueryCounts};
