//! Output symbols numbered in order of first appearance, for learners that compare outputs
//! often (numbers compare and hash faster than, say, strings).

use crate::automata::Symbol;
use crate::learn::fxhash::FxHashMap;

/// Up to this many symbols, [`Interner::id`] scans instead of hashing.
const SCAN: usize = 8;

/// Numbers output symbols `0, 1, …` in order of first appearance.
///
/// # Example (crate-internal)
/// `id(&"x")` is 0, `id(&"y")` is 1, `id(&"x")` is 0 again; `symbol(1)` is `"y"`.
#[derive(Clone, Debug)]
pub(crate) struct Interner<O> {
    symbols: Vec<O>,
    index: FxHashMap<O, u32>,
}

impl<O> Default for Interner<O> {
    fn default() -> Self {
        Self { symbols: Vec::new(), index: FxHashMap::default() }
    }
}

impl<O: Symbol> Interner<O> {
    /// The number of `symbol`, numbering it if it is new.
    pub(crate) fn id(&mut self, symbol: &O) -> u32 {
        // Machines have few outputs: a scan beats hashing them.
        if self.symbols.len() <= SCAN {
            if let Some(i) = self.symbols.iter().position(|s| s == symbol) {
                return i as u32;
            }
        } else if let Some(&i) = self.index.get(symbol) {
            return i;
        }
        let i = self.symbols.len() as u32;
        self.symbols.push(symbol.clone());
        // The index is only kept once scanning stops.
        if self.symbols.len() == SCAN + 1 {
            self.index = self.symbols.iter().cloned().zip(0..).collect();
        } else if self.symbols.len() > SCAN + 1 {
            self.index.insert(symbol.clone(), i);
        }
        i
    }

    /// Appends the numbers of `symbols` to `out`.
    pub(crate) fn ids_into(&mut self, symbols: &[O], out: &mut Vec<u32>) {
        out.reserve(symbols.len());
        for o in symbols {
            let i = self.id(o);
            out.push(i);
        }
    }

    /// The symbols, by number.
    pub(crate) fn symbols(&self) -> &[O] {
        &self.symbols
    }

    /// The symbols, in the order of their numbers.
    pub(crate) fn into_symbols(self) -> Vec<O> {
        self.symbols
    }

    /// The symbol numbered `id`.
    pub(crate) fn symbol(&self, id: u32) -> &O {
        &self.symbols[id as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_follow_first_appearance_past_the_scan_limit() {
        let mut n = Interner::default();
        let words: Vec<String> = (0..20).map(|i| format!("o{}", i % 13)).collect();
        let ids: Vec<u32> = words.iter().map(|w| n.id(w)).collect();
        let expected: Vec<u32> = (0..20).map(|i| i % 13).collect();
        assert_eq!(ids, expected);
        assert_eq!(n.symbol(12), "o12");
        assert_eq!(n.id(&"o3".to_string()), 3);
        assert_eq!(n.id(&"new".to_string()), 13);
        assert_eq!(n.into_symbols().len(), 14);
    }
}
