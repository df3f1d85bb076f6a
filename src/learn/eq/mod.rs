//! Equivalence oracles: ways to look for a word on which a hypothesis and the system differ.
//!
//! | oracle | finds every difference? | cost |
//! |---|---|---|
//! | [`PerfectOracle`] | yes (white box: needs the true model), and the shortest one | no queries |
//! | [`WMethodOracle`], [`WpMethodOracle`] | yes, if the system has at most `hypothesis states + K` states | grows as `k^K` |
//! | [`RandomWpOracle`] (Smetsers et al.) | no; good at finding the rare long ones | `N` tests |
//! | [`RandomWalkOracle`] | no | `N` steps |
//! | [`RandomWordsOracle`] | no | `N` words |
//! | [`StatePrefixOracle`] (AALpy's) | no | walks per state |
//!
//! Chain several with [`crate::learn::OracleChain`]. Every random oracle takes a seed, so the
//! same run gives the same counterexamples. Tests are generated lazily and sent in small
//! batches (never a materialised test suite); the first failing test, in generation order, is
//! returned, trimmed to its first differing position.

mod perfect;
mod random;
mod wmethod;

pub use perfect::PerfectOracle;
pub use random::{RandomWalkOracle, RandomWordsOracle, RandomWpOracle, StatePrefixOracle};
pub use wmethod::{WMethodOracle, WpMethodOracle};

use crate::automata::{ops, DetMachine, SymbolIdx};
use crate::learn::hypothesis::{first_difference, initial_output_of};
use crate::learn::traits::{Counterexample, MembershipOracle, OracleError};

/// The structure conformance tests are built from: access sequences of the reachable states
/// (by state), the harmonised separating family, and a characterisation set (never empty: a
/// machine with one state is "characterised" by the empty word).
pub(crate) struct TestStructure {
    pub(crate) access_by_state: Vec<Option<Vec<SymbolIdx>>>,
    pub(crate) access: Vec<Vec<SymbolIdx>>,
    pub(crate) family: Vec<Vec<Vec<SymbolIdx>>>,
    pub(crate) characterisation: Vec<Vec<SymbolIdx>>,
}

impl TestStructure {
    pub(crate) fn of<H: DetMachine>(hypothesis: &H) -> Self {
        let access_by_state = ops::access_sequences(hypothesis);
        let access = access_by_state.iter().flatten().cloned().collect();
        let family = ops::separating_family(hypothesis);
        let mut characterisation = ops::characterization_set(hypothesis);
        if characterisation.is_empty() {
            characterisation.push(Vec::new());
        }
        Self { access_by_state, access, family, characterisation }
    }
}

/// Sends generated test words to the system in growing batches and stops at the first one
/// on which the hypothesis is wrong.
pub(crate) struct Tester<'a, H: DetMachine> {
    hypothesis: &'a H,
    system: &'a mut dyn MembershipOracle<Output = H::Output>,
    batch: Vec<Vec<SymbolIdx>>,
    limit: usize,
    found: Option<Counterexample<H::Output>>,
}

const FIRST_BATCH: usize = 8;
const LARGEST_BATCH: usize = 512;

impl<'a, H: DetMachine> Tester<'a, H> {
    /// A tester; first checks the initial output (DFA, Moore).
    pub(crate) fn new(
        hypothesis: &'a H,
        system: &'a mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<Self, OracleError> {
        let mut t = Self { hypothesis, system, batch: Vec::new(), limit: FIRST_BATCH, found: None };
        if let Some(h) = initial_output_of(hypothesis) {
            let s = t.system.initial_output()?;
            if s.as_ref() != Some(h) {
                t.found = Some(Counterexample { input: Vec::new(), output: Vec::new() });
            }
        }
        Ok(t)
    }

    /// Whether a counterexample was found (stop generating tests).
    pub(crate) fn done(&self) -> bool {
        self.found.is_some()
    }

    /// Queues a test; returns `true` once a counterexample is known.
    pub(crate) fn push(&mut self, word: Vec<SymbolIdx>) -> Result<bool, OracleError> {
        if self.found.is_some() {
            return Ok(true);
        }
        self.batch.push(word);
        if self.batch.len() >= self.limit {
            self.flush()?;
            self.limit = (self.limit * 2).min(LARGEST_BATCH);
        }
        Ok(self.found.is_some())
    }

    fn flush(&mut self) -> Result<(), OracleError> {
        if self.batch.is_empty() || self.found.is_some() {
            return Ok(());
        }
        let refs: Vec<&[SymbolIdx]> = self.batch.iter().map(|w| w.as_slice()).collect();
        let answers = self.system.answer(&refs)?;
        for (word, answer) in self.batch.iter().zip(answers) {
            if let Some(pos) = first_difference(self.hypothesis, word, &answer) {
                let mut output = answer;
                output.truncate(pos + 1);
                self.found = Some(Counterexample { input: word[..=pos].to_vec(), output });
                break;
            }
        }
        self.batch.clear();
        Ok(())
    }

    /// Sends what is queued and returns the counterexample, if any.
    pub(crate) fn finish(mut self) -> Result<Option<Counterexample<H::Output>>, OracleError> {
        self.flush()?;
        Ok(self.found)
    }
}

/// Calls `f` with every word over `k` inputs of length `0..=max_len`, shortest first, then in
/// input order; stops early when `f` returns `true`.
pub(crate) fn for_each_word_up_to(
    k: usize,
    max_len: usize,
    mut f: impl FnMut(&[SymbolIdx]) -> Result<bool, OracleError>,
) -> Result<bool, OracleError> {
    for len in 0..=max_len {
        if k == 0 && len > 0 {
            break;
        }
        let mut word = vec![SymbolIdx(0); len];
        loop {
            if f(&word)? {
                return Ok(true);
            }
            // Next word of this length, as a base-k counter; overflow ends the length.
            let mut carry = true;
            let mut pos = len;
            while carry && pos > 0 {
                pos -= 1;
                word[pos].0 += 1;
                if word[pos].index() < k {
                    carry = false;
                } else {
                    word[pos] = SymbolIdx(0);
                }
            }
            if carry {
                break;
            }
        }
    }
    Ok(false)
}

/// Test fixtures shared by the oracles' tests.
#[cfg(test)]
pub(crate) mod fixtures {
    use crate::automata::{Alphabet, Mealy};
    use crate::learn::hypothesis::LearnedMachine;

    /// States 0..=n: `b` climbs (capped at n), `a` resets; only `a` in state n outputs 1. A
    /// hypothesis with one state misses the difference until a test climbs n times.
    pub(crate) fn ladder(n: u32) -> Mealy<char, u8> {
        let ab = Alphabet::new(['a', 'b']);
        let mut succ = Vec::new();
        let mut out = Vec::new();
        for s in 0..=n {
            succ.extend([0, (s + 1).min(n)]);
            out.extend([u8::from(s == n), 0]);
        }
        Mealy::assemble(&ab, &succ, &[], &out)
    }
}

/// Runs the tests `next` generates (until it returns `None`) through a [`Tester`] and returns
/// the first counterexample: the loop every testing oracle shares. Nothing is generated when
/// the hypothesis has no inputs or its initial output is already wrong.
pub(crate) fn run_tests<H: DetMachine>(
    hypothesis: &H,
    system: &mut dyn MembershipOracle<Output = H::Output>,
    mut next: impl FnMut() -> Option<Vec<SymbolIdx>>,
) -> Result<Option<Counterexample<H::Output>>, OracleError> {
    let mut tester = Tester::new(hypothesis, system)?;
    if hypothesis.inputs().is_empty() || tester.done() {
        return tester.finish();
    }
    while let Some(word) = next() {
        if tester.push(word)? {
            break;
        }
    }
    tester.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_up_to_length_are_enumerated_shortest_first() {
        let mut seen = Vec::new();
        for_each_word_up_to(2, 2, |w| {
            seen.push(w.iter().map(|i| i.0).collect::<Vec<_>>());
            Ok(false)
        })
        .unwrap();
        assert_eq!(seen, vec![vec![], vec![0], vec![1], vec![0, 0], vec![0, 1], vec![1, 0], vec![1, 1]]);
    }
}
