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
