//! Fixtures the learners' unit tests share: a white-box oracle that runs a known machine and
//! counts queries, the shortest difference between two machines (a perfect equivalence
//! oracle), the learning loop under it, and seeded random complete machines.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::automata::{Alphabet, DetMachine, Dfa, Mealy, Moore, StateId, SymbolIdx};
use crate::learn::traits::{Counterexample, Learner, MembershipOracle, OracleError};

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
        crate::learn::sul::adaptive_session(prefix, next, |i| {
            let (t, o) = self.step(s, i);
            s = t;
            Ok(o)
        })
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
        match shortest_difference(learner.hypothesis().expect("started"), target) {
            None => return (learner.hypothesis().expect("started").clone(), oracle.queries),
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
