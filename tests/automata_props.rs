//! Property tests of `automata::ops`: minimisation preserves behaviour and finds the true
//! minimal size, `find_separating_word` returns the shortest (shortlex-first) separating word,
//! checked against brute force over all words, and W sets / separating families separate.

use enap::automata::ops::{
    access_sequences, characterization_set, equivalent, find_separating_word, is_minimal, minimize, random_dfa,
    random_mealy, random_moore, separating_family, shortest_difference, state_cover, transition_cover, Quotient,
};
use enap::automata::{Alphabet, DetMachine, Dfa, MachineKind, Mealy, Moore, StateId, SymbolIdx};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A machine of any kind as plain tables over spec indices: input `i` is the symbol
/// `letter(i)`, output `o` is `o{o}` (a DFA: accepting when odd).
#[derive(Clone, Debug)]
struct Spec {
    kind: MachineKind,
    n: usize,
    k: usize,
    m: usize,
    succ: Vec<Option<u32>>,
    state_out: Vec<u32>,
    trans_out: Vec<u32>,
}

fn letter(i: usize) -> String {
    ((b'a' + i as u8) as char).to_string()
}

/// Input alphabet; when `reversed`, alphabet index `j` is spec input `k - 1 - j`.
fn inputs(k: usize, reversed: bool) -> Alphabet<String> {
    if reversed {
        Alphabet::new((0..k).rev().map(letter))
    } else {
        Alphabet::new((0..k).map(letter))
    }
}

fn spec_input(k: usize, reversed: bool, j: usize) -> usize {
    if reversed {
        k - 1 - j
    } else {
        j
    }
}

impl Spec {
    fn random(rng: &mut ChaCha8Rng, kind: MachineKind, n: usize, k: usize, m: usize, undefined: f64) -> Spec {
        let succ = (0..n * k).map(|_| (!rng.random_bool(undefined)).then(|| rng.random_range(0..n as u32))).collect();
        Spec {
            kind,
            n,
            k,
            m,
            succ,
            state_out: (0..n).map(|_| rng.random_range(0..m as u32)).collect(),
            trans_out: (0..n * k).map(|_| rng.random_range(0..m as u32)).collect(),
        }
    }

    fn outputs(&self) -> Alphabet<String> {
        Alphabet::new((0..self.m).map(|o| format!("o{o}")))
    }

    fn table<T>(&self, reversed: bool, f: impl Fn(usize) -> Option<T>) -> Vec<Option<T>> {
        (0..self.n)
            .flat_map(|s| (0..self.k).map(move |j| (s, j)))
            .map(|(s, j)| f(s * self.k + spec_input(self.k, reversed, j)))
            .collect()
    }

    fn dfa(&self, reversed: bool) -> Dfa<String> {
        let tr = self.table(reversed, |x| self.succ[x].map(StateId));
        Dfa::from_parts(
            inputs(self.k, reversed),
            StateId(0),
            self.state_out.iter().map(|o| o % 2 == 1).collect(),
            tr,
            vec![],
        )
        .unwrap()
    }

    fn moore(&self, reversed: bool) -> Moore<String, String> {
        let tr = self.table(reversed, |x| self.succ[x].map(StateId));
        let so = self.state_out.iter().map(|&o| SymbolIdx(o)).collect();
        Moore::from_parts(inputs(self.k, reversed), self.outputs(), StateId(0), so, tr, vec![]).unwrap()
    }

    fn mealy(&self, reversed: bool) -> Mealy<String, String> {
        let tr = self.table(reversed, |x| self.succ[x].map(|t| (StateId(t), SymbolIdx(self.trans_out[x]))));
        let names = (0..self.n).map(|s| format!("s{s}")).collect();
        Mealy::from_parts(inputs(self.k, reversed), self.outputs(), StateId(0), tr, names).unwrap()
    }

    /// One small change: flip an output, redirect an edge, or drop one.
    fn mutate(&self, rng: &mut ChaCha8Rng) -> Spec {
        let mut b = self.clone();
        let x = rng.random_range(0..self.n * self.k);
        match rng.random_range(0..3) {
            0 if self.kind == MachineKind::Mealy => b.trans_out[x] = (b.trans_out[x] + 1) % self.m as u32,
            0 => {
                let s = rng.random_range(0..self.n);
                b.state_out[s] = (b.state_out[s] + 1) % self.m as u32;
            }
            1 => b.succ[x] = Some(rng.random_range(0..self.n as u32)),
            _ => b.succ[x] = None,
        }
        b
    }
}

/// What `m` outputs on `word` (symbols), with `None` once undefined: DFA/Moore include the
/// initial output.
fn trace<M: DetMachine>(m: &M, word: &[M::Input]) -> Vec<Option<M::Output>> {
    let sym = |o: Option<SymbolIdx>| o.map(|o| m.outputs().symbol(o).clone());
    let mut out = Vec::new();
    if m.kind() != MachineKind::Mealy {
        out.push(sym(m.state_output(m.initial())));
    }
    let mut s = Some(m.initial());
    for x in word {
        let i = m.inputs().index_of(x).unwrap();
        out.push(s.and_then(|s| sym(m.step_output(s, i))));
        s = s.and_then(|s| m.successor(s, i));
    }
    out
}

/// All words over `symbols` of length `len`, in lexicographic order of `symbols`.
fn words_of_len<S: Clone>(symbols: &[S], len: usize) -> Vec<Vec<S>> {
    let mut ws = vec![Vec::new()];
    for _ in 0..len {
        ws = ws.iter().flat_map(|w| symbols.iter().map(move |x| [w.clone(), vec![x.clone()]].concat())).collect();
    }
    ws
}

/// The shortlex-first word (in `a`'s input order) on which the traces differ, up to `max_len`.
fn brute_force_separation<A, B>(a: &A, b: &B, max_len: usize) -> Option<Vec<A::Input>>
where
    A: DetMachine,
    B: DetMachine<Input = A::Input, Output = A::Output>,
{
    (0..=max_len)
        .find_map(|len| words_of_len(a.inputs().symbols(), len).into_iter().find(|w| trace(a, w) != trace(b, w)))
}

fn random_word(rng: &mut ChaCha8Rng, symbols: &[String]) -> Vec<String> {
    let len = rng.random_range(0..12);
    (0..len).map(|_| symbols[rng.random_range(0..symbols.len())].clone()).collect()
}

/// Minimisation: equivalent (by product search and by random words), minimal, idempotent.
fn check_minimize<M: Quotient<Input = String> + PartialEq + std::fmt::Debug>(m: &M, rng: &mut ChaCha8Rng) {
    let min = minimize(m);
    assert_eq!(find_separating_word(m, &min).unwrap(), None);
    for _ in 0..20 {
        let w = random_word(rng, m.inputs().symbols());
        assert_eq!(trace(m, &w), trace(&min, &w), "word {w:?}");
    }
    assert!(is_minimal(&min));
    assert_eq!(minimize(&min), min);
    assert!(min.num_states() <= m.num_states());
}

/// `find_separating_word` against brute force; `b` may list its inputs in another order.
fn check_separation<A>(a: &A, b: &A, same_order: bool)
where
    A: DetMachine<Input = String>,
{
    let sep = find_separating_word(a, b).unwrap();
    // Any difference shows within |Q_a| + |Q_b| + 1 steps (the union machine plus a sink).
    let bound = a.num_states() + b.num_states() + 1;
    let brute = brute_force_separation(a, b, bound);
    assert_eq!(sep.as_ref().map(|s| s.word.clone()), brute);
    if let Some(s) = &sep {
        assert_eq!(s.output_a, trace(a, &s.word));
        assert_eq!(s.output_b, trace(b, &s.word));
        assert_ne!(s.output_a.last(), s.output_b.last());
    }
    assert_eq!(equivalent(a, b).unwrap(), sep.is_none());
    if same_order {
        let diff = shortest_difference(a, b).map(|w| a.inputs().decode(&w));
        assert_eq!(diff, sep.map(|s| s.word));
    }
}

/// W and the separating family separate every inequivalent pair by the last output.
fn check_w<M: DetMachine>(m: &M) {
    let w = characterization_set(m);
    let h = separating_family(m);
    let last = |s: StateId, x: &[SymbolIdx]| {
        let Some((&l, init)) = x.split_last() else { return m.state_output(s) };
        m.walk(s, init).and_then(|t| m.step_output(t, l))
    };
    for p in m.states() {
        for q in m.states() {
            let (sp, sq) = (p, q);
            let differs = |x: &Vec<SymbolIdx>| last(sp, x) != last(sq, x);
            let inequivalent = enap::automata::ops::distinguishing_word(m, p, q).is_some();
            assert_eq!(w.iter().any(differs), inequivalent, "W on {p} {q}");
            assert_eq!(h[p.index()].iter().filter(|x| h[q.index()].contains(x)).any(differs), inequivalent);
        }
    }
}

/// Access sequences are the shortlex-least words reaching their states (brute force), the
/// state cover lists them, and the transition cover is {ε} ∪ P·Σ.
fn check_cover<M: DetMachine>(m: &M) {
    let acc = access_sequences(m);
    let idx: Vec<SymbolIdx> = m.inputs().indices().collect();
    let mut first: Vec<Option<Vec<SymbolIdx>>> = vec![None; m.num_states()];
    for len in 0..m.num_states() {
        for w in words_of_len(&idx, len) {
            if let Some(t) = m.walk(m.initial(), &w) {
                first[t.index()].get_or_insert(w);
            }
        }
    }
    assert_eq!(acc, first);
    let cover = state_cover(m);
    assert_eq!(cover.len(), acc.iter().flatten().count());
    assert!(cover.iter().all(|w| acc.contains(&Some(w.clone()))));
    let tc = transition_cover(m);
    assert_eq!(tc.len(), 1 + cover.len() * idx.len());
    for p in &cover {
        for &i in &idx {
            assert!(tc.contains(&[p.clone(), vec![i]].concat()));
        }
    }
}

fn kind_of(x: u8) -> MachineKind {
    [MachineKind::Dfa, MachineKind::Mealy, MachineKind::Moore][x as usize % 3]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn minimisation_preserves_behaviour(seed in any::<u64>(), kind in 0u8..3, n in 1usize..12, k in 1usize..4,
                                        m in 1usize..4, partial in prop::bool::ANY) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let spec = Spec::random(&mut rng, kind_of(kind), n, k, m, if partial { 0.2 } else { 0.0 });
        match spec.kind {
            MachineKind::Dfa => check_minimize(&spec.dfa(false), &mut rng),
            MachineKind::Mealy => check_minimize(&spec.mealy(false), &mut rng),
            _ => check_minimize(&spec.moore(false), &mut rng),
        }
    }

    #[test]
    fn minimisation_finds_the_true_size_of_blown_up_machines(seed in any::<u64>(), kind in 0u8..3,
                                                              n in 1usize..40, k in 1usize..4) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // A random minimal machine, as a spec.
        let spec = match kind_of(kind) {
            MachineKind::Dfa => {
                let d = random_dfa(n, k, seed).unwrap();
                spec_of(&d, MachineKind::Dfa)
            }
            MachineKind::Mealy => spec_of(&random_mealy(n, k, 2, seed).unwrap(), MachineKind::Mealy),
            _ => spec_of(&random_moore(n, k, 3, seed).unwrap(), MachineKind::Moore),
        };
        let big = blow_up(&spec, &mut rng);
        match spec.kind {
            MachineKind::Dfa => {
                let (small, large) = (spec.dfa(false), big.dfa(false));
                prop_assert_eq!(minimize(&large).num_states(), n);
                prop_assert_eq!(minimize(&large), minimize(&small));
            }
            MachineKind::Mealy => {
                let (small, large) = (spec.mealy(false), big.mealy(false));
                prop_assert_eq!(minimize(&large).num_states(), n);
                prop_assert_eq!(minimize(&large), minimize(&small));
            }
            _ => {
                let (small, large) = (spec.moore(false), big.moore(false));
                prop_assert_eq!(minimize(&large).num_states(), n);
                prop_assert_eq!(minimize(&large), minimize(&small));
            }
        }
    }

    #[test]
    fn separating_word_on_mutated_copies_is_shortest(seed in any::<u64>(), kind in 0u8..3, n in 1usize..5,
                                                     k in 1usize..3, m in 2usize..4, reversed in prop::bool::ANY,
                                                     partial in prop::bool::ANY) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let a = Spec::random(&mut rng, kind_of(kind), n, k, m, if partial { 0.15 } else { 0.0 });
        let b = a.mutate(&mut rng);
        match a.kind {
            MachineKind::Dfa => check_separation(&a.dfa(false), &b.dfa(reversed), !reversed),
            MachineKind::Mealy => check_separation(&a.mealy(false), &b.mealy(reversed), !reversed),
            _ => check_separation(&a.moore(false), &b.moore(reversed), !reversed),
        }
    }

    #[test]
    fn characterization_sets_separate_and_covers_are_shortest(seed in any::<u64>(), kind in 0u8..3, n in 1usize..10, k in 1usize..4,
                                      partial in prop::bool::ANY) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let spec = Spec::random(&mut rng, kind_of(kind), n, k, 2, if partial { 0.2 } else { 0.0 });
        match spec.kind {
            MachineKind::Dfa => { check_w(&spec.dfa(false)); check_cover(&spec.dfa(false)) }
            MachineKind::Mealy => { check_w(&spec.mealy(false)); check_cover(&spec.mealy(false)) }
            _ => { check_w(&spec.moore(false)); check_cover(&spec.moore(false)) }
        }
    }
}

/// The spec of a complete machine whose inputs are `a, b, ...` in order and outputs `o0..`.
fn spec_of<M: DetMachine<Input = String>>(m: &M, kind: MachineKind) -> Spec {
    let (n, k) = (m.num_states(), m.inputs().len());
    let succ = m.states().flat_map(|s| m.inputs().indices().map(move |i| m.successor(s, i).map(|t| t.0))).collect();
    let trans_out = m
        .states()
        .flat_map(|s| m.inputs().indices().map(move |i| m.transition_output(s, i).map_or(0, |o| o.0)))
        .collect();
    let state_out = m.states().map(|s| m.state_output(s).map_or(0, |o| o.0)).collect();
    Spec { kind, n, k, m: m.outputs().len().max(1), succ, state_out, trans_out }
}

/// 1–3 copies of every state (edges to a random copy of their target) plus a few unreachable
/// junk states; state 0 stays the initial state.
fn blow_up(spec: &Spec, rng: &mut ChaCha8Rng) -> Spec {
    let copies: Vec<usize> = (0..spec.n).map(|_| rng.random_range(1..=3)).collect();
    let mut of: Vec<Vec<u32>> = vec![Vec::new(); spec.n];
    let mut origin = Vec::new();
    for (s, &c) in copies.iter().enumerate() {
        for _ in 0..c {
            of[s].push(origin.len() as u32);
            origin.push(s);
        }
    }
    let junk = rng.random_range(0..3);
    let total = origin.len() + junk;
    let k = spec.k;
    let mut b = Spec { n: total, succ: Vec::new(), state_out: Vec::new(), trans_out: Vec::new(), ..spec.clone() };
    for s in 0..total {
        let src = origin.get(s).copied();
        b.state_out.push(src.map_or_else(|| rng.random_range(0..spec.m as u32), |o| spec.state_out[o]));
        for i in 0..k {
            match src {
                Some(o) => {
                    let t = spec.succ[o * k + i].map(|t| of[t as usize][rng.random_range(0..of[t as usize].len())]);
                    b.succ.push(t);
                    b.trans_out.push(spec.trans_out[o * k + i]);
                }
                None => {
                    b.succ.push(Some(rng.random_range(0..total as u32)));
                    b.trans_out.push(rng.random_range(0..spec.m as u32));
                }
            }
        }
    }
    b
}
