//! Interval iteration against exact rational solving on seeded random models, and the
//! `enap bench prob` command.

mod support;

use enap::automata::ops::RandomPmmConfig;
use enap::check::prob::exact::{reach_bounded_exact, reach_exact};
use enap::check::prob::interval::{reach_bounded, reach_interval, Opt};
use enap::check::prob::random::{random_goal_pmm, random_mdp, RandomMdpSpec};
use enap::check::prob::{evaluate_str, ProbOptions};
use num_traits::ToPrimitive;

#[test]
fn interval_iteration_contains_the_exact_value_on_random_mdps() {
    // Random f64 probabilities make large fractions: keep the models small for exact solving.
    for seed in 0..12 {
        let spec = RandomMdpSpec { states: 12, transitions: 12 * 6, actions: 2, exit: 0.2, seed };
        let r = random_mdp(&spec).unwrap();
        let mut target = vec![false; r.mdp.num_states()];
        target[r.goal as usize] = true;
        for opt in [Opt::Max, Opt::Min] {
            let exact = reach_exact(&r.mdp, &target, opt).to_f64().unwrap();
            let b = reach_interval(&r.mdp, &target, opt, 1e-6, u64::MAX);
            assert!(b.converged && b.upper - b.lower <= 1e-6, "seed {seed} {opt:?}: {b:?}");
            assert!(b.lower <= exact + 1e-12 && exact <= b.upper + 1e-12, "seed {seed} {opt:?}: {b:?} vs {exact}");
            let k = 1 + seed % 6;
            let be = reach_bounded_exact(&r.mdp, &target, opt, k).to_f64().unwrap();
            assert!((reach_bounded(&r.mdp, &target, opt, k) - be).abs() < 1e-12, "seed {seed} {opt:?} k={k}");
        }
    }
}

/// Random PMMs with self-loops (end components for the maximiser), through the query front end.
#[test]
fn random_pmms_agree_with_exact_solving() {
    for seed in 0..16u64 {
        let cfg = RandomPmmConfig {
            states: 5 + (seed as usize % 7),
            inputs: 1 + seed as usize % 3,
            branching: 1 + seed as usize % 3,
            self_loop: (seed % 2 == 0).then_some(0.7),
            seed,
            ..Default::default()
        };
        let pmm = random_goal_pmm(&cfg).unwrap();
        for q in
            ["Pmax=? [ F \"goal\" ]", "Pmin=? [ F \"goal\" ]", "Pmax=? [ G !\"goal\" ]", "Pmin=? [ F<=4 \"goal\" ]"]
        {
            let sound = evaluate_str(&pmm, q, &ProbOptions::default()).unwrap();
            let exact = evaluate_str(&pmm, q, &ProbOptions { exact: true, ..Default::default() }).unwrap();
            let v = exact.lower;
            assert!(sound.lower <= v + 1e-12 && v <= sound.upper + 1e-12, "seed {seed} {q}: {sound} vs {exact}");
            assert!(sound.upper - sound.lower <= 1e-6, "seed {seed} {q}: {sound}");
        }
    }
}

use support::run_enap as enap;

#[test]
fn bench_prob_is_deterministic_and_sound() {
    let args = ["bench", "prob", "--states", "2000", "--transitions", "12000", "--seed", "5", "--json"];
    let a = enap(&args);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let v: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    let (lo, hi) = (v["lower"].as_f64().unwrap(), v["upper"].as_f64().unwrap());
    assert!(lo <= hi && hi - lo <= 1e-6 && lo > 0.0, "{v}");
    assert_eq!(v["transitions"], 12000);
    let b: serde_json::Value = serde_json::from_slice(&enap(&args).stdout).unwrap();
    assert_eq!((&v["lower"], &v["upper"], &v["state_updates"]), (&b["lower"], &b["upper"], &b["state_updates"]));

    let dir = support::TempDir::new("prob-bench");
    let prefix = dir.join("m");
    let out = enap(&[
        "bench",
        "prob",
        "--states",
        "10",
        "--transitions",
        "60",
        "--export-explicit",
        prefix.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let tra = std::fs::read_to_string(dir.join("m.tra")).unwrap();
    assert!(tra.starts_with("mdp\n0 0 "));
    assert_eq!(tra.lines().count(), 61);
    let lab = std::fs::read_to_string(dir.join("m.lab")).unwrap();
    assert_eq!(lab, "#DECLARATION\ninit goal fail\n#END\n0 init\n8 goal\n9 fail\n");
    let out = enap(&["bench", "prob", "--differential", dir.path().to_str().unwrap(), "--count", "3"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("enap.json")).unwrap()).unwrap();
    assert_eq!(j["cases"].as_array().unwrap().len(), 3);
    assert!(std::fs::read_to_string(dir.join("pmm_0.prism")).unwrap().contains("mdp"));
}

#[test]
fn bench_prob_rejects_bad_sizes() {
    let out = enap(&["bench", "prob", "--states", "100", "--transitions", "300"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--transitions 300 is too few"));
    let out = enap(&["bench", "prob", "--states", "2", "--transitions", "300"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--states must be"));
}
