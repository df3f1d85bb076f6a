//! A prefix-tree cache in front of a membership oracle, which also detects non-determinism.

use crate::automata::{Alphabet, Symbol, SymbolIdx};
use crate::learn::traits::{MembershipOracle, OracleError};

const NONE: u32 = u32::MAX;

/// Answers a word from memory when it (or a longer word it is a prefix of) was asked before.
///
/// The cache is a prefix tree of every trace seen. Within one batch, words are sent longest
/// first and a word that is a prefix of another word of the batch is not sent at all. When the
/// system answers a word differently from what the tree already holds, the query fails with
/// [`OracleError::NonDeterministic`] carrying the input and both output traces, up to the first
/// position where they differ.
///
/// # Example
/// ```
/// use enap::automata::{MealyBuilder, SymbolIdx, DetMachine};
/// use enap::learn::{CachedOracle, CountingOracle, MachineOracle, MembershipOracle};
/// let mut b = MealyBuilder::<String, String>::new();
/// b.add_transition("s0", "a", "x", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// let mut cache = CachedOracle::new(CountingOracle::new(MachineOracle::indices(&m)), m.inputs());
/// let a = SymbolIdx(0);
/// cache.answer(&[&[a, a, a], &[a]]).unwrap();
/// assert_eq!(cache.inner().counts().queries, 1); // [a] is a prefix of [a, a, a]
/// assert_eq!(cache.hits(), 1);
/// ```
#[derive(Debug)]
pub struct CachedOracle<M: MembershipOracle> {
    inner: M,
    k: usize,
    input_names: Vec<String>,
    /// `children[node * k + i]`: the node reached from `node` on input `i`, or `NONE`.
    children: Vec<u32>,
    /// The output on the edge into each node (`None` only for the root and, transiently,
    /// for nodes of words being asked).
    outputs: Vec<Option<M::Output>>,
    initial: Option<Option<M::Output>>,
    hits: u64,
}

impl<M: MembershipOracle> CachedOracle<M> {
    /// A cache over `inner` for words over `inputs` (used for the size and for naming
    /// symbols in non-determinism errors).
    pub fn new<I: Symbol>(inner: M, inputs: &Alphabet<I>) -> Self {
        let input_names = inputs.symbols().iter().map(|s| crate::learn::symbol_text(s)).collect();
        let k = inputs.len();
        Self { inner, k, input_names, children: vec![NONE; k], outputs: vec![None], initial: None, hits: 0 }
    }

    /// Queries answered from the cache so far (a word that was a prefix of another word of
    /// the same batch counts as a hit).
    pub fn hits(&self) -> u64 {
        self.hits
    }

    /// Number of nodes in the prefix tree (one per distinct non-empty prefix seen, plus the root).
    pub fn size(&self) -> usize {
        self.outputs.len()
    }

    /// The wrapped oracle.
    pub fn inner(&self) -> &M {
        &self.inner
    }

    /// The wrapped oracle, mutably.
    pub fn inner_mut(&mut self) -> &mut M {
        &mut self.inner
    }

    /// The answer to `word` if every output along it is known.
    pub fn lookup(&self, word: &[SymbolIdx]) -> Option<Vec<M::Output>> {
        let mut node = 0usize;
        let mut out = Vec::with_capacity(word.len());
        for &i in word {
            if i.index() >= self.k {
                return None;
            }
            let next = self.children[node * self.k + i.index()];
            if next == NONE {
                return None;
            }
            node = next as usize;
            out.push(self.outputs[node].clone()?);
        }
        Some(out)
    }

    /// Whether the path of `word` exists (outputs known or being asked).
    fn has_path(&self, word: &[SymbolIdx]) -> bool {
        let mut node = 0usize;
        for &i in word {
            let next = self.children[node * self.k + i.index()];
            if next == NONE {
                return false;
            }
            node = next as usize;
        }
        true
    }

    /// Adds the path of `word`, recording every new child slot in `created`.
    fn add_path(&mut self, word: &[SymbolIdx], created: &mut Vec<usize>) {
        let mut node = 0usize;
        for &i in word {
            let slot = node * self.k + i.index();
            let next = self.children[slot];
            node = if next == NONE {
                let n = self.outputs.len();
                self.children[slot] = n as u32;
                self.children.extend(std::iter::repeat_n(NONE, self.k));
                self.outputs.push(None);
                created.push(slot);
                n
            } else {
                next as usize
            };
        }
    }

    /// Writes the system's `answer` to `word` into the tree; a conflict is non-determinism.
    fn store(&mut self, word: &[SymbolIdx], answer: &[M::Output]) -> Result<(), OracleError> {
        if answer.len() != word.len() {
            return Err(OracleError::Other(format!(
                "the system answered {} outputs to a word of {} inputs",
                answer.len(),
                word.len()
            )));
        }
        let mut node = 0usize;
        for (pos, (&i, o)) in word.iter().zip(answer).enumerate() {
            node = self.children[node * self.k + i.index()] as usize;
            match &self.outputs[node] {
                Some(old) if old != o => return Err(self.conflict(word, answer, pos)),
                Some(_) => {}
                None => self.outputs[node] = Some(o.clone()),
            }
        }
        Ok(())
    }

    fn conflict(&self, word: &[SymbolIdx], answer: &[M::Output], pos: usize) -> OracleError {
        let mut node = 0usize;
        let mut first = Vec::with_capacity(pos + 1);
        for &i in &word[..=pos] {
            node = self.children[node * self.k + i.index()] as usize;
            first.push(self.outputs[node].as_ref().map_or_else(|| "?".to_string(), crate::learn::symbol_text));
        }
        OracleError::NonDeterministic {
            input: word[..=pos].iter().map(|i| self.input_names[i.index()].clone()).collect(),
            first,
            second: answer[..=pos].iter().map(crate::learn::symbol_text).collect(),
        }
    }

    /// Removes the nodes added for a batch that failed, so no half-known path remains.
    fn roll_back(&mut self, created: &[usize], nodes_before: usize) {
        for &slot in created {
            self.children[slot] = NONE;
        }
        self.outputs.truncate(nodes_before);
        self.children.truncate(nodes_before * self.k);
    }
}

impl<M: MembershipOracle> MembershipOracle for CachedOracle<M> {
    type Output = M::Output;

    fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<M::Output>>, OracleError> {
        if let Some(w) = words.iter().find(|w| w.iter().any(|i| i.index() >= self.k)) {
            return Err(OracleError::Other(format!(
                "query {:?} uses an input index outside the alphabet of {}",
                w.iter().map(|i| i.0).collect::<Vec<_>>(),
                self.k
            )));
        }
        let mut answers: Vec<Option<Vec<M::Output>>> = words.iter().map(|w| self.lookup(w)).collect();
        let mut missing: Vec<usize> = (0..words.len()).filter(|&j| answers[j].is_none()).collect();
        self.hits += (words.len() - missing.len()) as u64;
        if missing.is_empty() {
            return Ok(answers.into_iter().map(|a| a.expect("all answered")).collect());
        }
        // Longest first, so that shorter words of the batch become prefixes of asked ones.
        missing.sort_by_key(|&j| std::cmp::Reverse(words[j].len()));
        let nodes_before = self.outputs.len();
        let mut created = Vec::new();
        let mut ask: Vec<&[SymbolIdx]> = Vec::new();
        for &j in &missing {
            if self.has_path(words[j]) {
                self.hits += 1;
            } else {
                self.add_path(words[j], &mut created);
                ask.push(words[j]);
            }
        }
        let result = self.inner.answer(&ask).and_then(|got| {
            for (w, a) in ask.iter().zip(&got) {
                self.store(w, a)?;
            }
            Ok(())
        });
        if let Err(e) = result {
            self.roll_back(&created, nodes_before);
            return Err(e);
        }
        for j in missing {
            answers[j] = self.lookup(words[j]);
        }
        Ok(answers.into_iter().map(|a| a.expect("answered by the system")).collect())
    }

    fn initial_output(&mut self) -> Result<Option<M::Output>, OracleError> {
        if let Some(o) = &self.initial {
            self.hits += 1;
            return Ok(o.clone());
        }
        let o = self.inner.initial_output()?;
        self.initial = Some(o.clone());
        Ok(o)
    }

    /// Follows `next` through the cache as long as it knows the answers, and hands the rest of
    /// the session to the system as one adaptive query.
    fn answer_adaptive(
        &mut self,
        prefix: &[SymbolIdx],
        next: &mut dyn FnMut(&[M::Output]) -> Option<SymbolIdx>,
    ) -> Result<(Vec<SymbolIdx>, Vec<M::Output>), OracleError> {
        if prefix.iter().any(|i| i.index() >= self.k) {
            return Err(OracleError::Other(format!(
                "query {:?} uses an input index outside the alphabet of {}",
                prefix.iter().map(|i| i.0).collect::<Vec<_>>(),
                self.k
            )));
        }
        let mut ask = prefix.to_vec();
        if let Some(mut outputs) = self.lookup(prefix) {
            let mut node = 0usize;
            for &i in prefix {
                node = self.children[node * self.k + i.index()] as usize;
            }
            loop {
                let Some(i) = next(&outputs) else {
                    self.hits += 1;
                    return Ok((ask, outputs));
                };
                ask.push(i);
                let child = if i.index() < self.k { self.children[node * self.k + i.index()] } else { NONE };
                match (child != NONE).then(|| self.outputs[child as usize].clone()).flatten() {
                    Some(o) => {
                        outputs.push(o);
                        node = child as usize;
                    }
                    None => break,
                }
            }
        }
        let (word, answer) = self.inner.answer_adaptive(&ask, next)?;
        let nodes_before = self.outputs.len();
        let mut created = Vec::new();
        self.add_path(&word, &mut created);
        if let Err(e) = self.store(&word, &answer) {
            self.roll_back(&created, nodes_before);
            return Err(e);
        }
        Ok((word, answer))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::oracles::CountingOracle;

    /// Answers `1` for every symbol, except that the n-th query (1-based) answers `2` at its
    /// first position: a system that is not deterministic.
    struct Flaky {
        calls: usize,
        flip_at: usize,
    }

    impl MembershipOracle for Flaky {
        type Output = u8;
        fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<u8>>, OracleError> {
            Ok(words
                .iter()
                .map(|w| {
                    self.calls += 1;
                    let mut v = vec![1u8; w.len()];
                    if self.calls == self.flip_at {
                        if let Some(l) = v.first_mut() {
                            *l = 2;
                        }
                    }
                    v
                })
                .collect())
        }
        fn initial_output(&mut self) -> Result<Option<u8>, OracleError> {
            Ok(None)
        }
    }

    fn ab() -> Alphabet<char> {
        Alphabet::new(['a', 'b'])
    }

    #[test]
    fn prefixes_and_repeats_are_answered_from_the_tree() {
        let mut c = CachedOracle::new(CountingOracle::new(Flaky { calls: 0, flip_at: 0 }), &ab());
        let (a, b) = (SymbolIdx(0), SymbolIdx(1));
        let got = c.answer(&[&[a], &[a, b, a], &[a, b], &[b]]).unwrap();
        assert_eq!(got, vec![vec![1], vec![1, 1, 1], vec![1, 1], vec![1]]);
        assert_eq!(c.inner().counts(), QueryCounts { queries: 2, symbols: 4 });
        assert_eq!(c.hits(), 2);
        c.answer(&[&[a, b]]).unwrap();
        assert_eq!(c.inner().counts().queries, 2);
        assert_eq!(c.hits(), 3);
        assert_eq!(c.size(), 5);
    }

    use crate::learn::oracles::QueryCounts;

    #[test]
    fn a_conflicting_answer_is_non_determinism_with_both_traces() {
        let mut c = CachedOracle::new(Flaky { calls: 0, flip_at: 2 }, &ab());
        let (a, b) = (SymbolIdx(0), SymbolIdx(1));
        c.answer(&[&[a, b]]).unwrap();
        let e = c.answer(&[&[a, b, b]]).unwrap_err();
        match &e {
            OracleError::NonDeterministic { input, first, second } => {
                assert_eq!(input, &vec!["a".to_string()]);
                assert_eq!(first, &vec!["1".to_string()]);
                assert_eq!(second, &vec!["2".to_string()]);
            }
            other => panic!("unexpected {other}"),
        }
        assert!(e.to_string().contains("input [a] gave [1] and later [2]"), "{e}");
        // The failed batch left nothing behind: the old trace is still answered, the new one is not.
        assert_eq!(c.lookup(&[a, b]), Some(vec![1, 1]));
        assert_eq!(c.lookup(&[a, b, b]), None);
        assert_eq!(c.size(), 3);
    }
}
