//! The DOT writer: AALpy's syntax, one line per node and per edge, in index order.

use std::collections::HashSet;
use std::fmt::{Display, Write as _};

use super::read::START_PREFIX;
use super::text::{dot_id, quote};
use super::DotOptions;
use crate::automata::{DetMachine, Dfa, Mealy, Moore, Pmm, PmmBranch, StateId, Symbol, SymbolIdx};

const HIGHLIGHT: &str = ", color=red, penwidth=2";

/// DOT ids for the states: the names when they are unique and cannot be mistaken for the
/// start marker, else `s0, s1, ...`.
fn node_ids<'a>(names: impl ExactSizeIterator<Item = &'a str> + Clone) -> Vec<String> {
    let n = names.len();
    let distinct: HashSet<&str> = names.clone().collect();
    let usable = distinct.len() == n && names.clone().all(|s| !s.is_empty() && !s.starts_with(START_PREFIX));
    if usable {
        names.map(dot_id).collect()
    } else {
        (0..n).map(|i| format!("s{i}")).collect()
    }
}

struct Out {
    buf: String,
    highlight: HashSet<(StateId, SymbolIdx)>,
}

impl Out {
    fn new(opts: &DotOptions) -> Self {
        let mut buf = String::new();
        buf.push_str("digraph g {\n");
        Self { buf, highlight: opts.highlight.iter().copied().collect() }
    }
    fn node(&mut self, id: &str, attrs: &str) {
        let _ = writeln!(self.buf, "{id} [{attrs}];");
    }
    fn edge(&mut self, from: &str, to: &str, label: &str, key: (StateId, SymbolIdx)) {
        let hl = if self.highlight.contains(&key) { HIGHLIGHT } else { "" };
        let _ = writeln!(self.buf, "{from} -> {to} [label={label}{hl}];");
    }
    fn finish(mut self, initial: &str) -> String {
        self.buf.push_str("__start0 [label=\"\", shape=none];\n");
        let _ = writeln!(self.buf, "__start0 -> {initial} [label=\"\"];");
        self.buf.push_str("}\n");
        self.buf
    }
}

/// Escapes the characters that structure a record label (`|{}<>`).
fn record_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if matches!(c, '|' | '{' | '}' | '<' | '>') {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A DFA in AALpy's syntax: accepting states are `doublecircle`.
pub fn dfa_to_dot<I: Symbol + Display>(m: &Dfa<I>, opts: &DotOptions) -> String {
    let ids = node_ids(m.names().iter().map(String::as_str));
    let mut out = Out::new(opts);
    for s in m.states() {
        let shape = if m.is_accepting(s) { "doublecircle" } else { "circle" };
        out.node(&ids[s.index()], &format!("label={}, shape={shape}", quote(m.state_name(s))));
    }
    for s in m.states() {
        for (i, sym) in m.inputs().iter() {
            if let Some(t) = m.successor(s, i) {
                out.edge(&ids[s.index()], &ids[t.index()], &quote(&sym.to_string()), (s, i));
            }
        }
    }
    out.finish(&ids[m.initial().index()])
}

/// A Mealy machine in AALpy's syntax: edge labels `input/output`. An input that itself
/// contains `/` is written as an HTML label `<input<br/>output>`, which enap reads back.
pub fn mealy_to_dot<I: Symbol + Display, O: Symbol + Display>(m: &Mealy<I, O>, opts: &DotOptions) -> String {
    let ids = node_ids(m.names().iter().map(String::as_str));
    let mut out = Out::new(opts);
    for s in m.states() {
        out.node(&ids[s.index()], &format!("label={}", quote(m.state_name(s))));
    }
    for s in m.states() {
        for (i, sym) in m.inputs().iter() {
            if let Some((t, o)) = m.transition(s, i) {
                let (inp, outp) = (sym.to_string(), m.outputs().symbol(o).to_string());
                let label = if inp.contains('/') || inp.contains('\n') || outp.contains('\n') {
                    format!("<{}<br/>{}>", html_escape(&inp), html_escape(&outp))
                } else {
                    quote(&format!("{inp}/{outp}"))
                };
                out.edge(&ids[s.index()], &ids[t.index()], &label, (s, i));
            }
        }
    }
    out.finish(&ids[m.initial().index()])
}

/// A Moore machine in AALpy's syntax: `label="name|output"` records.
pub fn moore_to_dot<I: Symbol + Display, O: Symbol + Display>(m: &Moore<I, O>, opts: &DotOptions) -> String {
    let ids = node_ids(m.names().iter().map(String::as_str));
    let mut out = Out::new(opts);
    for s in m.states() {
        let label = format!(
            "{}|{}",
            record_escape(m.state_name(s)),
            record_escape(&m.outputs().symbol(m.output_of(s)).to_string())
        );
        out.node(&ids[s.index()], &format!("label={}, shape=record, style=rounded", quote(&label)));
    }
    for s in m.states() {
        for (i, sym) in m.inputs().iter() {
            if let Some(t) = m.successor(s, i) {
                out.edge(&ids[s.index()], &ids[t.index()], &quote(&sym.to_string()), (s, i));
            }
        }
    }
    out.finish(&ids[m.initial().index()])
}

/// How a PMM's edges are labelled.
#[derive(Clone, Copy, PartialEq, Eq)]
enum PmmStyle {
    /// AALpy's MDP: state label = output on entering it (its props joined by `__`),
    /// edge `input:probability`.
    Mdp,
    /// AALpy's stochastic Mealy machine: edge `input/output:probability`.
    Smm,
    /// A learned PMM: `input / mean action / probability / NIS`.
    Learned,
}

fn pmm_style<I: Symbol, O: Symbol + Display>(m: &Pmm<I, O>) -> PmmStyle {
    let branches = || m.state_ids().flat_map(move |s| m.inputs().indices().flat_map(move |i| m.distribution(s, i)));
    if branches().any(|b| b.stats.is_some() || b.output.is_none()) {
        return PmmStyle::Learned;
    }
    let mdp = branches()
        .all(|b| b.output.is_some_and(|o| m.outputs().symbol(o).to_string() == m.state(b.to).props.join("__")));
    if mdp {
        PmmStyle::Mdp
    } else {
        PmmStyle::Smm
    }
}

/// Numbers in learned labels: at most 3 decimals, trailing zeros dropped.
fn short(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
}

fn learned_label<I: Symbol + Display, O: Symbol + Display>(m: &Pmm<I, O>, input: &I, b: &PmmBranch) -> String {
    let mut parts = vec![input.to_string()];
    if let Some(o) = b.output {
        parts.push(m.outputs().symbol(o).to_string());
    }
    match &b.stats {
        Some(st) => {
            let mean: Vec<String> = st.action_mean.iter().map(|&x| short(x)).collect();
            parts.push(format!("[{}]", mean.join(", ")));
            parts.push(short(b.prob));
            let nis: Vec<String> = st.nis.iter().map(|&x| m.inputs().symbol(x).to_string()).collect();
            parts.push(format!("{{{}}}", nis.join(", ")));
        }
        None => parts.push(short(b.prob)),
    }
    parts.join(" / ")
}

/// A PMM in DOT: as an AALpy MDP when every output is the label of the state it enters, as
/// an AALpy stochastic Mealy machine (`input/output:probability`) otherwise, and with the
/// learned-edge label `input / mean action / probability / NIS` when edges carry statistics.
pub fn pmm_to_dot<I: Symbol + Display, O: Symbol + Display>(m: &Pmm<I, O>, opts: &DotOptions) -> String {
    let style = pmm_style(m);
    let ids = node_ids(m.states().iter().map(|s| s.label.as_str()));
    let mut out = Out::new(opts);
    for s in m.state_ids() {
        let st = m.state(s);
        let attrs = match style {
            PmmStyle::Mdp => format!("label={}", quote(&st.props.join("__"))),
            _ if st.props.is_empty() => format!("label={}", quote(&st.label)),
            _ => format!("label={}, xlabel={}", quote(&st.label), quote(&format!("{{{}}}", st.props.join(",")))),
        };
        out.node(&ids[s.index()], &attrs);
    }
    for s in m.state_ids() {
        for (i, sym) in m.inputs().iter() {
            for b in m.distribution(s, i) {
                let label = match style {
                    PmmStyle::Mdp => format!("{sym}:{}", b.prob),
                    PmmStyle::Smm => {
                        let o = b.output.map(|o| m.outputs().symbol(o).to_string()).unwrap_or_default();
                        format!("{sym}/{o}:{}", b.prob)
                    }
                    PmmStyle::Learned => learned_label(m, sym, b),
                };
                out.edge(&ids[s.index()], &ids[b.to.index()], &quote(&label), (s, i));
            }
        }
    }
    out.finish(&ids[m.initial().index()])
}
