//! The whole enap pipeline on models and data shipped in the repository, through the library.
//!
//! 1. Learn the TCP Linux client (`examples/models/tcp_linux_client.dot`) from a black box with
//!    L# and the default equivalence oracle, and check the result is exactly the target.
//! 2. Verify the LTL/LTLf properties of `specs/tcp_linux_client.spec` on the learned model; two of
//!    them are violated on purpose.
//! 3. Learn the FrozenLake PMM of the ENAP paper's appendix from two demonstrations
//!    (`examples/data/frozenlake.jsonl`) with extended L*, run it as a reactive controller, and
//!    check `specs/frozenlake.spec` on it (reachability of the goal, safety of every
//!    demonstrated prefix, and one property violated on purpose).
//! 4. From features instead of symbols: symbolize the pick-and-place demonstrations of
//!    `examples/data/pick-place-features.jsonl` with HDBSCAN while holding a quarter of the
//!    episodes out (all of them must be explained), run the PMM on one episode's raw features
//!    (symbolized step by step by the fitted symbolizer), and check `specs/pick_place.spec` (a
//!    failed grasp that goes back to reaching is found on purpose).
//!
//! Each step is what one `enap` command of the README does (named before it runs). Files go
//! to `target/pipeline/`.
//!
//! Run: `cargo run --example pipeline` (the debug build `cargo test` uses; add `--release` for speed)

use std::path::{Path, PathBuf};

use enap::automata::ops::equivalent;
use enap::automata::{DetMachine, Mealy, SymbolIdx};
use enap::check::report::{CheckOptions, Checker, Verdict};
use enap::check::spec::{parse_spec_file, PropertyKind};
use enap::io::dataset::Dataset;
use enap::io::{load_model, save_model, AnyModel};
use enap::learn::extended::{learn_pmm, EncoderSpec, ExtendedConfig, PmmPipeline};
use enap::learn::{Algorithm, Experiment, LearnerConfig, MachineSul, OracleSpec, SulOracle};
use enap::robot::PmmController;

/// Checks every property of `spec` on `model`, prints one line each, and returns how many
/// are violated.
fn check_spec(model: &AnyModel, spec: &str) -> usize {
    println!("\n$ enap check MODEL --spec {spec}");
    let text = std::fs::read_to_string(spec).expect("the specification is in the repository");
    let properties = parse_spec_file(spec, &text).expect("the specification parses");
    let checker = Checker::new(model);
    let options = CheckOptions::default();
    let mut violated = 0;
    for p in &properties {
        let report = match p.kind {
            PropertyKind::Prob => checker.check_prob(p, &options),
            _ => checker.check_temporal(p, &options).map(|(report, _)| report),
        }
        .expect("the property is checkable on this model");
        println!("{report}");
        violated += usize::from(report.result == Verdict::Violated);
    }
    violated
}

/// Runs the PMM as a controller on `inputs` and prints the phase it tracks.
fn run_controller(pmm: &enap::automata::Pmm, inputs: &[String]) {
    let inputs: Vec<SymbolIdx> =
        inputs.iter().map(|s| pmm.inputs().index_of(s).expect("an input of the learned PMM")).collect();
    let trace = PmmController::new(pmm).run(&inputs).expect("the controller runs");
    for (t, s) in trace.iter().enumerate() {
        println!(
            "{t:<4} {:<6} {:<8} -> {}",
            pmm.state(s.state).label,
            pmm.inputs().symbol(s.input),
            pmm.state(s.next).label
        );
    }
}

fn main() {
    // Paths below are relative to the repository root, as in the README.
    std::env::set_current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR"))).expect("enter the repository root");
    std::fs::create_dir_all("target/pipeline").expect("create target/pipeline");

    println!("== 1. Active learning: the TCP Linux client as a black box");
    println!("$ enap learn active --target examples/models/tcp_linux_client.dot --type mealy --algorithm lsharp");
    let AnyModel::Mealy(target) =
        load_model(Path::new("examples/models/tcp_linux_client.dot")).expect("the model loads")
    else {
        panic!("the TCP client is a Mealy machine")
    };
    let learner = Algorithm::LSharp.learner::<Mealy>(target.inputs().clone(), &LearnerConfig::default());
    let oracle = OracleSpec::Default.build::<Mealy, _>(&target, 0);
    let system = SulOracle::new(MachineSul::new(&target), target.inputs().clone());
    let outcome = Experiment::builder(learner, oracle).run(system).expect("the simulated system answers");
    println!(
        "learned {} states in {} rounds ({} membership queries)",
        outcome.stats.states, outcome.stats.learning_rounds, outcome.stats.membership_queries
    );
    assert!(equivalent(&outcome.hypothesis, &target).expect("same alphabets"), "L# learns the target exactly");
    let learned = AnyModel::Mealy(outcome.hypothesis);
    save_model(&learned, Path::new("target/pipeline/tcp_learned.dot")).expect("write the learned model");

    println!("\n== 2. Verification: LTL and LTLf properties of the learned model (two fail on purpose)");
    assert_eq!(check_spec(&learned, "specs/tcp_linux_client.spec"), 2);

    println!("\n== 3. Extended L*: a PMM from two FrozenLake demonstrations");
    println!("$ enap learn pmm --data examples/data/frozenlake.jsonl --encoder window:1");
    let data = Dataset::read("examples/data/frozenlake.jsonl").expect("the demonstrations load");
    let mut config = ExtendedConfig::default();
    config.encoder = EncoderSpec::Window(1);
    let frozenlake = learn_pmm(&data, &config).expect("extended L* learns").pmm;
    println!("learned {} states", frozenlake.num_states());
    let inputs: Vec<String> = ["c0", "c4", "c8", "c9", "c13", "c14", "c15"].map(String::from).to_vec();
    run_controller(&frozenlake, &inputs);
    let frozenlake = AnyModel::Pmm(frozenlake);
    save_model(&frozenlake, Path::new("target/pipeline/frozenlake.json")).expect("write the PMM");
    assert_eq!(check_spec(&frozenlake, "specs/frozenlake.spec"), 1);

    println!("\n== 4. From features: symbolize pick-and-place demonstrations, learn with a held-out quarter, check");
    println!("$ enap learn pmm --data examples/data/pick-place-features.jsonl --holdout 0.25 --seed 1");
    let features = Dataset::read("examples/data/pick-place-features.jsonl").expect("the demonstrations load");
    let mut config = ExtendedConfig::default();
    config.seed = 1;
    let pipeline = PmmPipeline { holdout: Some(0.25), seed: 1, ..PmmPipeline::new(config) };
    let mut prepared = pipeline.prepare(features.clone()).expect("hold out and symbolize");
    let learned = prepared.learn().expect("extended L* learns");
    let report = prepared.held_out_check(&learned).expect("a quarter was held out");
    println!("held out {} episodes: {} explained", report.episodes(), report.explained());
    assert_eq!(report.explained(), report.episodes(), "every held-out episode is explained");
    // The controller on raw features: each step of `ep07` symbolized by the fitted symbolizer.
    let symbolizer = &prepared.symbolization.as_ref().expect("the features were symbolized").symbolizer;
    let e = features.episode_ids().iter().position(|id| id == "ep07").expect("episode ep07");
    let cols = features.features().expect("the dataset has features");
    let symbols: Vec<String> = features
        .episode_range(e)
        .map(|r| symbolizer.inputs().symbol(symbolizer.assign(cols.row(r)).expect("a cluster")).clone())
        .collect();
    run_controller(&learned.pmm, &symbols);
    let pick_place = AnyModel::Pmm(learned.pmm);
    save_model(&pick_place, Path::new("target/pipeline/pick_place.json")).expect("write the PMM");
    assert_eq!(check_spec(&pick_place, "specs/pick_place.spec"), 1);

    println!("\nAll steps gave the expected results. Files are in target/pipeline/.");
}
