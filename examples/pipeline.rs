//! The whole enap pipeline on models and data shipped in the repository, as the CLI runs it.
//!
//! 1. Learn the TCP Linux client (`examples/models/tcp_linux_client.dot`) from a black box with
//!    L# and the default equivalence oracle, and check the result is exactly the target.
//! 2. Verify the LTL/LTLf properties of `specs/tcp_linux_client.spec` on the learned model; two of
//!    them are violated on purpose, and their counterexamples are printed as step tables.
//! 3. Learn the FrozenLake PMM of the ENAP paper's appendix from two demonstrations
//!    (`examples/data/frozenlake.jsonl`) with extended L*, run it as a reactive controller, and
//!    check `specs/frozenlake.spec` on it (reachability of the goal, safety of
//!    every demonstrated prefix, and one property violated on purpose, whose counterexample
//!    names the demonstration steps behind each edge).
//! 4. From features instead of symbols: symbolize the pick-and-place demonstrations of
//!    `examples/data/pick-place-features.jsonl` with HDBSCAN, learn their PMM while holding a
//!    quarter of the episodes out (all of them must be explained), run it on one episode's raw
//!    features (symbolized step by step by the saved symbolizer), and check
//!    `specs/pick_place.spec` (a failed grasp that goes back to reaching is found on purpose).
//!
//! Each step is one `enap` command (printed before it runs); the example asserts every exit
//! code. Files go to `target/pipeline/`.
//!
//! Run: `cargo run --example pipeline` (the debug build `cargo test` uses; add `--release` for speed)

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use enap::cli::{run, Cli};

/// Runs one `enap` command line, printing it first, and checks its exit code.
fn enap(args: &[&str], expected: u8) {
    println!("\n$ enap {}", args.join(" "));
    let cli = Cli::try_parse_from(std::iter::once("enap").chain(args.iter().copied()))
        .unwrap_or_else(|e| panic!("bad command line: {e}"));
    let code = match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    };
    assert_eq!(code, ExitCode::from(expected), "`enap {}` should exit with {expected}", args.join(" "));
}

fn main() {
    // Paths below are relative to the repository root, as in the README.
    std::env::set_current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR"))).expect("enter the repository root");
    std::fs::create_dir_all("target/pipeline").expect("create target/pipeline");
    let target = "examples/models/tcp_linux_client.dot";
    let learned = "target/pipeline/tcp_learned.dot";
    let stats = "target/pipeline/tcp_stats.json";
    let spec = "specs/tcp_linux_client.spec";
    let data = "examples/data/frozenlake.jsonl";
    let pmm = "target/pipeline/frozenlake.json";

    println!("== 1. Active learning: the TCP Linux client as a black box");
    enap(&["info", target], 0);
    enap(
        &[
            "learn",
            "active",
            "--target",
            target,
            "--type",
            "mealy",
            "--algorithm",
            "lsharp",
            "--out",
            learned,
            "--stats",
            stats,
        ],
        0,
    );
    enap(&["equiv", learned, target], 0);

    println!("\n== 2. Verification: LTL and LTLf properties of the learned model (two fail on purpose)");
    enap(&["check", learned, "--spec", spec], 1);

    println!("\n== 3. Extended L*: a PMM from two FrozenLake demonstrations");
    enap(&["learn", "pmm", "--data", data, "--encoder", "window:1", "--out", pmm], 0);
    enap(&["run", "pmm", pmm, "--inputs", "c0,c4,c8,c9,c13,c14,c15"], 0);
    enap(&["check", pmm, "--spec", "specs/frozenlake.spec"], 1);

    println!("\n== 4. From features: symbolize pick-and-place demonstrations, learn with a held-out quarter, check");
    let pp = "target/pipeline/pick_place.json";
    enap(
        &[
            "symbolize",
            "--data",
            "examples/data/pick-place-features.jsonl",
            "--out",
            "target/pipeline/pick_place_symbols.jsonl",
        ],
        0,
    );
    let pp_stats = "target/pipeline/pick_place_stats.json";
    let symbolizer = "target/pipeline/pick_place_symbolizer.json";
    enap(
        &[
            "learn",
            "pmm",
            "--data",
            "examples/data/pick-place-features.jsonl",
            "--holdout",
            "0.25",
            "--seed",
            "1",
            "--out",
            pp,
            "--stats",
            pp_stats,
            "--save-symbolizer",
            symbolizer,
        ],
        0,
    );
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(pp_stats).expect("stats written")).expect("stats are JSON");
    assert_eq!(stats["held_out"]["explained"], stats["held_out"]["episodes"], "every held-out episode is explained");
    // The controller on raw features: each step symbolized online by the saved symbolizer.
    let features = "examples/data/pick-place-features.jsonl";
    enap(&["run", "pmm", pp, "--features", features, "--symbolizer", symbolizer, "--episode", "ep07"], 0);
    enap(&["check", pp, "--spec", "specs/pick_place.spec"], 1);

    println!("\nAll steps gave the expected results. Files are in target/pipeline/.");
}
