//! A learned machine as a petgraph graph: petgraph's algorithms give the machine's facts, and
//! the graph converts back to the same machine.

use enap::automata::graph::{mealy_from_graph, to_graph};
use enap::automata::ops::{access_sequences, equivalent, random_mealy};
use enap::automata::{DetMachine, Mealy};
use enap::learn::{Algorithm, Experiment, LearnerConfig, MachineOracle, PerfectOracle};
use petgraph::algo::{dijkstra, is_isomorphic_matching};
use petgraph::graph::NodeIndex;

#[test]
fn a_learned_machine_is_a_petgraph_graph_and_comes_back() {
    let target = random_mealy(15, 3, 2, 4).unwrap();
    let learner = Algorithm::LSharp.learner::<Mealy>(target.inputs().clone(), &LearnerConfig::default());
    let h = Experiment::builder(learner, PerfectOracle::symbols(&target))
        .run(MachineOracle::symbols(&target))
        .unwrap()
        .hypothesis;
    let g = to_graph(&h);
    assert_eq!((g.node_count(), g.edge_count()), (15, 45), "a complete machine: one edge per (state, input)");
    // petgraph's Dijkstra with unit weights gives the length of each state's shortest access word.
    let depth = dijkstra(&g, NodeIndex::new(h.initial().index()), None, |_| 1usize);
    assert_eq!(depth.len(), 15, "every state is reachable");
    for (s, word) in access_sequences(&h).iter().enumerate() {
        assert_eq!(depth[&NodeIndex::new(s)], word.as_ref().expect("reachable").len(), "state {s}");
    }
    // The learned graph is the target's up to renaming states (edges compared by symbols).
    let same_edge = |a: &enap::automata::graph::Transition, b: &enap::automata::graph::Transition| {
        a.input == b.input && a.output.map(|o| h.outputs().symbol(o)) == b.output.map(|o| target.outputs().symbol(o))
    };
    assert!(is_isomorphic_matching(&g, &to_graph(&target), |_, _| true, same_edge));
    let back = mealy_from_graph(&g, h.inputs().clone(), h.outputs().clone(), NodeIndex::new(0)).unwrap();
    assert!(equivalent(&back, &h).unwrap());
    assert_eq!(back.num_states(), 15);
}
