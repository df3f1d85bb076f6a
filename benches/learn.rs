//! Learning time per model, in-process (no CLI, no model loading): `cargo bench --bench learn`.
//!
//! Each benchmark learns one public benchmark model (or a seeded random Mealy machine) with
//! one learner under the perfect oracle, through the same experiment loop, cache and counters
//! as `enap learn active`, with the system answering output numbers
//! ([`with_output_indices`]). The models are the repository's copy of AALpy's benchmark suite,
//! `examples/models/aalpy/`; set `ENAP_BENCHMARKS` to measure another folder.

use std::path::PathBuf;

use divan::Bencher;
use enap::automata::ops::random_mealy;
use enap::automata::{DetMachine, Mealy, SymbolIdx};
use enap::io::{load_model, AnyModel};
use enap::learn::hypothesis::with_output_indices;
use enap::learn::{Algorithm, Experiment, LearnerConfig, MachineOracle, PerfectOracle};

fn main() {
    divan::main();
}

/// The Mealy models measured: the large ones of the suite and a few typical ones.
const MODELS: &[&str] = &[
    "MQTT/ActiveMQ__two_client_will_retain.dot",
    "TCP/TCP_Linux_Client.dot",
    "TCP/tcp_server_windows_trans.dot",
    "TCP/tcp_server_bsd_trans.dot",
    "TCP/tcp_server_ubuntu_trans.dot",
    "five_clients_mqtt_abstracted_onfsm.dot",
];

fn suite() -> PathBuf {
    if let Ok(dir) = std::env::var("ENAP_BENCHMARKS") {
        return PathBuf::from(dir);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/models/aalpy")
}

fn model(name: &str) -> Mealy<String, SymbolIdx> {
    let path = suite().join(name);
    match load_model(&path) {
        Ok(AnyModel::Mealy(m)) => with_output_indices(&m),
        Ok(other) => panic!("{}: a {} model, expected Mealy", path.display(), other.kind()),
        Err(e) => panic!("{e} (set ENAP_BENCHMARKS to the benchmark folder)"),
    }
}

/// Learns `target` once; returns the states learned.
fn learn(target: &Mealy<String, SymbolIdx>, algorithm: Algorithm) -> usize {
    let learner = algorithm.learner::<Mealy<String, SymbolIdx>>(target.inputs().clone(), &LearnerConfig::default());
    let outcome = Experiment::builder(learner, PerfectOracle::symbols(target))
        .run(MachineOracle::symbols(target))
        .expect("a simulated machine answers every query");
    outcome.stats.states
}

fn bench_models(bencher: Bencher, name: &str, algorithm: Algorithm) {
    let target = model(name);
    bencher.bench_local(|| learn(divan::black_box(&target), algorithm));
}

#[divan::bench(args = MODELS)]
fn lstar(bencher: Bencher, name: &str) {
    bench_models(bencher, name, Algorithm::LStar);
}

#[divan::bench(args = MODELS)]
fn kv(bencher: Bencher, name: &str) {
    bench_models(bencher, name, Algorithm::Kv);
}

#[divan::bench(args = MODELS)]
fn lsharp(bencher: Bencher, name: &str) {
    bench_models(bencher, name, Algorithm::LSharp);
}

/// The scale target: a random minimal 1000-state Mealy machine, 5 inputs, 5 outputs.
#[divan::bench(args = [Algorithm::LStar, Algorithm::Kv, Algorithm::LSharp], sample_count = 5, sample_size = 1)]
fn random_mealy_1000(bencher: Bencher, algorithm: Algorithm) {
    let target: Mealy<String, SymbolIdx> = with_output_indices(&random_mealy(1000, 5, 5, 1).expect("valid sizes"));
    bencher.bench_local(|| learn(&target, algorithm));
}
