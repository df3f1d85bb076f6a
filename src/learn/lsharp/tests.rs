//! Unit tests of L#.

use super::*;
use crate::automata::{DetMachine, Dfa, Mealy, Moore, StateId};
use crate::learn::testkit::{
    learn_exactly, random_dfa, random_mealy, random_moore, shortest_difference, MachineAnswers,
};

fn all_configs() -> Vec<LSharpConfig> {
    let mut v = Vec::new();
    for separation in [SeparationRule::Ads, SeparationRule::SeparatingSequence] {
        for extension in [ExtensionRule::Plain, ExtensionRule::SeparatingSequence, ExtensionRule::Ads] {
            v.push(LSharpConfig { separation, extension });
        }
    }
    v
}

#[test]
fn learns_random_mealy_machines_with_every_rule() {
    for seed in 0..20 {
        let target = random_mealy(2 + seed as usize * 2, 2 + seed as usize % 4, 2 + seed as usize % 3, seed);
        for config in all_configs() {
            let (h, _) = learn_exactly(&target, LSharp::<Mealy<u32, u32>>::new(target.inputs().clone(), config));
            assert!(shortest_difference(&h, &target).is_none());
            assert!(h.num_states() <= target.num_states());
        }
    }
}

#[test]
fn learns_random_moore_machines_and_dfas() {
    for seed in 0..20 {
        let (n, k) = (2 + seed as usize * 2, 2 + seed as usize % 4);
        let moore = random_moore(n, k, 3, seed);
        let dfa = random_dfa(n, k, seed);
        for config in all_configs() {
            let (h, _) = learn_exactly(&moore, LSharp::<Moore<u32, u32>>::new(moore.inputs().clone(), config));
            assert!(shortest_difference(&h, &moore).is_none());
            let (d, _) = learn_exactly(&dfa, LSharp::<Dfa<u32>>::new(dfa.inputs().clone(), config));
            assert!(shortest_difference(&d, &dfa).is_none());
            assert!(d.num_states() <= dfa.num_states());
        }
    }
}

#[test]
fn states_that_differ_only_in_their_own_output_are_kept_apart() {
    // s0 -a-> s1 -a-> s1, s0 -b-> s2 -a,b-> s1; s1 and s2 have the same future but different outputs.
    let moore = Moore::from_parts(
        Alphabet::new(['a', 'b']),
        Alphabet::new(["x", "y", "z"]),
        StateId(0),
        vec![SymbolIdx(0), SymbolIdx(1), SymbolIdx(2)],
        [1, 2, 1, 1, 1, 1].iter().map(|&t| Some(StateId(t))).collect(),
        Vec::new(),
    )
    .unwrap();
    let (h, _) =
        learn_exactly(&moore, LSharp::<Moore<char, &str>>::new(moore.inputs().clone(), LSharpConfig::default()));
    assert_eq!(h.num_states(), 3);
    assert!(shortest_difference(&h, &moore).is_none());
}

#[test]
fn a_conflicting_answer_is_a_non_determinism_error() {
    let target = random_mealy(4, 2, 2, 7);
    let mut learner = LSharp::<Mealy<u32, u32>>::new(target.inputs().clone(), LSharpConfig::default());
    let mut oracle = MachineAnswers::new(&target);
    learner.start(&mut oracle).unwrap();
    let word = vec![SymbolIdx(0)];
    let mut output = oracle.answer_one(&word).unwrap();
    output[0] = 1 - output[0];
    let err = learner.refine(&Counterexample { input: word, output }, &mut oracle).unwrap_err();
    assert!(matches!(err, OracleError::NonDeterministic { .. }), "{err}");
}

#[test]
fn a_word_the_hypothesis_already_agrees_with_changes_nothing() {
    let target = random_mealy(5, 3, 2, 3);
    let (_, _) =
        learn_exactly(&target, LSharp::<Mealy<u32, u32>>::new(target.inputs().clone(), LSharpConfig::default()));
    let mut learner = LSharp::<Mealy<u32, u32>>::new(target.inputs().clone(), LSharpConfig::default());
    let mut oracle = MachineAnswers::new(&target);
    learner.start(&mut oracle).unwrap();
    while let Some(cex) = shortest_difference(learner.hypothesis().expect("started"), &target) {
        learner.refine(&cex, &mut oracle).unwrap();
    }
    let word = vec![SymbolIdx(0), SymbolIdx(1), SymbolIdx(2)];
    let output = oracle.answer_one(&word).unwrap();
    assert!(!learner.refine(&Counterexample { input: word, output }, &mut oracle).unwrap());
}

/// Not a timing assertion: run by hand (`--release -- --ignored --nocapture`) to see the scale.
#[test]
#[ignore]
fn scale_1000_states() {
    let target = random_mealy(1000, 5, 5, 1);
    for config in [
        LSharpConfig::default(),
        LSharpConfig { separation: SeparationRule::SeparatingSequence, extension: ExtensionRule::Plain },
    ] {
        let t = std::time::Instant::now();
        let (h, q) = learn_exactly(&target, LSharp::<Mealy<u32, u32>>::new(target.inputs().clone(), config));
        eprintln!("{config:?}: {} states, {q} queries, {:?}", h.num_states(), t.elapsed());
    }
}

#[test]
fn an_adaptive_query_is_one_query_and_is_cached() {
    use crate::learn::{CachedOracle, CountingOracle, MachineOracle};
    let target = random_mealy(6, 2, 3, 11);
    let mut cache = CachedOracle::new(CountingOracle::new(MachineOracle::symbols(&target)), target.inputs());
    // Follow input 0 three times after the prefix [1], whatever the outputs.
    let run = |cache: &mut CachedOracle<_>| {
        let mut left = 3;
        cache
            .answer_adaptive(&[SymbolIdx(1)], &mut |outs: &[u32]| {
                assert_eq!(outs.len(), 4 - left);
                (left > 0).then(|| {
                    left -= 1;
                    SymbolIdx(0)
                })
            })
            .unwrap()
    };
    let (word, outputs) = run(&mut cache);
    assert_eq!(word, vec![SymbolIdx(1), SymbolIdx(0), SymbolIdx(0), SymbolIdx(0)]);
    assert_eq!(outputs, MachineAnswers::new(&target).answer_one(&word).unwrap());
    assert_eq!(cache.inner().counts().queries, 1);
    assert_eq!(cache.inner().counts().symbols, 4);
    assert_eq!(run(&mut cache), (word.clone(), outputs));
    assert_eq!(cache.inner().counts().queries, 1, "the second run is answered by the cache");
    assert_eq!(cache.lookup(&word[..2]), Some(MachineAnswers::new(&target).answer_one(&word[..2]).unwrap()));
}
