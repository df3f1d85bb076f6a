//! `enap bench`: measured benchmarks (learning suites, PMM recovery, probabilistic engines).

use std::process::ExitCode;

use super::CliError;

pub mod active;
pub mod bc;
pub mod enap;
pub mod ltl;
pub mod pmm;
pub mod pmm_scale;
pub mod prob;
pub mod structure;
pub mod sweep;

/// The benchmarks.
#[derive(Debug, clap::Subcommand)]
pub enum BenchCommand {
    /// Learn every deterministic model of a folder with L*, KV and L#; print the queries and time.
    Active(active::Args),
    /// PMM recovery: learn random task PMMs back from sampled episodes (Alergia, extended L*).
    Pmm(pmm::Args),
    /// Extended L* scaling: seconds and peak memory from 10k to 1M steps with 64-d embeddings.
    PmmScale(pmm_scale::Args),
    /// Probabilistic engine: sound Pmax on a random MDP (scale), random PMMs for Storm (differential).
    Prob(prob::Args),
    /// Behaviour cloning: BC-MLP/GRU closed-loop success against the share of demonstrations.
    Bc(bc::Args),
    /// ENAP against behaviour cloning: success, structure and metrics against the share of demonstrations.
    Enap(enap::Args),
    /// LTL model checking on a large random Mealy machine (default 100,000 states).
    Ltl(ltl::Args),
    /// Structure recovery stage by stage: oracle, phase symbols, HDBSCAN symbols, EM (no rollouts).
    Structure(structure::Args),
}

/// Runs `enap bench ...`.
pub fn run(cmd: BenchCommand) -> Result<ExitCode, CliError> {
    match cmd {
        BenchCommand::Active(a) => active::run(a),
        BenchCommand::Pmm(a) => pmm::run(a),
        BenchCommand::PmmScale(a) => pmm_scale::run(a),
        BenchCommand::Prob(a) => prob::run(a),
        BenchCommand::Ltl(a) => ltl::run(a),
        BenchCommand::Bc(a) => bc::run(a),
        BenchCommand::Enap(a) => enap::run(a),
        BenchCommand::Structure(a) => structure::run(a),
    }
}
