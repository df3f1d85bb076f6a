//! Shared test helpers: snapshot settings and paths to shipped and benchmark models.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The public benchmark models (AALpy's `DotModels`, MIT): the repository's copy in
/// `examples/models/aalpy/` (its `LICENSE-NOTE.txt` says where they come from).
pub fn benchmarks() -> PathBuf {
    root().join("examples/models/aalpy")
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

/// Runs the `enap` binary with `args` in `dir`: (exit code, stdout, stderr), the output as text.
/// A panic is never an answer: the test fails if stderr shows one.
pub fn run_enap_in(dir: impl AsRef<Path>, args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_enap"))
        .args(args)
        .current_dir(dir.as_ref())
        .output()
        .expect("enap runs");
    let (o, e) = output_text(&out);
    assert!(!e.contains("panicked"), "enap {args:?} panicked: {e}");
    (out.status.code().unwrap_or(-1), o, e)
}

/// Standard output and standard error of a run, as text.
pub fn output_text(o: &std::process::Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// A scratch folder `<tmp>/enap-<tag>-<pid>-<n>`, created empty and removed with everything in
/// it when the guard is dropped (also when the test panics), so test runs leave nothing behind.
pub struct TempDir(PathBuf);

impl TempDir {
    /// Creates a fresh folder; `tag` only makes its name readable.
    pub fn new(tag: &str) -> TempDir {
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("enap-{tag}-{}-{n}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        std::fs::create_dir_all(&dir).expect("temp dir");
        TempDir(dir)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// A path in the folder.
    pub fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// A path in the folder, as text (for command lines).
    pub fn file(&self, name: &str) -> String {
        self.0.join(name).display().to_string()
    }

    /// Writes `text` to `name` in the folder; returns its path as text.
    pub fn write(&self, name: &str, text: &str) -> String {
        let p = self.0.join(name);
        std::fs::write(&p, text).expect("write scratch file");
        p.display().to_string()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

/// A network file (JSON header + base64 safetensors, as `train bc/enap/encoder` write it) whose
/// last weight is NaN: the readers must refuse it.
pub fn with_nan_last_weight(network_file: &str) -> String {
    use base64::Engine as _;
    let mut v: serde_json::Value = serde_json::from_str(network_file).expect("a network file is JSON");
    let b64 = base64::engine::general_purpose::STANDARD;
    let mut weights = b64.decode(v["weights"]["data"].as_str().expect("base64 weights")).expect("valid base64");
    let n = weights.len();
    weights[n - 4..].copy_from_slice(&f32::NAN.to_le_bytes());
    v["weights"]["data"] = serde_json::json!(b64.encode(&weights));
    v.to_string()
}
