//! Hostile input (issue 17): one regression test per class of attack that used to give a wrong
//! verdict, crash, hang or mislead. Each asserts the exact exit code and the words of the
//! message; none may panic.

mod support;

use std::fs;
use std::io::Read;
use std::process::{Command, Stdio};

const CHAIN: &str = "examples/models/req_ack_chain.json";

fn assert_bad(args: &[&str], words: &str) {
    let (code, _, err) = support::run_enap_in(support::root(), args);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert!(err.contains(words), "{args:?}: expected `{words}` in: {err}");
}

/// `"req" OP "req" OP ...` with `n` operands.
fn chain_of(n: usize, op: &str) -> String {
    std::iter::repeat_n("\"req\"", n).collect::<Vec<_>>().join(op)
}

// --- wrong verdicts ---

#[test]
fn huge_step_bounds_are_checked_not_wrapped() {
    // F<=2 gives 0.75; every larger bound gives more, up to 1 — never the wrapped "P = 0".
    let (code, out, err) = support::run_enap_in(
        support::root(),
        &["check", CHAIN, "--prob", r#"P<=0.5 [ F<=18446744073709551614 "ack" ]"#],
    );
    assert_eq!(code, 1, "{out}{err}");
    assert!(out.contains(r#"P(F<=18446744073709551614 "ack") = 1 "#), "{out}");
    assert_bad(&["check", CHAIN, "--prob", r#"P<=0.5 [ F<=18446744073709551615 "ack" ]"#], "is too large");
    for q in [r#"P>=0.5 [ G<=10000000000 "req" ]"#, r#"P<=0.5 [ "req" U<=10000000000 "ack" ]"#] {
        let (code, out, err) = support::run_enap_in(support::root(), &["check", CHAIN, "--prob", q, "--json"]);
        assert_eq!(code, 1, "{q}: {out}{err}");
        assert!(out.contains(r#""converged":true"#) || out.contains("\"result\":\"violated\""), "{out}");
    }
    // The G query's value is exactly 0 (s0 is left with probability 1), the U query's 1.
    let (_, out, _) =
        support::run_enap_in(support::root(), &["check", CHAIN, "--prob", r#"P=? [ G<=10000000000 "req" ]"#]);
    assert!(out.contains(r#"P(G<=10000000000 "req") = 0 "#), "{out}");
    // Exact rationals without a fixed point grow each step: a huge bound is refused, a small
    // one answered exactly.
    assert_bad(&["check", CHAIN, "--exact", "--prob", r#"P<=0.5 [ F<=10000000000 "ack" ]"#], "drop --exact");
    let (code, out, _) =
        support::run_enap_in(support::root(), &["check", CHAIN, "--exact", "--prob", r#"P=? [ F<=2 "ack" ]"#]);
    assert_eq!(code, 0);
    assert!(out.contains("= 3/4"), "{out}");
}

#[test]
fn dot_detection_does_not_read_a_bad_mdp_as_a_moore_machine() {
    let dir = support::TempDir::new("t");
    for bad in ["go:NaN", "go:inf", "go:", "go:-inf"] {
        let src = format!(
            "digraph m {{\nq0 [label=\"init\"];\nq1 [label=\"goal\"];\nq0 -> q1 [label=\"go:1.0\"];\n\
             q1 -> q1 [label=\"{bad}\"];\n__start0 [label=\"\", shape=none];\n__start0 -> q0 [label=\"\"];\n}}\n"
        );
        let p = dir.write("bad.dot", &src);
        assert_bad(&["info", &p], ":5:1: ");
        let (_, _, err) = support::run_enap_in(support::root(), &["info", &p]);
        assert!(err.contains("every edge needs a probability"), "{bad}: {err}");
    }
    // Half the edges with a probability: still an MDP with a bad label, not Moore.
    let src = "digraph m {\nq0 [label=\"init\"];\nq1 [label=\"goal\"];\nq0 -> q1 [label=\"go:0.5\"];\n\
               q1 -> q1 [label=\"stay\"];\n__start0 [label=\"\", shape=none];\n__start0 -> q0 [label=\"\"];\n}\n";
    assert_bad(&["info", &dir.write("half.dot", src)], "\"stay\": it has no `:probability`");
    // A stochastic Mealy edge with NaN is about the probability, not non-determinism.
    let src = "digraph m {\nq0 [label=\"q0\"];\nq1 [label=\"q1\"];\nq0 -> q1 [label=\"go/x:NaN\"];\n\
               q0 -> q0 [label=\"go/y:0.5\"];\nq1 -> q1 [label=\"go/y:1.0\"];\n__start0 [label=\"\", shape=none];\n\
               __start0 -> q0;\n}\n";
    let p = dir.write("smm.dot", src);
    assert_bad(&["info", &p], "`NaN` is not a probability");
    assert_bad(&["info", "--type", "smm", &p], "`NaN` is not a probability");
}

#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = support::TempDir::new("t");
    let model = dir.file("m.dot");
    fs::copy(support::root().join("examples/models/tcp_linux_client.dot"), &model).unwrap();
    let before = fs::read(&model).unwrap();
    let parent = std::path::Path::new(&model).parent().unwrap().display().to_string();
    let dotted = format!("{parent}/./m.dot");
    let ltl = "G (in = CONNECT -> F out = \"SYN(FRESH,ZERO,0)\")";
    assert_bad(&["check", &model, "--ltl", ltl, "--dot", &dotted], "also the input (MODEL)");
    assert_bad(&["convert", &model, "--to", "json", "-o", &model], "also the input (MODEL)");
    assert_bad(&["minimize", &model, "-o", &dotted], "also the input (MODEL)");
    assert_bad(
        &["learn", "active", "--target", &model, "--type", "mealy", "--algorithm", "lstar", "--out", &model],
        "also the input",
    );
    assert_eq!(fs::read(&model).unwrap(), before, "the model is untouched");
    let data = dir.file("d.jsonl");
    fs::copy(support::root().join("examples/data/frozenlake.jsonl"), &data).unwrap();
    assert_bad(&["learn", "pmm", "--data", &data, "--out", &data], "also the input (--data)");
    assert_bad(&["learn", "alergia", "--data", &data, "--out", &data], "also the input (--data)");
    let stats = dir.file("s.json");
    assert_bad(&["learn", "pmm", "--data", &data, "--out", &stats, "--stats", &stats], "writes the same file");
    let spec = dir.write("p.spec", "ltl: G true\n");
    assert_bad(&["check", &model, "--spec", &spec, "--dot", &spec], "also the input (--spec)");
}

// --- crashes ---

#[test]
fn deep_formulas_are_refused_with_the_limit() {
    let dir = support::TempDir::new("t");
    let parens = format!("{}\"req\"{}", "(".repeat(5200), ")".repeat(5200));
    assert_bad(&["check", CHAIN, "--ltl", &parens], "nests deeper than 500 levels");
    assert_bad(&["check", CHAIN, "--ltlf", &format!("{}\"req\"", "! ".repeat(40_000))], "nests deeper than 500");
    assert_bad(&["check", CHAIN, "--ltl", &format!("{}\"req\"", "X ".repeat(40_000))], "nests deeper than 500");
    assert_bad(&["check", CHAIN, "--ltl", &chain_of(10_000, " -> ")], "nests deeper than 500");
    assert_bad(&["check", CHAIN, "--ltl", &chain_of(10_000, " | ")], "nests deeper than 500");
    let prob = format!("P>=0.5 [ F {}\"ack\"{} ]", "(".repeat(5200), ")".repeat(5200));
    assert_bad(&["check", CHAIN, "--prob", &prob], "nests deeper than 500 levels");
    let prob = format!("P>=0.5 [ F {}\"ack\" ]", "!".repeat(40_000));
    assert_bad(&["check", CHAIN, "--prob", &prob], "nests deeper than 500 levels");
    let spec = dir.write("deep.spec", &format!("ltl: {parens}\n"));
    assert_bad(&["check", CHAIN, "--spec", &spec], "nests deeper than 500 levels");
    // 400 levels are fine.
    let ok = format!("{}\"req\"{}", "(".repeat(400), ")".repeat(400));
    assert_eq!(support::run_enap_in(support::root(), &["check", CHAIN, "--ltl", &format!("G F {ok}")]).0, 0);
}

#[test]
fn dot_nesting_and_edges_into_the_start_marker_are_errors() {
    let dir = support::TempDir::new("t");
    let deep = format!(
        "digraph g {{\n{}\n{}\ns0 -> s0 [label=\"a/b\"];\n__start0 -> s0;\n}}\n",
        "subgraph {".repeat(5000),
        "}".repeat(5000)
    );
    assert_bad(&["info", &dir.write("deep.dot", &deep)], "nest deeper than 100 levels");
    let into = "digraph g {\ns0 -> s0 [label=\"a/b\"];\ns0 -> __start0 [label=\"a/b\"];\n__start0 -> s0;\n}\n";
    assert_bad(&["info", &dir.write("into.dot", into)], ":3:1: an edge s0 -> __start0 leads into the start marker");
}

#[test]
fn a_closed_pipe_ends_quietly_and_a_full_device_exits_3() {
    let args = ["random", "--type", "mealy", "--states", "3000", "--inputs", "3", "--outputs", "2", "--seed", "1"];
    let mut child = Command::new(env!("CARGO_BIN_EXE_enap"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child.stdout.as_mut().unwrap().read_exact(&mut first).unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "{err}");
    let tcp = "examples/models/tcp_linux_client.dot";
    let data = "examples/data/frozenlake.jsonl";
    let cmds: [&[&str]; 9] = [
        &args[..],
        &["info", CHAIN],
        &["convert", CHAIN, "--to", "dot"],
        &["check", CHAIN, "--ltl", "G F \"req\""],
        &["equiv", tcp, tcp],
        &["run", "pmm", "examples/models/frozenlake.json", "--inputs", "c0,c4"],
        &["symbolize", "--data", "examples/data/pick-place-features.jsonl"],
        &["learn", "pmm", "--data", data],
        &["learn", "active", "--target", tcp, "--type", "mealy", "--algorithm", "lstar", "--oracle", "perfect"],
    ];
    for cmd in cmds {
        let out = Command::new(env!("CARGO_BIN_EXE_enap"))
            .args(cmd)
            .current_dir(support::root())
            .stdout(fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(3), "{cmd:?}: {err}");
        assert!(err.contains("cannot write to standard output: No space left on device"), "{cmd:?}: {err}");
    }
}

#[test]
fn sizes_are_checked_before_anything_is_allocated() {
    let dir = support::TempDir::new("t");
    // 5,000 states × 5,000 inputs (25M cells) from a file of a few hundred KB.
    let n = 5000;
    let names = |p: &str| (0..n).map(|i| format!("\"{p}{i}\"")).collect::<Vec<_>>().join(",");
    let states = (0..n).map(|i| format!("{{\"id\":{i},\"label\":\"s{i}\"}}")).collect::<Vec<_>>().join(",");
    let json = format!(
        "{{\"format\":\"enap.mealy\",\"version\":1,\"initial\":0,\"inputs\":[{}],\"outputs\":[\"x\"],\
         \"states\":[{states}],\"transitions\":[{{\"from\":0,\"input\":\"i0\",\"output\":\"x\",\"to\":0}}]}}",
        names("i")
    );
    let too_big = "5000 states × 5000 inputs is a table of 25000000 (state, input) cells";
    assert_bad(&["info", &dir.write("wide.json", &json)], too_big);
    let mut dot = String::from("digraph g {\n");
    for i in 0..n {
        dot.push_str(&format!("s{i};\ns0 -> s0 [label=\"i{i}/x\"];\n"));
    }
    dot.push_str("__start0 -> s0;\n}\n");
    assert_bad(&["info", &dir.write("wide.dot", &dot)], too_big);
    assert_bad(&["random", "--type", "mealy", "--states", "1000000000"], "is too large (at most 67108864 transitions)");
    assert_bad(
        &["random", "--type", "pmm", "--states", "3", "--action-dim", "1000000000"],
        "action dimension 1000000000 is too large",
    );
    // A window longer than every episode is the whole history: learned, not allocated.
    let out = dir.file("w.json");
    let data = "examples/data/frozenlake.jsonl";
    let args = ["learn", "pmm", "--data", data, "--encoder", "window:1000000000", "--out", &out];
    let (code, _, err) = support::run_enap_in(support::root(), &args);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn symbolizing_too_few_or_huge_features_is_an_error() {
    let dir = support::TempDir::new("t");
    let episode = |rows: &[[f64; 2]]| {
        let steps: Vec<String> =
            rows.iter().map(|r| format!("{{\"features\":[{:e},{:e}],\"action\":[0]}}", r[0], r[1])).collect();
        format!("{{\"id\":\"e\",\"steps\":[{}]}}\n", steps.join(","))
    };
    let one = dir.write("one.jsonl", &episode(&[[1.0, 2.0]]));
    assert_bad(&["symbolize", "--data", &one], "HDBSCAN found no cluster among 1 steps");
    let two = dir.write("two.jsonl", &episode(&[[1.0, 2.0], [1.5, 2.0]]));
    assert_bad(&["symbolize", "--data", &two, "--min-cluster-size", "2"], "found no cluster among 2 steps");
    let five: Vec<[f64; 2]> = (0..5).map(|i| [f64::from(i), 0.0]).collect();
    let five = dir.write("five.jsonl", &episode(&five));
    assert_bad(
        &["symbolize", "--data", &five, "--min-cluster-size", "2", "--min-samples", "5"],
        "no cluster among 5 steps (min_cluster_size 2, min_samples 5)",
    );
    let huge: Vec<[f64; 2]> = (0..30).map(|i| [if i < 15 { 1.7e308 } else { -1.7e308 }, f64::from(i % 2)]).collect();
    let huge = dir.write("huge.jsonl", &episode(&huge));
    assert_bad(&["symbolize", "--data", &huge], "the features are too large to standardise");
}

#[test]
fn every_file_is_written_through_write_atomic() {
    // A write that fails part-way must leave the old file: nothing under src/ may create or
    // truncate a file except `io::atomic` (its own unit tests show the old file survives).
    let mut bad = Vec::new();
    let mut dirs = vec![support::root().join("src")];
    while let Some(d) = dirs.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") && !p.ends_with("io/atomic.rs") {
                let text = fs::read_to_string(&p).unwrap();
                // Test modules may write their own scratch files.
                let code = text.split("#[cfg(test)]").next().unwrap_or("");
                for (i, line) in code.lines().enumerate() {
                    if ["File::create(", "fs::write(", "OpenOptions"].iter().any(|w| line.contains(w)) {
                        bad.push(format!("{}:{}: {}", p.display(), i + 1, line.trim()));
                    }
                }
            }
        }
    }
    assert!(bad.is_empty(), "files written without io::write_atomic:\n{}", bad.join("\n"));
}

// --- hangs ---

#[test]
fn long_probability_bounds_and_big_ltl_formulas_end_quickly() {
    assert_bad(&["check", CHAIN, "--prob", r#"P<=1e-9999999 [ F "ack" ]"#], "more than 1000 digits");
    let (code, _, _) = support::run_enap_in(support::root(), &["check", CHAIN, "--prob", r#"P<=1e-300 [ F "ack" ]"#]);
    assert_eq!(code, 1);
    let chain = chain_of(15, " U ");
    assert_bad(&["check", CHAIN, "--ltl", &chain], "tableau nodes");
}

// --- output and messages ---

#[test]
fn empty_trace_files_are_errors() {
    let dir = support::TempDir::new("t");
    let p = dir.write("empty.jsonl", "\n\n");
    assert_bad(&["check", CHAIN, "--ltlf", "F \"ack\"", "--traces", &p], "the file has no episodes");
}

#[test]
fn a_byte_order_mark_is_accepted_everywhere() {
    let dir = support::TempDir::new("t");
    let bom = "\u{feff}";
    let json = fs::read_to_string(support::root().join(CHAIN)).unwrap();
    let m = dir.write("m.json", &format!("{bom}{json}"));
    let dot = fs::read_to_string(support::root().join("examples/models/tcp_linux_client.dot")).unwrap();
    let d = dir.write("m.dot", &format!("{bom}{dot}"));
    let spec = dir.write("s.spec", &format!("{bom}ltl: G F \"req\"\n"));
    let jsonl = fs::read_to_string(support::root().join("examples/data/frozenlake.jsonl")).unwrap();
    let data = dir.write("d.jsonl", &format!("{bom}{jsonl}"));
    let traces = dir.write("t.jsonl", &format!("{bom}{{\"id\": \"t\", \"steps\": [{{\"input\": \"step\"}}]}}\n"));
    assert_eq!(support::run_enap_in(support::root(), &["info", &m]).0, 0);
    assert_eq!(support::run_enap_in(support::root(), &["info", &d]).0, 0);
    assert_eq!(support::run_enap_in(support::root(), &["check", &m, "--spec", &spec]).0, 0);
    // Read past the mark: the error is about the trace's content, not its syntax.
    assert_bad(&["check", &m, "--ltlf", "true", "--traces", &traces], "the trace does not determine the model's state");
    let out = dir.file("a.json");
    assert_eq!(support::run_enap_in(support::root(), &["learn", "alergia", "--data", &data, "--out", &out]).0, 0);
}

#[test]
fn a_bad_ends_in_is_blamed_on_ends_in() {
    let (code, _, err) =
        support::run_enap_in(support::root(), &["check", CHAIN, "--ltlf", "F \"ack\"", "--ends-in", "nope"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--ends-in") && err.contains("unknown proposition `nope`"), "{err}");
    assert!(!err.contains("--ltlf"), "{err}");
}
