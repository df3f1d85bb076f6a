//! Benchmark workloads and scorers, for the `enap bench` commands, for tests and for your own
//! measurements: each submodule generates its inputs from a seed, runs the library on them
//! and scores the result. The command line only adds argument parsing, progress bars and
//! printing.
//!
//! - [`task`]: random task PMMs (the phases ENAP recovers) and episodes sampled from them.
//! - [`pmm`]: the PMM recovery benchmark over those tasks (Alergia and the extended L*).
//! - [`scale`]: the extended L* scaling workload (dense history embeddings).
//! - [`active`]: learn deterministic models with L*, KV, L# and tabulate the queries.
//! - [`prob`]: the random PMMs of the differential check against Storm.

pub mod active;
pub mod pmm;
pub mod prob;
pub mod scale;
pub mod task;
