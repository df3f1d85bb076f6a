//! Shared test helpers: snapshot settings and paths to shipped and benchmark models.
#![allow(dead_code)]

use std::path::PathBuf;

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The public benchmark models: `../shared/benchmarks/aalpy-dotmodels` beside the checkout, or
/// two levels up when the checkout is a worktree in a folder of worktrees.
pub fn benchmarks() -> PathBuf {
    let beside = root().join("../shared/benchmarks/aalpy-dotmodels");
    if beside.is_dir() {
        return beside;
    }
    root().join("../../shared/benchmarks/aalpy-dotmodels")
}

/// Insta settings used by every snapshot test: snapshots live in `<root>/snapshots`, named
/// without a module prefix.
pub fn snapshot_settings() -> insta::Settings {
    let mut s = insta::Settings::clone_current();
    s.set_snapshot_path(root().join("snapshots"));
    s.set_prepend_module_to_snapshot(false);
    s
}

/// Runs the `enap` binary built for these tests with `args` (in the current directory).
pub fn run_enap(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_enap")).args(args).output().expect("enap runs")
}

/// Standard output and standard error of a run, as text.
pub fn output_text(o: &std::process::Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// A path for a scratch file: `<tmp>/enap-<tag>-<pid>/<name>` (the folder is created).
pub fn temp_path(tag: &str, name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("enap-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name).display().to_string()
}
