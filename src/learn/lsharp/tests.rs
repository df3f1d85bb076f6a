//! Unit tests of L#, and the small white-box oracle the learners' unit tests share.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::automata::{DetMachine, Dfa, Mealy, Moore, StateId};

/// Answers queries by running a known machine; counts queries (adaptive ones once) and symbols.
pub(crate) struct MachineAnswers<'a, M: DetMachine> {
    pub(crate) machine: &'a M,
    pub(crate) queries: usize,
    pub(crate) symbols: usize,
}

impl<'a, M: DetMachine> MachineAnswers<'a, M> {
    pub(crate) fn new(machine: &'a M) -> Self {
        Self { machine, queries: 0, symbols: 0 }
    }

    fn step(&mut self, s: StateId, i: SymbolIdx) -> (StateId, M::Output) {
        self.symbols += 1;
        let o = self.machine.step_output(s, i).expect("complete machine");
        (self.machine.successor(s, i).expect("complete machine"), self.machine.outputs().symbol(o).clone())
    }
}

impl<M: DetMachine> MembershipOracle for MachineAnswers<'_, M> {
    type Output = M::Output;
    fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<M::Output>>, OracleError> {
        let mut res = Vec::new();
        for w in words {
            self.queries += 1;
            let mut s = self.machine.initial();
            let mut out = Vec::new();
            for &i in *w {
                let (t, o) = self.step(s, i);
                out.push(o);
                s = t;
            }
            res.push(out);
        }
        Ok(res)
    }
    fn initial_output(&mut self) -> Result<Option<M::Output>, OracleError> {
        Ok(self.machine.state_output(self.machine.initial()).map(|o| self.machine.outputs().symbol(o).clone()))
    }
    fn answer_adaptive(
        &mut self,
        prefix: &[SymbolIdx],
        next: &mut dyn FnMut(&[M::Output]) -> Option<SymbolIdx>,
    ) -> Result<(Vec<SymbolIdx>, Vec<M::Output>), OracleError> {
        self.queries += 1;
        let mut s = self.machine.initial();
        let mut word = prefix.to_vec();
        let mut out = Vec::new();
        for &i in prefix {
            let (t, o) = self.step(s, i);
            out.push(o);
            s = t;
        }
        while let Some(i) = next(&out) {
            let (t, o) = self.step(s, i);
            out.push(o);
            word.push(i);
            s = t;
        }
        Ok((word, out))
    }
}

/// A shortest word on which `h` and `m` (same input alphabet) differ, with `m`'s outputs.
pub(crate) fn shortest_difference<A, B>(h: &A, m: &B) -> Option<Counterexample<B::Output>>
where
    A: DetMachine,
    B: DetMachine<Output = A::Output>,
{
    let out = |x: &A, s: StateId, i: SymbolIdx| x.step_output(s, i).map(|o| x.outputs().symbol(o).clone());
    let out_m = |s: StateId, i: SymbolIdx| m.step_output(s, i).map(|o| m.outputs().symbol(o).clone());
    let k = m.inputs().len();
    let mut seen = std::collections::HashMap::new();
    let start = (h.initial(), m.initial());
    seen.insert(start, None::<((StateId, StateId), SymbolIdx)>);
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some((p, q)) = queue.pop_front() {
        for i in (0..k as u32).map(SymbolIdx) {
            let (a, b) = (out(h, p, i), out_m(q, i));
            let next = (h.successor(p, i).expect("complete"), m.successor(q, i).expect("complete"));
            if a != b {
                let mut word = vec![i];
                let mut cur = (p, q);
                while let Some(Some((prev, j))) = seen.get(&cur) {
                    word.push(*j);
                    cur = *prev;
                }
                word.reverse();
                let output = MachineAnswers::new(m).answer_one(&word).expect("machine answers");
                return Some(Counterexample { input: word, output });
            }
            if let std::collections::hash_map::Entry::Vacant(e) = seen.entry(next) {
                e.insert(Some(((p, q), i)));
                queue.push_back(next);
            }
        }
    }
    None
}

/// Learns `target` with `learner` under the perfect oracle; returns the hypothesis and the
/// number of membership queries.
pub(crate) fn learn_exactly<M, L>(target: &M, mut learner: L) -> (L::Hypothesis, usize)
where
    M: DetMachine,
    L: Learner<Output = M::Output>,
    L::Hypothesis: DetMachine<Output = M::Output> + Clone,
{
    let mut oracle = MachineAnswers::new(target);
    learner.start(&mut oracle).unwrap();
    for _ in 0..10_000 {
        match shortest_difference(learner.hypothesis(), target) {
            None => return (learner.hypothesis().clone(), oracle.queries),
            Some(cex) => {
                assert!(learner.refine(&cex, &mut oracle).unwrap(), "a counterexample must change the hypothesis");
            }
        }
    }
    panic!("learning did not converge");
}

/// A random complete Mealy machine whose states are all reachable.
pub(crate) fn random_mealy(n: usize, k: usize, m: usize, seed: u64) -> Mealy<u32, u32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tr = vec![None; n * k];
    for s in 1..n {
        loop {
            let p = rng.random_range(0..s);
            let i = rng.random_range(0..k);
            if tr[p * k + i].is_none() {
                tr[p * k + i] = Some((StateId(s as u32), SymbolIdx(rng.random_range(0..m) as u32)));
                break;
            }
        }
    }
    for t in tr.iter_mut().filter(|t| t.is_none()) {
        *t = Some((StateId(rng.random_range(0..n) as u32), SymbolIdx(rng.random_range(0..m) as u32)));
    }
    Mealy::from_parts(Alphabet::new(0..k as u32), Alphabet::new(0..m as u32), StateId(0), tr, Vec::new()).unwrap()
}

/// A random complete Moore machine whose states are all reachable.
pub(crate) fn random_moore(n: usize, k: usize, m: usize, seed: u64) -> Moore<u32, u32> {
    let mealy = random_mealy(n, k, m, seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xabcdef);
    let outs = (0..n).map(|_| SymbolIdx(rng.random_range(0..m) as u32)).collect();
    let tr = (0..n * k).map(|e| mealy.successor(StateId((e / k) as u32), SymbolIdx((e % k) as u32))).collect();
    Moore::from_parts(Alphabet::new(0..k as u32), Alphabet::new(0..m as u32), StateId(0), outs, tr, Vec::new()).unwrap()
}

/// A random complete DFA whose states are all reachable.
pub(crate) fn random_dfa(n: usize, k: usize, seed: u64) -> Dfa<u32> {
    let moore = random_moore(n, k, 2, seed);
    let acc = (0..n).map(|s| moore.output_of(StateId(s as u32)).0 == 1).collect();
    let tr = (0..n * k).map(|e| moore.successor(StateId((e / k) as u32), SymbolIdx((e % k) as u32))).collect();
    Dfa::from_parts(Alphabet::new(0..k as u32), StateId(0), acc, tr, Vec::new()).unwrap()
}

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
    while let Some(cex) = shortest_difference(learner.hypothesis(), &target) {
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
