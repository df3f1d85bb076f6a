//! Progress bars and spinners are for a person at a terminal: with standard error a pipe (as
//! under this test harness), no command draws one. Each command below shows progress on a
//! terminal (`src/cli/progress.rs`); here its standard error must hold only its messages.

mod support;

use support::{root, run_enap_in, TempDir};

/// What progress drawing leaves on standard error: carriage returns and escape sequences
/// (redraws), indicatif's bar and spinner characters, the `[elapsed]` of the templates.
fn progress_marks(stderr: &str) -> Vec<&'static str> {
    let marks = ["\r", "\x1b[", "█", "░", "⠁", "⠂", "⠄", "⡀", "⢀", "⠠", "⠐", "⠈", "[0s]", "[1s]"];
    marks.into_iter().filter(|m| stderr.contains(m)).collect()
}

#[test]
fn no_command_draws_progress_when_standard_error_is_not_a_terminal() {
    let dir = TempDir::new("cli-progress");
    let out = |name: &str| dir.path().join(name).display().to_string();
    let (demos, learned, pmm) = (out("demos.jsonl"), out("learned.dot"), out("pmm.json"));
    let tcp = "examples/models/aalpy/TCP/tcp_server_windows_trans.dot";
    let commands: Vec<Vec<&str>> = vec![
        vec!["learn", "active", "--target", tcp, "--type", "mealy", "--algorithm", "kv", "--oracle", "perfect"],
        vec![
            "learn",
            "active",
            "--target",
            tcp,
            "--type",
            "mealy",
            "--algorithm",
            "lstar",
            "--oracle",
            "perfect",
            "--out",
            &learned,
        ],
        vec!["check", "examples/models/tcp_linux_client.dot", "--spec", "specs/tcp_linux_client.spec"],
        vec!["convert", tcp, "--to", "json"],
        vec!["learn", "alergia", "--data", "examples/data/frozenlake.jsonl"],
        vec!["learn", "pmm", "--data", "examples/data/frozenlake.jsonl", "--encoder", "window:1", "--out", &pmm],
        vec!["symbolize", "--data", "examples/data/pick-place-features.jsonl"],
        vec!["sim", "record", "--task", "grasp-retry", "--episodes", "3", "--seed", "1", "--out", &demos],
        vec!["eval", "--task", "grasp-retry", "--policy", "expert", "--episodes", "3"],
        vec!["bench", "active", "--random-mealy", "12", "--algorithms", "lstar,kv"],
        vec!["bench", "ltl", "--states", "300"],
        vec!["bench", "prob", "--states", "300", "--transitions", "1500"],
    ];
    for args in &commands {
        let (code, _, stderr) = run_enap_in(root(), args);
        assert!(code == 0 || code == 1, "enap {args:?} failed ({code}): {stderr}");
        assert!(progress_marks(&stderr).is_empty(), "enap {args:?} drew progress: {stderr:?}");
    }
    // Commands that report on standard error still do, in plain lines.
    let (_, _, stderr) = run_enap_in(root(), &["symbolize", "--data", "examples/data/pick-place-features.jsonl"]);
    assert!(stderr.lines().count() >= 1 && !stderr.contains('\r'), "{stderr:?}");
}
