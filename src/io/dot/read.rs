//! The DOT reader: graphviz-rust parses, this file interprets AALpy's conventions.

use std::collections::HashMap;
use std::path::Path;

use graphviz_rust::dot_structures::{Attribute, EdgeTy, Graph, GraphAttributes, Id, Stmt, Vertex};

use super::text::{self, HtmlLabel, HTML_MARK};
use super::{DotModelType, DotReadOptions};
use crate::automata::{Alphabet, Dfa, Mealy, Moore, Pmm, PmmBranch, PmmState, StateId, SymbolIdx, PROB_SUM_TOLERANCE};
use crate::io::{AnyModel, IoError, Location};

/// Node ids starting with this mark the initial state (`__start0 -> s0`).
pub(crate) const START_PREFIX: &str = "__start";

type Attrs = HashMap<String, String>;

#[derive(Debug)]
struct RawEdge {
    from: String,
    to: String,
    attrs: Attrs,
}

#[derive(Default, Debug)]
struct Scan {
    /// State names in order of first appearance (start markers excluded).
    states: Vec<String>,
    state_index: HashMap<String, usize>,
    /// Attributes of every node, start markers included.
    node_attrs: HashMap<String, Attrs>,
    edges: Vec<RawEdge>,
    /// `(start marker, target)` pairs.
    starts: Vec<(String, String)>,
}

struct Ctx<'a> {
    path: &'a Path,
    src: &'a str,
    html: Vec<HtmlLabel>,
}

impl Ctx<'_> {
    fn err_at(&self, line: Option<usize>, msg: impl Into<String>) -> IoError {
        match line {
            Some(line) => IoError::new(self.path, Location::Line { line, column: 0 }, msg),
            None => IoError::new(self.path, Location::File, msg),
        }
    }
    fn edge_err(&self, e: &RawEdge, msg: impl Into<String>) -> IoError {
        let frag = e.attrs.get("label").map(|l| l.lines().next().unwrap_or("").to_string()).unwrap_or_default();
        self.err_at(text::edge_line(self.src, &e.from, &e.to, &frag), msg)
    }
    fn node_err(&self, id: &str, msg: impl Into<String>) -> IoError {
        self.err_at(text::node_line(self.src, id), msg)
    }

    fn id_text(&self, id: &Id) -> String {
        match id {
            Id::Plain(s) | Id::Anonymous(s) => s.clone(),
            Id::Escaped(s) => {
                let t = text::unquote(s);
                if let Some(n) = t.strip_prefix(HTML_MARK).and_then(|n| n.parse::<usize>().ok()) {
                    if let Some(h) = self.html.get(n) {
                        return h.text.clone();
                    }
                }
                t
            }
            Id::Html(s) => {
                let inner = s.strip_prefix('<').and_then(|s| s.strip_suffix('>')).unwrap_or(s);
                text::decode_html(inner)
            }
        }
    }

    fn attrs(&self, list: &[Attribute], base: &Attrs) -> Attrs {
        let mut m = base.clone();
        for Attribute(k, v) in list {
            m.insert(self.id_text(k), self.id_text(v));
        }
        m
    }
}

impl Scan {
    fn touch_state(&mut self, id: &str) {
        if !self.state_index.contains_key(id) {
            self.state_index.insert(id.to_string(), self.states.len());
            self.states.push(id.to_string());
        }
    }
    fn touch_node(&mut self, id: &str, defaults: &Attrs) {
        self.node_attrs.entry(id.to_string()).or_insert_with(|| defaults.clone());
        if !id.starts_with(START_PREFIX) {
            self.touch_state(id);
        }
    }

    fn walk(
        &mut self,
        ctx: &Ctx,
        stmts: &[Stmt],
        node_defaults: &mut Attrs,
        edge_defaults: &mut Attrs,
    ) -> Result<(), IoError> {
        for stmt in stmts {
            match stmt {
                Stmt::Node(n) => {
                    let id = ctx.id_text(&n.id.0);
                    let existing = self.node_attrs.get(&id).cloned().unwrap_or_else(|| node_defaults.clone());
                    let attrs = ctx.attrs(&n.attributes, &existing);
                    self.touch_node(&id, node_defaults);
                    self.node_attrs.insert(id, attrs);
                }
                Stmt::Edge(e) => {
                    let vertices: Vec<&Vertex> = match &e.ty {
                        EdgeTy::Pair(a, b) => vec![a, b],
                        EdgeTy::Chain(v) => v.iter().collect(),
                    };
                    let mut ids = Vec::with_capacity(vertices.len());
                    for v in vertices {
                        match v {
                            Vertex::N(nid) => ids.push(ctx.id_text(&nid.0)),
                            Vertex::S(_) => return Err(ctx.err_at(
                                None,
                                "an edge has a subgraph as an end point; enap reads edges between single states only",
                            )),
                        }
                    }
                    let attrs = ctx.attrs(&e.attributes, edge_defaults);
                    for w in ids.windows(2) {
                        let (from, to) = (&w[0], &w[1]);
                        if to.starts_with(START_PREFIX) {
                            return Err(ctx.err_at(
                                text::edge_line(ctx.src, from, to, ""),
                                format!(
                                    "an edge {from} -> {to} leads into the start marker `{to}`: names starting with \
                                     `{START_PREFIX}` mark the initial state (`{to} -> STATE`) and take no edges"
                                ),
                            ));
                        }
                        if from.starts_with(START_PREFIX) {
                            self.node_attrs.entry(from.clone()).or_default();
                            self.starts.push((from.clone(), to.clone()));
                            continue;
                        }
                        self.touch_node(from, node_defaults);
                        self.touch_node(to, node_defaults);
                        self.edges.push(RawEdge { from: from.clone(), to: to.clone(), attrs: attrs.clone() });
                    }
                }
                Stmt::Subgraph(s) => {
                    let (mut nd, mut ed) = (node_defaults.clone(), edge_defaults.clone());
                    self.walk(ctx, &s.stmts, &mut nd, &mut ed)?;
                }
                Stmt::GAttribute(GraphAttributes::Node(a)) => *node_defaults = ctx.attrs(a, node_defaults),
                Stmt::GAttribute(GraphAttributes::Edge(a)) => *edge_defaults = ctx.attrs(a, edge_defaults),
                Stmt::GAttribute(GraphAttributes::Graph(_)) | Stmt::Attribute(_) => {}
            }
        }
        Ok(())
    }
}

/// The deepest nesting of `{ ... }` (subgraphs) the reader accepts; the parser recurses per
/// level, so deeper files are refused before parsing instead of overflowing the stack.
pub const MAX_DOT_NESTING: usize = 100;

/// The line of the first `{` nested deeper than [`MAX_DOT_NESTING`] in `src`, outside quoted
/// strings and comments.
fn too_deep(src: &str) -> Option<usize> {
    let (mut depth, mut line) = (0usize, 1usize);
    let mut chars = src.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\n' => line += 1,
            '"' => {
                while let Some(c) = chars.next() {
                    match c {
                        // An escape consumes the next character (an escaped newline too).
                        '\\' if chars.next() == Some('\n') => line += 1,
                        '\n' => line += 1,
                        '"' => break,
                        _ => {}
                    }
                }
            }
            '/' if chars.peek() == Some(&'/') => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        line += 1;
                        break;
                    }
                }
            }
            '/' if chars.peek() == Some(&'*') => {
                chars.next();
                let mut prev = ' ';
                for c in chars.by_ref() {
                    if c == '\n' {
                        line += 1;
                    }
                    if prev == '*' && c == '/' {
                        break;
                    }
                    prev = c;
                }
            }
            '{' => {
                depth += 1;
                if depth > MAX_DOT_NESTING {
                    return Some(line);
                }
            }
            '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

/// Turns graphviz-rust's (pest's) error text into a line, column and the expectation.
fn parse_error(ctx: &Ctx, err: &str) -> IoError {
    let pos = err.lines().find_map(|l| {
        let rest = l.trim_start().strip_prefix("--> ")?;
        let (a, b) = rest.split_once(':')?;
        Some((a.trim().parse::<usize>().ok()?, b.trim().parse::<usize>().ok()?))
    });
    let expected = err
        .lines()
        .find_map(|l| l.trim_start().strip_prefix("= ").map(friendly_expectation))
        .unwrap_or_else(|| "syntax error".to_string());
    let truncated = pos.is_some_and(|(l, c)| {
        let last_line = ctx.src.lines().count().max(1);
        let tail = ctx.src.lines().nth(l.saturating_sub(1)).map(|s| s.chars().count() + 1).unwrap_or(1);
        l >= last_line && c >= tail
    }) || ctx.src.trim_end().is_empty();
    let what = if ctx.src.trim().is_empty() {
        "the file is empty: expected `digraph NAME { ... }`".to_string()
    } else if truncated {
        format!("the file ends too early (is it truncated? a `}}` or `]` may be missing): {expected}")
    } else {
        format!("DOT syntax error: {expected}")
    };
    match pos {
        Some((line, column)) => IoError::new(ctx.path, Location::Line { line, column }, what),
        None => IoError::new(ctx.path, Location::File, what),
    }
}

/// pest names grammar rules (`expected bare_attr`); say what they mean instead.
fn friendly_expectation(pest_text: &str) -> String {
    let meaning = |rule: &str| -> Option<&'static str> {
        Some(match rule {
            "bare_attr" => "an attribute `name=value`",
            "edge_tail" => "`->` and a node",
            "attr_list" => "an attribute list `[...]`",
            "attr_stmt" => "a `graph`/`node`/`edge` attribute statement",
            "node_id" | "vertex" => "a node id",
            "graph_ty" => "`digraph`",
            "graph" => "`digraph NAME { ... }`",
            "body" => "`{`",
            "string_qt" => "a quoted string",
            "plain" => "an identifier",
            "stmt" => "a statement",
            "EOI" => "end of file",
            "id" => "an identifier or a quoted string",
            "port" => "a port",
            _ => return None,
        })
    };
    let mut result = String::with_capacity(pest_text.len());
    let mut token = String::new();
    for c in pest_text.chars().map(Some).chain(std::iter::once(None)) {
        match c {
            Some(c) if c.is_alphanumeric() || c == '_' => token.push(c),
            _ => {
                result.push_str(meaning(&token).unwrap_or(&token));
                token.clear();
                if let Some(c) = c {
                    result.push(c);
                }
            }
        }
    }
    result
}

/// What the label of an edge says, once the model type is known.
struct EdgeLabel {
    inputs: Vec<String>,
    output: Option<String>,
    prob: Option<f64>,
}

fn split_prob(label: &str) -> Option<(&str, f64)> {
    let (head, tail) = label.rsplit_once(':')?;
    let p: f64 = tail.trim().parse().ok()?;
    p.is_finite().then_some((head, p))
}

fn is_mealy_label(label: &str) -> bool {
    label.contains('/') || label.contains('\n')
}

fn is_record_label(attrs: &Attrs) -> bool {
    attrs.get("shape").is_some_and(|s| s.eq_ignore_ascii_case("record") || s.eq_ignore_ascii_case("Mrecord"))
        || attrs.get("label").is_some_and(|l| split_record(l).is_some())
}

fn is_accepting(attrs: &Attrs) -> bool {
    attrs.get("shape").is_some_and(|s| s.eq_ignore_ascii_case("doublecircle"))
}

/// `name|output` or `{ name | output }` → `(name, output)`; `\|` escapes a bar.
fn split_record(label: &str) -> Option<(String, String)> {
    let t = label.trim();
    let t = t.strip_prefix('{').and_then(|s| s.strip_suffix('}')).unwrap_or(t);
    let mut prev_backslash = false;
    for (p, c) in t.char_indices() {
        if c == '|' && !prev_backslash {
            let unescape = |s: &str| {
                let mut out = String::new();
                let mut it = s.chars().peekable();
                while let Some(c) = it.next() {
                    if c == '\\' && matches!(it.peek(), Some('|' | '{' | '}' | '<' | '>')) {
                        out.push(it.next().unwrap_or('\\'));
                    } else {
                        out.push(c);
                    }
                }
                out.trim().to_string()
            };
            return Some((unescape(&t[..p]), unescape(&t[p + 1..])));
        }
        prev_backslash = c == '\\' && !prev_backslash;
    }
    None
}

/// Whether `label` is the display label of a learned PMM edge,
/// `input [/ output] / [mean action] / probability / {NIS}`.
fn is_learned_label(label: &str) -> bool {
    let parts: Vec<&str> = label.split(" / ").map(str::trim).collect();
    let n = parts.len();
    (n == 4 || n == 5)
        && parts[n - 1].starts_with('{')
        && parts[n - 1].ends_with('}')
        && parts[n - 2].parse::<f64>().is_ok()
        && parts[n - 3].starts_with('[')
        && parts[n - 3].ends_with(']')
}

/// Picks the model type from the file's conventions (see [`DotModelType`]).
fn detect(ctx: &Ctx, scan: &Scan) -> Result<DotModelType, IoError> {
    let labels: Vec<(&RawEdge, &str)> =
        scan.edges.iter().map(|e| (e, e.attrs.get("label").map(String::as_str).unwrap_or(""))).collect();
    if let Some((e, _)) = labels.iter().find(|(_, l)| is_learned_label(l)) {
        return Err(ctx.edge_err(
            e,
            "this edge has the label of a learned PMM (`input / mean action / probability / NIS`): such DOT \
             files are pictures with rounded numbers; load the model's JSON file instead",
        ));
    }
    let nodes = || scan.states.iter().filter_map(|s| scan.node_attrs.get(s).map(|a| (s, a)));
    // A label ending in `:NUMBER` (or a bare `:`) is probabilistic; then every label must carry
    // a probability, and a bad one is an error here, not a hint that the file is deterministic.
    let tail = |l: &str| l.rsplit_once(':').map(|(_, t)| t.trim().to_string());
    let prob_like = |l: &str| tail(l).is_some_and(|t| t.is_empty() || t.parse::<f64>().is_ok());
    if labels.iter().any(|(_, l)| prob_like(l)) {
        if let Some((e, l)) = labels.iter().find(|(_, l)| split_prob(l).is_none()) {
            let why = match tail(l) {
                Some(t) if t.is_empty() => "nothing follows `:`".to_string(),
                Some(t) if t.parse::<f64>().is_ok() => format!("`{t}` is not a probability (a finite number)"),
                _ => "it has no `:probability`".to_string(),
            };
            return Err(ctx.edge_err(
                e,
                format!(
                    "edge label \"{l}\": {why}; other edges are labelled `input:probability` (MDP) or \
                     `input/output:probability` (stochastic Mealy), so every edge needs a probability \
                     (pass --type to read the file as another model type)"
                ),
            ));
        }
    }
    if !labels.is_empty() && labels.iter().all(|(_, l)| split_prob(l).is_some()) {
        let with_out = labels.iter().filter(|(_, l)| split_prob(l).is_some_and(|(h, _)| h.contains('/'))).count();
        if with_out == labels.len() {
            return Ok(DotModelType::Smm);
        }
        if with_out == 0 {
            return Ok(DotModelType::Mdp);
        }
        let (e, _) = labels
            .iter()
            .find(|(_, l)| split_prob(l).is_some_and(|(h, _)| !h.contains('/')))
            .expect("some label lacks an output");
        return Err(ctx.edge_err(
            e,
            "edge labels mix `input/output:probability` (stochastic Mealy) and `input:probability` (MDP); use one form",
        ));
    }
    let with_prob = labels.iter().filter(|(_, l)| split_prob(l).is_some()).count();
    if with_prob * 2 > labels.len() {
        let (bad, _) = labels.iter().find(|(_, l)| split_prob(l).is_none()).expect("some label has no probability");
        return Err(ctx.edge_err(
            bad,
            "expected a label `input:probability` (MDP) or `input/output:probability` like the other edges",
        ));
    }
    if nodes().any(|(_, a)| is_record_label(a)) {
        return Ok(DotModelType::Moore);
    }
    let mealy = labels.iter().filter(|(_, l)| is_mealy_label(l)).count();
    if mealy > 0 && mealy == labels.len() {
        return Ok(DotModelType::Mealy);
    }
    if mealy > 0 {
        let (bad, l) = labels.iter().find(|(_, l)| !is_mealy_label(l)).expect("some label is plain");
        return Err(ctx.edge_err(
            bad,
            format!(
                "edge label \"{l}\" has no output, but other edges use `input/output`: expected `input/output` \
                 (a model with push/pop labels is a pushdown automaton, which enap does not read; \
                 pass --type dfa to read every label as one input symbol)"
            ),
        ));
    }
    if nodes().any(|(_, a)| is_accepting(a)) {
        return Ok(DotModelType::Dfa);
    }
    if nodes().any(|(id, a)| a.get("label").is_some_and(|l| l != id)) {
        return Ok(DotModelType::Moore);
    }
    Ok(DotModelType::Dfa)
}

fn parse_label(ctx: &Ctx, e: &RawEdge, ty: DotModelType) -> Result<EdgeLabel, IoError> {
    let Some(label) = e.attrs.get("label") else {
        return Err(
            ctx.edge_err(e, format!("edge {} -> {} has no label; expected {}", e.from, e.to, ty.label_syntax()))
        );
    };
    let wrong =
        |why: &str| ctx.edge_err(e, format!("wrong edge label \"{label}\": {why}; expected {}", ty.label_syntax()));
    let nonempty = |s: &str, what: &str| {
        let t = s.trim();
        if t.is_empty() {
            Err(wrong(&format!("the {what} is empty")))
        } else {
            Ok(t.to_string())
        }
    };
    let (head, prob) = match ty {
        DotModelType::Mdp | DotModelType::Smm => match split_prob(label) {
            Some((h, p)) => (h, Some(p)),
            None => {
                return Err(match label.rsplit_once(':') {
                    Some((_, t)) if t.trim().parse::<f64>().is_ok() => {
                        wrong(&format!("`{}` is not a probability (a finite number)", t.trim()))
                    }
                    _ => wrong("no probability after `:`"),
                })
            }
        },
        _ => (label.as_str(), None),
    };
    match ty {
        DotModelType::Dfa | DotModelType::Moore | DotModelType::Mdp => {
            Ok(EdgeLabel { inputs: vec![nonempty(head, "input")?], output: None, prob })
        }
        DotModelType::Mealy | DotModelType::Smm => {
            // `in/out`, or (StateLearner/LearnLib HTML labels) `in1 | in2<br/>out`.
            let (ins, out): (Vec<&str>, &str) = if let Some((i, o)) = head.split_once('\n') {
                (i.split('|').collect(), o)
            } else if let Some((i, o)) = head.split_once('/') {
                (vec![i], o)
            } else {
                return Err(wrong("no `/` between input and output"));
            };
            let inputs = ins.into_iter().map(|i| nonempty(i, "input")).collect::<Result<Vec<_>, _>>()?;
            let output = out.split('\n').map(str::trim).collect::<Vec<_>>().join(" ");
            Ok(EdgeLabel { inputs, output: Some(nonempty(&output, "output")?), prob })
        }
    }
}

fn sorted_alphabet<'a>(symbols: impl IntoIterator<Item = &'a String>) -> Alphabet<String> {
    let mut v: Vec<&String> = symbols.into_iter().collect();
    v.sort_by(|a, b| text::natural_cmp(a, b));
    v.dedup();
    Alphabet::new(v.into_iter().cloned())
}

/// Reads a DOT model from `src` (the contents of `path`, used in errors).
pub(crate) fn read(src: &str, path: &Path, opts: &DotReadOptions) -> Result<AnyModel, IoError> {
    let (rewritten, html) = text::rewrite_html_labels(src).map_err(|u| {
        IoError::new(
            path,
            Location::Line { line: u.line, column: u.column },
            "an HTML label `<...>` is never closed (missing `>`; is the file truncated?)",
        )
    })?;
    let ctx = Ctx { path, src, html };
    if let Some(line) = too_deep(&rewritten) {
        return Err(ctx.err_at(
            Some(line),
            format!("subgraphs `{{ ... }}` nest deeper than {MAX_DOT_NESTING} levels; enap reads at most that many"),
        ));
    }
    let graph = graphviz_rust::parse(&rewritten).map_err(|e| parse_error(&ctx, &e))?;
    let stmts = match &graph {
        Graph::DiGraph { stmts, .. } => stmts,
        Graph::Graph { .. } => {
            return Err(ctx.err_at(Some(1), "this is an undirected `graph`; automata are read from a `digraph`"))
        }
    };
    let mut scan = Scan::default();
    scan.walk(&ctx, stmts, &mut Attrs::new(), &mut Attrs::new())?;

    // The initial state.
    let initial_name = match scan.starts.as_slice() {
        [] => {
            let closing = src.lines().enumerate().filter(|(_, l)| l.contains('}')).map(|(n, _)| n + 1).last();
            return Err(ctx.err_at(
                closing,
                "no initial state: expected an edge `__start0 -> STATE` marking the start state (AALpy's convention)",
            ));
        }
        [(m, s)] => {
            if !scan.state_index.contains_key(s) {
                return Err(ctx.err_at(
                    text::edge_line(src, m, s, ""),
                    format!("unknown start state `{s}`: it has no node and no transitions in this file"),
                ));
            }
            s.clone()
        }
        [(m0, s0), (m, s), ..] => {
            return Err(ctx.err_at(
                text::edge_line(src, m, s, ""),
                format!("a second start edge `{m} -> {s}`: the start state is already `{s0}` (from `{m0}`)"),
            ))
        }
    };
    let initial = StateId(scan.state_index[&initial_name] as u32);

    let ty = match opts.kind {
        Some(t) => t,
        None => detect(&ctx, &scan)?,
    };
    let labels = scan.edges.iter().map(|e| parse_label(&ctx, e, ty)).collect::<Result<Vec<_>, _>>()?;
    let inputs = sorted_alphabet(labels.iter().flat_map(|l| l.inputs.iter()));
    let n = scan.states.len();
    let k = inputs.len();
    crate::io::check_table_size(n, k, scan.edges.len()).map_err(|m| ctx.err_at(None, m))?;
    let sid = |name: &str| StateId(scan.state_index[name] as u32);
    let model_err = |e: crate::automata::ModelError| ctx.err_at(None, e.to_string());
    let node_label = |s: &str| scan.node_attrs.get(s).and_then(|a| a.get("label")).cloned();

    match ty {
        DotModelType::Dfa | DotModelType::Moore | DotModelType::Mealy => {
            // One successor (and, for Mealy, output) per (state, input); a repeated identical
            // edge is harmless, a different one makes the model non-deterministic.
            let mut outputs_seen: Vec<&String> = Vec::new();
            if ty == DotModelType::Mealy {
                outputs_seen.extend(labels.iter().filter_map(|l| l.output.as_ref()));
            }
            let moore_outputs: Vec<String> = if ty == DotModelType::Moore {
                scan.states
                    .iter()
                    .map(|s| {
                        let label = node_label(s).ok_or_else(|| {
                            ctx.node_err(s, format!("state {s} has no label; expected `label=\"{s}|OUTPUT\"`"))
                        })?;
                        let out = match split_record(&label) {
                            Some((_, o)) => o,
                            None => label.trim().to_string(),
                        };
                        Ok(out)
                    })
                    .collect::<Result<_, IoError>>()?
            } else {
                Vec::new()
            };
            let outputs = sorted_alphabet(outputs_seen.into_iter().chain(moore_outputs.iter()));
            let mut table: Vec<Option<(StateId, Option<SymbolIdx>)>> = vec![None; n * k];
            for (e, l) in scan.edges.iter().zip(&labels) {
                let (f, t) = (sid(&e.from), sid(&e.to));
                let o = l.output.as_ref().and_then(|o| outputs.index_of(o));
                for inp in &l.inputs {
                    let i = inputs.index_of(inp).expect("input is in the alphabet");
                    let slot = &mut table[f.index() * k + i.index()];
                    match slot {
                        Some(prev) if *prev != (t, o) => {
                            return Err(ctx.edge_err(
                                e,
                                format!(
                                    "state {} has a second transition on input `{inp}` (to {}), but a {} must be \
                                     deterministic{}",
                                    e.from,
                                    e.to,
                                    ty.long_name(),
                                    if ty == DotModelType::Mealy {
                                        "; non-deterministic (ONFSM) models are not supported"
                                    } else {
                                        ""
                                    }
                                ),
                            ))
                        }
                        _ => *slot = Some((t, o)),
                    }
                }
            }
            let names = scan.states.clone();
            match ty {
                DotModelType::Dfa => {
                    let accepting =
                        scan.states.iter().map(|s| scan.node_attrs.get(s).is_some_and(is_accepting)).collect();
                    let tr = table.into_iter().map(|t| t.map(|(t, _)| t)).collect();
                    Dfa::from_parts(inputs, initial, accepting, tr, names).map(AnyModel::Dfa).map_err(model_err)
                }
                DotModelType::Moore => {
                    let outs = moore_outputs.iter().map(|o| outputs.index_of(o).expect("output is known")).collect();
                    let tr = table.into_iter().map(|t| t.map(|(t, _)| t)).collect();
                    Moore::from_parts(inputs, outputs, initial, outs, tr, names).map(AnyModel::Moore).map_err(model_err)
                }
                _ => {
                    let tr =
                        table.into_iter().map(|t| t.map(|(t, o)| (t, o.expect("Mealy edges have outputs")))).collect();
                    Mealy::from_parts(inputs, outputs, initial, tr, names).map(AnyModel::Mealy).map_err(model_err)
                }
            }
        }
        DotModelType::Mdp | DotModelType::Smm => {
            // MDP: the state label is the output seen on entering it; its `__`-separated
            // parts are the state's propositions (AALpy's PRISM convention).
            let state_labels: Vec<String> = if ty == DotModelType::Mdp {
                scan.states
                    .iter()
                    .map(|s| {
                        node_label(s).ok_or_else(|| {
                            ctx.node_err(s, format!("state {s} has no label; an MDP state needs `label=\"OUTPUT\"`"))
                        })
                    })
                    .collect::<Result<_, _>>()?
            } else {
                Vec::new()
            };
            let outputs = if ty == DotModelType::Mdp {
                sorted_alphabet(state_labels.iter())
            } else {
                sorted_alphabet(labels.iter().filter_map(|l| l.output.as_ref()))
            };
            let states: Vec<PmmState> = scan
                .states
                .iter()
                .enumerate()
                .map(|(idx, s)| {
                    let props = if ty == DotModelType::Mdp {
                        split_props(&state_labels[idx], "__")
                    } else {
                        scan.node_attrs
                            .get(s)
                            .and_then(|a| a.get("xlabel"))
                            .map(|x| split_props(x.trim().trim_start_matches('{').trim_end_matches('}'), ","))
                            .unwrap_or_default()
                    };
                    PmmState { label: s.clone(), props }
                })
                .collect();
            let mut dist: Vec<Vec<PmmBranch>> = vec![Vec::new(); n * k];
            let mut first_edge: Vec<Option<usize>> = vec![None; n * k];
            for (ei, (e, l)) in scan.edges.iter().zip(&labels).enumerate() {
                let (f, t) = (sid(&e.from), sid(&e.to));
                let prob = l.prob.expect("probabilistic labels have a probability");
                if !(prob > 0.0 && prob <= 1.0 + PROB_SUM_TOLERANCE) {
                    return Err(ctx.edge_err(e, format!("probability {prob} is not in (0, 1]")));
                }
                let output = match ty {
                    DotModelType::Mdp => outputs.index_of(&state_labels[t.index()]),
                    _ => l.output.as_ref().and_then(|o| outputs.index_of(o)),
                };
                let i = inputs.index_of(&l.inputs[0]).expect("input is in the alphabet");
                let cell = f.index() * k + i.index();
                first_edge[cell].get_or_insert(ei);
                dist[cell].push(PmmBranch { output, to: t, prob, stats: None });
            }
            // Check cells in file order, so the error names the earliest bad edge.
            let mut order: Vec<usize> = (0..dist.len()).filter(|&c| first_edge[c].is_some()).collect();
            order.sort_by_key(|&c| first_edge[c]);
            for cell in order {
                let d = &mut dist[cell];
                let sum: f64 = d.iter().map(|b| b.prob).sum();
                if d.is_empty() || (sum - 1.0).abs() <= PROB_SUM_TOLERANCE {
                    continue;
                }
                if opts.normalize_probabilities {
                    for b in d.iter_mut() {
                        b.prob /= sum;
                    }
                    continue;
                }
                let e = &scan.edges[first_edge[cell].expect("non-empty cell has an edge")];
                let lines: Vec<String> = scan
                    .edges
                    .iter()
                    .zip(&labels)
                    .filter(|(x, l)| x.from == e.from && l.inputs[0] == inputs.symbols()[cell % k])
                    .filter_map(|(x, _)| {
                        text::edge_line(src, &x.from, &x.to, x.attrs.get("label").map(String::as_str).unwrap_or(""))
                    })
                    .map(|l| l.to_string())
                    .collect();
                return Err(ctx.edge_err(
                    e,
                    format!(
                        "the probabilities of state {} on input `{}` sum to {sum}, expected 1 (edges on lines {}); \
                         pass --normalize to divide them by their sum",
                        e.from,
                        inputs.symbols()[cell % k],
                        lines.join(", ")
                    ),
                ));
            }
            Pmm::from_parts(inputs, outputs, initial, states, dist).map(AnyModel::Pmm).map_err(model_err)
        }
    }
}

/// The propositions in `s`, split at `sep` when that is lossless (no empty or padded part),
/// so that joining them gives `s` back; else `s` itself is the one proposition.
fn split_props(s: &str, sep: &str) -> Vec<String> {
    if s.is_empty() {
        return Vec::new();
    }
    let parts: Vec<&str> = s.split(sep).collect();
    if parts.iter().all(|p| !p.is_empty() && p.trim() == *p && !p.starts_with('_') && !p.ends_with('_')) {
        parts.into_iter().map(str::to_string).collect()
    } else {
        vec![s.to_string()]
    }
}
