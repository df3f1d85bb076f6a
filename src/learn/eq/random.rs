//! Seeded random-testing equivalence oracles.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::automata::{ops, DetMachine, SymbolIdx};
use crate::learn::traits::{Counterexample, EquivalenceOracle, MembershipOracle, OracleError};

use super::{run_tests, TestStructure};

fn random_word(rng: &mut ChaCha8Rng, k: usize, len: usize) -> impl Iterator<Item = SymbolIdx> + '_ {
    (0..len).map(move |_| SymbolIdx(rng.random_range(0..k as u32)))
}

/// Randomised Wp-method (Smetsers, Moerman, Janssen, Verwer 2016, as in LearnLib and AALpy):
/// each test is a random access sequence, a random middle part (at least `min_length`
/// symbols, then geometrically many more with mean `expected_length`), and a random word of
/// the reached state's identification set (or, half of the time, of the global
/// characterisation set). `tests` tests per equivalence query.
#[derive(Clone, Debug)]
pub struct RandomWpOracle {
    tests: usize,
    per_state: bool,
    min_length: usize,
    expected_length: usize,
    rng: ChaCha8Rng,
}

impl RandomWpOracle {
    /// `tests` tests per query, middle parts of at least 1 symbol and 10 more on average.
    pub fn new(tests: usize, seed: u64) -> Self {
        Self::with_lengths(tests, 1, 10, seed)
    }

    /// Full control over the middle part's length.
    pub fn with_lengths(tests: usize, min_length: usize, expected_length: usize, seed: u64) -> Self {
        Self { tests, per_state: false, min_length, expected_length, rng: ChaCha8Rng::seed_from_u64(seed) }
    }

    /// `tests_per_state` tests per hypothesis state per query (so larger hypotheses are tested
    /// harder), middle parts as in [`RandomWpOracle::new`].
    pub fn per_state(tests_per_state: usize, seed: u64) -> Self {
        Self { per_state: true, ..Self::new(tests_per_state, seed) }
    }

    /// Tests per hypothesis state, with full control over the middle part's length.
    pub fn per_state_with_lengths(
        tests_per_state: usize,
        min_length: usize,
        expected_length: usize,
        seed: u64,
    ) -> Self {
        Self { per_state: true, ..Self::with_lengths(tests_per_state, min_length, expected_length, seed) }
    }
}

impl<H: DetMachine> EquivalenceOracle<H> for RandomWpOracle {
    type Output = H::Output;

    fn name(&self) -> String {
        format!("random-wp:{}{}", self.tests, if self.per_state { "/state" } else { "" })
    }

    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        system: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<Option<Counterexample<H::Output>>, OracleError> {
        let k = hypothesis.inputs().len();
        let TestStructure { access, family, characterisation: global, .. } = TestStructure::of(hypothesis);
        let stop = 1.0 / (self.expected_length as f64 + 1.0);
        let mut left = if self.per_state { self.tests * hypothesis.num_states() } else { self.tests };
        let (rng, min_length) = (&mut self.rng, self.min_length);
        run_tests(hypothesis, system, || {
            while left > 0 {
                left -= 1;
                let mut word = access[rng.random_range(0..access.len())].clone();
                let mut len = min_length;
                while !rng.random_bool(stop) {
                    len += 1;
                }
                word.extend(random_word(rng, k, len));
                // A middle part the hypothesis cannot run is a test skipped.
                let Some(state) = hypothesis.walk(hypothesis.initial(), &word) else { continue };
                let local = &family[state.index()];
                let suffixes = if local.is_empty() || rng.random_bool(0.5) { &global } else { local };
                word.extend_from_slice(&suffixes[rng.random_range(0..suffixes.len())]);
                return Some(word);
            }
            None
        })
    }
}

/// A random walk of `steps` steps in total, reset with probability `reset_probability` after
/// each step (AALpy's `RandomWalkEqOracle`, default 0.09). Each stretch between resets is one
/// test word.
#[derive(Clone, Debug)]
pub struct RandomWalkOracle {
    steps: usize,
    reset_probability: f64,
    rng: ChaCha8Rng,
}

impl RandomWalkOracle {
    /// `steps` steps per query with reset probability 0.09.
    pub fn new(steps: usize, seed: u64) -> Self {
        Self::with_reset_probability(steps, 0.09, seed)
    }

    /// Steps per query and the reset probability (clamped to `(0, 1]`).
    pub fn with_reset_probability(steps: usize, reset_probability: f64, seed: u64) -> Self {
        let p = if reset_probability.is_finite() { reset_probability.clamp(1e-6, 1.0) } else { 0.09 };
        Self { steps, reset_probability: p, rng: ChaCha8Rng::seed_from_u64(seed) }
    }
}

impl<H: DetMachine> EquivalenceOracle<H> for RandomWalkOracle {
    type Output = H::Output;

    fn name(&self) -> String {
        format!("random-walk:{}", self.steps)
    }

    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        system: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<Option<Counterexample<H::Output>>, OracleError> {
        let k = hypothesis.inputs().len() as u32;
        let mut left = self.steps;
        let (rng, reset) = (&mut self.rng, self.reset_probability);
        run_tests(hypothesis, system, || {
            if left == 0 {
                return None;
            }
            let mut word = Vec::new();
            while left > 0 {
                word.push(SymbolIdx(rng.random_range(0..k)));
                left -= 1;
                if rng.random_bool(reset) {
                    break;
                }
            }
            Some(word)
        })
    }
}

/// `words` random words with lengths uniform in `min_length..=max_length` (AALpy's
/// `RandomWordEqOracle`: 10 to 30).
#[derive(Clone, Debug)]
pub struct RandomWordsOracle {
    words: usize,
    min_length: usize,
    max_length: usize,
    rng: ChaCha8Rng,
}

impl RandomWordsOracle {
    /// `words` words of 10 to 30 symbols per query.
    pub fn new(words: usize, seed: u64) -> Self {
        Self::with_lengths(words, 10, 30, seed)
    }

    /// Words per query and their length range.
    pub fn with_lengths(words: usize, min_length: usize, max_length: usize, seed: u64) -> Self {
        Self { words, min_length, max_length: max_length.max(min_length), rng: ChaCha8Rng::seed_from_u64(seed) }
    }
}

impl<H: DetMachine> EquivalenceOracle<H> for RandomWordsOracle {
    type Output = H::Output;

    fn name(&self) -> String {
        format!("random-words:{}", self.words)
    }

    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        system: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<Option<Counterexample<H::Output>>, OracleError> {
        let k = hypothesis.inputs().len();
        let mut left = self.words;
        let (rng, lengths) = (&mut self.rng, self.min_length..=self.max_length);
        run_tests(hypothesis, system, || {
            left = left.checked_sub(1)?;
            let len = rng.random_range(lengths.clone());
            Some(random_word(rng, k, len).collect())
        })
    }
}

/// AALpy's `StatePrefixEqOracle`: for every state of the hypothesis (in random order),
/// `walks_per_state` tests made of the state's access sequence and `walk_length` random symbols.
#[derive(Clone, Debug)]
pub struct StatePrefixOracle {
    walks_per_state: usize,
    walk_length: usize,
    rng: ChaCha8Rng,
}

impl StatePrefixOracle {
    /// `walks_per_state` walks of `walk_length` random symbols after each access sequence.
    pub fn new(walks_per_state: usize, walk_length: usize, seed: u64) -> Self {
        Self { walks_per_state, walk_length, rng: ChaCha8Rng::seed_from_u64(seed) }
    }
}

impl<H: DetMachine> EquivalenceOracle<H> for StatePrefixOracle {
    type Output = H::Output;

    fn name(&self) -> String {
        format!("state-prefix:{}", self.walks_per_state)
    }

    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        system: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<Option<Counterexample<H::Output>>, OracleError> {
        let k = hypothesis.inputs().len();
        let mut access: Vec<Vec<SymbolIdx>> = ops::access_sequences(hypothesis).into_iter().flatten().collect();
        let (rng, walks, walk_length) = (&mut self.rng, self.walks_per_state, self.walk_length);
        let (mut state, mut walk, mut shuffled) = (0usize, 0usize, false);
        run_tests(hypothesis, system, || {
            if !shuffled {
                // Fisher–Yates shuffle of the states, then the walks.
                for i in (1..access.len()).rev() {
                    let j = rng.random_range(0..=i);
                    access.swap(i, j);
                }
                shuffled = true;
            }
            if walk == walks {
                (state, walk) = (state + 1, 0);
            }
            let prefix = access.get(state).filter(|_| walks > 0)?;
            walk += 1;
            let mut word = prefix.clone();
            word.extend(random_word(rng, k, walk_length));
            Some(word)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::ladder;
    use super::*;
    use crate::automata::Mealy;
    use crate::learn::hypothesis::LearnedMachine;
    use crate::learn::MachineOracle;

    fn check_finds_and_is_seeded<E: EquivalenceOracle<Mealy<char, u8>, Output = u8>>(make: impl Fn(u64) -> E) {
        let target = ladder(3);
        let hyp: Mealy<char, u8> = Mealy::assemble(target.inputs(), &[0, 0], &[], &[0, 0]);
        let mut sys = MachineOracle::symbols(&target);
        let a = make(7).find_counterexample(&hyp, &mut sys).unwrap().expect("found");
        let b = make(7).find_counterexample(&hyp, &mut sys).unwrap().expect("found");
        assert_eq!(a, b, "same seed, same counterexample");
        // Trimmed: the last output is the first difference, the only 1 in the answer.
        assert_eq!(a.output.last(), Some(&1));
        assert!(a.output[..a.output.len() - 1].iter().all(|&o| o == 0));
        assert!(a.input.ends_with(&[SymbolIdx(1), SymbolIdx(1), SymbolIdx(1), SymbolIdx(0)]));
        assert!(make(7).find_counterexample(&target, &mut sys).unwrap().is_none());
    }

    #[test]
    fn random_oracles_find_a_deep_difference_reproducibly() {
        check_finds_and_is_seeded(|s| RandomWpOracle::new(500, s));
        check_finds_and_is_seeded(|s| RandomWalkOracle::with_reset_probability(5000, 0.05, s));
        check_finds_and_is_seeded(|s| RandomWordsOracle::new(200, s));
        check_finds_and_is_seeded(|s| StatePrefixOracle::new(200, 12, s));
    }
}
