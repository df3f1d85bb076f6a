//! `enap equiv`, `enap minimize` and `enap random` end to end.

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;

use enap::automata::ops::{equivalent, is_minimal};
use enap::automata::DetMachine;
use enap::io::{load_model, AnyModel};

use support::run_enap as enap;

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

/// A fresh scratch directory for one test.
fn scratch(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_ops").join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bench(rel: &str) -> String {
    support::benchmarks().join(rel).to_str().unwrap().to_string()
}

fn states(model: &AnyModel) -> usize {
    match model {
        AnyModel::Dfa(m) => m.num_states(),
        AnyModel::Mealy(m) => m.num_states(),
        AnyModel::Moore(m) => m.num_states(),
        AnyModel::Pmm(m) => m.num_states(),
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// A Mealy machine over a, b: s0 -a/x-> s1 -a/y-> s0, b loops with output x.
const TOGGLE: &str = r#"digraph g {
s0 [label="s0"];
s1 [label="s1"];
s0 -> s1 [label="a/x"];
s1 -> s0 [label="a/y"];
s0 -> s0 [label="b/x"];
s1 -> s1 [label="b/x"];
__start0 [label="", shape=none];
__start0 -> s0 [label=""];
}
"#;

/// TOGGLE with s1's b-loop output changed to y: differs on `a b`.
const TOGGLE_MUTATED: &str = r#"digraph g {
s0 [label="s0"];
s1 [label="s1"];
s0 -> s1 [label="a/x"];
s1 -> s0 [label="a/y"];
s0 -> s0 [label="b/x"];
s1 -> s1 [label="b/y"];
__start0 [label="", shape=none];
__start0 -> s0 [label=""];
}
"#;

/// TOGGLE unrolled to four states (t0 ≡ t2, t1 ≡ t3) plus an unreachable state.
const TOGGLE_UNROLLED: &str = r#"digraph g {
t0 [label="t0"];
t1 [label="t1"];
t2 [label="t2"];
t3 [label="t3"];
junk [label="junk"];
t0 -> t1 [label="a/x"];
t1 -> t2 [label="a/y"];
t2 -> t3 [label="a/x"];
t3 -> t0 [label="a/y"];
t0 -> t2 [label="b/x"];
t1 -> t3 [label="b/x"];
t2 -> t0 [label="b/x"];
t3 -> t1 [label="b/x"];
junk -> t0 [label="a/z"];
junk -> junk [label="b/z"];
__start0 [label="", shape=none];
__start0 -> t0 [label=""];
}
"#;

#[test]
fn equiv_reports_equivalent_models() {
    let dir = scratch("equiv_equal");
    let (a, b) = (write(&dir, "a.dot", TOGGLE), write(&dir, "b.dot", TOGGLE_UNROLLED));
    let o = enap(&["equiv", &a, &b]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(stdout(&o), "equivalent\n");
    let o = enap(&["equiv", "--json", &a, &b]);
    assert_eq!(stdout(&o), "{\"equivalent\":true}\n");
}

#[test]
fn equiv_prints_the_shortest_separating_word_and_exits_1() {
    let dir = scratch("equiv_differ");
    let (a, b) = (write(&dir, "a.dot", TOGGLE), write(&dir, "b.dot", TOGGLE_MUTATED));
    let o = enap(&["equiv", &a, &b]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stdout(&o),
        format!("not equivalent: shortest separating word (length 2): a b\noutputs:\n  {a}: x x\n  {b}: x y\n")
    );
    let o = enap(&["equiv", "--json", &a, &b]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stdout(&o),
        "{\"equivalent\":false,\"word\":[\"a\",\"b\"],\"output_a\":[\"x\",\"x\"],\"output_b\":[\"x\",\"y\"]}\n"
    );
}

#[test]
fn equiv_on_benchmarks() {
    let bsd = bench("TCP/tcp_server_bsd_trans.dot");
    let o = enap(&["equiv", &bsd, &bsd]);
    assert_eq!((o.status.code(), stdout(&o)), (Some(0), "equivalent\n".to_string()));
    let win = bench("TCP/tcp_server_windows_trans.dot");
    let o = enap(&["equiv", &win, &bsd]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stdout(&o).starts_with("not equivalent: shortest separating word (length 1): ACK(V,V,0)\n"),
        "{}",
        stdout(&o)
    );
    // DFA: the empty word separates, outputs include the initial state's.
    let o = enap(&["equiv", &bench("tomitaGrammars/tomita_1.dot"), &bench("tomitaGrammars/tomita_2.dot")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).starts_with(
        "not equivalent: shortest separating word (length 0): ε (the empty word)\noutputs (the first output is the initial state's):\n"
    ));
}

#[test]
fn equiv_bad_input_exits_2() {
    let dir = scratch("equiv_bad");
    let a = write(&dir, "a.dot", TOGGLE);
    // different kinds
    let o = enap(&["equiv", &a, &bench("Angluin_Moore.dot")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("(a mealy model)") && stderr(&o).contains("same kind"), "{}", stderr(&o));
    // different input symbols
    let c = write(&dir, "c.dot", &TOGGLE.replace("b/x", "c/x"));
    let o = enap(&["equiv", &a, &c]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("only the first model has \"b\"; only the second model has \"c\""), "{}", stderr(&o));
    // probabilistic model
    let o = enap(&["equiv", &a, &bench("MDPs/slot_machine.dot")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("probabilistic model"), "{}", stderr(&o));
    // missing and truncated files
    let o = enap(&["equiv", &a, dir.join("nope.dot").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nope.dot"), "{}", stderr(&o));
    let t = write(&dir, "t.dot", &TOGGLE[..40]);
    let o = enap(&["equiv", &t, &a]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("t.dot"), "{}", stderr(&o));
}

#[test]
fn minimize_benchmarks_to_their_true_size() {
    let dir = scratch("minimize_bench");
    for (rel, n, ext) in
        [("TCP/tcp_server_bsd_trans.dot", 55, "dot"), ("MQTT/ActiveMQ__two_client_will_retain.dot", 18, "json")]
    {
        let out = dir.join(format!("min.{ext}"));
        let o = enap(&["minimize", &bench(rel), "-o", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let min = load_model(&out).unwrap();
        assert_eq!(states(&min), n, "{rel}");
        let orig = load_model(&support::benchmarks().join(rel)).unwrap();
        match (&orig, &min) {
            (AnyModel::Mealy(a), AnyModel::Mealy(b)) => assert!(equivalent(a, b).unwrap() && is_minimal(b)),
            _ => panic!("{rel} should be a Mealy machine"),
        }
        let o = enap(&["equiv", &bench(rel), out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0));
    }
}

#[test]
fn minimize_merges_and_numbers_states_canonically() {
    let dir = scratch("minimize_merge");
    let big = write(&dir, "big.dot", TOGGLE_UNROLLED);
    let o = enap(&["minimize", &big]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Printed as DOT on stdout; equal to minimising the already minimal TOGGLE.
    let small = write(&dir, "small.dot", TOGGLE);
    let o2 = enap(&["minimize", &small]);
    // The unreachable state's output `z` stays in the alphabet, which the DOT declares.
    let big_out = stdout(&o);
    assert!(big_out.contains(r#"enap_outputs="[\"x\",\"y\",\"z\"]";"#), "{big_out}");
    let undeclared: String = big_out.lines().filter(|l| !l.starts_with("enap_")).map(|l| format!("{l}\n")).collect();
    assert_eq!(undeclared, stdout(&o2));
    let o = o2;
    assert_eq!(
        stdout(&o),
        "digraph g {\ns0 [label=\"s0\"];\ns1 [label=\"s1\"];\ns0 -> s1 [label=\"a/x\"];\ns0 -> s0 [label=\"b/x\"];\n\
         s1 -> s0 [label=\"a/y\"];\ns1 -> s1 [label=\"b/x\"];\n__start0 [label=\"\", shape=none];\n\
         __start0 -> s0 [label=\"\"];\n}\n"
    );
}

#[test]
fn minimize_bad_input_exits_2() {
    let dir = scratch("minimize_bad");
    let a = write(&dir, "a.dot", TOGGLE);
    let o = enap(&["minimize", &a, "-o", dir.join("out.txt").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("out.txt") && stderr(&o).contains("extension"), "{}", stderr(&o));
    let o = enap(&["minimize", &bench("MDPs/slot_machine.dot")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("probabilistic model"));
    let two_edges = write(
        &dir,
        "nd.dot",
        &TOGGLE.replace("s1 -> s1 [label=\"b/x\"];", "s1 -> s1 [label=\"b/x\"];\ns1 -> s0 [label=\"b/y\"];"),
    );
    let o = enap(&["minimize", &two_edges]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nd.dot"), "{}", stderr(&o));
}

#[test]
fn random_is_deterministic_minimal_and_reloadable() {
    let dir = scratch("random");
    for (kind, ext) in [("dfa", "dot"), ("mealy", "dot"), ("moore", "json"), ("mealy", "json")] {
        let (p1, p2, p3) = (dir.join(format!("1.{ext}")), dir.join(format!("2.{ext}")), dir.join(format!("3.{ext}")));
        let args = |p: &Path, seed: &str| {
            let o = enap(&[
                "random",
                "--type",
                kind,
                "--states",
                "40",
                "--inputs",
                "3",
                "--outputs",
                "3",
                "--seed",
                seed,
                "-o",
                p.to_str().unwrap(),
            ]);
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        };
        args(&p1, "5");
        args(&p2, "5");
        args(&p3, "6");
        let (b1, b2, b3) = (std::fs::read(&p1).unwrap(), std::fs::read(&p2).unwrap(), std::fs::read(&p3).unwrap());
        assert_eq!(b1, b2, "{kind}: same seed, same bytes");
        assert_ne!(b1, b3, "{kind}: another seed, another machine");
        let m = load_model(&p1).unwrap();
        assert_eq!(states(&m), 40);
        let minimal = match &m {
            AnyModel::Dfa(d) => is_minimal(d) && d.is_complete(),
            AnyModel::Mealy(d) => is_minimal(d) && d.is_complete() && d.outputs().len() <= 3,
            AnyModel::Moore(d) => is_minimal(d) && d.is_complete(),
            AnyModel::Pmm(_) => false,
        };
        assert!(minimal, "{kind}");
    }
    // PMM: same bytes for the same seed, JSON reloads.
    let p = dir.join("p.json");
    let run = || {
        let o = enap(&[
            "random",
            "--type",
            "pmm",
            "--states",
            "6",
            "--inputs",
            "2",
            "--outputs",
            "2",
            "--branching",
            "2",
            "--self-loop",
            "0.75",
            "--action-dim",
            "2",
            "--seed",
            "9",
            "-o",
            p.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        std::fs::read(&p).unwrap()
    };
    assert_eq!(run(), run());
    match load_model(&p).unwrap() {
        AnyModel::Pmm(m) => {
            assert_eq!(m.num_states(), 6);
            assert!(m.is_complete());
        }
        other => panic!("expected a PMM, got {:?}", other.kind()),
    }
    // stdout is DOT, byte-identical across runs
    let a = enap(&["random", "--type", "moore", "--states", "5", "--seed", "1"]);
    let b = enap(&["random", "--type", "moore", "--states", "5", "--seed", "1"]);
    assert!(stdout(&a).starts_with("digraph g {"));
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn random_bad_parameters_exit_2() {
    for args in [
        &["random", "--type", "dfa", "--states", "0"][..],
        &["random", "--type", "mealy", "--states", "4", "--outputs", "1"],
        &["random", "--type", "moore", "--states", "4", "--inputs", "0"],
        &["random", "--type", "pmm", "--states", "3", "--self-loop", "1.5"],
        &["random", "--type", "pmm", "--states", "3", "--branching", "0"],
        &["random", "--type", "nfa", "--states", "3"],
        &["random", "--type", "dfa", "--states", "3", "-o", "x.txt"],
    ] {
        let o = enap(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).is_empty());
    }
}

#[test]
fn help_texts_carry_an_example() {
    for cmd in ["equiv", "minimize", "random"] {
        let o = enap(&[cmd, "--help"]);
        assert_eq!(o.status.code(), Some(0));
        let text = stdout(&o);
        assert!(
            (text.contains("Example:\n  enap ") || text.contains("Examples:\n  enap "))
                && text.contains(&format!("enap {cmd} ")),
            "{cmd}: {text}"
        );
    }
}
