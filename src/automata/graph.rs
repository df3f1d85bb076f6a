//! Machines as [`petgraph`] graphs, for the graph algorithms a Rust user already knows
//! (shortest paths, strongly connected components, dominators, isomorphism, Graphviz via
//! `petgraph::dot`).
//!
//! Node `i` of the graph is state `i` of the machine (its weight is the [`StateId`]), so
//! results map back without a lookup table. Edges carry the symbol indices, which name
//! symbols in the machine's own alphabets.
//!
//! - [`to_graph`]: any deterministic machine ([`Dfa`](super::Dfa), [`Mealy`], [`Moore`](super::Moore)), one
//!   edge per defined transition, with its input and transition output.
//! - [`pmm_to_graph`]: a [`Pmm`], one edge per branch, with input, output and probability.
//! - [`mealy_from_graph`]: back from a graph whose edges carry (input, output): the inverse of
//!   [`to_graph`] on a Mealy machine.
//!
//! # Example
//! ```
//! use enap::automata::graph::to_graph;
//! use enap::automata::ops::random_mealy;
//! use petgraph::algo::dijkstra;
//! let m = random_mealy(20, 3, 2, 1).unwrap();
//! let g = to_graph(&m);
//! assert_eq!((g.node_count(), g.edge_count()), (20, 60));
//! // Every state is reachable: distances from the initial state reach all 20 nodes.
//! let dist = dijkstra(&g, petgraph::graph::NodeIndex::new(0), None, |_| 1);
//! assert_eq!(dist.len(), 20);
//! ```

use petgraph::graph::{DiGraph, NodeIndex};

use super::error::{ModelError, ModelErrorKind};
use super::{Alphabet, DetMachine, Mealy, Pmm, StateId, Symbol, SymbolIdx};

/// The label of a deterministic machine's edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Transition {
    /// The input read.
    pub input: SymbolIdx,
    /// The transition's output (Mealy), `None` for DFA and Moore machines (their outputs sit on
    /// states).
    pub output: Option<SymbolIdx>,
}

/// The label of a PMM's edge: one branch of a distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Branch {
    /// The input read.
    pub input: SymbolIdx,
    /// The output emitted (`None` when outputs are continuous actions).
    pub output: Option<SymbolIdx>,
    /// The branch's probability.
    pub prob: f64,
}

/// The machine's transition graph: node `i` is state `i`, one edge per defined transition in
/// (state, input) order.
pub fn to_graph<M: DetMachine>(m: &M) -> DiGraph<StateId, Transition> {
    let k = m.inputs().len();
    let mut g = DiGraph::with_capacity(m.num_states(), m.num_states() * k);
    for s in 0..m.num_states() {
        g.add_node(StateId(s as u32));
    }
    let transition_outputs = m.state_output(m.initial()).is_none();
    for s in (0..m.num_states() as u32).map(StateId) {
        for i in (0..k as u32).map(SymbolIdx) {
            if let Some(t) = m.successor(s, i) {
                let output = if transition_outputs { m.step_output(s, i) } else { None };
                g.add_edge(NodeIndex::new(s.index()), NodeIndex::new(t.index()), Transition { input: i, output });
            }
        }
    }
    g
}

/// The PMM's support graph: node `i` is state `i`, one edge per branch with positive
/// probability, in (state, input, branch) order.
pub fn pmm_to_graph<I: Symbol, O: Symbol>(p: &Pmm<I, O>) -> DiGraph<StateId, Branch> {
    let mut g = DiGraph::with_capacity(p.num_states(), p.num_states());
    for q in p.state_ids() {
        g.add_node(q);
    }
    for q in p.state_ids() {
        for i in p.inputs().indices() {
            for b in p.distribution(q, i) {
                let e = Branch { input: i, output: b.output, prob: b.prob };
                g.add_edge(NodeIndex::new(q.index()), NodeIndex::new(b.to.index()), e);
            }
        }
    }
    g
}

/// A Mealy machine from a graph whose edges carry (input, output) indices into `inputs` and
/// `outputs`; node `initial` is the initial state, states are named `s0, s1, …`. An edge
/// without an output, or two edges on one (state, input), is an error.
pub fn mealy_from_graph<N, I: Symbol, O: Symbol>(
    g: &DiGraph<N, Transition>,
    inputs: Alphabet<I>,
    outputs: Alphabet<O>,
    initial: NodeIndex,
) -> Result<Mealy<I, O>, ModelError> {
    let (n, k) = (g.node_count(), inputs.len());
    let mut table = vec![None; n * k];
    for e in g.raw_edges() {
        let (from, to, t) = (e.source().index(), e.target().index(), e.weight);
        let input = format!("{}", t.input.0);
        if t.input.index() >= k {
            return Err(ModelError::new(ModelErrorKind::UnknownSymbol { alphabet: "input", index: t.input.0 }));
        }
        let Some(output) = t.output else {
            return Err(ModelError::new(ModelErrorKind::NonDeterministic { state: format!("s{from}"), input }));
        };
        let slot = &mut table[from * k + t.input.index()];
        if slot.is_some() {
            return Err(ModelError::new(ModelErrorKind::NonDeterministic { state: format!("s{from}"), input }));
        }
        *slot = Some((StateId(to as u32), output));
    }
    let names = (0..n).map(|s| format!("s{s}")).collect();
    Mealy::from_parts(inputs, outputs, StateId(initial.index() as u32), table, names)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::ops::{random_pmm, RandomPmmConfig};

    #[test]
    fn a_pmm_graph_has_one_edge_per_branch() {
        let p =
            random_pmm(&RandomPmmConfig { states: 6, inputs: 2, branching: 2, seed: 3, ..Default::default() }).unwrap();
        let g = pmm_to_graph(&p);
        let branches: usize =
            p.state_ids().map(|q| p.inputs().indices().map(|i| p.distribution(q, i).len()).sum::<usize>()).sum();
        assert_eq!((g.node_count(), g.edge_count()), (6, branches));
        for q in p.state_ids() {
            for i in p.inputs().indices() {
                let total: f64 =
                    g.edges(NodeIndex::new(q.index())).filter(|e| e.weight().input == i).map(|e| e.weight().prob).sum();
                let expected = if p.distribution(q, i).is_empty() { 0.0 } else { 1.0 };
                assert!((total - expected).abs() < 1e-9, "state {q:?} input {i:?}: {total}");
            }
        }
    }

    #[test]
    fn two_edges_on_one_state_and_input_are_rejected() {
        let mut g: DiGraph<(), Transition> = DiGraph::new();
        let (a, b) = (g.add_node(()), g.add_node(()));
        let t = Transition { input: SymbolIdx(0), output: Some(SymbolIdx(0)) };
        g.add_edge(a, b, t);
        g.add_edge(a, a, t);
        assert!(mealy_from_graph(&g, Alphabet::new(["x"]), Alphabet::new(["o"]), a).is_err());
    }
}
