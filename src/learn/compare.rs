//! Comparing a learned PMM with the truth: structural isomorphism and the total-variation
//! error of its transition probabilities.
//!
//! Use it to score learners on models sampled from a known PMM (`enap bench pmm`, tests of
//! Alergia and extended L*). Structure and probabilities are judged separately:
//! [`isomorphism`] looks for a bijection of states that preserves the initial state and, for
//! every (state, input, output), the *set* of successors — probabilities are ignored there;
//! [`delta_tv`] then measures, under that bijection, how far the learned δ(·|q, σ) is from the
//! true one.
//!
//! Symbols are matched by value, not by index, so the two models may order their alphabets
//! differently (a learner numbers symbols in the order it first sees them).

use std::collections::{BTreeMap, VecDeque};

use crate::automata::{Pmm, StateId, Symbol, SymbolIdx};

/// How many assignments [`isomorphism`] may try before it gives up (answers "not isomorphic").
/// Only reached by models with many states that branch to several successors on the same
/// (input, output); deterministic models need one assignment per state.
pub const ISOMORPHISM_SEARCH_BUDGET: usize = 1_000_000;

/// A state bijection between two PMMs: `map[a] = b`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateMap {
    /// The state of the second model matched to each state of the first.
    pub map: Vec<StateId>,
}

impl StateMap {
    /// The image of state `a` of the first model.
    pub fn apply(&self, a: StateId) -> StateId {
        self.map[a.index()]
    }
}

/// Per (state, input) of one model: (input value, output value) -> successors.
type Signature<'m, I, O> = BTreeMap<(&'m I, Option<&'m O>), Vec<StateId>>;

fn signature<'m, I: Symbol, O: Symbol>(m: &'m Pmm<I, O>, s: StateId) -> Signature<'m, I, O> {
    let mut sig: Signature<'m, I, O> = BTreeMap::new();
    for (i, sym) in m.inputs().iter() {
        for b in m.distribution(s, i) {
            let out = b.output.map(|o| m.outputs().symbol(o));
            let v = sig.entry((sym, out)).or_default();
            if !v.contains(&b.to) {
                v.push(b.to);
            }
        }
    }
    sig
}

struct Search<'m, I: Symbol, O: Symbol> {
    sig_a: Vec<Signature<'m, I, O>>,
    sig_b: Vec<Signature<'m, I, O>>,
    budget: usize,
}

#[derive(Clone)]
struct Partial {
    ab: Vec<Option<StateId>>,
    ba: Vec<Option<StateId>>,
    pending: VecDeque<(StateId, StateId)>,
}

impl Partial {
    /// Records `a -> b`; false when it contradicts the map so far.
    fn bind(&mut self, a: StateId, b: StateId) -> bool {
        match (self.ab[a.index()], self.ba[b.index()]) {
            (Some(x), _) if x != b => false,
            (_, Some(y)) if y != a => false,
            (Some(_), Some(_)) => true,
            _ => {
                self.ab[a.index()] = Some(b);
                self.ba[b.index()] = Some(a);
                self.pending.push_back((a, b));
                true
            }
        }
    }
}

impl<I: Symbol, O: Symbol> Search<'_, I, O> {
    fn run(&mut self, mut p: Partial) -> Option<Partial> {
        let Some((a, b)) = p.pending.pop_front() else { return Some(p) };
        let (sa, sb) = (&self.sig_a[a.index()], &self.sig_b[b.index()]);
        if sa.len() != sb.len() {
            return None;
        }
        let mut groups: Vec<(Vec<StateId>, Vec<StateId>)> = Vec::new();
        for ((key, ta), (key_b, tb)) in sa.iter().zip(sb) {
            if key != key_b || ta.len() != tb.len() {
                return None;
            }
            groups.push((ta.clone(), tb.clone()));
        }
        let used = vec![false; groups.first().map_or(0, |x| x.1.len())];
        self.assign(p, &groups, 0, 0, used)
    }

    /// Assigns successor `k` of group `g` (`used` marks the taken successors of `b`'s side of
    /// the group), then the rest of the groups, then continues the breadth-first search.
    fn assign(
        &mut self,
        p: Partial,
        groups: &[(Vec<StateId>, Vec<StateId>)],
        g: usize,
        k: usize,
        used: Vec<bool>,
    ) -> Option<Partial> {
        if self.budget == 0 {
            return None;
        }
        self.budget -= 1;
        let Some((ta, tb)) = groups.get(g) else { return self.run(p) };
        if k == ta.len() {
            let next_used = vec![false; groups.get(g + 1).map_or(0, |x| x.1.len())];
            return self.assign(p, groups, g + 1, 0, next_used);
        }
        for j in 0..tb.len() {
            if used[j] {
                continue;
            }
            let mut q = p.clone();
            if !q.bind(ta[k], tb[j]) {
                continue;
            }
            let mut u = used.clone();
            u[j] = true;
            if let Some(done) = self.assign(q, groups, g, k + 1, u) {
                return Some(done);
            }
        }
        None
    }
}

/// Looks for an isomorphism from `a` to `b`: a bijection of all states that maps the initial
/// state to the initial state and, for every state, input and output (by value), the set of
/// successors onto the set of successors. Probabilities are not compared (see [`delta_tv`]).
///
/// Found by breadth-first search from the initial states; where one (input, output) has several
/// successors, their assignments are searched with backtracking, up to
/// [`ISOMORPHISM_SEARCH_BUDGET`] steps.
///
/// # Returns
/// `Some(map)` with `map[a] = b` when the models are isomorphic; `None` otherwise (also when
/// some state is unreachable, or the two have different state counts).
///
/// # Complexity
/// O(n · k) for models where each (state, input, output) has one successor.
pub fn isomorphism<I: Symbol, O: Symbol>(a: &Pmm<I, O>, b: &Pmm<I, O>) -> Option<StateMap> {
    let n = a.num_states();
    if n != b.num_states() {
        return None;
    }
    let mut search = Search {
        sig_a: a.state_ids().map(|s| signature(a, s)).collect(),
        sig_b: b.state_ids().map(|s| signature(b, s)).collect(),
        budget: ISOMORPHISM_SEARCH_BUDGET,
    };
    let mut start = Partial { ab: vec![None; n], ba: vec![None; n], pending: VecDeque::new() };
    start.bind(a.initial(), b.initial());
    let done = search.run(start)?;
    let map: Option<Vec<StateId>> = done.ab.into_iter().collect();
    map.map(|map| StateMap { map })
}

/// Total-variation distance of δ, per (state, input) enabled in both models under `map`.
#[derive(Clone, Debug, PartialEq)]
pub struct TvReport {
    /// Mean over the compared (state, input) pairs.
    pub mean: f64,
    /// Maximum over them.
    pub max: f64,
    /// How many (state, input) pairs were compared.
    pub pairs: usize,
}

/// The total-variation error of δ(·|q, σ) = Σ over outputs of the (output, next) distribution:
/// for every state `q` of `a` and input `σ` enabled at both `q` and `map(q)`,
/// `½ Σ_q' |δ_a(q'|q,σ) − δ_b(map(q')|map(q),σ)|`. Returns `None` when no pair is comparable.
pub fn delta_tv<I: Symbol, O: Symbol>(a: &Pmm<I, O>, b: &Pmm<I, O>, map: &StateMap) -> Option<TvReport> {
    let (mut sum, mut max, mut pairs) = (0.0f64, 0.0f64, 0usize);
    for q in a.state_ids() {
        let qb = map.apply(q);
        for (i, sym) in a.inputs().iter() {
            let Some(ib) = b.inputs().index_of(sym) else { continue };
            let (da, db) = (a.next_state_marginal(q, i), b.next_state_marginal(qb, ib));
            if da.is_empty() || db.is_empty() {
                continue;
            }
            let tv = tv_distance(da.into_iter().map(|(s, p)| (map.apply(s), p)), db);
            sum += tv;
            max = max.max(tv);
            pairs += 1;
        }
    }
    (pairs > 0).then(|| TvReport { mean: sum / pairs as f64, max, pairs })
}

/// ½ Σ |p − q| of two finite distributions given as (outcome, probability) lists.
pub fn tv_distance<K: Ord>(p: impl IntoIterator<Item = (K, f64)>, q: impl IntoIterator<Item = (K, f64)>) -> f64 {
    let mut m: BTreeMap<K, f64> = BTreeMap::new();
    for (k, x) in p {
        *m.entry(k).or_default() += x;
    }
    for (k, x) in q {
        *m.entry(k).or_default() -= x;
    }
    0.5 * m.values().map(|d| d.abs()).sum::<f64>()
}

/// For an input-driven PMM (the ENAP form), how often each input was seen in each state,
/// normalised: `P(σ | q) = count(q, σ) / Σ count(q, ·)` from [`crate::automata::EdgeStats::count`]
/// (states or inputs without statistics count 0). The next-input distribution a passive
/// learner estimates beside δ.
pub fn input_frequencies<I: Symbol, O: Symbol>(m: &Pmm<I, O>, q: StateId) -> Vec<(SymbolIdx, f64)> {
    let counts: Vec<(SymbolIdx, u64)> = m
        .inputs()
        .indices()
        .map(|i| (i, m.distribution(q, i).iter().filter_map(|b| b.stats.as_ref()).map(|s| s.count).sum()))
        .filter(|&(_, c)| c > 0)
        .collect();
    let total: u64 = counts.iter().map(|&(_, c)| c).sum();
    counts.into_iter().map(|(i, c)| (i, c as f64 / total as f64)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{Alphabet, PmmBranch, PmmState};

    fn branch(output: Option<u32>, to: u32, prob: f64) -> PmmBranch {
        PmmBranch { output: output.map(SymbolIdx), to: StateId(to), prob, stats: None }
    }

    /// A 3-state PMM over inputs [a, b]; `order` permutes the state numbering.
    fn model(order: [u32; 3], p: f64, inputs: [&str; 2]) -> Pmm<String, String> {
        let ins = Alphabet::new(inputs.map(String::from));
        let a = ins.index_of(&"a".to_string()).unwrap().index();
        let b = ins.index_of(&"b".to_string()).unwrap().index();
        let outs = Alphabet::new(["x".to_string(), "y".to_string()]);
        let s = |k: usize| order[k];
        let mut dist = vec![Vec::new(); 6];
        // logical state 0: a -> {x: 1 (p), y: 2 (1-p)}; b -> x: 0
        dist[s(0) as usize * 2 + a] = vec![branch(Some(0), s(1), p), branch(Some(1), s(2), 1.0 - p)];
        dist[s(0) as usize * 2 + b] = vec![branch(Some(0), s(0), 1.0)];
        // logical 1: a -> x: 1 or 2 (0.5/0.5, same output: needs backtracking); 2: b -> y: 0
        dist[s(1) as usize * 2 + a] = vec![branch(Some(0), s(1), 0.5), branch(Some(0), s(2), 0.5)];
        dist[s(2) as usize * 2 + b] = vec![branch(Some(1), s(0), 1.0)];
        let states = (0..3).map(|k| PmmState { label: format!("q{k}"), props: vec![] }).collect();
        Pmm::from_parts(ins, outs, StateId(s(0)), states, dist).unwrap()
    }

    #[test]
    fn permuted_models_are_isomorphic_and_the_map_is_the_permutation() {
        let a = model([0, 1, 2], 0.7, ["a", "b"]);
        let b = model([2, 0, 1], 0.6, ["b", "a"]);
        let m = isomorphism(&a, &b).expect("isomorphic");
        assert_eq!(m.map, vec![StateId(2), StateId(0), StateId(1)]);
        let tv = delta_tv(&a, &b, &m).unwrap();
        // Only logical state 0 on `a` differs: |0.7-0.6| on both successors, halved.
        assert_eq!(tv.pairs, 4);
        assert!((tv.max - 0.1).abs() < 1e-12, "{tv:?}");
        assert!((tv.mean - 0.025).abs() < 1e-12, "{tv:?}");
    }

    #[test]
    fn a_changed_target_breaks_isomorphism() {
        let a = model([0, 1, 2], 0.7, ["a", "b"]);
        let (ins, outs, init, states, mut dist) = model([0, 1, 2], 0.7, ["a", "b"]).into_parts();
        dist[2 * 2 + 1] = vec![branch(Some(1), 1, 1.0)]; // 2 -b/y-> 1 instead of 0
        let b = Pmm::from_parts(ins, outs, init, states, dist).unwrap();
        assert_eq!(isomorphism(&a, &b), None);
        assert_eq!(isomorphism(&a, &a).unwrap().map, vec![StateId(0), StateId(1), StateId(2)]);
    }

    #[test]
    fn tv_distance_of_disjoint_supports_is_one() {
        assert_eq!(tv_distance([(0, 1.0)], [(1, 1.0)]), 1.0);
        assert!((tv_distance([(0, 0.5), (1, 0.5)], [(0, 0.25), (1, 0.75)]) - 0.25).abs() < 1e-12);
    }
}
