//! The paper's FrozenLake walkthrough: the hypothesis of every round (text table and DOT) as
//! snapshots, the final structure, the EQ on both trajectories, and byte-identical reruns.

mod support;

use enap::automata::StateId;
use enap::io::dataset::Dataset;
use enap::io::dot::{pmm_to_dot, DotOptions};
use enap::io::{to_json_string, AnyModel};
use enap::learn::extended::{
    learn_pmm, pmm_table, track_episode, ActionCheck, EncoderSpec, ExtendedConfig, LearnedPmm,
};

fn data() -> Dataset {
    Dataset::read(support::root().join("examples/data/frozenlake.jsonl")).unwrap()
}

fn learn(encoder: EncoderSpec) -> (Dataset, ExtendedConfig, LearnedPmm) {
    let d = data();
    let mut cfg = ExtendedConfig::default();
    cfg.encoder = encoder;
    cfg.seed = 0;
    cfg.action_check = ActionCheck::Mean;
    cfg.record_iterations = true;
    let l = learn_pmm(&d, &cfg).unwrap();
    (d, cfg, l)
}

#[test]
fn random_rnn_rounds_match_the_snapshots() {
    let (_, _, l) = learn(EncoderSpec::RandomRnn);
    assert_eq!(l.iterations.len(), 2);
    support::snapshot_settings().bind(|| {
        for it in &l.iterations {
            let cex = match &it.counterexample {
                Some(c) => {
                    format!("counterexample in {} at step {}: ({})\n", c.episode_id, c.step, c.prefix.join(", "))
                }
                None => "EQ passes\n".to_string(),
            };
            insta::assert_snapshot!(format!("frozenlake_round{}_table", it.round), pmm_table(&it.pmm) + &cex);
            insta::assert_snapshot!(
                format!("frozenlake_round{}_dot", it.round),
                pmm_to_dot(&it.pmm, &DotOptions::default())
            );
        }
    });
}

#[test]
fn round_one_conflates_the_decision_point_and_the_eq_finds_it() {
    let (_, _, l) = learn(EncoderSpec::RandomRnn);
    let r1 = &l.iterations[0];
    let c9 = r1.pmm.inputs().index_of(&"c9".to_string()).unwrap();
    let d = r1.pmm.distribution(StateId(3), c9);
    assert_eq!(d.len(), 1, "one conflated successor after c9");
    assert_eq!(d[0].stats.as_ref().unwrap().action_mean, vec![0.0, 0.5, 0.5, 0.0]);
    let cex = r1.counterexample.as_ref().unwrap();
    assert_eq!((cex.episode_id.as_str(), cex.step, cex.added), ("tau2", 3, 1));
}

#[test]
fn final_machine_has_shared_past_branch_and_convergence() {
    for enc in [EncoderSpec::RandomRnn, EncoderSpec::Window(1)] {
        let (d, cfg, l) = learn(enc);
        let p = &l.pmm;
        let s = |c: &str| p.inputs().index_of(&c.to_string()).unwrap();
        let next = |q: u32, c: &str| -> Vec<(u32, f64)> {
            p.next_state_marginal(StateId(q), s(c)).into_iter().map(|(t, x)| (t.0, x)).collect()
        };
        assert_eq!(next(0, "c0"), vec![(1, 1.0)], "{enc}");
        assert_eq!(next(1, "c4"), vec![(2, 1.0)]);
        assert_eq!(next(2, "c8"), vec![(3, 1.0)]);
        assert_eq!(next(3, "c9"), vec![(4, 0.5), (5, 0.5)], "the branch at the decision point");
        assert_eq!(next(4, "c13"), vec![(6, 1.0)]);
        assert_eq!(next(5, "c10"), vec![(7, 1.0)]);
        assert_eq!(next(6, "c14"), vec![(8, 1.0)], "convergence at c14 ...");
        assert_eq!(next(7, "c14"), vec![(8, 1.0)], "... into one state");
        assert_eq!(next(8, "c15"), vec![(9, 1.0)]);
        assert_eq!(p.num_states(), 10);
        assert!(l.stats.eq_passed);
        for e in 0..d.num_episodes() {
            assert_eq!(track_episode(&d, &l.hypothesis, e, &cfg), None, "{enc}: episode {e} passes the EQ");
        }
    }
}

#[test]
fn learning_twice_gives_identical_bytes() {
    let a = to_json_string(&AnyModel::Pmm(learn(EncoderSpec::RandomRnn).2.pmm));
    let b = to_json_string(&AnyModel::Pmm(learn(EncoderSpec::RandomRnn).2.pmm));
    assert_eq!(a, b);
}
