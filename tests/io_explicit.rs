//! Storm's DRN and PRISM's explicit `.tra`/`.lab`/`.sta` files: reading the files as Storm and
//! PRISM write them, exact round trips through enap's writers, errors naming file and line,
//! and `enap convert` between every format.

mod support;

use std::path::Path;

use enap::automata::ops::{random_pmm, RandomPmmConfig};
use enap::automata::{Pmm, StateId};
use enap::check::prob::{evaluate_str, ProbOptions};
use enap::io::{load_model, load_model_with, save_model, AnyModel, LoadOptions, Location};
use support::TempDir;

fn data(name: &str) -> std::path::PathBuf {
    support::root().join("tests/data/explicit").join(name)
}

fn pmm(m: AnyModel) -> Pmm {
    match m {
        AnyModel::Pmm(p) => p,
        other => panic!("expected a PMM, got a {}", other.kind().name()),
    }
}

fn branches(p: &Pmm, s: u32, input: &str) -> Vec<(u32, f64)> {
    let i = p.inputs().index_of(&input.to_string()).unwrap_or_else(|| panic!("no input {input}"));
    p.distribution(StateId(s), i).iter().map(|b| (b.to.0, b.prob)).collect()
}

#[test]
fn a_drn_file_as_storm_writes_it_reads_with_labels_actions_and_fractions() {
    let p = pmm(load_model(&data("storm_mdp.drn")).unwrap());
    assert_eq!(p.num_states(), 4);
    assert_eq!(p.inputs().symbols(), ["0", "1"]);
    assert_eq!(p.initial(), StateId(0));
    assert_eq!(branches(&p, 0, "0"), [(1, 0.5), (2, 0.5)]);
    assert_eq!(branches(&p, 0, "1"), [(3, 1.0)]);
    assert_eq!(branches(&p, 3, "0"), [(0, 1.0 / 3.0), (3, 2.0 / 3.0)]);
    // `init` marks the initial state and is not kept; quoted labels keep their space.
    let props: Vec<Vec<String>> = p.states().iter().map(|s| s.props.clone()).collect();
    assert_eq!(props, [vec![], vec!["two words".to_string()], vec!["goal".into()], vec!["goal".into(), "done".into()]]);
    // Pmax(F goal) = 1 from state 0 (action 1 reaches goal surely).
    let r = evaluate_str(&p, "Pmax=? [ F \"goal\" ]", &ProbOptions::default()).unwrap();
    assert!((r.lower - 1.0).abs() < 1e-6, "{r}");
    let r = evaluate_str(&p, "Pmin=? [ F \"goal\" ]", &ProbOptions::default()).unwrap();
    assert!((r.lower - 0.5).abs() < 1e-6 && (r.upper - 0.5).abs() < 1e-6, "{r}");
}

#[test]
fn six_digit_probabilities_need_normalize() {
    let e = load_model(&data("storm_dtmc_6digits.drn")).unwrap_err();
    assert_eq!(e.location(), &Location::Line { line: 12, column: 0 }, "{e}");
    assert!(e.to_string().contains("sum to 0.999999") && e.to_string().contains("--normalize"), "{e}");
    let opts = LoadOptions { normalize_probabilities: true, ..Default::default() };
    let p = pmm(load_model_with(&data("storm_dtmc_6digits.drn"), &opts).unwrap());
    let b = branches(&p, 0, "0");
    assert!((b[0].1 + b[1].1 - 1.0).abs() < 1e-15 && (b[0].1 - 1.0 / 3.0).abs() < 1e-6, "{b:?}");
}

#[test]
fn prism_explicit_files_read_with_labels_and_state_values() {
    let p = pmm(load_model(&data("prism_mdp.tra")).unwrap());
    assert_eq!(p.inputs().symbols(), ["go", "stay"]);
    assert_eq!(branches(&p, 0, "go"), [(1, 0.5), (2, 0.5)]);
    assert_eq!(branches(&p, 0, "stay"), [(0, 1.0)]);
    let names: Vec<&str> = p.states().iter().map(|s| s.label.as_str()).collect();
    assert_eq!(names, ["x=0,y=0", "x=1,y=0", "x=1,y=1"]);
    assert_eq!(p.state(StateId(2)).props, ["goal"]);
    let c = pmm(load_model(&data("prism_dtmc.tra")).unwrap());
    assert_eq!(c.inputs().symbols(), ["step"]);
    let r = evaluate_str(&c, "Pmax=? [ F \"goal\" ]", &ProbOptions::default()).unwrap();
    assert!((r.lower - 0.75).abs() < 1e-6, "{r}");
}

/// Random PMMs without outputs, with propositions and a deadlock state.
fn models() -> Vec<AnyModel> {
    let mut out = Vec::new();
    for (seed, inputs) in [(1, 1), (2, 2), (3, 3)] {
        let cfg = RandomPmmConfig { states: 7, inputs, outputs: 0, self_loop: Some(0.3), seed, ..Default::default() };
        let (ins, outs, init, mut states, mut dist) = random_pmm(&cfg).unwrap().into_parts();
        states[2].props = vec!["goal".into(), "two".into()];
        states[5].label = "named \"state\"".into();
        for i in 0..inputs {
            dist[4 * inputs + i].clear();
        }
        let m = Pmm::from_parts(ins, outs, init, states, dist).unwrap();
        assert_eq!(m.enabled(StateId(4)).count(), 0);
        out.push(AnyModel::Pmm(m));
    }
    out
}

#[test]
fn drn_round_trips_exactly() {
    let dir = TempDir::new("drn_rt");
    for (n, m) in models().into_iter().enumerate() {
        let path = dir.join(&format!("m{n}.drn"));
        save_model(&m, &path).unwrap();
        let back = load_model(&path).unwrap();
        assert_eq!(back, m, "model {n}:\n{}", std::fs::read_to_string(&path).unwrap());
    }
}

#[test]
fn prism_explicit_round_trips_exactly_but_for_state_names() {
    let dir = TempDir::new("tra_rt");
    for (n, m) in models().into_iter().enumerate() {
        let path = dir.join(&format!("m{n}.tra"));
        save_model(&m, &path).unwrap();
        assert!(dir.join(&format!("m{n}.lab")).exists());
        let back = pmm(load_model(&path).unwrap());
        let AnyModel::Pmm(want) = &m else { unreachable!() };
        let (wi, wo, winit, mut wstates, wdist) = want.clone().into_parts();
        for (i, st) in wstates.iter_mut().enumerate() {
            st.label = format!("s{i}");
        }
        let want = Pmm::from_parts(wi, wo, winit, wstates, wdist).unwrap();
        assert_eq!(back, want, "model {n}:\n{}", std::fs::read_to_string(&path).unwrap());
    }
}

#[test]
fn models_drn_cannot_hold_are_refused_before_a_file_is_written() {
    let dir = TempDir::new("drn_refuse");
    let mealy = load_model(&support::benchmarks().join("Angluin_Mealy.dot")).unwrap();
    let path = dir.join("m.drn");
    let e = save_model(&mealy, &path).unwrap_err();
    assert!(e.to_string().contains("Mealy machine cannot be written as DRN"), "{e}");
    assert!(!path.exists());
    // An SMM's outputs are not state labels: refused; an MDP's are: dropped.
    let cfg = RandomPmmConfig { states: 5, inputs: 2, outputs: 3, seed: 4, ..Default::default() };
    let smm = AnyModel::Pmm(random_pmm(&cfg).unwrap());
    assert!(save_model(&smm, &path).unwrap_err().to_string().contains("not the labels of the states"));
    let mdp = pmm(load_model(&support::benchmarks().join("MDPs/faulty_car_alarm.dot")).unwrap());
    save_model(&AnyModel::Pmm(mdp.clone()), &path).unwrap();
    let back = pmm(load_model(&path).unwrap());
    assert_eq!((back.num_states(), back.num_branches()), (mdp.num_states(), mdp.num_branches()));
    for q in ["Pmax=? [ F \"alarm\" ]", "Pmin=? [ F<=5 \"alarm\" ]"] {
        let (a, b) = (evaluate_str(&mdp, q, &ProbOptions::default()), evaluate_str(&back, q, &ProbOptions::default()));
        if let (Ok(a), Ok(b)) = (a, b) {
            assert!((a.lower - b.lower).abs() < 1e-12 && (a.upper - b.upper).abs() < 1e-12, "{q}: {a} vs {b}");
        }
    }
    // A DFA becomes a Dirac MDP with `accepting` labels.
    let dfa = load_model(&support::benchmarks().join("tomitaGrammars/tomita_3.dot")).unwrap();
    save_model(&dfa, &path).unwrap();
    let back = pmm(load_model(&path).unwrap());
    assert!(back.states().iter().any(|s| s.props == ["accepting"]));
}

#[test]
fn bad_files_name_the_file_and_line() {
    let dir = TempDir::new("drn_bad");
    let good = std::fs::read_to_string(data("storm_mdp.drn")).unwrap();
    let cases = [
        (good.replace("@type: MDP", "@type: CTMC"), 3, "not `CTMC`"),
        (good.replace("state 1 [0]", "state 2 [0]"), 20, "expected state 1"),
        (good.replace("\t\t3 : 1\n", "\t\t9 : 1\n"), 19, "target state 9 is past the 4 states"),
        (good.replace("1 : 0.5", "1 : 1.5"), 16, "expected a probability in (0, 1]"),
        (good.replace("\t\t1 : 0.5", "\t\t1 0.5"), 16, "expected `state N"),
        (good.replace("@nr_states\n4", "@nr_states\n5"), 29, "`@nr_states` is 5, but the file has 4"),
        (good.replace("@value_type: double", "@valu: double"), 4, "expected a header line"),
        (good.replace("\taction 1 [0]", "\taction 0 [0]"), 18, "two choices `0`"),
    ];
    for (text, line, msg) in cases {
        let p = dir.write("bad.drn", &text);
        let e = load_model(Path::new(&p)).unwrap_err();
        assert_eq!(e.location(), &Location::Line { line, column: 0 }, "{e}");
        assert!(e.to_string().contains(msg), "{e}");
        assert!(e.to_string().starts_with(&format!("{p}:{line}: ")), "{e}");
        let out = support::run_enap(&["info", &p]);
        assert_eq!(out.status.code(), Some(2));
    }
    let tra = dir.write("t.tra", "2 2\n0 1 0.5\n1 1 1\n");
    dir.write("t.lab", "0=\"init\"\n0: 0\n");
    let e = load_model(Path::new(&tra)).unwrap_err();
    assert!(e.to_string().contains("sum to 0.5"), "{e}");
    let tra = dir.write("u.tra", "2 2\n0 1 1\n1 1 1\n");
    let e = load_model(Path::new(&tra)).unwrap_err();
    assert!(e.to_string().contains("u.lab is missing"), "{e}");
    dir.write("u.lab", "0=\"init\"\n7: 0\n");
    let e = load_model(Path::new(&tra)).unwrap_err();
    assert_eq!(e.location(), &Location::Line { line: 2, column: 0 }, "{e}");
}

#[test]
fn convert_goes_between_every_format_by_extension_or_to() {
    let dir = TempDir::new("convert_all");
    let src = data("storm_mdp.drn");
    let (json, drn, tra) = (dir.file("m.json"), dir.file("m.drn"), dir.file("m.tra"));
    let run = |from: &str, to: &str| {
        let out = support::run_enap(&["convert", from, "-o", to]);
        assert_eq!(out.status.code(), Some(0), "{from} -> {to}: {:?}", support::output_text(&out));
    };
    run(src.to_str().unwrap(), &json);
    run(&json, &drn);
    run(&drn, &json);
    assert_eq!(pmm(load_model(Path::new(&json)).unwrap()), pmm(load_model(&src).unwrap()));
    // PRISM explicit in, through DRN and JSON, and back out.
    let prism = data("prism_mdp.tra");
    run(prism.to_str().unwrap(), &drn);
    run(&drn, &json);
    run(&json, &tra);
    let want = pmm(load_model(&prism).unwrap());
    let back = pmm(load_model(Path::new(&tra)).unwrap());
    assert_eq!(
        (back.inputs(), back.num_branches(), back.states()[2].props.clone()),
        (want.inputs(), want.num_branches(), want.states()[2].props.clone())
    );
    // The label "two words" does not fit a .lab file.
    run(src.to_str().unwrap(), &drn);
    let out = support::run_enap(&["convert", &drn, "-o", &tra]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("\"two words\""));
    run(src.to_str().unwrap(), &json);
    let out = support::run_enap(&["convert", &json, "--to", "drn"]);
    assert_eq!(String::from_utf8(out.stdout).unwrap(), std::fs::read_to_string(&drn).unwrap());
    let out = support::run_enap(&["convert", &json, "--to", "prism-explicit"]);
    assert_eq!(out.status.code(), Some(2));
    let out =
        support::run_enap(&["convert", support::benchmarks().join("Angluin_Mealy.dot").to_str().unwrap(), "-o", &drn]);
    assert_eq!(out.status.code(), Some(2), "{:?}", support::output_text(&out));
    // DOT in, DRN out: an AALpy MDP (its outputs are the labels of the states they enter).
    let dot = support::benchmarks().join("MDPs/faulty_car_alarm.dot");
    let out = support::run_enap(&["convert", dot.to_str().unwrap(), "--to", "drn", "-o", &drn]);
    assert_eq!(out.status.code(), Some(0), "{:?}", support::output_text(&out));
}
