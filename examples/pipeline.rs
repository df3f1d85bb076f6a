//! The whole enap pipeline on models and data shipped in the repository, as the CLI runs it.
//!
//! 1. Learn the TCP Linux client (`examples/models/tcp_linux_client.dot`) from a black box with
//!    L# and the default equivalence oracle, and check the result is exactly the target.
//! 2. Verify the LTL/LTLf properties of `specs/tcp_linux_client.spec` on the learned model; two of
//!    them are violated on purpose, and their counterexamples are printed as step tables.
//! 3. Learn the FrozenLake PMM of the ENAP paper's appendix from two demonstrations
//!    (`examples/data/frozenlake.jsonl`) with extended L*, run it as a reactive controller, and
//!    compute the probability of reaching the goal cell.
//!
//! Each step is one `enap` command (printed before it runs); the example asserts every exit
//! code. Files go to `target/pipeline/`.
//!
//! Run: `cargo run --release --example pipeline`

use std::path::{Path, PathBuf};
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

fn path(root: &Path, rel: &str) -> String {
    root.join(rel).display().to_string()
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = root.join("target/pipeline");
    std::fs::create_dir_all(&out).expect("create target/pipeline");
    let target = path(&root, "examples/models/tcp_linux_client.dot");
    let learned = path(&out, "tcp_learned.dot");
    let stats = path(&out, "tcp_stats.json");
    let spec = path(&root, "specs/tcp_linux_client.spec");
    let data = path(&root, "examples/data/frozenlake.jsonl");
    let pmm = path(&out, "frozenlake.json");

    println!("== 1. Active learning: the TCP Linux client as a black box");
    enap(&["info", &target], 0);
    enap(&["learn", "active", "--target", &target, "--type", "mealy", "--algorithm", "lsharp", "--out", &learned, "--stats", &stats], 0);
    enap(&["equiv", &learned, &target], 0);

    println!("\n== 2. Verification: LTL and LTLf properties of the learned model (two fail on purpose)");
    enap(&["check", &learned, "--spec", &spec], 1);

    println!("\n== 3. Extended L*: a PMM from two FrozenLake demonstrations");
    enap(&["learn", "pmm", "--data", &data, "--encoder", "window:1", "--out", &pmm], 0);
    enap(&["run", "pmm", &pmm, "--inputs", "c0,c4,c8,c9,c13,c14,c15"], 0);
    enap(&["check", &pmm, "--prob", "Pmax=? [ F in = c15 ]"], 0);

    println!("\nAll steps gave the expected results. Files are in {}.", out.display());
}
