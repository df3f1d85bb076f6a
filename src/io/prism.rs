//! PRISM export, to cross-check enap's probabilistic results with PRISM or Storm.
//!
//! A PMM becomes an MDP: each input is an action (a nondeterministic choice of the
//! adversary), each (state, input) distribution one guarded command. State propositions
//! become labels; transition outputs become labels `out_<name>` over a variable `o` that holds
//! the last output (0 before the first step). When every output is the label of the state it
//! enters (AALpy's MDPs), the outputs are already the state labels and `o` is left out, so the
//! labels of AALpy's `prism_eval_props` files (`"goal"`, `"crash"`) work unchanged.
//! Deterministic machines are exported the same way with probability 1 (a DFA's accepting
//! states get the label `accepting`). Names that are not PRISM identifiers are rewritten
//! (a comment at the top lists every rewrite).
//!
//! Usage: `enap convert model.dot --to prism -o model.prism`, then
//! `storm --prism model.prism --prop 'Pmax=? [F "goal"]'`.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::Write as _;

use super::AnyModel;
use crate::automata::{DetMachine, Pmm};

/// PRISM keywords and built-in labels that cannot be used as names.
const RESERVED: &[&str] = &[
    "A",
    "bool",
    "clock",
    "const",
    "ctmc",
    "C",
    "double",
    "dtmc",
    "E",
    "endinit",
    "endinvariant",
    "endmodule",
    "endobservables",
    "endrewards",
    "endsystem",
    "false",
    "formula",
    "filter",
    "func",
    "F",
    "global",
    "G",
    "init",
    "invariant",
    "I",
    "int",
    "label",
    "max",
    "mdp",
    "min",
    "module",
    "X",
    "nondeterministic",
    "observable",
    "observables",
    "of",
    "Pmax",
    "Pmin",
    "P",
    "pomdp",
    "popta",
    "probabilistic",
    "prob",
    "pta",
    "rate",
    "rewards",
    "Rmax",
    "Rmin",
    "R",
    "S",
    "stochastic",
    "system",
    "true",
    "U",
    "W",
    "deadlock",
    "s",
    "o",
    "path",
    "ceil",
    "floor",
    "pow",
    "mod",
    "log",
];

/// Makes PRISM identifiers out of arbitrary names, keeping them unique.
#[derive(Default)]
struct Names {
    used: HashSet<String>,
    renamed: Vec<(String, String)>,
}

impl Names {
    fn make(&mut self, raw: &str, prefix: &str) -> String {
        let mut id: String = raw.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
        if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) || RESERVED.contains(&id.as_str()) {
            id = format!("{prefix}{id}");
        }
        let base = id.clone();
        let mut n = 2;
        while self.used.contains(&id) {
            id = format!("{base}_{n}");
            n += 1;
        }
        self.used.insert(id.clone());
        if id != raw {
            self.renamed.push((raw.to_string(), id.clone()));
        }
        id
    }
}

/// One (state, input) outcome in the exporter's neutral form.
struct Branch {
    to: usize,
    output: Option<usize>,
    prob: f64,
}

/// What the exporter needs from any model.
struct Mdp {
    kind: &'static str,
    n: usize,
    initial: usize,
    actions: Vec<String>,
    outputs: Vec<String>,
    /// `dist[s][i]`.
    dist: Vec<Vec<Vec<Branch>>>,
    props: Vec<Vec<String>>,
    /// Whether transition outputs need the variable `o` (false when they are state labels).
    track_output: bool,
}

fn from_det<M: DetMachine>(m: &M, kind: &'static str, props: impl Fn(usize) -> Vec<String>, track: bool) -> Mdp
where
    M::Input: ToString,
    M::Output: ToString,
{
    let n = m.num_states();
    let dist = m
        .states()
        .map(|s| {
            m.inputs()
                .indices()
                .map(|i| match m.successor(s, i) {
                    Some(t) => vec![Branch {
                        to: t.index(),
                        output: if track { m.transition_output(s, i).map(|o| o.index()) } else { None },
                        prob: 1.0,
                    }],
                    None => Vec::new(),
                })
                .collect()
        })
        .collect();
    Mdp {
        kind,
        n,
        initial: m.initial().index(),
        actions: m.inputs().symbols().iter().map(ToString::to_string).collect(),
        outputs: m.outputs().symbols().iter().map(ToString::to_string).collect(),
        dist,
        props: (0..n).map(props).collect(),
        track_output: track,
    }
}

fn from_pmm(m: &Pmm) -> Mdp {
    let n = m.num_states();
    let k = m.inputs().len();
    let outputs: Vec<String> = m.outputs().symbols().to_vec();
    let state_labelled = m.state_ids().all(|s| {
        m.inputs()
            .indices()
            .flat_map(|i| m.distribution(s, i))
            .all(|b| b.output.is_some_and(|o| outputs[o.index()] == m.state(b.to).props.join("__")))
    });
    let dist = m
        .state_ids()
        .map(|s| {
            (0..k as u32)
                .map(|i| {
                    m.distribution(s, crate::automata::SymbolIdx(i))
                        .iter()
                        .map(|b| Branch {
                            to: b.to.index(),
                            output: if state_labelled { None } else { b.output.map(|o| o.index()) },
                            prob: b.prob,
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    Mdp {
        kind: "probabilistic Mealy machine",
        n,
        initial: m.initial().index(),
        actions: m.inputs().symbols().to_vec(),
        outputs,
        dist,
        props: m.states().iter().map(|s| s.props.clone()).collect(),
        track_output: !state_labelled,
    }
}

/// The model as a PRISM MDP (see the module documentation for the encoding).
pub fn to_prism(model: &AnyModel) -> String {
    let mdp = match model {
        AnyModel::Pmm(m) => from_pmm(m),
        AnyModel::Dfa(m) => from_det(
            m,
            "DFA",
            |s| if m.is_accepting(crate::automata::StateId(s as u32)) { vec!["accepting".into()] } else { vec![] },
            false,
        ),
        AnyModel::Mealy(m) => from_det(m, "Mealy machine", |_| Vec::new(), true),
        AnyModel::Moore(m) => from_det(
            m,
            "Moore machine",
            |s| vec![format!("out_{}", m.outputs().symbol(m.output_of(crate::automata::StateId(s as u32))))],
            false,
        ),
    };
    render(&mdp)
}

fn render(m: &Mdp) -> String {
    let mut names = Names::default();
    let actions: Vec<String> = m.actions.iter().map(|a| names.make(a, "i_")).collect();
    let mut out_labels: Vec<String> = Vec::new();
    if m.track_output {
        out_labels = m.outputs.iter().map(|o| names.make(&format!("out_{o}"), "l_")).collect();
    }
    // Propositions → states, in order of first appearance by state.
    let mut props: BTreeMap<usize, (String, Vec<usize>)> = BTreeMap::new();
    let mut prop_index: HashMap<&str, usize> = HashMap::new();
    for (s, ps) in m.props.iter().enumerate() {
        for p in ps {
            let next = prop_index.len();
            let idx = *prop_index.entry(p.as_str()).or_insert(next);
            props.entry(idx).or_insert_with(|| (p.clone(), Vec::new())).1.push(s);
        }
    }
    let prop_names: Vec<(String, Vec<usize>)> =
        props.into_values().map(|(p, states)| (names.make(&p, "l_"), states)).collect();

    let mut w = String::new();
    let _ = writeln!(w, "// Exported by enap: a {} as an MDP ({} states, {} actions).", m.kind, m.n, m.actions.len());
    let _ = writeln!(w, "// Inputs are actions; state propositions and outputs are labels.");
    if !names.renamed.is_empty() {
        let _ = writeln!(w, "// Renamed to PRISM identifiers:");
        for (raw, id) in &names.renamed {
            let _ = writeln!(w, "//   {id} = {raw:?}");
        }
    }
    w.push_str("\nmdp\n\nmodule enap_model\n");
    let _ = writeln!(w, "  s : [0..{}] init {};", m.n.saturating_sub(1), m.initial);
    if m.track_output {
        let _ = writeln!(w, "  // o = 0 before the first step, j + 1 after output j");
        let _ = writeln!(w, "  o : [0..{}] init 0;", m.outputs.len());
    }
    w.push('\n');
    for s in 0..m.n {
        let mut enabled = false;
        for (i, d) in m.dist[s].iter().enumerate() {
            if d.is_empty() {
                continue;
            }
            enabled = true;
            let updates: Vec<String> = d
                .iter()
                .map(|b| {
                    let upd = match (m.track_output, b.output) {
                        (true, Some(o)) => format!("(s'={})&(o'={})", b.to, o + 1),
                        (true, None) => format!("(s'={})&(o'=0)", b.to),
                        _ => format!("(s'={})", b.to),
                    };
                    format!("{}:{upd}", b.prob)
                })
                .collect();
            let _ = writeln!(w, "  [{}] s={s} -> {};", actions[i], updates.join(" + "));
        }
        if !enabled {
            let _ = writeln!(w, "  [] s={s} -> true; // no input enabled: absorbing");
        }
    }
    w.push_str("endmodule\n");
    if !prop_names.is_empty() || !out_labels.is_empty() {
        w.push('\n');
    }
    for (label, states) in &prop_names {
        let cond: Vec<String> = states.iter().map(|s| format!("s={s}")).collect();
        let _ = writeln!(w, "label \"{label}\" = {};", cond.join(" | "));
    }
    for (j, label) in out_labels.iter().enumerate() {
        let _ = writeln!(w, "label \"{label}\" = o={};", j + 1);
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_unique_identifiers() {
        let mut n = Names::default();
        assert_eq!(n.make("ACK+RST(V,V,0)", "i_"), "ACK_RST_V_V_0_");
        assert_eq!(n.make("ACK+RST(V,V,1)", "i_"), "ACK_RST_V_V_1_");
        assert_eq!(n.make("ACK-RST(V,V,0)", "i_"), "ACK_RST_V_V_0__2");
        assert_eq!(n.make("init", "l_"), "l_init");
        assert_eq!(n.make("0", "i_"), "i_0");
        assert_eq!(n.make("goal", "l_"), "goal");
    }
}
