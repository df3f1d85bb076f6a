//! The DOT reader: [`super::parse`] streams the statements, this file keeps what AALpy's
//! conventions need (interned state names and labels, one small record per edge) and builds
//! the model.

use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use super::parse::{self, Attr, Pos, Sink, SyntaxError};
use super::text;
use super::{DotModelType, DotReadOptions};
use crate::automata::{Alphabet, Dfa, Mealy, Moore, Pmm, PmmBranch, PmmState, StateId, SymbolIdx, PROB_SUM_TOLERANCE};
use crate::io::{AnyModel, IoError, Location};

/// Node ids starting with this mark the initial state (`__start0 -> s0`).
pub(crate) const START_PREFIX: &str = "__start";

/// Graph attributes the writer adds when AALpy's conventions alone cannot say the model
/// exactly (see the module docs of [`super`]).
pub(crate) const META_KIND: &str = "enap_kind";
pub(crate) const META_INPUTS: &str = "enap_inputs";
pub(crate) const META_OUTPUTS: &str = "enap_outputs";
pub(crate) const META_EPISODES: &str = "enap_episodes";
/// Node attribute: a PMM state's propositions as a JSON array (when `xlabel` cannot hold them).
pub(crate) const META_PROPS: &str = "enap_props";
/// Edge attribute: the input of an edge whose `input/output` label splits more than one way.
pub(crate) const META_INPUT: &str = "enap_input";

const NONE: u32 = u32::MAX;

/// The node attributes the reader uses; the rest are drawing hints.
#[derive(Clone, Default, Debug)]
struct NodeAttrs {
    label: Option<Box<str>>,
    shape: Option<Box<str>>,
    xlabel: Option<Box<str>>,
    props: Option<Box<str>>,
}

impl NodeAttrs {
    fn apply(&mut self, attrs: &[Attr<'_>]) {
        for (k, v) in attrs {
            let slot = match k.as_ref() {
                "label" => &mut self.label,
                "shape" => &mut self.shape,
                "xlabel" => &mut self.xlabel,
                META_PROPS => &mut self.props,
                _ => continue,
            };
            *slot = Some(v.as_ref().into());
        }
    }
}

/// Strings seen many times (edge labels) stored once.
#[derive(Default)]
struct Interner {
    strings: Vec<Box<str>>,
    index: HashMap<Box<str>, u32>,
}

impl Interner {
    fn intern(&mut self, s: &str) -> u32 {
        if let Some(&i) = self.index.get(s) {
            return i;
        }
        let i = self.strings.len() as u32;
        self.strings.push(s.into());
        self.index.insert(s.into(), i);
        i
    }
    fn get(&self, i: u32) -> Option<&str> {
        (i != NONE).then(|| &*self.strings[i as usize])
    }
}

/// An edge label as the reader keeps it. Probabilistic labels are mostly distinct (each edge
/// its own number), so one whose number is written as Rust writes it (`a/o1:0.47203040251825495`,
/// what enap writes) is kept as its interned text before the last `:` (shared by many edges)
/// and the number; any other label is interned whole. Either way the text is exactly there
/// ([`Scan::label_text`]).
#[derive(Clone, Copy, Debug)]
struct LabelRef {
    /// The interned head (when `prob` is a number) or whole label; [`NONE`]: no label.
    text: u32,
    /// The probability after the head, or NaN when `text` is the whole label.
    prob: f64,
}

impl LabelRef {
    const NONE: LabelRef = LabelRef { text: NONE, prob: f64::NAN };
    /// Whether the label is kept as head and probability.
    fn split(self) -> bool {
        !self.prob.is_nan()
    }
}

#[derive(Clone, Copy, Debug)]
struct EdgeDefaults {
    label: LabelRef,
    input: u32,
}

#[derive(Clone, Copy, Debug)]
struct RawEdge {
    from: u32,
    to: u32,
    label: LabelRef,
    /// `enap_input`, interned with the labels.
    input: u32,
    pos: Pos,
}

/// A graph attribute the reader honours, with its place.
type Meta = Option<(String, Pos)>;

/// What the reader keeps of a file's statements.
pub(crate) struct Scan<'p> {
    path: &'p Path,
    /// State names in order of first appearance (start markers excluded).
    states: Vec<Box<str>>,
    state_index: HashMap<Box<str>, u32>,
    nodes: Vec<NodeAttrs>,
    /// Where each state is declared (its first node statement), else first mentioned.
    node_pos: Vec<(Pos, bool)>,
    edges: Vec<RawEdge>,
    labels: Interner,
    /// `(start marker, target, place)`.
    starts: Vec<(String, String, Pos)>,
    defaults: Vec<(NodeAttrs, EdgeDefaults)>,
    kind: Meta,
    inputs: Meta,
    outputs: Meta,
    episodes: Meta,
    /// The last `}` seen (where a missing start edge is reported).
    closing: Pos,
    /// Scratch text for [`Scan::label_ref`].
    number: String,
}

impl From<SyntaxError> for IoError {
    fn from(e: SyntaxError) -> Self {
        // Only the parse entry point builds these, and it sets the path afterwards.
        IoError::new(Path::new(""), line_at(e.pos), e.msg)
    }
}

fn line_at(p: Pos) -> Location {
    Location::Line { line: p.line as usize, column: p.col as usize }
}

impl Scan<'_> {
    fn edge_defaults(&mut self) -> &mut EdgeDefaults {
        &mut self.defaults.last_mut().expect("the graph's defaults are always there").1
    }
    /// Keeps a label (see [`LabelRef`]).
    fn label_ref(&mut self, label: &str) -> LabelRef {
        if let Some((head, tail)) = label.rsplit_once(':') {
            if let Ok(p) = tail.parse::<f64>() {
                self.number.clear();
                let _ = write!(self.number, "{p}");
                if p.is_finite() && self.number == tail {
                    return LabelRef { text: self.labels.intern(head), prob: p };
                }
            }
        }
        LabelRef { text: self.labels.intern(label), prob: f64::NAN }
    }
    /// The text of a label, as it was in the file; `None` for an edge without a label.
    fn label_text(&self, l: LabelRef) -> Option<Cow<'_, str>> {
        let text = self.labels.get(l.text)?;
        Some(if l.split() { Cow::Owned(format!("{text}:{}", l.prob)) } else { Cow::Borrowed(text) })
    }
    fn err(&self, pos: Pos, msg: impl Into<String>) -> IoError {
        IoError::new(self.path, line_at(pos), msg)
    }
    fn state(&mut self, id: &str, pos: Pos) -> u32 {
        if let Some(&i) = self.state_index.get(id) {
            return i;
        }
        let i = self.states.len() as u32;
        self.states.push(id.into());
        self.state_index.insert(id.into(), i);
        let defaults = self.defaults.last().map(|d| d.0.clone()).unwrap_or_default();
        self.nodes.push(defaults);
        self.node_pos.push((pos, false));
        i
    }
}

impl Sink for Scan<'_> {
    type Error = IoError;

    fn graph_attr(&mut self, key: &str, value: &str, pos: Pos) -> Result<(), IoError> {
        let slot = match key {
            META_KIND => &mut self.kind,
            META_INPUTS => &mut self.inputs,
            META_OUTPUTS => &mut self.outputs,
            META_EPISODES => &mut self.episodes,
            _ => return Ok(()),
        };
        *slot = Some((value.to_string(), pos));
        Ok(())
    }

    fn defaults(&mut self, edge: bool, attrs: &[Attr<'_>]) -> Result<(), IoError> {
        if edge {
            for (k, v) in attrs {
                match k.as_ref() {
                    "label" => {
                        let l = self.label_ref(v);
                        self.edge_defaults().label = l;
                    }
                    META_INPUT => {
                        let i = self.labels.intern(v);
                        self.edge_defaults().input = i;
                    }
                    _ => {}
                }
            }
        } else {
            self.defaults.last_mut().expect("the graph's defaults are always there").0.apply(attrs);
        }
        Ok(())
    }

    fn subgraph(&mut self, open: bool) {
        if open {
            let top = self.defaults.last().cloned().expect("the graph's defaults are always there");
            self.defaults.push(top);
        } else {
            self.defaults.pop();
        }
    }

    fn node(&mut self, id: &str, attrs: &[Attr<'_>], pos: Pos) -> Result<(), IoError> {
        if id.starts_with(START_PREFIX) {
            return Ok(());
        }
        let s = self.state(id, pos) as usize;
        if !self.node_pos[s].1 {
            self.node_pos[s] = (pos, true);
        }
        self.nodes[s].apply(attrs);
        Ok(())
    }

    fn edge(&mut self, ends: &[(Cow<'_, str>, Pos)], attrs: &[Attr<'_>]) -> Result<(), IoError> {
        let d = self.defaults.last().expect("the graph's defaults are always there").1;
        let (mut label, mut input) = (d.label, d.input);
        for (k, v) in attrs {
            match k.as_ref() {
                "label" => label = self.label_ref(v),
                META_INPUT => input = self.labels.intern(v),
                _ => {}
            }
        }
        for w in ends.windows(2) {
            let ((from, pos), (to, to_pos)) = (&w[0], &w[1]);
            if to.starts_with(START_PREFIX) {
                return Err(self.err(
                    *pos,
                    format!(
                        "an edge {from} -> {to} leads into the start marker `{to}`: names starting with \
                         `{START_PREFIX}` mark the initial state (`{to} -> STATE`) and take no edges"
                    ),
                ));
            }
            if from.starts_with(START_PREFIX) {
                self.starts.push((from.to_string(), to.to_string(), *pos));
                continue;
            }
            let f = self.state(from, *pos);
            let t = self.state(to, *to_pos);
            self.edges.push(RawEdge { from: f, to: t, label, input, pos: *pos });
        }
        Ok(())
    }
}

/// The deepest nesting of `{ ... }` (the graph's body and its subgraphs) the reader accepts;
/// the parser recurses per level, so deeper files are refused instead of overflowing the stack.
pub const MAX_DOT_NESTING: usize = 100;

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

fn is_record(n: &NodeAttrs) -> bool {
    n.shape.as_deref().is_some_and(|s| s.eq_ignore_ascii_case("record") || s.eq_ignore_ascii_case("Mrecord"))
        || n.label.as_deref().is_some_and(|l| split_record(l, false).is_some())
}

fn is_accepting(n: &NodeAttrs) -> bool {
    n.shape.as_deref().is_some_and(|s| s.eq_ignore_ascii_case("doublecircle"))
}

/// Characters a record label escapes with a backslash.
pub(crate) const RECORD_SPECIAL: [char; 6] = ['\\', '|', '{', '}', '<', '>'];

/// `name|output` or `{ name | output }` → `(name, output)`; a backslash escapes the next of
/// [`RECORD_SPECIAL`]. `exact` (files enap wrote with `enap_kind`) keeps white space and the
/// braces; otherwise both parts are trimmed, as AALpy's files are spaced.
fn split_record(label: &str, exact: bool) -> Option<(String, String)> {
    let t = if exact { label } else { label.trim() };
    let t = if exact { t } else { t.strip_prefix('{').and_then(|s| s.strip_suffix('}')).unwrap_or(t) };
    let unescape = |s: &str| {
        let mut out = String::new();
        let mut it = s.chars().peekable();
        while let Some(c) = it.next() {
            if c == '\\' && it.peek().is_some_and(|n| RECORD_SPECIAL.contains(n)) {
                out.push(it.next().unwrap_or('\\'));
            } else {
                out.push(c);
            }
        }
        if exact {
            out
        } else {
            out.trim().to_string()
        }
    };
    let mut escaped = false;
    for (p, c) in t.char_indices() {
        if c == '|' && !escaped {
            return Some((unescape(&t[..p]), unescape(&t[p + 1..])));
        }
        escaped = c == '\\' && !escaped;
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

/// The distinct edge labels in order of first use, each with the first edge that has it
/// (a missing label counts as the empty one). Labels kept as head and probability count once
/// per head: what detection asks of them depends on the head alone.
fn distinct_labels<'s>(scan: &'s Scan) -> Vec<(&'s RawEdge, Cow<'s, str>)> {
    let strings = scan.labels.strings.len();
    let mut seen = vec![false; 2 * strings + 1];
    let mut out = Vec::new();
    for e in &scan.edges {
        let l = e.label;
        let slot = match (l.text, l.split()) {
            (NONE, _) => 2 * strings,
            (t, false) => t as usize,
            (t, true) => strings + t as usize,
        };
        if !seen[slot] {
            seen[slot] = true;
            out.push((e, scan.label_text(l).unwrap_or(Cow::Borrowed(""))));
        }
    }
    out
}

/// Picks the model type from the file's conventions (see [`DotModelType`]).
fn detect(scan: &Scan) -> Result<DotModelType, IoError> {
    let labels = distinct_labels(scan);
    let edge_err = |e: &RawEdge, msg: String| scan.err(e.pos, msg);
    if let Some((e, _)) = labels.iter().find(|(_, l)| is_learned_label(l)) {
        return Err(edge_err(
            e,
            "this edge has the label of a learned PMM (`input / mean action / probability / NIS`): such DOT \
             files are pictures with rounded numbers; load the model's JSON file instead"
                .into(),
        ));
    }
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
            return Err(edge_err(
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
        let has_out = |l: &str| split_prob(l).is_some_and(|(h, _)| h.contains('/'));
        let with_out = labels.iter().filter(|(_, l)| has_out(l)).count();
        if with_out == labels.len() {
            return Ok(DotModelType::Smm);
        }
        if with_out == 0 {
            return Ok(DotModelType::Mdp);
        }
        let (e, _) = labels.iter().find(|(_, l)| !has_out(l)).expect("some label lacks an output");
        return Err(edge_err(
            e,
            "edge labels mix `input/output:probability` (stochastic Mealy) and `input:probability` (MDP); use one form"
                .into(),
        ));
    }
    if let Some((bad, _)) = labels.iter().find(|(_, l)| split_prob(l).is_some()) {
        let with_prob = scan
            .edges
            .iter()
            .filter(|e| e.label.split() || split_prob(scan.labels.get(e.label.text).unwrap_or("")).is_some());
        if with_prob.count() * 2 > scan.edges.len() {
            let bad = labels.iter().find(|(_, l)| split_prob(l).is_none()).map_or(*bad, |(e, _)| *e);
            return Err(edge_err(
                bad,
                "expected a label `input:probability` (MDP) or `input/output:probability` like the other edges".into(),
            ));
        }
    }
    if scan.nodes.iter().any(is_record) {
        return Ok(DotModelType::Moore);
    }
    let mealy = labels.iter().filter(|(_, l)| is_mealy_label(l)).count();
    if mealy > 0 && mealy == labels.len() {
        return Ok(DotModelType::Mealy);
    }
    if mealy > 0 {
        let (bad, l) = labels.iter().find(|(_, l)| !is_mealy_label(l)).expect("some label is plain");
        return Err(edge_err(
            bad,
            format!(
                "edge label \"{l}\" has no output, but other edges use `input/output`: expected `input/output` \
                 (a model with push/pop labels is a pushdown automaton, which enap does not read; \
                 pass --type dfa to read every label as one input symbol)"
            ),
        ));
    }
    if scan.nodes.iter().any(is_accepting) {
        return Ok(DotModelType::Dfa);
    }
    if scan.states.iter().zip(&scan.nodes).any(|(id, n)| n.label.as_deref().is_some_and(|l| l != &**id)) {
        return Ok(DotModelType::Moore);
    }
    Ok(DotModelType::Dfa)
}

/// The alphabets an enap-written file declares (`enap_inputs`, `enap_outputs`).
pub(crate) struct Declared {
    pub(crate) inputs: Alphabet<String>,
    pub(crate) outputs: Alphabet<String>,
}

impl Declared {
    /// The split of `head` into `input/output` with both parts declared (`input` given by
    /// `enap_input` when the label splits several ways).
    pub(crate) fn split_io(&self, head: &str, input: Option<&str>) -> Result<(String, String), String> {
        if let Some(i) = input {
            return match head.strip_prefix(i).and_then(|r| r.strip_prefix('/')) {
                Some(o) if self.outputs.contains(&o.to_string()) => Ok((i.to_string(), o.to_string())),
                _ => Err(format!("`{META_INPUT}` \"{i}\" and a declared output do not make up the label")),
            };
        }
        let mut found = None;
        for (p, _) in head.match_indices('/') {
            let (i, o) = (&head[..p], &head[p + 1..]);
            if self.inputs.contains(&i.to_string()) && self.outputs.contains(&o.to_string()) {
                if found.is_some() {
                    return Err(format!(
                        "it splits into `input/output` of the declared alphabets in more than one way; \
                         give the input as `{META_INPUT}`"
                    ));
                }
                found = Some((i.to_string(), o.to_string()));
            }
        }
        found.ok_or_else(|| "it is not `input/output` of the declared alphabets".to_string())
    }
}

fn parse_label(scan: &Scan, e: &RawEdge, ty: DotModelType, declared: Option<&Declared>) -> Result<EdgeLabel, IoError> {
    let Some(label) = scan.label_text(e.label) else {
        let (f, t) = (&scan.states[e.from as usize], &scan.states[e.to as usize]);
        return Err(scan.err(e.pos, format!("edge {f} -> {t} has no label; expected {}", ty.label_syntax())));
    };
    let label = &*label;
    let wrong =
        |why: &str| scan.err(e.pos, format!("wrong edge label \"{label}\": {why}; expected {}", ty.label_syntax()));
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
        _ => (label, None),
    };
    let mealy_like = matches!(ty, DotModelType::Mealy | DotModelType::Smm);
    if let Some(d) = declared {
        // A file enap wrote: symbols are exact and must be declared.
        let input = scan.labels.get(e.input);
        if ty == DotModelType::Smm && input == Some(head) {
            // An edge without an output: `input:probability` with `enap_input="input"`.
            if !d.inputs.contains(&head.to_string()) {
                return Err(wrong(&format!("`{head}` is not one of the inputs declared in `{META_INPUTS}`")));
            }
            return Ok(EdgeLabel { inputs: vec![head.to_string()], output: None, prob });
        }
        if mealy_like {
            let (i, o) = d.split_io(head, input).map_err(|why| wrong(&why))?;
            return Ok(EdgeLabel { inputs: vec![i], output: Some(o), prob });
        }
        if !d.inputs.contains(&head.to_string()) {
            return Err(wrong(&format!("`{head}` is not one of the inputs declared in `{META_INPUTS}`")));
        }
        return Ok(EdgeLabel { inputs: vec![head.to_string()], output: None, prob });
    }
    let nonempty = |s: &str, what: &str| {
        let t = s.trim();
        if t.is_empty() {
            Err(wrong(&format!("the {what} is empty")))
        } else {
            Ok(t.to_string())
        }
    };
    if !mealy_like {
        return Ok(EdgeLabel { inputs: vec![nonempty(head, "input")?], output: None, prob });
    }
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

fn sorted_alphabet<'a>(symbols: impl IntoIterator<Item = &'a String>) -> Alphabet<String> {
    let mut v: Vec<&String> = symbols.into_iter().collect();
    v.sort_by(|a, b| text::natural_cmp(a, b));
    v.dedup();
    Alphabet::new(v.into_iter().cloned())
}

/// A JSON array of strings in a graph attribute (`enap_inputs` and the like).
fn json_list(path: &Path, meta: &Meta, key: &str) -> Result<Option<Vec<String>>, IoError> {
    let Some((text, pos)) = meta else { return Ok(None) };
    let list: Vec<String> = serde_json::from_str(text).map_err(|e| {
        IoError::new(path, line_at(*pos), format!("`{key}` must be a JSON array of strings (as enap writes it): {e}"))
    })?;
    Ok(Some(list))
}

fn declared_alphabet(path: &Path, meta: &Meta, key: &str) -> Result<Alphabet<String>, IoError> {
    let list = json_list(path, meta, key)?.unwrap_or_default();
    let a = Alphabet::new(list.iter().cloned());
    if a.len() != list.len() {
        let (_, pos) = meta.as_ref().expect("a list was read");
        let dup = list.iter().enumerate().find(|(i, s)| list[..*i].contains(s)).map(|(_, s)| s.clone());
        return Err(IoError::new(
            path,
            line_at(*pos),
            format!("symbol `{}` appears twice in `{key}`", dup.unwrap_or_default()),
        ));
    }
    Ok(a)
}

/// Reads a DOT model from `src` (the contents of `path`, used in errors).
pub(crate) fn read(src: &str, path: &Path, opts: &DotReadOptions) -> Result<AnyModel, IoError> {
    build(&scan(src, path)?, opts)
}

/// Reads the statements of `src` into a [`Scan`], which keeps no reference to the text (a
/// caller that owns the text frees it before [`build`] makes the model).
pub(crate) fn scan<'p>(src: &str, path: &'p Path) -> Result<Scan<'p>, IoError> {
    let mut scan = Scan {
        path,
        states: Vec::new(),
        state_index: HashMap::new(),
        nodes: Vec::new(),
        node_pos: Vec::new(),
        edges: Vec::new(),
        labels: Interner::default(),
        starts: Vec::new(),
        defaults: vec![(NodeAttrs::default(), EdgeDefaults { label: LabelRef::NONE, input: NONE })],
        kind: None,
        inputs: None,
        outputs: None,
        episodes: None,
        closing: Pos::default(),
        number: String::new(),
    };
    parse::parse(src, &mut scan).map_err(|e| IoError::new(path, e.location().clone(), e.message()))?;
    scan.closing = last_brace(src);
    Ok(scan)
}

/// The place of the last `}` in `src` (the end of the graph), found without a second parse.
fn last_brace(src: &str) -> Pos {
    let Some(at) = src.rfind('}') else { return Pos::default() };
    let before = &src[..at];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().unwrap_or("").chars().count() + 1;
    Pos { line: line as u32, col: col as u32 }
}

pub(crate) fn build(scan: &Scan, opts: &DotReadOptions) -> Result<AnyModel, IoError> {
    let path = scan.path;
    // The initial state.
    let initial = match scan.starts.as_slice() {
        [] => {
            return Err(scan.err(
                scan.closing,
                "no initial state: expected an edge `__start0 -> STATE` marking the start state (AALpy's convention)",
            ));
        }
        [(_, s, pos)] => match scan.state_index.get(s.as_str()) {
            Some(&i) => StateId(i),
            None => {
                return Err(scan
                    .err(*pos, format!("unknown start state `{s}`: it has no node and no transitions in this file")))
            }
        },
        [(m0, s0, _), (m, s, pos), ..] => {
            return Err(scan.err(
                *pos,
                format!("a second start edge `{m} -> {s}`: the start state is already `{s0}` (from `{m0}`)"),
            ))
        }
    };

    // A file enap wrote with its alphabets declared is read exactly; others by AALpy's conventions.
    let declared_kind = match &scan.kind {
        Some((k, pos)) => Some(k.parse::<DotModelType>().map_err(|e| scan.err(*pos, format!("`{META_KIND}`: {e}")))?),
        None => None,
    };
    let ty = match (opts.kind, declared_kind) {
        (Some(t), Some(d)) if t != d => {
            let pos = scan.kind.as_ref().map(|k| k.1).unwrap_or_default();
            return Err(scan.err(pos, format!("the file declares `{META_KIND}={d}`, but --type asks for {t}")));
        }
        (Some(t), _) | (None, Some(t)) => t,
        (None, None) => detect(scan)?,
    };
    let declared = match declared_kind {
        Some(_) => Some(Declared {
            inputs: declared_alphabet(path, &scan.inputs, META_INPUTS)?,
            outputs: declared_alphabet(path, &scan.outputs, META_OUTPUTS)?,
        }),
        None => None,
    };
    let exact = declared.is_some();

    // Each distinct (label, enap_input) is parsed once; a probabilistic type reads the
    // probability of a label kept as head and number from the edge, so the head is parsed once.
    let probabilistic = matches!(ty, DotModelType::Mdp | DotModelType::Smm);
    let mut parsed: HashMap<(u32, bool, u64, u32), usize> = HashMap::new();
    let mut labels: Vec<EdgeLabel> = Vec::new();
    let mut edge_label: Vec<u32> = Vec::with_capacity(scan.edges.len());
    for e in &scan.edges {
        let l = e.label;
        let number = if l.split() && !probabilistic { l.prob.to_bits() } else { 0 };
        let key = (l.text, l.split(), number, if exact { e.input } else { NONE });
        let idx = match parsed.get(&key) {
            Some(&i) => i,
            None => {
                labels.push(parse_label(scan, e, ty, declared.as_ref())?);
                parsed.insert(key, labels.len() - 1);
                labels.len() - 1
            }
        };
        edge_label.push(idx as u32);
    }
    drop(parsed);

    let inputs = match &declared {
        Some(d) => d.inputs.clone(),
        None => sorted_alphabet(labels.iter().flat_map(|l| l.inputs.iter())),
    };
    let n = scan.states.len();
    let k = inputs.len();
    crate::io::check_table_size(n, k, scan.edges.len()).map_err(|m| IoError::new(path, Location::File, m))?;
    let model_err = |e: crate::automata::ModelError| IoError::new(path, Location::File, e.to_string());
    let node_err = |s: usize, msg: String| scan.err(scan.node_pos[s].0, msg);
    let name = |s: usize| &*scan.states[s];
    // Input indices of each distinct label.
    let label_inputs: Vec<Vec<SymbolIdx>> = labels
        .iter()
        .map(|l| l.inputs.iter().map(|i| inputs.index_of(i).expect("input is in the alphabet")).collect())
        .collect();

    match ty {
        DotModelType::Dfa | DotModelType::Moore | DotModelType::Mealy => {
            let moore_states: Vec<(String, String)> = if ty == DotModelType::Moore {
                (0..n)
                    .map(|s| {
                        let label = scan.nodes[s].label.as_deref().ok_or_else(|| {
                            let id = name(s);
                            node_err(s, format!("state {id} has no label; expected `label=\"{id}|OUTPUT\"`"))
                        })?;
                        Ok(match split_record(label, exact) {
                            Some((nm, o)) => (nm, o),
                            None if exact => (name(s).to_string(), label.to_string()),
                            None => (name(s).to_string(), label.trim().to_string()),
                        })
                    })
                    .collect::<Result<_, IoError>>()?
            } else {
                Vec::new()
            };
            let outputs = match &declared {
                Some(d) => d.outputs.clone(),
                None => {
                    let edge_outputs = labels.iter().filter_map(|l| l.output.as_ref());
                    sorted_alphabet(edge_outputs.chain(moore_states.iter().map(|(_, o)| o)))
                }
            };
            let label_outputs: Vec<Option<SymbolIdx>> =
                labels.iter().map(|l| l.output.as_ref().and_then(|o| outputs.index_of(o))).collect();
            let mut table: Vec<Option<(StateId, Option<SymbolIdx>)>> = vec![None; n * k];
            for (e, &li) in scan.edges.iter().zip(&edge_label) {
                let (f, t) = (e.from as usize, StateId(e.to));
                let o = label_outputs[li as usize];
                for &i in &label_inputs[li as usize] {
                    let slot = &mut table[f * k + i.index()];
                    match slot {
                        Some(prev) if *prev != (t, o) => {
                            return Err(scan.err(
                                e.pos,
                                format!(
                                    "state {} has a second transition on input `{}` (to {}), but a {} must be \
                                     deterministic{}",
                                    name(f),
                                    inputs.symbol(i),
                                    name(t.index()),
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
            // Names: the node ids, or (files enap wrote) the labels, which hold them exactly.
            let names: Vec<String> = match ty {
                DotModelType::Moore if exact => moore_states.iter().map(|(nm, _)| nm.clone()).collect(),
                DotModelType::Dfa | DotModelType::Mealy if exact => {
                    (0..n).map(|s| scan.nodes[s].label.as_deref().unwrap_or(name(s)).to_string()).collect()
                }
                _ => scan.states.iter().map(|s| s.to_string()).collect(),
            };
            let successors = |table: Vec<Option<(StateId, Option<SymbolIdx>)>>| {
                table.into_iter().map(|t| t.map(|(t, _)| t)).collect::<Vec<_>>()
            };
            match ty {
                DotModelType::Dfa => {
                    let accepting = scan.nodes.iter().map(is_accepting).collect();
                    Dfa::from_parts(inputs, initial, accepting, successors(table), names)
                        .map(AnyModel::Dfa)
                        .map_err(model_err)
                }
                DotModelType::Moore => {
                    let mut outs = Vec::with_capacity(n);
                    for (s, (_, o)) in moore_states.iter().enumerate() {
                        match outputs.index_of(o) {
                            Some(i) => outs.push(i),
                            None => {
                                return Err(node_err(
                                    s,
                                    format!("output `{o}` of state {} is not declared in `{META_OUTPUTS}`", name(s)),
                                ))
                            }
                        }
                    }
                    Moore::from_parts(inputs, outputs, initial, outs, successors(table), names)
                        .map(AnyModel::Moore)
                        .map_err(model_err)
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
            let state_labels: Vec<&str> = if ty == DotModelType::Mdp {
                (0..n)
                    .map(|s| {
                        scan.nodes[s].label.as_deref().ok_or_else(|| {
                            node_err(
                                s,
                                format!("state {} has no label; an MDP state needs `label=\"OUTPUT\"`", name(s)),
                            )
                        })
                    })
                    .collect::<Result<_, _>>()?
            } else {
                Vec::new()
            };
            let outputs = match &declared {
                Some(d) => d.outputs.clone(),
                None if ty == DotModelType::Mdp => {
                    let owned: Vec<String> = state_labels.iter().map(|s| s.to_string()).collect();
                    sorted_alphabet(owned.iter())
                }
                None => sorted_alphabet(labels.iter().filter_map(|l| l.output.as_ref())),
            };
            let mut states: Vec<PmmState> = Vec::with_capacity(n);
            let mut state_output: Vec<Option<SymbolIdx>> = Vec::new();
            #[allow(clippy::needless_range_loop)] // `s` indexes four tables
            for s in 0..n {
                let node = &scan.nodes[s];
                let props = if ty == DotModelType::Mdp {
                    split_props(state_labels[s], "__")
                } else if let (true, Some(p)) = (exact, node.props.as_deref()) {
                    serde_json::from_str::<Vec<String>>(p).map_err(|e| {
                        node_err(s, format!("`{META_PROPS}` must be a JSON array of strings (as enap writes it): {e}"))
                    })?
                } else {
                    node.xlabel
                        .as_deref()
                        .map(|x| split_props(x.trim().trim_start_matches('{').trim_end_matches('}'), ","))
                        .unwrap_or_default()
                };
                let label = match (exact, ty, node.label.as_deref()) {
                    (true, DotModelType::Smm, Some(l)) => l.to_string(),
                    _ => name(s).to_string(),
                };
                if ty == DotModelType::Mdp {
                    let o = outputs.index_of(&state_labels[s].to_string());
                    if o.is_none() {
                        return Err(node_err(
                            s,
                            format!(
                                "output `{}` of state {} is not declared in `{META_OUTPUTS}`",
                                state_labels[s],
                                name(s)
                            ),
                        ));
                    }
                    state_output.push(o);
                }
                states.push(PmmState { label, props });
            }
            let label_outputs: Vec<Option<SymbolIdx>> =
                labels.iter().map(|l| l.output.as_ref().and_then(|o| outputs.index_of(o))).collect();
            let mut dist: Vec<Vec<PmmBranch>> = vec![Vec::new(); n * k];
            let mut first_edge: Vec<u32> = vec![NONE; n * k];
            for (ei, (e, &li)) in scan.edges.iter().zip(&edge_label).enumerate() {
                let (f, t) = (e.from as usize, StateId(e.to));
                let prob = match e.label.split() {
                    true => e.label.prob,
                    false => labels[li as usize].prob.expect("probabilistic labels have a probability"),
                };
                if !(prob > 0.0 && prob <= 1.0 + PROB_SUM_TOLERANCE) {
                    return Err(scan.err(e.pos, format!("probability {prob} is not in (0, 1]")));
                }
                let output = match ty {
                    DotModelType::Mdp => state_output[t.index()],
                    _ => label_outputs[li as usize],
                };
                let i = label_inputs[li as usize][0];
                let cell = f * k + i.index();
                if first_edge[cell] == NONE {
                    first_edge[cell] = ei as u32;
                }
                dist[cell].push(PmmBranch { output, to: t, prob, stats: None });
            }
            // Check cells in file order, so the error names the earliest bad edge.
            let mut order: Vec<usize> = (0..dist.len()).filter(|&c| first_edge[c] != NONE).collect();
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
                let e = &scan.edges[first_edge[cell] as usize];
                let input = SymbolIdx((cell % k) as u32);
                let lines: Vec<String> = scan
                    .edges
                    .iter()
                    .zip(&edge_label)
                    .filter(|(x, &li)| x.from == e.from && label_inputs[li as usize][0] == input)
                    .map(|(x, _)| x.pos.line.to_string())
                    .collect();
                return Err(scan.err(
                    e.pos,
                    format!(
                        "the probabilities of state {} on input `{}` sum to {sum}, expected 1 (edges on lines {}); \
                         pass --normalize to divide them by their sum",
                        name(e.from as usize),
                        inputs.symbol(input),
                        lines.join(", ")
                    ),
                ));
            }
            let episodes = json_list(path, &scan.episodes, META_EPISODES)?.unwrap_or_default();
            Pmm::from_parts(inputs, outputs, initial, states, dist)
                .map(|m| AnyModel::Pmm(m.with_episode_ids(episodes)))
                .map_err(model_err)
        }
    }
}

/// The propositions in `s`, split at `sep` when that is lossless (no empty or padded part),
/// so that joining them gives `s` back; else `s` itself is the one proposition.
pub(crate) fn split_props(s: &str, sep: &str) -> Vec<String> {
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
