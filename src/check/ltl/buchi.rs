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

/// Too many until subformulas for the `u64` acceptance masks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TooManyUntils(pub usize);

const INIT: u32 = u32::MAX;

struct Tableau<'a> {
    arena: &'a NnfArena,
    /// Finished nodes: (old, next) -> index; with incoming sets.
    index: HashMap<(BTreeSet<u32>, BTreeSet<u32>), usize>,
    nodes: Vec<(BTreeSet<u32>, BTreeSet<u32>, BTreeSet<u32>)>,
}

struct Pending {
    incoming: BTreeSet<u32>,
    new: BTreeSet<u32>,
    old: BTreeSet<u32>,
    next: BTreeSet<u32>,
}

impl Tableau<'_> {
    fn expand(&mut self, mut node: Pending, work: &mut Vec<Pending>) {
        loop {
            let Some(&eta) = node.new.iter().next() else {
                let key = (node.old, node.next);
                if let Some(&i) = self.index.get(&key) {
                    self.nodes[i].2.extend(node.incoming);
                    return;
                }
                let id = self.nodes.len();
                self.index.insert(key.clone(), id);
                let next = key.1.clone();
                self.nodes.push((key.0, key.1, node.incoming));
                let succ = Pending {
                    incoming: BTreeSet::from([id as u32]),
                    new: next,
                    old: BTreeSet::new(),
                    next: BTreeSet::new(),
                };
                work.push(succ);
                return;
            };
            node.new.remove(&eta);
            if node.old.contains(&eta) {
                continue;
            }
            match self.arena.get(eta) {
                Nnf::False => return,
                Nnf::True => {
                    node.old.insert(eta);
                }
                Nnf::Lit(a, pos) => {
                    let contradiction = node.old.iter().any(|&o| self.arena.get(o) == Nnf::Lit(a, !pos));
                    if contradiction {
                        return;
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
                    let mut second = Pending {
                        incoming: node.incoming.clone(),
                        new: node.new.clone(),
                        old: node.old.clone(),
                        next: node.next.clone(),
                    };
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
pub fn translate(arena: &NnfArena, root: u32) -> Result<Buchi, TooManyUntils> {
    let untils: Vec<u32> =
        arena.closure(root).into_iter().filter(|&x| matches!(arena.get(x), Nnf::Until(..))).collect();
    if untils.len() > 64 {
        return Err(TooManyUntils(untils.len()));
    }
    let mut t = Tableau { arena, index: HashMap::new(), nodes: Vec::new() };
    let mut work = vec![Pending {
        incoming: BTreeSet::from([INIT]),
        new: BTreeSet::from([root]),
        old: BTreeSet::new(),
        next: BTreeSet::new(),
    }];
    while let Some(p) = work.pop() {
        t.expand(p, &mut work);
    }
    let n = t.nodes.len();
    let mut b = Buchi {
        pos: vec![0; n],
        neg: vec![0; n],
        succ: vec![Vec::new(); n],
        initial: Vec::new(),
        accepting: vec![0; n],
        num_sets: untils.len() as u32,
    };
    for (i, (old, _next, incoming)) in t.nodes.iter().enumerate() {
        for &o in old {
            if let Nnf::Lit(a, p) = arena.get(o) {
                if p {
                    b.pos[i] |= 1 << a;
                } else {
                    b.neg[i] |= 1 << a;
                }
            }
        }
        for &from in incoming {
            if from == INIT {
                b.initial.push(i as u32);
            } else {
                b.succ[from as usize].push(i as u32);
            }
        }
        for (j, &u) in untils.iter().enumerate() {
            let Nnf::Until(_, rhs) = arena.get(u) else { unreachable!("filtered above") };
            if !old.contains(&u) || old.contains(&rhs) {
                b.accepting[i] |= 1 << j;
            }
        }
    }
    for s in &mut b.succ {
        s.sort_unstable();
        s.dedup();
    }
    Ok(b)
}
