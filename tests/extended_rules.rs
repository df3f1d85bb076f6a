//! The reading switches of the extended L* (`ExtendedConfig`: closedness, support, EQ order,
//! counterexample rows, NIS scope, pruning rule), each on a dataset small enough to follow by
//! hand, with embeddings chosen so that every cosine is known.

use enap::io::dataset::{Dataset, Episode, Step};
use enap::learn::extended::{
    equivalence_failures, learn_from_embeddings, ActionCheck, CexRows, Closedness, EqFailure, EqOrder, ExtendedConfig,
    ExtendedLStar, HistoryEmbeddings, Hypothesis, NisScope, PruneRule, Rules, Support,
};

/// One episode per list of (symbol, action a): the action is [a, 1 - a].
fn data(episodes: &[&[(&str, f64)]]) -> Dataset {
    let eps = episodes
        .iter()
        .enumerate()
        .map(|(i, steps)| Episode {
            id: format!("ep{i}"),
            steps: steps
                .iter()
                .map(|&(s, a)| Step { input: Some(s.into()), action: vec![a, 1.0 - a], ..Default::default() })
                .collect(),
        })
        .collect();
    Dataset::from_episodes(eps, "mem").unwrap()
}

fn dense(rows: &[&[f32]]) -> HistoryEmbeddings {
    HistoryEmbeddings::dense(rows[0].len(), rows.iter().flat_map(|r| r.iter().copied()).collect())
}

/// The edges of a hypothesis as (from, input, to) with input names.
fn edges(d: &Dataset, h: &Hypothesis) -> Vec<(u32, String, u32)> {
    h.edges().iter().map(|e| (e.from, d.inputs().symbol(e.input).clone(), e.to)).collect()
}

fn e(from: u32, c: &str, to: u32) -> (u32, String, u32) {
    (from, c.to_string(), to)
}

// x, y, z with orthogonal histories: every history is its own phase.
fn chain() -> (Dataset, HistoryEmbeddings) {
    (data(&[&[("x", 0.0), ("y", 0.0), ("z", 0.0)]]), dense(&[&[1.0, 0.0, 0.0], &[0.0, 1.0, 0.0], &[0.0, 0.0, 1.0]]))
}

#[test]
fn full_closedness_finds_every_phase_in_one_round() {
    let (d, h) = chain();
    let l = learn_from_embeddings(&d, h, "test", &ExtendedConfig::default()).unwrap();
    assert_eq!(l.stats.hypotheses, [4]);
    assert!(l.stats.counterexamples.is_empty());
}

#[test]
fn initial_closedness_with_eq2_support_learns_from_counterexamples() {
    let (d, h) = chain();
    let mut cfg = ExtendedConfig::with_rules(Rules::Enap);
    cfg.closedness = Closedness::Initial;
    cfg.support = Support::Similar;
    cfg.record_iterations = true;
    let l = learn_from_embeddings(&d, h, "test", &cfg).unwrap();
    // Round 1: 𝒰 = {h after x}. y leaves q1 (its previous history is the representative) and
    // lands on the only representative; z's previous history (after y) is similar to nothing, so
    // z supports no edge and the EQ fails there.
    assert_eq!(l.stats.hypotheses, [2, 4]);
    assert_eq!(l.stats.counterexamples, [vec!["x".to_string(), "y".into(), "z".into()]]);
    let r1 = &l.iterations[0];
    assert_eq!(r1.pmm.num_branches(), 2, "q0 -x-> q1, q1 -y-> q1");
    assert!(l.stats.eq_passed);
}

#[test]
fn initial_closedness_with_nearest_support_never_fails_on_its_own_episodes() {
    // Every step builds an edge from its nearest node, so the single node explains everything.
    let (d, h) = chain();
    let mut cfg = ExtendedConfig::with_rules(Rules::Enap);
    cfg.closedness = Closedness::Initial;
    let l = learn_from_embeddings(&d, h, "test", &cfg).unwrap();
    assert_eq!(l.stats.hypotheses, [2]);
    assert_eq!(l.pmm.num_branches(), 3, "q0 -x-> q1 and self-loops on y and z");
}

// Histories [1,0], [0.8,0.6], [0,1]: the middle one has cosine 0.8 with the first and 0.6 with the last.
fn fan() -> (Dataset, HistoryEmbeddings) {
    (data(&[&[("x", 0.0), ("y", 0.0), ("z", 0.0)]]), dense(&[&[1.0, 0.0], &[0.8, 0.6], &[0.0, 1.0]]))
}

fn two_representatives(support: Support, cex_rows: CexRows) -> (Dataset, Hypothesis, usize) {
    let (d, h) = fan();
    let mut cfg = ExtendedConfig::with_rules(Rules::Enap);
    cfg.closedness = Closedness::Initial;
    cfg.support = support;
    cfg.cex_rows = cex_rows;
    let mut l = ExtendedLStar::new(&d, h, cfg).unwrap();
    assert_eq!(l.close(), 1, "only the first step is examined");
    let added = l.add_counterexample(&EqFailure { episode: 0, step: 1 });
    let hyp = l.hypothesis();
    (d, hyp, added)
}

#[test]
fn eq2_support_lets_a_step_leave_every_similar_node() {
    let (d, hyp, added) = two_representatives(Support::Similar, CexRows::New);
    assert_eq!(added, 1);
    // q1 = h after x, q2 = h after y. The history after x is similar to both (1 and 0.8), and so
    // is the history after y (0.8 and 1): y and z each leave both nodes; both land on q2, the
    // nearest to their own history (z: 0 with q1, 0.6 with q2).
    assert_eq!(edges(&d, &hyp), [e(0, "x", 1), e(1, "y", 2), e(1, "z", 2), e(2, "y", 2), e(2, "z", 2)]);
    let (d, hyp, _) = two_representatives(Support::Nearest, CexRows::New);
    assert_eq!(edges(&d, &hyp), [e(0, "x", 1), e(1, "y", 2), e(2, "z", 2)], "nearest: one source per step");
}

#[test]
fn dissimilar_counterexample_rows_skip_histories_close_to_a_representative() {
    let (_, _, added) = two_representatives(Support::Similar, CexRows::Dissimilar);
    assert_eq!(added, 0, "0.8 ≥ τ_sim: the history after y is not a new state");
}

#[test]
fn eq_order_picks_the_shortest_prefix_or_the_first_episode() {
    // One node for everything: w carries actions 0 (ep0, step 2) and 1 (ep1, step 1), mean 0.5,
    // which the mean check rejects for both.
    let d = data(&[&[("x", 0.0), ("y", 0.0), ("w", 0.0)], &[("x", 0.0), ("w", 1.0)]]);
    let hyp = Hypothesis::from_assignment(&d, &[1; 5]);
    let mut cfg = ExtendedConfig::with_rules(Rules::Enap);
    cfg.action_check = ActionCheck::Mean;
    let shortest = equivalence_failures(&d, &hyp, &cfg);
    assert_eq!(shortest, [EqFailure { episode: 1, step: 1 }, EqFailure { episode: 0, step: 2 }]);
    cfg.eq_order = EqOrder::FirstEpisode;
    let first = equivalence_failures(&d, &hyp, &cfg);
    assert_eq!(first, [EqFailure { episode: 0, step: 2 }, EqFailure { episode: 1, step: 1 }]);
}

// ep0: a c c c, ep1: a c c e; the third history of ep1 (C') is a phase of its own.
fn stable_phase() -> (Dataset, HistoryEmbeddings) {
    let d =
        data(&[&[("a", 0.0), ("c", 0.0), ("c", 0.0), ("c", 0.0)], &[("a", 0.0), ("c", 0.0), ("c", 0.0), ("e", 0.0)]]);
    let (a, c, c2, e) = ([1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]);
    (d, dense(&[&a, &c, &c, &c, &a, &c, &c2, &e]))
}

#[test]
fn pruning_rule_nis_only_or_any_self_loop() {
    // q2 loops on c (NIS {c}) and q2 -c-> q3 is followed by e (NIS {e}).
    let (d, h) = stable_phase();
    let l = learn_from_embeddings(&d, h.clone(), "test", &ExtendedConfig::default()).unwrap();
    assert_eq!((l.stats.states_before_pruning, l.stats.states), (5, 5), "NIS {{e}} ≠ {{c}}: no merge");
    let mut cfg = ExtendedConfig::with_rules(Rules::Enap);
    cfg.prune_rule = PruneRule::SelfLoop;
    let l = learn_from_embeddings(&d, h, "test", &cfg).unwrap();
    assert_eq!((l.stats.states_before_pruning, l.stats.states), (5, 4), "the paper's rule merges q3 into q2");
    assert_eq!(edges(&d, &l.hypothesis), [e(0, "a", 1), e(1, "c", 2), e(2, "c", 2), e(2, "e", 3)]);
}

#[test]
fn node_nis_is_what_the_target_accepts() {
    let (d, h) = stable_phase();
    let mut cfg = ExtendedConfig::with_rules(Rules::Enap);
    cfg.nis = NisScope::Node;
    cfg.prune = false;
    let l = learn_from_embeddings(&d, h, "test", &cfg).unwrap();
    let name = |e: &enap::learn::extended::HypothesisEdge| -> Vec<String> {
        e.nis.iter().map(|&i| d.inputs().symbol(i).clone()).collect()
    };
    for edge in l.hypothesis.edges() {
        let accepts: Vec<String> = l
            .hypothesis
            .edges()
            .iter()
            .filter(|x| x.from == edge.to)
            .map(|x| d.inputs().symbol(x.input).clone())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let mut got = name(edge);
        got.sort();
        assert_eq!(got, accepts, "edge {} -> {}", edge.from, edge.to);
    }
    // q2 loops on c and goes on to q3 on c: it accepts only c.
    let q2_loop = l.hypothesis.edges().iter().find(|x| x.from == 2 && x.to == 2).unwrap();
    assert_eq!(name(q2_loop), ["c"]);
}

#[test]
fn presets_set_every_switch() {
    let p = ExtendedConfig::paper();
    assert_eq!(
        (p.closedness, p.support, p.eq_order, p.action_check, p.cex_rows, p.nis, p.prune_rule),
        (
            Closedness::Initial,
            Support::Similar,
            EqOrder::FirstEpisode,
            ActionCheck::Nearest,
            CexRows::Dissimilar,
            NisScope::Node,
            PruneRule::SelfLoop
        )
    );
    let a = ExtendedConfig::algorithm1();
    assert_eq!((a.closedness, a.action_check, a.cex_rows), (Closedness::All, ActionCheck::Mean, CexRows::New));
    assert_eq!(ExtendedConfig::with_rules(Rules::Enap), ExtendedConfig::default());
    for r in ["enap", "paper", "algorithm1"] {
        assert_eq!(r.parse::<Rules>().unwrap().to_string(), r);
    }
    assert!("strict".parse::<Rules>().is_err());
}
