//! Output symbols numbered in order of first appearance, for learners that compare outputs
//! often (numbers compare and hash faster than, say, strings).

use crate::automata::Symbol;
use crate::learn::fxhash::FxHashMap;

/// Numbers output symbols `0, 1, …` in order of first appearance.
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
        if let Some(&i) = self.index.get(symbol) {
            return i;
        }
        let i = self.symbols.len() as u32;
        self.symbols.push(symbol.clone());
        self.index.insert(symbol.clone(), i);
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

    /// The symbol numbered `id`.
    pub(crate) fn symbol(&self, id: u32) -> &O {
        &self.symbols[id as usize]
    }
}
