//! Input completion: give every state a transition on every input.

use crate::automata::{DetMachine, Dfa, Mealy, Moore, StateId, Symbol, SymbolIdx};

/// How [`complete_dfa`] and [`complete_moore`] fill in missing transitions.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Completion<O> {
    /// To one new sink state that loops on every input and has this output (for a DFA:
    /// whether the sink accepts).
    Sink(O),
    /// Back to the state itself.
    SelfLoop,
}

/// How [`complete_mealy`] fills in missing transitions.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MealyCompletion<O> {
    /// To one new sink state that loops on every input; every added transition (into the sink
    /// and inside it) outputs this symbol.
    Sink(O),
    /// Back to the state itself, with this output.
    SelfLoop(O),
}

/// A name for the sink that no state has yet: `sink`, else `sink1`, `sink2`, ...
fn sink_name<M: DetMachine>(m: &M) -> String {
    let taken: std::collections::HashSet<&str> = m.states().map(|s| m.state_name(s)).collect();
    std::iter::once("sink".to_string())
        .chain((1..).map(|j| format!("sink{j}")))
        .find(|n| !taken.contains(n.as_str()))
        .expect("an unused name exists")
}

fn names_of<M: DetMachine>(m: &M) -> Vec<String> {
    m.states().map(|s| m.state_name(s).to_string()).collect()
}

/// Completed successor table of a DFA or Moore machine, and whether a sink (index n) is used.
fn complete_table<M: DetMachine>(m: &M, sink: bool) -> Vec<Option<StateId>> {
    let n = m.num_states() as u32;
    let mut t = Vec::with_capacity((m.num_states() + 1) * m.inputs().len());
    for s in m.states() {
        for i in m.inputs().indices() {
            t.push(Some(m.successor(s, i).unwrap_or(if sink { StateId(n) } else { s })));
        }
    }
    if sink {
        t.extend(m.inputs().indices().map(|_| Some(StateId(n))));
    }
    t
}

/// The DFA with every missing transition filled in.
///
/// A complete DFA is returned unchanged (no sink is added). With [`Completion::Sink`] the new
/// sink is the last state, named `sink` (or `sink1`, ... if taken).
/// `complete_dfa(d, Completion::Sink(false))` accepts the same words as `d` under
/// [`Dfa::accepts`].
///
/// # Complexity
/// Time and space O(|Q| · |Σ|).
///
/// # Example
/// ```
/// use enap::automata::{ops::{complete_dfa, Completion}, DetMachine, DfaBuilder};
/// let mut b = DfaBuilder::<char>::new();
/// b.set_accepting("s0", true);
/// b.add_transition("s0", 'a', "s0").unwrap();
/// b.add_transition("s0", 'b', "s1").unwrap();
/// let d = complete_dfa(&b.build("s0").unwrap(), Completion::Sink(false));
/// assert!(d.is_complete());
/// assert_eq!(d.num_states(), 3);
/// assert!(!d.accepts(&['b', 'a']).unwrap());
/// ```
pub fn complete_dfa<I: Symbol>(d: &Dfa<I>, how: Completion<bool>) -> Dfa<I> {
    if d.is_complete() {
        return d.clone();
    }
    let mut accepting: Vec<bool> = d.states().map(|s| d.is_accepting(s)).collect();
    let mut names = names_of(d);
    let sink = match how {
        Completion::Sink(acc) => {
            accepting.push(acc);
            names.push(sink_name(d));
            true
        }
        Completion::SelfLoop => false,
    };
    Dfa::from_parts(d.inputs().clone(), d.initial(), accepting, complete_table(d, sink), names)
        .expect("a completed DFA is valid")
}

/// The Moore machine with every missing transition filled in.
///
/// A complete machine is returned unchanged. With [`Completion::Sink`] the sink's output is
/// added to the output alphabet if new; the sink is the last state, named `sink`.
///
/// # Complexity
/// Time and space O(|Q| · |Σ|).
///
/// # Example
/// ```
/// use enap::automata::{ops::{complete_moore, Completion}, MooreBuilder};
/// let mut b = MooreBuilder::<char, &str>::new();
/// b.set_output("s0", "idle");
/// b.add_transition("s0", 'a', "s0").unwrap();
/// b.add_transition("s0", 'b', "s1").unwrap();
/// b.set_output("s1", "busy");
/// let m = complete_moore(&b.build("s0").unwrap(), Completion::Sink("error"));
/// assert_eq!(m.run(&['b', 'b', 'a']).unwrap(), vec!["idle", "busy", "error", "error"]);
/// ```
pub fn complete_moore<I: Symbol, O: Symbol>(m: &Moore<I, O>, how: Completion<O>) -> Moore<I, O> {
    if m.is_complete() {
        return m.clone();
    }
    let mut outputs = m.outputs().clone();
    let mut state_out: Vec<SymbolIdx> = m.states().map(|s| m.output_of(s)).collect();
    let mut names = names_of(m);
    let sink = match how {
        Completion::Sink(o) => {
            state_out.push(outputs.insert(o));
            names.push(sink_name(m));
            true
        }
        Completion::SelfLoop => false,
    };
    Moore::from_parts(m.inputs().clone(), outputs, m.initial(), state_out, complete_table(m, sink), names)
        .expect("a completed Moore machine is valid")
}

/// The Mealy machine with every missing transition filled in.
///
/// A complete machine is returned unchanged. The given output is added to the output
/// alphabet if new. With [`MealyCompletion::Sink`] the sink is the last state, named `sink`.
///
/// # Complexity
/// Time and space O(|Q| · |Σ|).
///
/// # Example
/// ```
/// use enap::automata::{ops::{complete_mealy, MealyCompletion}, MealyBuilder};
/// let mut b = MealyBuilder::<char, &str>::new();
/// b.add_transition("s0", 'a', "ok", "s0").unwrap();
/// b.add_transition("s1", 'b', "ok", "s0").unwrap();
/// let m = complete_mealy(&b.build("s0").unwrap(), MealyCompletion::SelfLoop("ignored"));
/// assert_eq!(m.run(&['b', 'a']).unwrap(), vec!["ignored", "ok"]);
/// ```
pub fn complete_mealy<I: Symbol, O: Symbol>(m: &Mealy<I, O>, how: MealyCompletion<O>) -> Mealy<I, O> {
    if m.is_complete() {
        return m.clone();
    }
    let mut outputs = m.outputs().clone();
    let mut names = names_of(m);
    let n = m.num_states() as u32;
    let (filler, sink) = match how {
        MealyCompletion::Sink(o) => (outputs.insert(o), true),
        MealyCompletion::SelfLoop(o) => (outputs.insert(o), false),
    };
    let mut t = Vec::with_capacity((m.num_states() + 1) * m.inputs().len());
    for s in m.states() {
        for i in m.inputs().indices() {
            t.push(Some(m.transition(s, i).unwrap_or((if sink { StateId(n) } else { s }, filler))));
        }
    }
    if sink {
        t.extend(m.inputs().indices().map(|_| Some((StateId(n), filler))));
        names.push(sink_name(m));
    }
    Mealy::from_parts(m.inputs().clone(), outputs, m.initial(), t, names).expect("a completed Mealy machine is valid")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::ops::{find_separating_word, is_minimal};
    use crate::automata::{DfaBuilder, MealyBuilder, MooreBuilder};

    #[test]
    fn mealy_sink_keeps_defined_behaviour_and_names_the_sink_freshly() {
        let mut b = MealyBuilder::<char, &str>::new();
        b.add_transition("sink", 'a', "x", "s1").unwrap();
        b.add_transition("s1", 'b', "y", "sink").unwrap();
        let m = b.build("sink").unwrap();
        let c = complete_mealy(&m, MealyCompletion::Sink("err"));
        assert!(c.is_complete());
        assert_eq!(c.num_states(), 3);
        assert_eq!(c.state_name(StateId(2)), "sink1");
        assert_eq!(c.run(&['a', 'b', 'a']).unwrap(), vec!["x", "y", "x"]);
        assert_eq!(c.run(&['b', 'a', 'b']).unwrap(), vec!["err", "err", "err"]);
        // The completion differs from the partial machine exactly where it was undefined.
        let sep = find_separating_word(&m, &c).unwrap().unwrap();
        assert_eq!((sep.word, sep.output_a, sep.output_b), (vec!['b'], vec![None], vec![Some("err")]));
        // Already complete: unchanged, no sink added.
        assert_eq!(complete_mealy(&c, MealyCompletion::Sink("other")), c);
    }

    #[test]
    fn mealy_self_loops_add_the_output_symbol() {
        let mut b = MealyBuilder::<char, &str>::new();
        b.add_transition("s0", 'a', "x", "s1").unwrap();
        b.add_transition("s1", 'a', "x", "s0").unwrap();
        b.add_transition("s1", 'b', "x", "s1").unwrap();
        let c = complete_mealy(&b.build("s0").unwrap(), MealyCompletion::SelfLoop("quiet"));
        assert_eq!(c.num_states(), 2);
        assert_eq!(c.outputs().symbols(), &["x", "quiet"]);
        assert_eq!(c.transition(StateId(0), SymbolIdx(1)), Some((StateId(0), SymbolIdx(1))));
    }

    #[test]
    fn dfa_and_moore_completions() {
        let mut b = DfaBuilder::<char>::new();
        b.set_accepting("s0", true);
        b.add_transition("s0", 'a', "s0").unwrap();
        b.add_transition("s0", 'b', "s1").unwrap();
        let d = b.build("s0").unwrap();
        let loops = complete_dfa(&d, Completion::SelfLoop);
        assert_eq!(loops.num_states(), 2);
        assert_eq!(loops.successor(StateId(1), SymbolIdx(0)), Some(StateId(1)));
        let sink = complete_dfa(&d, Completion::Sink(false));
        for w in [&['a', 'b'][..], &['b', 'a'], &['a', 'a'], &['b', 'b', 'a']] {
            assert_eq!(sink.accepts(w).unwrap(), d.accepts(w).unwrap(), "{w:?}");
        }
        // s1 (rejecting, no transitions) and the rejecting sink are equivalent once completed.
        assert!(!is_minimal(&sink));

        let mut b = MooreBuilder::<char, u8>::new();
        b.set_output("s0", 0);
        b.add_transition("s0", 'a', "s0").unwrap();
        b.add_transition("s0", 'b', "s0").unwrap();
        b.set_output("s1", 1);
        b.add_transition("s1", 'a', "s0").unwrap();
        let m = b.build("s0").unwrap();
        let c = complete_moore(&m, Completion::Sink(9));
        assert_eq!(c.num_states(), 3);
        assert_eq!(c.outputs().symbol(c.output_of(StateId(2))), &9);
        assert_eq!(c.successor(StateId(1), SymbolIdx(1)), Some(StateId(2)));
        assert_eq!(complete_moore(&m, Completion::SelfLoop).successor(StateId(1), SymbolIdx(1)), Some(StateId(1)));
    }
}
