//! Invariants of the extended L* over random datasets: distributions sum to 1, every node is
//! reachable, every replayed training step lands on an edge that records it, the EQ passes on the
//! training episodes at convergence, and repeated runs give identical bytes.

use std::collections::{BTreeSet, VecDeque};

use enap::automata::{Pmm, Provenance, StateId};
use enap::io::dataset::{Dataset, Episode, Step};
use enap::io::{to_json_string, AnyModel};
use enap::learn::extended::{learn_pmm, track_episode, ActionCheck, EncoderSpec, ExtendedConfig};
use proptest::prelude::*;

/// Episodes over `k` symbols with actions from a small grid (so histories repeat and states merge).
fn episodes() -> impl Strategy<Value = Vec<Vec<(u8, u8)>>> {
    prop::collection::vec(prop::collection::vec((0u8..3, 0u8..3), 1..9), 1..6)
}

fn dataset(eps: &[Vec<(u8, u8)>]) -> Dataset {
    let episodes = eps
        .iter()
        .enumerate()
        .map(|(i, steps)| Episode {
            id: format!("e{i}"),
            steps: steps
                .iter()
                .map(|&(s, a)| Step {
                    input: Some(format!("s{s}")),
                    action: vec![a as f64 * 0.5, 1.0 - a as f64 * 0.25],
                    ..Default::default()
                })
                .collect(),
        })
        .collect();
    Dataset::from_episodes(episodes, "random").unwrap()
}

fn encoders() -> impl Strategy<Value = EncoderSpec> {
    prop_oneof![
        Just(EncoderSpec::Exact),
        Just(EncoderSpec::Window(1)),
        Just(EncoderSpec::Window(2)),
        Just(EncoderSpec::RandomRnn),
    ]
}

fn reachable(p: &Pmm) -> BTreeSet<StateId> {
    let mut seen = BTreeSet::from([p.initial()]);
    let mut q = VecDeque::from([p.initial()]);
    while let Some(s) = q.pop_front() {
        for i in p.inputs().indices() {
            for b in p.distribution(s, i) {
                if seen.insert(b.to) {
                    q.push_back(b.to);
                }
            }
        }
    }
    seen
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn learned_pmms_are_well_formed(eps in episodes(), enc in encoders(), tau in 0.3f32..0.95, seed in 0u64..4, mean in any::<bool>()) {
        let data = dataset(&eps);
        let mut cfg = ExtendedConfig::default();
        cfg.tau_sim = tau;
        cfg.encoder = enc;
        cfg.seed = seed;
        cfg.action_check = if mean { ActionCheck::Mean } else { ActionCheck::Nearest };
        let l = learn_pmm(&data, &cfg).unwrap();
        let p = &l.pmm;

        // Every distribution sums to 1.
        for q in p.state_ids() {
            for i in p.inputs().indices() {
                let d = p.distribution(q, i);
                if !d.is_empty() {
                    let s: f64 = d.iter().map(|b| b.prob).sum();
                    prop_assert!((s - 1.0).abs() < 1e-9, "sum {s}");
                }
            }
        }
        // Every node is reachable.
        prop_assert_eq!(reachable(p).len(), p.num_states());
        // Every replayed training step lands on an edge whose provenance records it.
        let symbols = data.symbols().unwrap();
        let states: Vec<StateId> = l.step_states().collect();
        for ep in data.episodes() {
            let mut q = p.initial();
            for (t, r) in ep.rows().enumerate() {
                let d = p.distribution(q, symbols[r]);
                let b = d.iter().find(|b| b.to == states[r]);
                prop_assert!(b.is_some(), "step {t} of {} has no edge", ep.id());
                let prov = &b.unwrap().stats.as_ref().unwrap().provenance;
                let me = Provenance { episode: ep.index() as u32, step: t as u32 };
                prop_assert!(prov.contains(&me), "provenance misses {:?}", me);
                q = states[r];
            }
        }
        let total: u64 = p.state_ids()
            .flat_map(|q| p.inputs().indices().map(move |i| (q, i)))
            .flat_map(|(q, i)| p.distribution(q, i).iter().map(|b| b.stats.as_ref().unwrap().count))
            .sum();
        prop_assert_eq!(total as usize, data.num_steps(), "every step is counted once");
        // At convergence the EQ passes on every training episode.
        if !mean {
            prop_assert!(l.stats.eq_passed, "the nearest-action EQ always converges on its own data");
        }
        // Nearest-action EQ passes on the final (pruned) machine too: every step is on its edge.
        if !mean {
            for e in 0..data.num_episodes() {
                prop_assert_eq!(track_episode(&data, &l.hypothesis, e, &cfg), None);
            }
        }
        // Identical bytes on a second run.
        let again = learn_pmm(&data, &cfg).unwrap();
        prop_assert_eq!(to_json_string(&AnyModel::Pmm(again.pmm)), to_json_string(&AnyModel::Pmm(l.pmm.clone())));
    }

    #[test]
    fn mean_check_converges_before_pruning(eps in episodes(), enc in encoders(), seed in 0u64..4) {
        let data = dataset(&eps);
        let mut cfg = ExtendedConfig::default();
        cfg.encoder = enc;
        cfg.seed = seed;
        cfg.action_check = ActionCheck::Mean;
        cfg.prune = false;
        let l = learn_pmm(&data, &cfg).unwrap();
        if l.stats.eq_passed {
            for e in 0..data.num_episodes() {
                prop_assert_eq!(track_episode(&data, &l.hypothesis, e, &cfg), None);
            }
        } else {
            prop_assert!(l.stats.stalled || l.stats.rounds == cfg.max_rounds);
        }
    }
}

#[test]
fn exact_encoder_gives_the_prefix_tree() {
    // Two episodes sharing a prefix: the exact encoder keeps every distinct history apart.
    let data = dataset(&[vec![(0, 0), (1, 0), (2, 1)], vec![(0, 0), (1, 0), (0, 1)]]);
    let mut cfg = ExtendedConfig::default();
    cfg.encoder = EncoderSpec::Exact;
    let l = learn_pmm(&data, &cfg).unwrap();
    // root, s0, s0 s1, then two leaves.
    assert_eq!(l.pmm.num_states(), 5);
    assert_eq!(l.stats.rounds, 1);
}

#[test]
fn stable_phase_pruning_merges_a_dwell_continuation() {
    // A long dwell in `s0` whose embedding drifts: the history after step 2 is dissimilar to the
    // one after step 0, so closedness opens a second s0 node. Both the self-loop and the edge to
    // the new node are followed only by s0: pruning merges the continuation back.
    let step = |s: &str, e: [f32; 2]| Step {
        input: Some(s.into()),
        action: vec![0.0],
        embedding: Some(e.to_vec()),
        ..Default::default()
    };
    let ep = Episode {
        id: "dwell".into(),
        steps: vec![
            step("s0", [1.0, 0.0]),
            step("s0", [1.0, 0.0]),
            step("s0", [0.5, 0.866]),
            step("s0", [0.5, 0.866]),
            step("s1", [0.0, -1.0]),
        ],
    };
    let data = Dataset::from_episodes(vec![ep], "dwell").unwrap();
    let mut cfg = ExtendedConfig::default();
    cfg.encoder = EncoderSpec::Embeddings;
    let mut unpruned_cfg = cfg.clone();
    unpruned_cfg.prune = false;
    let unpruned = learn_pmm(&data, &unpruned_cfg).unwrap();
    assert_eq!(unpruned.pmm.num_states(), 4, "{}", enap::learn::extended::pmm_table(&unpruned.pmm));
    let l = learn_pmm(&data, &cfg).unwrap();
    let p = &l.pmm;
    let (s0, s1) = (p.inputs().index_of(&"s0".to_string()).unwrap(), p.inputs().index_of(&"s1".to_string()).unwrap());
    assert_eq!(l.stats.merged_by_pruning, 1);
    assert_eq!(p.num_states(), 3, "{}", enap::learn::extended::pmm_table(p));
    assert_eq!(p.next_state_marginal(StateId(0), s0), vec![(StateId(1), 1.0)]);
    assert_eq!(p.next_state_marginal(StateId(1), s0), vec![(StateId(1), 1.0)], "one self-loop");
    assert_eq!(p.next_state_marginal(StateId(1), s1), vec![(StateId(2), 1.0)]);
    let count = p.distribution(StateId(1), s0)[0].stats.as_ref().unwrap().count;
    assert_eq!(count, 3, "the replay puts all three dwell steps on the self-loop");
}
