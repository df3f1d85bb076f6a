//! LTL to generalised Büchi automata by the tableau construction of Gerth, Peled, Vardi and
//! Wolper ("Simple on-the-fly automatic verification of linear temporal logic", 1995).
//!
//! Each automaton state carries the literals that must hold at the position it reads, so a
//! state reads the letter of the step taken from it. There is one acceptance set per until
//! subformula `a U b`: the states that do not promise `a U b` or already fulfil `b`.
//! Emptiness of the product works on the generalised condition directly (SCC based), so no
//! degeneralisation is needed.

use std::collections::{BTreeSet, HashMap};

use crate::check::nnf::{Nnf, NnfArena};

/// A generalised Büchi automaton with literal-labelled states.
#[derive(Clone, Debug)]
pub struct Buchi {
    /// Per state: atoms that must be true (bit set).
    pub pos: Vec<u64>,
    /// Per state: atoms that must be false (bit set).
    pub neg: Vec<u64>,
    /// Per state: successors.
    pub succ: Vec<Vec<u32>>,
    /// Initial states.
    pub initial: Vec<u32>,
    /// Per state: the acceptance sets it belongs to (bit *j* = set *j*).
    pub accepting: Vec<u64>,
    /// Number of acceptance sets (0: every infinite run accepts).
    pub num_sets: u32,
}

impl Buchi {
    /// Number of states.
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    /// Whether the automaton has no states (its language is empty).
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
    /// Whether state `b` may read `letter`.
    #[inline]
    pub fn reads(&self, b: u32, letter: u64) -> bool {
        let b = b as usize;
        letter & self.pos[b] == self.pos[b] && letter & self.neg[b] == 0
    }
    /// The bit set with every acceptance set.
    pub fn all_sets(&self) -> u64 {
        if self.num_sets == 64 {
            u64::MAX
        } else {
            (1u64 << self.num_sets) - 1
        }
    }
}

/// Why a formula has no automaton here.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TranslateError {
    /// More until subformulas (the count) than the `u64` acceptance masks hold (64).
    TooManyUntils(usize),
    /// The tableau grew past [`TABLEAU_LIMIT`] nodes (states or partial expansions).
    TooLarge,
}

/// The most tableau nodes (finished states plus partial expansions) a translation may build: the
/// construction is exponential in the formula in the worst case, and a formula past this is
/// refused with an error instead of running for minutes.
pub const TABLEAU_LIMIT: usize = 100_000;

/// A partial expansion: formulas still to expand, those already taken, those promised next.
#[derive(Clone, PartialEq, Eq, Hash)]
struct Pending {
    new: BTreeSet<u32>,
    old: BTreeSet<u32>,
    next: BTreeSet<u32>,
}

/// What of a finished tableau node the automaton sees: the literals it reads, the acceptance
/// sets it is in, and what it promises next (its successors depend on that alone). Nodes that
/// agree on these are the same state.
#[derive(Clone, PartialEq, Eq, Hash)]
struct StateKey {
    pos: u64,
    neg: u64,
    accepting: u64,
    next: BTreeSet<u32>,
}

/// The GPVW expansion, memoised: a state's successors are the covers of its `next` set, which
/// depend on that set alone, so each distinct set is expanded once (the original algorithm
/// expands it again for every predecessor); identical partial expansions are merged, and
/// finished nodes that agree on [`StateKey`] are one state.
struct Tableau<'a> {
    arena: &'a NnfArena,
    /// The until subformulas, one acceptance set each.
    untils: &'a [u32],
    /// Covers already computed: set of formulas -> the states that fulfil it.
    covers: HashMap<BTreeSet<u32>, Vec<u32>>,
    /// States -> index.
    index: HashMap<StateKey, u32>,
    states: Vec<StateKey>,
    /// Nodes built so far, against [`TABLEAU_LIMIT`].
    work_done: usize,
}

impl Tableau<'_> {
    /// The states whose literals and obligations fulfil every formula of `set`.
    fn covers(&mut self, set: &BTreeSet<u32>) -> Result<Vec<u32>, TranslateError> {
        if let Some(c) = self.covers.get(set) {
            return Ok(c.clone());
        }
        let mut seen: std::collections::HashSet<Pending> = std::collections::HashSet::new();
        let mut work = vec![Pending { new: set.clone(), old: BTreeSet::new(), next: BTreeSet::new() }];
        let mut found: Vec<u32> = Vec::new();
        while let Some(p) = work.pop() {
            if !seen.insert(p.clone()) {
                continue;
            }
            self.work_done += 1;
            if self.work_done > TABLEAU_LIMIT {
                return Err(TranslateError::TooLarge);
            }
            if let Some((old, next)) = self.expand(p, &mut work) {
                let key = self.key(&old, next);
                let id = match self.index.get(&key) {
                    Some(&i) => i,
                    None => {
                        let i = self.states.len() as u32;
                        self.index.insert(key.clone(), i);
                        self.states.push(key);
                        i
                    }
                };
                found.push(id);
            }
        }
        found.sort_unstable();
        found.dedup();
        self.covers.insert(set.clone(), found.clone());
        Ok(found)
    }

    fn key(&self, old: &BTreeSet<u32>, next: BTreeSet<u32>) -> StateKey {
        let mut k = StateKey { pos: 0, neg: 0, accepting: 0, next };
        for &o in old {
            if let Nnf::Lit(a, p) = self.arena.get(o) {
                if p {
                    k.pos |= 1 << a;
                } else {
                    k.neg |= 1 << a;
                }
            }
        }
        for (j, &u) in self.untils.iter().enumerate() {
            let Nnf::Until(_, rhs) = self.arena.get(u) else { unreachable!("only untils are listed") };
            if !old.contains(&u) || old.contains(&rhs) {
                k.accepting |= 1 << j;
            }
        }
        k
    }

    /// Expands `node` until it is a state (returned) or contradictory (`None`); each split pushes
    /// its second branch on `work`.
    fn expand(&self, mut node: Pending, work: &mut Vec<Pending>) -> Option<(BTreeSet<u32>, BTreeSet<u32>)> {
        loop {
            let Some(&eta) = node.new.iter().next() else {
                return Some((node.old, node.next));
            };
            node.new.remove(&eta);
            if node.old.contains(&eta) {
                continue;
            }
            match self.arena.get(eta) {
                Nnf::False => return None,
                Nnf::True => {
                    node.old.insert(eta);
                }
                Nnf::Lit(a, pos) => {
                    let contradiction = node.old.iter().any(|&o| self.arena.get(o) == Nnf::Lit(a, !pos));
                    if contradiction {
                        return None;
                    }
                    node.old.insert(eta);
                }
                Nnf::And(l, r) => {
                    node.old.insert(eta);
                    for c in [l, r] {
                        if !node.old.contains(&c) {
                            node.new.insert(c);
                        }
                    }
                }
                Nnf::Next(c) | Nnf::WeakNext(c) => {
                    node.old.insert(eta);
                    node.next.insert(c);
                }
                Nnf::Or(l, r) | Nnf::Until(l, r) | Nnf::Release(l, r) => {
                    let (new1, next1, new2): (Vec<u32>, Option<u32>, Vec<u32>) = match self.arena.get(eta) {
                        Nnf::Or(..) => (vec![l], None, vec![r]),
                        Nnf::Until(..) => (vec![l], Some(eta), vec![r]),
                        _ => (vec![r], Some(eta), vec![l, r]),
                    };
                    node.old.insert(eta);
                    let mut second = node.clone();
                    for c in new2 {
                        if !second.old.contains(&c) {
                            second.new.insert(c);
                        }
                    }
                    for c in new1 {
                        if !node.old.contains(&c) {
                            node.new.insert(c);
                        }
                    }
                    if let Some(n) = next1 {
                        node.next.insert(n);
                    }
                    work.push(second);
                }
            }
        }
    }
}

/// Translates the NNF formula `root` of `arena` into a generalised Büchi automaton.
///
/// # Errors
/// [`TranslateError`] for more than 64 until subformulas, or a tableau past [`TABLEAU_LIMIT`].
pub fn translate(arena: &NnfArena, root: u32) -> Result<Buchi, TranslateError> {
    let untils: Vec<u32> =
        arena.closure(root).into_iter().filter(|&x| matches!(arena.get(x), Nnf::Until(..))).collect();
    if untils.len() > 64 {
        return Err(TranslateError::TooManyUntils(untils.len()));
    }
    let mut t = Tableau {
        arena,
        untils: &untils,
        covers: HashMap::new(),
        index: HashMap::new(),
        states: Vec::new(),
        work_done: 0,
    };
    let initial = t.covers(&BTreeSet::from([root]))?;
    let mut succ: Vec<Vec<u32>> = Vec::new();
    let mut i = 0;
    while i < t.states.len() {
        let next = t.states[i].next.clone();
        succ.push(t.covers(&next)?);
        i += 1;
    }
    let mut b = Buchi {
        pos: t.states.iter().map(|k| k.pos).collect(),
        neg: t.states.iter().map(|k| k.neg).collect(),
        succ,
        initial,
        accepting: t.states.iter().map(|k| k.accepting).collect(),
        num_sets: untils.len() as u32,
    };
    for s in &mut b.succ {
        s.sort_unstable();
        s.dedup();
    }
    Ok(b)
}
