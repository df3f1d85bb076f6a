//! A membership-oracle decorator that counts queries and symbols.

use crate::automata::SymbolIdx;
use crate::learn::traits::{MembershipOracle, OracleError};

/// How many queries and symbols went through a [`CountingOracle`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct QueryCounts {
    /// Queries (words; a query for the empty word's output counts as one).
    pub queries: u64,
    /// Input symbols in those queries.
    pub symbols: u64,
}

impl std::ops::Sub for QueryCounts {
    type Output = QueryCounts;
    fn sub(self, rhs: QueryCounts) -> QueryCounts {
        QueryCounts { queries: self.queries - rhs.queries, symbols: self.symbols - rhs.symbols }
    }
}

impl std::ops::AddAssign for QueryCounts {
    fn add_assign(&mut self, rhs: QueryCounts) {
        self.queries += rhs.queries;
        self.symbols += rhs.symbols;
    }
}

/// Counts the queries and symbols it passes to the oracle it wraps.
///
/// Put it directly above the system (below the cache) to count what the system really had to
/// answer.
#[derive(Debug)]
pub struct CountingOracle<M> {
    inner: M,
    counts: QueryCounts,
}

impl<M> CountingOracle<M> {
    /// Counts the queries sent to `inner`.
    pub fn new(inner: M) -> Self {
        Self { inner, counts: QueryCounts::default() }
    }

    /// The counts so far.
    pub fn counts(&self) -> QueryCounts {
        self.counts
    }

    /// The wrapped oracle.
    pub fn inner_mut(&mut self) -> &mut M {
        &mut self.inner
    }

    /// Gives the wrapped oracle back.
    pub fn into_inner(self) -> M {
        self.inner
    }
}

impl<M: MembershipOracle> MembershipOracle for CountingOracle<M> {
    type Output = M::Output;

    fn answer(&mut self, words: &[&[SymbolIdx]]) -> Result<Vec<Vec<M::Output>>, OracleError> {
        self.counts.queries += words.len() as u64;
        self.counts.symbols += words.iter().map(|w| w.len() as u64).sum::<u64>();
        self.inner.answer(words)
    }

    fn answer_flat(&mut self, words: &[&[SymbolIdx]], out: &mut Vec<M::Output>) -> Result<(), OracleError> {
        self.counts.queries += words.len() as u64;
        self.counts.symbols += words.iter().map(|w| w.len() as u64).sum::<u64>();
        self.inner.answer_flat(words, out)
    }

    fn initial_output(&mut self) -> Result<Option<M::Output>, OracleError> {
        self.counts.queries += 1;
        self.inner.initial_output()
    }

    fn answer_adaptive(
        &mut self,
        prefix: &[SymbolIdx],
        next: &mut dyn FnMut(&[M::Output]) -> Option<SymbolIdx>,
    ) -> Result<(Vec<SymbolIdx>, Vec<M::Output>), OracleError> {
        // One adaptive session is one query, as in AALpy.
        let (word, outputs) = self.inner.answer_adaptive(prefix, next)?;
        self.counts.queries += 1;
        self.counts.symbols += word.len() as u64;
        Ok((word, outputs))
    }
}
