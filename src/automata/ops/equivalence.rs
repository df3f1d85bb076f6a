//! Equivalence of two machines, with a shortest separating word (product BFS).

use std::collections::HashSet;
use std::fmt;

use crate::automata::{DetMachine, MachineKind, StateId, SymbolIdx};

/// Observation code for "undefined" (⊥).
const UNDEF: u32 = u32::MAX;
/// Observation code for an output of machine B that machine A's alphabet lacks.
const FOREIGN: u32 = u32::MAX - 1;

/// A word on which two machines differ, with what each machine outputs on it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Separation<I, O> {
    /// The separating input word (shortest; among the shortest, the first in the input order
    /// of machine A).
    pub word: Vec<I>,
    /// What machine A outputs on `word`: for DFA and Moore machines the initial state's output
    /// followed by one output per input (`word.len() + 1` entries), for Mealy machines one
    /// output per input. `None` where the machine is undefined. The last entry is the first
    /// place where the two differ.
    pub output_a: Vec<Option<O>>,
    /// What machine B outputs on `word`, as `output_a`.
    pub output_b: Vec<Option<O>>,
}

/// Two machines cannot be compared: different kinds, or different input symbols.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum IncomparableError {
    /// The machines are of different kinds.
    Kinds {
        /// Kind of machine A.
        a: MachineKind,
        /// Kind of machine B.
        b: MachineKind,
    },
    /// The input alphabets do not contain the same symbols.
    Inputs {
        /// Symbols (debug form) in A's inputs but not B's.
        only_a: Vec<String>,
        /// Symbols (debug form) in B's inputs but not A's.
        only_b: Vec<String>,
    },
}

impl fmt::Display for IncomparableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IncomparableError::Kinds { a, b } => {
                write!(f, "cannot compare a {a} machine with a {b} machine: both must be of the same kind")
            }
            IncomparableError::Inputs { only_a, only_b } => {
                write!(f, "the input alphabets differ")?;
                if !only_a.is_empty() {
                    write!(f, "; only the first model has {}", only_a.join(", "))?;
                }
                if !only_b.is_empty() {
                    write!(f, "; only the second model has {}", only_b.join(", "))?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for IncomparableError {}

/// Product breadth-first search from the pair (`sa`, `sb`).
///
/// `in_map[i]` is B's index of A's input `i`; `out_map[o]` is A's index of B's output `o`
/// (or `FOREIGN`). Returns a shortest word (A's indices) on which the observations differ;
/// among the shortest, the first in A's input order.
fn product_bfs<A: DetMachine, B: DetMachine>(
    a: &A,
    sa: StateId,
    b: &B,
    sb: StateId,
    in_map: &[SymbolIdx],
    out_map: &[u32],
) -> Option<Vec<SymbolIdx>> {
    let code_a = |o: Option<SymbolIdx>| o.map_or(UNDEF, |o| o.0);
    let code_b = |o: Option<SymbolIdx>| o.map_or(UNDEF, |o| out_map[o.index()]);
    if code_a(a.state_output(sa)) != code_b(b.state_output(sb)) {
        return Some(Vec::new());
    }
    // nodes[j] = (state in A, state in B, parent node, input from parent)
    let mut nodes: Vec<(StateId, StateId, u32, SymbolIdx)> = vec![(sa, sb, u32::MAX, SymbolIdx(0))];
    let mut seen: HashSet<(StateId, StateId)> = HashSet::from([(sa, sb)]);
    let word_to = |nodes: &[(StateId, StateId, u32, SymbolIdx)], mut j: usize, last: SymbolIdx| {
        let mut w = vec![last];
        while nodes[j].2 != u32::MAX {
            w.push(nodes[j].3);
            j = nodes[j].2 as usize;
        }
        w.reverse();
        w
    };
    let mut head = 0;
    while head < nodes.len() {
        let (pa, pb, _, _) = nodes[head];
        for i in a.inputs().indices() {
            let ib = in_map[i.index()];
            if code_a(a.step_output(pa, i)) != code_b(b.step_output(pb, ib)) {
                return Some(word_to(&nodes, head, i));
            }
            // Equal observations: either both undefined (nothing more to see) or both defined.
            if let (Some(ta), Some(tb)) = (a.successor(pa, i), b.successor(pb, ib)) {
                if seen.insert((ta, tb)) {
                    nodes.push((ta, tb, head as u32, i));
                }
            }
        }
        head += 1;
    }
    None
}

/// The outputs `m` shows on `word` (see [`Separation::output_a`]).
fn trace<M: DetMachine>(m: &M, word: &[SymbolIdx]) -> Vec<Option<M::Output>> {
    let sym = |o: Option<SymbolIdx>| o.map(|o| m.outputs().symbol(o).clone());
    let mut out = Vec::with_capacity(word.len() + 1);
    if m.kind() != MachineKind::Mealy {
        out.push(sym(m.state_output(m.initial())));
    }
    let mut s = Some(m.initial());
    for &i in word {
        out.push(s.and_then(|s| sym(m.step_output(s, i))));
        s = s.and_then(|s| m.successor(s, i));
    }
    out
}

fn output_map<A: DetMachine, B: DetMachine<Output = A::Output>>(a: &A, b: &B) -> Vec<u32> {
    b.outputs().symbols().iter().map(|o| a.outputs().index_of(o).map_or(FOREIGN, |x| x.0)).collect()
}

/// A shortest word on which two machines of the same kind differ, or `None` if they are
/// equivalent.
///
/// Inputs are matched by symbol, not by index, so the two input alphabets may list the same
/// symbols in different orders; outputs are compared by symbol too. A missing transition is
/// the output "undefined", which differs from every defined output (see the
/// [module docs](super)).
///
/// # Arguments
/// * `a`, `b`: two machines of the same [`MachineKind`] whose input alphabets hold the same
///   symbols.
///
/// # Returns
/// `Ok(None)` when they are equivalent; `Ok(Some(separation))` with a shortest separating word
/// (among the shortest, the first in `a`'s input order) and both machines' outputs on it;
/// `Err` when the machines cannot be compared.
///
/// # Complexity
/// Time O(|Σ| · |Q_a| · |Q_b|) in the worst case, O(|Σ| · (|Q_a| + |Q_b|)) on equivalent
/// minimal machines; auxiliary space of the same order as the pairs visited.
///
/// # Example
/// ```
/// use enap::automata::{ops::find_separating_word, MealyBuilder};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "y", "s0").unwrap();
/// let m1 = b.build("s0").unwrap();
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("t", "a", "x", "t").unwrap();
/// let m2 = b.build("t").unwrap();
/// let sep = find_separating_word(&m1, &m2).unwrap().unwrap();
/// assert_eq!(sep.word, vec!["a", "a"]);
/// assert_eq!(sep.output_a, vec![Some("x"), Some("y")]);
/// assert_eq!(sep.output_b, vec![Some("x"), Some("x")]);
/// ```
#[allow(clippy::type_complexity)]
pub fn find_separating_word<A, B>(a: &A, b: &B) -> Result<Option<Separation<A::Input, A::Output>>, IncomparableError>
where
    A: DetMachine,
    B: DetMachine<Input = A::Input, Output = A::Output>,
{
    if a.kind() != b.kind() {
        return Err(IncomparableError::Kinds { a: a.kind(), b: b.kind() });
    }
    let only = |x: &[A::Input], y: &crate::automata::Alphabet<A::Input>| {
        let mut v: Vec<&A::Input> = x.iter().filter(|s| !y.contains(s)).collect();
        v.sort();
        v.into_iter().map(|s| format!("{s:?}")).collect::<Vec<_>>()
    };
    let (only_a, only_b) = (only(a.inputs().symbols(), b.inputs()), only(b.inputs().symbols(), a.inputs()));
    if !only_a.is_empty() || !only_b.is_empty() {
        return Err(IncomparableError::Inputs { only_a, only_b });
    }
    let in_map: Vec<SymbolIdx> =
        a.inputs().symbols().iter().map(|s| b.inputs().index_of(s).expect("same symbols")).collect();
    let out_map = output_map(a, b);
    Ok(product_bfs(a, a.initial(), b, b.initial(), &in_map, &out_map).map(|w| {
        let wb: Vec<SymbolIdx> = w.iter().map(|i| in_map[i.index()]).collect();
        Separation { word: a.inputs().decode(&w), output_a: trace(a, &w), output_b: trace(b, &wb) }
    }))
}

/// Whether two machines of the same kind and input symbols are equivalent.
///
/// Shorthand for [`find_separating_word`]`(a, b)?.is_none()`.
///
/// # Example
/// ```
/// use enap::automata::{ops::{equivalent, minimize}, MealyBuilder};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "x", "s0").unwrap();
/// let m = b.build("s0").unwrap();
/// assert!(equivalent(&m, &minimize(&m)).unwrap());
/// ```
pub fn equivalent<A, B>(a: &A, b: &B) -> Result<bool, IncomparableError>
where
    A: DetMachine,
    B: DetMachine<Input = A::Input, Output = A::Output>,
{
    Ok(find_separating_word(a, b)?.is_none())
}

/// A shortest word, over the shared input indices, on which `hypothesis` and `target` differ.
///
/// The variant of [`find_separating_word`] for learners, whose hypothesis is built over the
/// target's own input alphabet: inputs are matched by index, outputs by symbol (the two
/// output alphabets may be ordered differently). Both machines should be of the same kind.
///
/// # Arguments
/// * `hypothesis`, `target`: machines over input alphabets of equal length, index `i`
///   meaning the same symbol in both.
///
/// # Returns
/// `None` when they are equivalent, else a shortest separating word (among the shortest, the
/// first in index order).
///
/// # Panics
/// If the input alphabets have different lengths.
///
/// # Complexity
/// As [`find_separating_word`].
///
/// # Example
/// ```
/// use enap::automata::{ops::shortest_difference, MealyBuilder, SymbolIdx};
/// let mut b = MealyBuilder::<&str, &str>::new();
/// b.add_transition("s0", "a", "x", "s0").unwrap();
/// b.add_transition("s0", "b", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "y", "s1").unwrap();
/// b.add_transition("s1", "b", "x", "s1").unwrap();
/// let target = b.build("s0").unwrap();
/// let mut h = MealyBuilder::<&str, &str>::new();
/// h.add_transition("h", "a", "x", "h").unwrap();
/// h.add_transition("h", "b", "x", "h").unwrap();
/// let hyp = h.build("h").unwrap();
/// assert_eq!(shortest_difference(&hyp, &target), Some(vec![SymbolIdx(1), SymbolIdx(0)]));
/// ```
pub fn shortest_difference<H, T>(hypothesis: &H, target: &T) -> Option<Vec<SymbolIdx>>
where
    H: DetMachine,
    T: DetMachine<Output = H::Output>,
{
    assert_eq!(hypothesis.inputs().len(), target.inputs().len(), "shortest_difference: input alphabets differ in size");
    let in_map: Vec<SymbolIdx> = hypothesis.inputs().indices().collect();
    let out_map = output_map(hypothesis, target);
    product_bfs(hypothesis, hypothesis.initial(), target, target.initial(), &in_map, &out_map)
}

/// A shortest word that separates states `p` and `q` of one machine, or `None` if they are
/// equivalent.
///
/// The word's last observation is the first that differs, so `p` and `q` also differ on
/// the *last* output of the word (for DFA and Moore machines the empty word separates states
/// with different outputs).
///
/// # Complexity
/// Time O(|Σ| · |Q|²) in the worst case; usually far less, since the search stops at the
/// first difference.
///
/// # Example
/// ```
/// use enap::automata::{ops::distinguishing_word, MooreBuilder, StateId, SymbolIdx};
/// let mut b = MooreBuilder::<char, u8>::new();
/// b.set_output("p", 0);
/// b.set_output("q", 0);
/// b.set_output("r", 1);
/// b.add_transition("p", 'a', "r").unwrap();
/// b.add_transition("q", 'a', "q").unwrap();
/// b.add_transition("r", 'a', "r").unwrap();
/// let m = b.build("p").unwrap();
/// assert_eq!(distinguishing_word(&m, StateId(0), StateId(1)), Some(vec![SymbolIdx(0)]));
/// assert_eq!(distinguishing_word(&m, StateId(0), StateId(2)), Some(vec![]));
/// ```
pub fn distinguishing_word<M: DetMachine>(m: &M, p: StateId, q: StateId) -> Option<Vec<SymbolIdx>> {
    let in_map: Vec<SymbolIdx> = m.inputs().indices().collect();
    let out_map: Vec<u32> = (0..m.outputs().len() as u32).collect();
    product_bfs(m, p, m, q, &in_map, &out_map)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{Alphabet, Dfa, Mealy, MealyBuilder, Moore};

    #[test]
    fn inputs_matched_by_symbol_not_index() {
        let mut b = MealyBuilder::<&str, &str>::new();
        b.add_transition("s0", "a", "x", "s0").unwrap();
        b.add_transition("s0", "b", "y", "s0").unwrap();
        let m1 = b.build("s0").unwrap();
        let mut b = MealyBuilder::<&str, &str>::with_alphabets(Alphabet::new(["b", "a"]), Alphabet::new(["y", "x"]));
        b.add_transition("t", "a", "x", "t").unwrap();
        b.add_transition("t", "b", "y", "t").unwrap();
        let m2 = b.build("t").unwrap();
        assert_eq!(find_separating_word(&m1, &m2), Ok(None));
        // Index-based comparison sees the swap.
        assert_eq!(shortest_difference(&m1, &m2), Some(vec![SymbolIdx(0)]));
    }

    #[test]
    fn undefined_differs_from_defined() {
        let ins = Alphabet::new(['a', 'b']);
        let outs = Alphabet::new(['x']);
        let full = Mealy::from_parts(
            ins.clone(),
            outs.clone(),
            StateId(0),
            vec![Some((StateId(0), SymbolIdx(0))), Some((StateId(0), SymbolIdx(0)))],
            vec![],
        )
        .unwrap();
        let part =
            Mealy::from_parts(ins, outs, StateId(0), vec![Some((StateId(0), SymbolIdx(0))), None], vec![]).unwrap();
        let sep = find_separating_word(&full, &part).unwrap().unwrap();
        assert_eq!(sep.word, vec!['b']);
        assert_eq!(sep.output_a, vec![Some('x')]);
        assert_eq!(sep.output_b, vec![None]);
        assert_eq!(find_separating_word(&part, &part.clone()), Ok(None));
    }

    #[test]
    fn dfa_difference_at_empty_word_and_kind_mismatch() {
        let ins = Alphabet::new(['a']);
        let acc = Dfa::from_parts(ins.clone(), StateId(0), vec![true], vec![Some(StateId(0))], vec![]).unwrap();
        let rej = Dfa::from_parts(ins.clone(), StateId(0), vec![false], vec![Some(StateId(0))], vec![]).unwrap();
        let sep = find_separating_word(&acc, &rej).unwrap().unwrap();
        assert!(sep.word.is_empty());
        assert_eq!((sep.output_a, sep.output_b), (vec![Some(true)], vec![Some(false)]));
        let moore = Moore::from_parts(
            ins,
            Alphabet::new([true, false]),
            StateId(0),
            vec![SymbolIdx(0)],
            vec![Some(StateId(0))],
            vec![],
        )
        .unwrap();
        assert_eq!(
            find_separating_word(&acc, &moore),
            Err(IncomparableError::Kinds { a: MachineKind::Dfa, b: MachineKind::Moore })
        );
    }

    #[test]
    fn alphabet_mismatch_names_the_symbols() {
        let a = Dfa::from_parts(Alphabet::new(['a', 'b']), StateId(0), vec![true], vec![None, None], vec![]).unwrap();
        let b = Dfa::from_parts(Alphabet::new(['a', 'c']), StateId(0), vec![true], vec![None, None], vec![]).unwrap();
        let e = find_separating_word(&a, &b).unwrap_err();
        assert_eq!(e, IncomparableError::Inputs { only_a: vec!["'b'".into()], only_b: vec!["'c'".into()] });
        assert_eq!(
            e.to_string(),
            "the input alphabets differ; only the first model has 'b'; only the second model has 'c'"
        );
    }

    #[test]
    fn foreign_output_symbols_differ() {
        let mut b = MealyBuilder::<&str, &str>::new();
        b.add_transition("s", "a", "x", "s").unwrap();
        let m1 = b.build("s").unwrap();
        let mut b = MealyBuilder::<&str, &str>::new();
        b.add_transition("s", "a", "z", "s").unwrap();
        let m2 = b.build("s").unwrap();
        let sep = find_separating_word(&m1, &m2).unwrap().unwrap();
        assert_eq!((sep.word, sep.output_b), (vec!["a"], vec![Some("z")]));
    }
}
