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
