//! The DOT writer: AALpy's syntax, one line per node and per edge, in index order.
//!
//! A model that AALpy's conventions describe exactly (plain symbols, every symbol used,
//! alphabets in natural order, the type visible from the labels) is written in that syntax
//! alone. Any other model also gets graph attributes that declare its type and alphabets
//! (`enap_kind`, `enap_inputs`, `enap_outputs`, as JSON arrays), which enap's reader honours
//! and other DOT readers ignore, so that every model reads back equal.

use std::collections::HashSet;
use std::fmt::{Display, Write as _};

use super::read::{
    split_props, Declared, META_EPISODES, META_INPUT, META_INPUTS, META_KIND, META_OUTPUTS, META_PROPS, RECORD_SPECIAL,
    START_PREFIX,
};
use super::text::{dot_id, natural_cmp, quote};
use super::{DotModelType, DotOptions};
use crate::automata::{
    Alphabet, DetMachine, Dfa, MachineKind, Mealy, Moore, Pmm, PmmBranch, StateId, Symbol, SymbolIdx,
};

const HIGHLIGHT: &str = ", color=red, penwidth=2";

/// Whether AALpy-style labels carry `s` unchanged: not empty, not padded, and free of the
/// characters the conventions give a meaning (`/` output, `:` probability, `|{}<>` records,
/// `,` proposition lists, quotes, backslashes, line breaks).
fn plain_symbol(s: &str) -> bool {
    !s.is_empty()
        && s.trim() == s
        && !s.contains(['/', ':', '|', '{', '}', '<', '>', ',', '"', '\\', '\n', '\r', '[', ']'])
}

/// Whether `a` is exactly the natural-order set of the `used` symbols (what the reader
/// rebuilds without declarations), every symbol plain.
fn rebuilt_exactly<S: Symbol + Display>(a: &Alphabet<S>, used: &[bool]) -> bool {
    let names: Vec<String> = a.symbols().iter().map(ToString::to_string).collect();
    used.iter().all(|&u| u)
        && names.iter().all(|s| plain_symbol(s))
        && names.windows(2).all(|w| natural_cmp(&w[0], &w[1]) == std::cmp::Ordering::Less)
}

/// Whether the names can serve as DOT node ids: unique, not empty, not a start marker.
fn names_usable<'a>(names: impl ExactSizeIterator<Item = &'a str> + Clone) -> bool {
    let n = names.len();
    let distinct: HashSet<&str> = names.clone().collect();
    distinct.len() == n && names.clone().all(|s| !s.is_empty() && !s.starts_with(START_PREFIX))
}

/// DOT ids for the states: the names when usable, else `s0, s1, ...`.
fn node_ids<'a>(names: impl ExactSizeIterator<Item = &'a str> + Clone) -> Vec<String> {
    if names_usable(names.clone()) {
        names.map(dot_id).collect()
    } else {
        (0..names.len()).map(|i| format!("s{i}")).collect()
    }
}

fn json_list<S: Display>(items: &[S]) -> String {
    let v: Vec<String> = items.iter().map(ToString::to_string).collect();
    quote(&serde_json::to_string(&v).expect("a list of strings serialises"))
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
    /// The declarations of a model AALpy's syntax cannot say exactly.
    fn declare<I: Display, O: Display>(&mut self, kind: DotModelType, inputs: &[I], outputs: Option<&[O]>) {
        let _ = writeln!(self.buf, "{META_KIND}={};", quote(kind.name()));
        let _ = writeln!(self.buf, "{META_INPUTS}={};", json_list(inputs));
        if let Some(o) = outputs {
            let _ = writeln!(self.buf, "{META_OUTPUTS}={};", json_list(o));
        }
    }
    fn node(&mut self, id: &str, attrs: &str) {
        let _ = writeln!(self.buf, "{id} [{attrs}];");
    }
    fn edge(&mut self, from: &str, to: &str, label: &str, extra: &str, key: (StateId, SymbolIdx)) {
        let hl = if self.highlight.contains(&key) { HIGHLIGHT } else { "" };
        let _ = writeln!(self.buf, "{from} -> {to} [label={label}{extra}{hl}];");
    }
    fn finish(mut self, initial: &str) -> String {
        self.buf.push_str("__start0 [label=\"\", shape=none];\n");
        let _ = writeln!(self.buf, "__start0 -> {initial} [label=\"\"];");
        self.buf.push_str("}\n");
        self.buf
    }
}

/// Escapes the characters that structure a record label (see [`RECORD_SPECIAL`]).
fn record_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if RECORD_SPECIAL.contains(&c) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// The declared alphabets as the reader sees them (to find labels that split two ways).
fn declared<I: Display, O: Display>(inputs: &[I], outputs: &[O]) -> Declared {
    Declared {
        inputs: Alphabet::new(inputs.iter().map(ToString::to_string)),
        outputs: Alphabet::new(outputs.iter().map(ToString::to_string)),
    }
}

/// ` , enap_input="..."` when `input/output` (the head of the label) splits more than one way.
fn input_attr(d: Option<&Declared>, input: &str, output: &str) -> String {
    match d {
        Some(d) if d.split_io(&format!("{input}/{output}"), None).is_err() => {
            format!(", {META_INPUT}={}", quote(input))
        }
        _ => String::new(),
    }
}

/// DFA, Mealy and Moore machines: one writer, the differences in the node and edge labels.
fn det_to_dot<M>(m: &M, opts: &DotOptions) -> String
where
    M: DetMachine,
    M::Input: Display,
    M::Output: Display,
{
    let kind = m.kind();
    let names = || m.states().map(|s| m.state_name(s));
    let usable = names_usable(names().collect::<Vec<_>>().into_iter());
    let ids = node_ids(names().collect::<Vec<_>>().into_iter());
    let (k, n) = (m.inputs().len(), m.num_states());
    let mut used_in = vec![false; k];
    let mut used_out = vec![false; m.outputs().len()];
    let mut edges = 0usize;
    for s in m.states() {
        if let Some(o) = m.state_output(s) {
            used_out[o.index()] = true;
        }
        for i in m.inputs().indices() {
            if m.successor(s, i).is_some() {
                used_in[i.index()] = true;
                edges += 1;
                if let Some(o) = m.transition_output(s, i) {
                    used_out[o.index()] = true;
                }
            }
        }
    }
    let dot_kind = match kind {
        MachineKind::Dfa => DotModelType::Dfa,
        MachineKind::Mealy => DotModelType::Mealy,
        _ => DotModelType::Moore,
    };
    let plain = usable
        && rebuilt_exactly(m.inputs(), &used_in)
        && (kind == MachineKind::Dfa || rebuilt_exactly(m.outputs(), &used_out))
        && (kind != MachineKind::Mealy || edges > 0)
        && (kind == MachineKind::Moore || names().all(|s| !s.contains('|')));
    let mut out = Out::new(opts);
    let decl = (!plain).then(|| declared(m.inputs().symbols(), m.outputs().symbols()));
    if !plain {
        let outputs = (kind != MachineKind::Dfa).then(|| m.outputs().symbols());
        out.declare(dot_kind, m.inputs().symbols(), outputs);
    }
    for s in m.states() {
        let attrs = match kind {
            MachineKind::Dfa => {
                let shape = if m.state_output(s).is_some_and(|o| o.index() == 1) { "doublecircle" } else { "circle" };
                format!("label={}, shape={shape}", quote(m.state_name(s)))
            }
            MachineKind::Mealy => format!("label={}", quote(m.state_name(s))),
            _ => {
                let o = m.state_output(s).expect("a Moore state has an output");
                let label =
                    format!("{}|{}", record_escape(m.state_name(s)), record_escape(&m.outputs().symbol(o).to_string()));
                format!("label={}, shape=record, style=rounded", quote(&label))
            }
        };
        out.node(&ids[s.index()], &attrs);
    }
    let _ = n;
    for s in m.states() {
        for (i, sym) in m.inputs().iter() {
            let Some(t) = m.successor(s, i) else { continue };
            let inp = sym.to_string();
            let (label, extra) = match (kind, m.transition_output(s, i)) {
                (MachineKind::Mealy, Some(o)) => {
                    let outp = m.outputs().symbol(o).to_string();
                    (quote(&format!("{inp}/{outp}")), input_attr(decl.as_ref(), &inp, &outp))
                }
                _ => (quote(&inp), String::new()),
            };
            out.edge(&ids[s.index()], &ids[t.index()], &label, &extra, (s, i));
        }
    }
    out.finish(&ids[m.initial().index()])
}

/// A DFA in AALpy's syntax: accepting states are `doublecircle`.
pub fn dfa_to_dot<I: Symbol + Display>(m: &Dfa<I>, opts: &DotOptions) -> String {
    det_to_dot(m, opts)
}

/// A Mealy machine in AALpy's syntax: edge labels `input/output`.
pub fn mealy_to_dot<I: Symbol + Display, O: Symbol + Display>(m: &Mealy<I, O>, opts: &DotOptions) -> String {
    det_to_dot(m, opts)
}

/// A Moore machine in AALpy's syntax: `label="name|output"` records.
pub fn moore_to_dot<I: Symbol + Display, O: Symbol + Display>(m: &Moore<I, O>, opts: &DotOptions) -> String {
    det_to_dot(m, opts)
}

/// How a PMM's edges are labelled.
#[derive(Clone, Copy, PartialEq, Eq)]
enum PmmStyle {
    /// AALpy's MDP: state label = output on entering it (its props joined by `__`),
    /// edge `input:probability`.
    Mdp,
    /// AALpy's stochastic Mealy machine: edge `input/output:probability`; an edge without
    /// an output `input:probability` with `enap_input="input"` (declared, so exact).
    Smm,
    /// A learned PMM (edges with statistics): `input / mean action / probability / NIS`.
    Learned,
}

fn branches<I: Symbol, O: Symbol>(m: &Pmm<I, O>) -> impl Iterator<Item = (SymbolIdx, &PmmBranch)> + '_ {
    m.state_ids()
        .flat_map(move |s| m.inputs().indices().flat_map(move |i| m.distribution(s, i).iter().map(move |b| (i, b))))
}

fn pmm_style<I: Symbol, O: Symbol + Display>(m: &Pmm<I, O>, ids_are_names: bool) -> PmmStyle {
    if branches(m).any(|(_, b)| b.stats.is_some()) {
        return PmmStyle::Learned;
    }
    // An MDP state is named by its id, so the names must serve as ids; its label is its props
    // joined by `__`, so they must split back.
    let outputs: HashSet<String> = m.outputs().symbols().iter().map(ToString::to_string).collect();
    let mdp = ids_are_names
        && m.states().iter().all(|s| {
            let label = s.props.join("__");
            split_props(&label, "__") == s.props && outputs.contains(&label)
        })
        && branches(m).all(|(_, b)| {
            b.output.is_some_and(|o| m.outputs().symbol(o).to_string() == m.state(b.to).props.join("__"))
        });
    if mdp {
        PmmStyle::Mdp
    } else {
        PmmStyle::Smm
    }
}

/// How the reader gets a stochastic Mealy state's propositions back from its `xlabel`.
fn xlabel_props(x: &str) -> Vec<String> {
    split_props(x.trim().trim_start_matches('{').trim_end_matches('}'), ",")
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
/// learned-edge label `input / mean action / probability / NIS` when edges carry statistics
/// or outputs are continuous. The first two read back equal (declaring type and alphabets
/// when needed); a learned PMM's DOT is a picture with rounded numbers, which the reader
/// refuses (its JSON file holds the model).
pub fn pmm_to_dot<I: Symbol + Display, O: Symbol + Display>(m: &Pmm<I, O>, opts: &DotOptions) -> String {
    let labels = || m.states().iter().map(|s| s.label.as_str());
    let usable = names_usable(labels().collect::<Vec<_>>().into_iter());
    let ids = node_ids(labels().collect::<Vec<_>>().into_iter());
    let style = pmm_style(m, usable);
    let mut out = Out::new(opts);
    let mut decl = None;
    if style != PmmStyle::Learned {
        let mut used_in = vec![false; m.inputs().len()];
        let mut used_out = vec![false; m.outputs().len()];
        let mut edges = 0usize;
        for (i, b) in branches(m) {
            used_in[i.index()] = true;
            edges += 1;
            if let Some(o) = b.output {
                used_out[o.index()] = true;
            }
        }
        let outputs_plain = match style {
            // The reader takes every state's label as an output.
            PmmStyle::Mdp => {
                let mut joined: Vec<String> = m.states().iter().map(|s| s.props.join("__")).collect();
                joined.sort_by(|a, b| natural_cmp(a, b));
                joined.dedup();
                let mine: Vec<String> = m.outputs().symbols().iter().map(ToString::to_string).collect();
                joined == mine
            }
            _ => {
                rebuilt_exactly(m.outputs(), &used_out)
                    && m.states()
                        .iter()
                        .all(|s| s.props.is_empty() || xlabel_props(&format!("{{{}}}", s.props.join(","))) == s.props)
            }
        };
        // AALpy's syntax has no edge without an output.
        let all_outputs = branches(m).all(|(_, b)| b.output.is_some());
        let plain = usable
            && edges > 0
            && all_outputs
            && m.episode_ids().is_empty()
            && rebuilt_exactly(m.inputs(), &used_in)
            && outputs_plain;
        if !plain {
            let kind = if style == PmmStyle::Mdp { DotModelType::Mdp } else { DotModelType::Smm };
            out.declare(kind, m.inputs().symbols(), Some(m.outputs().symbols()));
            if !m.episode_ids().is_empty() {
                let _ = writeln!(out.buf, "{META_EPISODES}={};", json_list(m.episode_ids()));
            }
            decl = Some(declared(m.inputs().symbols(), m.outputs().symbols()));
        }
    }
    for s in m.state_ids() {
        let st = m.state(s);
        let attrs = match style {
            PmmStyle::Mdp => format!("label={}", quote(&st.props.join("__"))),
            _ if st.props.is_empty() => format!("label={}", quote(&st.label)),
            _ => {
                let x = format!("{{{}}}", st.props.join(","));
                let mut a = format!("label={}, xlabel={}", quote(&st.label), quote(&x));
                if decl.is_some() && xlabel_props(&x) != st.props {
                    let _ = write!(a, ", {META_PROPS}={}", json_list(&st.props));
                }
                a
            }
        };
        out.node(&ids[s.index()], &attrs);
    }
    for s in m.state_ids() {
        for (i, sym) in m.inputs().iter() {
            for b in m.distribution(s, i) {
                let (label, extra) = match style {
                    PmmStyle::Mdp => (format!("{sym}:{}", b.prob), String::new()),
                    PmmStyle::Smm => {
                        let inp = sym.to_string();
                        match b.output {
                            Some(o) => {
                                let o = m.outputs().symbol(o).to_string();
                                let extra = input_attr(decl.as_ref(), &inp, &o);
                                (format!("{inp}/{o}:{}", b.prob), extra)
                            }
                            // The head is the input itself, which no `input/output` equals.
                            None => (format!("{inp}:{}", b.prob), format!(", {META_INPUT}={}", quote(&inp))),
                        }
                    }
                    PmmStyle::Learned => (learned_label(m, sym, b), String::new()),
                };
                out.edge(&ids[s.index()], &ids[b.to.index()], &quote(&label), &extra, (s, i));
            }
        }
    }
    out.finish(&ids[m.initial().index()])
}
