//! `enap bench pmm`: seeded, byte-reproducible output; CSV; bad arguments exit 2; and the
//! recovery harness scores a learner that sees enough data as isomorphic.

mod support;

use enap::bench::pmm::{learn, score, PmmLearner};
use enap::bench::task::{random_task, SampleConfig, TaskClass, TaskConfig};

use support::run_enap as enap;

#[test]
fn same_seed_same_bytes_and_csv_matches_the_table() {
    let dir = support::TempDir::new("bench-pmm");
    let csv = dir.join("out.csv");
    let args = [
        "bench",
        "pmm",
        "--models",
        "3",
        "--episodes",
        "40",
        "--noise",
        "0.1",
        "--flip",
        "0.02",
        "--seed",
        "5",
        "--csv",
    ];
    let mut a: Vec<&str> = args.to_vec();
    a.push(csv.to_str().unwrap());
    let first = enap(&a);
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let csv_first = std::fs::read_to_string(&csv).unwrap();
    let second = enap(&a);
    assert_eq!(first.stdout, second.stdout);
    assert_eq!(csv_first, std::fs::read_to_string(&csv).unwrap());
    let table = String::from_utf8(first.stdout).unwrap();
    // header + separator + 2 classes × 4 settings (base, 40 episodes, noise 0.1, flip 0.02)
    // × 6 learners
    assert_eq!(table.lines().count(), 2 + 48, "{table}");
    assert_eq!(csv_first.lines().count(), 1 + 48, "{csv_first}");
    assert!(table.contains("| last-two | 200 | 0 | 0 | ext-window:2 |"), "{table}");
    assert!(csv_first.starts_with("class,episodes,noise,flip,learner,models,isomorphic,failures,"));
    let other_seed = enap(&["bench", "pmm", "--models", "3", "--episodes", "40", "--seed", "6"]);
    assert_ne!(table.as_bytes(), other_seed.stdout.as_slice());
}

#[test]
fn bad_arguments_exit_2() {
    for (bad, named) in
        [("--flip=1.5", "--flip"), ("--noise=-1", "--noise"), ("--models=0", "--models"), ("--eps=0", "--eps")]
    {
        let out = enap(&["bench", "pmm", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stderr).contains(named), "{bad}");
    }
}

#[test]
fn window_two_recovers_last_two_tasks_from_200_clean_episodes() {
    let sample = SampleConfig { episodes: 200, action_noise: 0.0, flip_rate: 0.0, max_len: 200 };
    for seed in 0..6 {
        let truth = random_task(&TaskConfig { class: TaskClass::LastTwo, ..TaskConfig::default() }, seed);
        let data = truth.sample(&sample, 100 + seed);
        let learned = learn(PmmLearner::ExtWindow2, &truth, &data, 0.005, 0).unwrap();
        let s = score(&truth, &learned, 0.0);
        assert!(s.isomorphic, "seed {seed}: {} states, truth {}", s.states, truth.pmm.num_states());
        // δ is deterministic in this class; P(σ | q) is estimated from a few thousand steps.
        assert_eq!(s.delta_tv, Some(0.0));
        assert!(s.input_tv.unwrap() < 0.1, "seed {seed}: {s:?}");
        // A window of one symbol cannot tell (b, c) from (b', c): fewer states than the truth.
        let w1 = learn(PmmLearner::ExtWindow1, &truth, &data, 0.005, 0).unwrap();
        assert!(w1.num_states() < truth.pmm.num_states() || score(&truth, &w1, 0.0).isomorphic, "seed {seed}");
    }
}

#[test]
fn alergia_recovers_general_tasks_with_a_deterministic_delta_from_plenty_of_episodes() {
    let sample = SampleConfig { episodes: 3000, action_noise: 0.0, flip_rate: 0.0, max_len: 200 };
    let cfg = TaskConfig { class: TaskClass::General, share_symbol: 0.0, ..TaskConfig::default() };
    // With distinct phase symbols δ is deterministic and the phases are Alergia's states.
    let mut isomorphic = 0;
    for seed in 0..6 {
        let truth = random_task(&cfg, seed);
        let data = truth.sample(&sample, 7 + seed);
        let learned = learn(PmmLearner::Alergia, &truth, &data, 0.05, 0).unwrap();
        let s = score(&truth, &learned, 0.0);
        if s.isomorphic {
            isomorphic += 1;
            assert!(s.input_tv.unwrap() < 0.03, "seed {seed}: {s:?}");
        }
    }
    assert!(isomorphic >= 5, "{isomorphic}/6 isomorphic");
}
