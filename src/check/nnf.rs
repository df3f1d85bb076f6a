//! Formulas in negation normal form over resolved atoms, hash-consed in an arena.
//!
//! Both checkers start here: [`NnfArena::build`] pushes negations to the atoms and rewrites
//! `F`, `G`, `W`, `->`, `<->` into `U`, `R`, `&`, `|`. Subformulas are shared, so the closure
//! of a formula is the set of arena ids reachable from its root.

use std::collections::HashMap;

use super::spec::{Atom, Formula};

/// A node of a formula in negation normal form. Children are arena ids.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Nnf {
    /// `true`.
    True,
    /// `false`.
    False,
    /// Atom number `.0` (a bit of the letter), positive when `.1`.
    Lit(u32, bool),
    /// Conjunction.
    And(u32, u32),
    /// Disjunction.
    Or(u32, u32),
    /// Strong next (false at the last position of a finite run).
    Next(u32),
    /// Weak next (true at the last position of a finite run); only in finite semantics.
    WeakNext(u32),
    /// Until.
    Until(u32, u32),
    /// Release.
    Release(u32, u32),
}

/// Hash-consed NNF nodes.
#[derive(Clone, Debug, Default)]
pub struct NnfArena {
    nodes: Vec<Nnf>,
    index: HashMap<Nnf, u32>,
}

impl NnfArena {
    /// Builds `formula` (negated when `negate`) in NNF; `bit_of` maps each atom to its bit.
    /// With `finite == false` weak next is the same as next (infinite runs).
    pub fn build(&mut self, formula: &Formula, negate: bool, finite: bool, bit_of: &dyn Fn(&Atom) -> u32) -> u32 {
        use Formula as F;
        let b = |arena: &mut Self, f: &Formula, neg: bool| arena.build(f, neg, finite, bit_of);
        match (formula, negate) {
            (F::True, false) | (F::False, true) => self.intern(Nnf::True),
            (F::True, true) | (F::False, false) => self.intern(Nnf::False),
            (F::Atom(a), neg) => self.intern(Nnf::Lit(bit_of(a), !neg)),
            (F::Not(a), neg) => b(self, a, !neg),
            (F::And(x, y), false) | (F::Or(x, y), true) => {
                let (l, r) = (b(self, x, negate), b(self, y, negate));
                self.and(l, r)
            }
            (F::Or(x, y), false) | (F::And(x, y), true) => {
                let (l, r) = (b(self, x, negate), b(self, y, negate));
                self.or(l, r)
            }
            (F::Implies(x, y), false) => {
                let (l, r) = (b(self, x, true), b(self, y, false));
                self.or(l, r)
            }
            (F::Implies(x, y), true) => {
                let (l, r) = (b(self, x, false), b(self, y, true));
                self.and(l, r)
            }
            (F::Iff(x, y), neg) => {
                // (x & y) | (!x & !y), negated: (x & !y) | (!x & y)
                let (px, nx) = (b(self, x, false), b(self, x, true));
                let (py, ny) = (b(self, y, false), b(self, y, true));
                let (l, r) =
                    if neg { (self.and(px, ny), self.and(nx, py)) } else { (self.and(px, py), self.and(nx, ny)) };
                self.or(l, r)
            }
            (F::Next(a), neg) => {
                let c = b(self, a, neg);
                self.intern(if neg && finite { Nnf::WeakNext(c) } else { Nnf::Next(c) })
            }
            (F::WeakNext(a), neg) => {
                let c = b(self, a, neg);
                self.intern(if !neg && finite { Nnf::WeakNext(c) } else { Nnf::Next(c) })
            }
            (F::Finally(a), false) | (F::Globally(a), true) => {
                let (t, c) = (self.intern(Nnf::True), b(self, a, negate));
                self.intern(Nnf::Until(t, c))
            }
            (F::Globally(a), false) | (F::Finally(a), true) => {
                let (f, c) = (self.intern(Nnf::False), b(self, a, negate));
                self.intern(Nnf::Release(f, c))
            }
            (F::Until(x, y), false) => {
                let (l, r) = (b(self, x, false), b(self, y, false));
                self.intern(Nnf::Until(l, r))
            }
            (F::Until(x, y), true) => {
                let (l, r) = (b(self, x, true), b(self, y, true));
                self.intern(Nnf::Release(l, r))
            }
            (F::Release(x, y), false) => {
                let (l, r) = (b(self, x, false), b(self, y, false));
                self.intern(Nnf::Release(l, r))
            }
            (F::Release(x, y), true) => {
                let (l, r) = (b(self, x, true), b(self, y, true));
                self.intern(Nnf::Until(l, r))
            }
            (F::WeakUntil(x, y), false) => {
                // x W y  ==  y R (x | y)
                let (px, py) = (b(self, x, false), b(self, y, false));
                let o = self.or(px, py);
                self.intern(Nnf::Release(py, o))
            }
            (F::WeakUntil(x, y), true) => {
                // !(x W y)  ==  !y U (!x & !y)
                let (nx, ny) = (b(self, x, true), b(self, y, true));
                let a = self.and(nx, ny);
                self.intern(Nnf::Until(ny, a))
            }
        }
    }

    /// Interns a node.
    pub fn intern(&mut self, n: Nnf) -> u32 {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = self.nodes.len() as u32;
        self.nodes.push(n);
        self.index.insert(n, id);
        id
    }

    fn and(&mut self, l: u32, r: u32) -> u32 {
        match (self.nodes[l as usize], self.nodes[r as usize]) {
            (Nnf::False, _) | (_, Nnf::False) => self.intern(Nnf::False),
            (Nnf::True, _) => r,
            (_, Nnf::True) => l,
            _ if l == r => l,
            _ => self.intern(Nnf::And(l.min(r), l.max(r))),
        }
    }

    fn or(&mut self, l: u32, r: u32) -> u32 {
        match (self.nodes[l as usize], self.nodes[r as usize]) {
            (Nnf::True, _) | (_, Nnf::True) => self.intern(Nnf::True),
            (Nnf::False, _) => r,
            (_, Nnf::False) => l,
            _ if l == r => l,
            _ => self.intern(Nnf::Or(l.min(r), l.max(r))),
        }
    }

    /// The node with id `id`.
    #[inline]
    pub fn get(&self, id: u32) -> Nnf {
        self.nodes[id as usize]
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena is empty.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The ids reachable from `root` (its closure), in increasing order.
    pub fn closure(&self, root: u32) -> Vec<u32> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack = vec![root];
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x as usize], true) {
                continue;
            }
            match self.get(x) {
                Nnf::True | Nnf::False | Nnf::Lit(..) => {}
                Nnf::Next(a) | Nnf::WeakNext(a) => stack.push(a),
                Nnf::And(a, b) | Nnf::Or(a, b) | Nnf::Until(a, b) | Nnf::Release(a, b) => {
                    stack.push(a);
                    stack.push(b);
                }
            }
        }
        (0..self.nodes.len() as u32).filter(|&i| seen[i as usize]).collect()
    }
}
