//! Finite alphabets: any symbol type interned to dense indices.
//!
//! Every machine in enap stores its transitions over [`SymbolIdx`], the dense index of a
//! symbol in an [`Alphabet`]. Use an alphabet whenever you turn user symbols (strings,
//! chars, enums, your own types) into the indices that algorithms work on.

use std::collections::HashMap;
use std::fmt;
use std::hash::Hash;

/// What a symbol must support: cloning, hashing, a total order (for deterministic output)
/// and `Debug` (for error messages).
///
/// Blanket-implemented; `String`, `char`, `bool`, integers and your own derived types qualify.
pub trait Symbol: Clone + Eq + Hash + Ord + fmt::Debug {}
impl<T: Clone + Eq + Hash + Ord + fmt::Debug> Symbol for T {}

/// The dense index of a symbol inside its [`Alphabet`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct SymbolIdx(pub u32);

impl SymbolIdx {
    /// The index as a `usize`, for indexing arrays.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A finite, ordered set of symbols, each with a dense index `0..len()`.
///
/// The order is the order of insertion; it fixes the order in which algorithms try symbols,
/// so it is part of what makes enap's output deterministic.
///
/// # Example
/// ```
/// use enap::automata::{Alphabet, SymbolIdx};
/// let a = Alphabet::new(["a", "b"]);
/// assert_eq!(a.index_of(&"b"), Some(SymbolIdx(1)));
/// assert_eq!(a.symbol(SymbolIdx(0)), &"a");
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Alphabet<S: Symbol> {
    symbols: Vec<S>,
    index: HashMap<S, SymbolIdx>,
}

impl<S: Symbol> Default for Alphabet<S> {
    fn default() -> Self {
        Self { symbols: Vec::new(), index: HashMap::new() }
    }
}

impl<S: Symbol> Alphabet<S> {
    /// An alphabet of the given symbols in the given order; repeated symbols are kept once
    /// (at their first position).
    pub fn new(symbols: impl IntoIterator<Item = S>) -> Self {
        let mut a = Self::default();
        for s in symbols {
            a.insert(s);
        }
        a
    }

    /// Adds `symbol` if it is new; returns its index either way.
    pub fn insert(&mut self, symbol: S) -> SymbolIdx {
        if let Some(&i) = self.index.get(&symbol) {
            return i;
        }
        let i = SymbolIdx(self.symbols.len() as u32);
        self.index.insert(symbol.clone(), i);
        self.symbols.push(symbol);
        i
    }

    /// Number of symbols.
    #[inline]
    pub fn len(&self) -> usize {
        self.symbols.len()
    }

    /// Whether the alphabet has no symbols.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.symbols.is_empty()
    }

    /// The symbol at `idx`. Panics if `idx` is out of range (indices come from this alphabet).
    #[inline]
    pub fn symbol(&self, idx: SymbolIdx) -> &S {
        &self.symbols[idx.index()]
    }

    /// The symbol at `idx`, or `None` when out of range.
    pub fn get(&self, idx: SymbolIdx) -> Option<&S> {
        self.symbols.get(idx.index())
    }

    /// The index of `symbol`, or `None` if it is not in the alphabet.
    #[inline]
    pub fn index_of(&self, symbol: &S) -> Option<SymbolIdx> {
        self.index.get(symbol).copied()
    }

    /// Whether `symbol` is in the alphabet.
    pub fn contains(&self, symbol: &S) -> bool {
        self.index.contains_key(symbol)
    }

    /// The symbols in index order.
    pub fn symbols(&self) -> &[S] {
        &self.symbols
    }

    /// All indices `0..len()`.
    pub fn indices(&self) -> impl ExactSizeIterator<Item = SymbolIdx> + Clone {
        (0..self.symbols.len() as u32).map(SymbolIdx)
    }

    /// `(index, symbol)` pairs in index order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (SymbolIdx, &S)> {
        self.symbols.iter().enumerate().map(|(i, s)| (SymbolIdx(i as u32), s))
    }

    /// Translates a word of symbols to indices; the first unknown symbol is returned as error.
    pub fn encode<'a>(&self, word: impl IntoIterator<Item = &'a S>) -> Result<Vec<SymbolIdx>, &'a S>
    where
        S: 'a,
    {
        word.into_iter().map(|s| self.index_of(s).ok_or(s)).collect()
    }

    /// Translates indices back to symbols.
    pub fn decode(&self, word: &[SymbolIdx]) -> Vec<S> {
        word.iter().map(|&i| self.symbol(i).clone()).collect()
    }
}

impl<S: Symbol> FromIterator<S> for Alphabet<S> {
    fn from_iter<T: IntoIterator<Item = S>>(iter: T) -> Self {
        Self::new(iter)
    }
}
