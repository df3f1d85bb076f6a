//! The JSON reader: typed, streaming visitors that build the model while serde_json parses, with
//! no intermediate `Value` tree, so reading a file costs little more than the model it holds.
//!
//! The visitors keep the JSON path of the value at hand (`$.transitions[3].prob`) and name it in
//! every error, with the line and column serde_json was at. Fields may come in any order; a file
//! whose fields come in an order the stream cannot follow (transitions before the states they
//! name, say) is read a second time as a `Value` and its fields visited in dependency order.

use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;
use std::path::Path;

use serde::de::{self, DeserializeSeed, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde_json::Value;

use super::FORMAT_VERSION;
use crate::automata::{
    Alphabet, AnyModel, Dfa, EdgeStats, Mealy, Moore, Pmm, PmmBranch, PmmState, Provenance, StateId, SymbolIdx,
    PROB_SUM_TOLERANCE,
};
use crate::io::{IoError, Location};

/// One step of a JSON path.
#[derive(Clone, Copy, Debug)]
enum Seg {
    Key(&'static str),
    Index(usize),
}

/// What the visitors share: the file, the path of the value at hand, and the first failure.
struct Ctx<'p> {
    file: &'p Path,
    at: RefCell<Vec<Seg>>,
    /// The JSON path and message of a failure the visitors found (serde_json only carries the
    /// position back).
    failure: RefCell<Option<(String, String)>>,
    /// Set when a field came before one it needs: the caller then reads the file as a tree.
    out_of_order: RefCell<bool>,
}

impl<'p> Ctx<'p> {
    fn new(file: &'p Path) -> Self {
        Self { file, at: RefCell::new(Vec::new()), failure: RefCell::new(None), out_of_order: RefCell::new(false) }
    }
    fn push(&self, s: Seg) {
        self.at.borrow_mut().push(s);
    }
    fn pop(&self) {
        self.at.borrow_mut().pop();
    }
    fn path(&self) -> String {
        render(&self.at.borrow())
    }
    /// Records a failure at the current path; the returned error stops serde_json.
    fn fail<E: de::Error>(&self, msg: impl Into<String>) -> E {
        self.fail_at(self.path(), msg)
    }
    /// Records a failure at the current path's field `key`.
    fn fail_in<E: de::Error>(&self, key: &str, msg: impl Into<String>) -> E {
        self.fail_at(format!("{}.{key}", self.path()), msg)
    }
    fn fail_at<E: de::Error>(&self, at: String, msg: impl Into<String>) -> E {
        let msg = msg.into();
        let mut f = self.failure.borrow_mut();
        if f.is_none() {
            *f = Some((at, msg.clone()));
        }
        E::custom(msg)
    }
    /// An error found after parsing (no position).
    fn post(&self, at: impl Into<String>, msg: impl Into<String>) -> IoError {
        IoError::new(self.file, Location::JsonPath(at.into()), msg)
    }
    /// The error to report for a serde_json error: the visitors' own failure (path, message and
    /// position), or the syntax error with the path where it happened.
    fn error(&self, e: serde_json::Error) -> IoError {
        let pos = if e.line() > 0 { format!(" (line {}, column {})", e.line(), e.column()) } else { String::new() };
        if let Some((at, msg)) = self.failure.borrow_mut().take() {
            return IoError::new(self.file, Location::JsonPath(at), format!("{msg}{pos}"));
        }
        if e.is_io() {
            return IoError::new(self.file, Location::File, format!("cannot read the file: {e}"));
        }
        let what = if e.is_eof() { "the file ends too early (is it truncated?)" } else { "invalid JSON" };
        let at = self.path();
        let inside = if at == "$" { String::new() } else { format!(" (in {at})") };
        IoError::new(self.file, Location::Line { line: e.line(), column: e.column() }, format!("{what}: {e}{inside}"))
    }
}

fn render(segs: &[Seg]) -> String {
    use fmt::Write as _;
    let mut s = String::from("$");
    for seg in segs {
        let _ = match seg {
            Seg::Key(k) => write!(s, ".{k}"),
            Seg::Index(i) => write!(s, "[{i}]"),
        };
    }
    s
}

/// A scalar as the visitors see it, before its kind is checked.
#[derive(Clone, Copy)]
enum Got<'a> {
    Null,
    Bool(bool),
    U(u64),
    I(i64),
    F(f64),
    Str(&'a str),
    Array,
    Object,
}

impl Got<'_> {
    fn kind(&self) -> &'static str {
        match self {
            Got::Null => "null",
            Got::Bool(_) => "a boolean",
            Got::U(_) | Got::I(_) | Got::F(_) => "a number",
            Got::Str(_) => "a string",
            Got::Array => "an array",
            Got::Object => "an object",
        }
    }
}

fn expected(what: &str, got: Got) -> String {
    format!("expected {what}, found {}", got.kind())
}

fn uint(g: Got) -> Result<u64, String> {
    match g {
        Got::U(x) => Ok(x),
        other => Err(expected("a non-negative integer", other)),
    }
}

fn number(g: Got) -> Result<f64, String> {
    match g {
        Got::U(x) => Ok(x as f64),
        Got::I(x) => Ok(x as f64),
        Got::F(x) => Ok(x),
        other => Err(expected("a number", other)),
    }
}

fn boolean(g: Got) -> Result<bool, String> {
    match g {
        Got::Bool(b) => Ok(b),
        other => Err(expected("a boolean", other)),
    }
}

fn string(g: Got) -> Result<String, String> {
    match g {
        Got::Str(s) => Ok(s.to_string()),
        other => Err(expected("a string", other)),
    }
}

/// A JSON value of some expected shape, read by one visitor that reports a wrong kind itself
/// ("expected an array, found a string") at the current path.
trait Node<'de>: Sized {
    type Out;
    /// What the node expects, for errors ("an array").
    const WANT: &'static str;
    /// A scalar (or the marker of an array or object the node does not take).
    fn scalar(self, g: Got) -> Result<Self::Out, String> {
        Err(expected(Self::WANT, g))
    }
    fn array<A: SeqAccess<'de>>(self, ctx: &Ctx, _a: A) -> Result<Self::Out, A::Error> {
        let g = Got::Array;
        self.scalar(g).map_err(|m| ctx.fail(m))
    }
    fn object<A: MapAccess<'de>>(self, ctx: &Ctx, _a: A) -> Result<Self::Out, A::Error> {
        let g = Got::Object;
        self.scalar(g).map_err(|m| ctx.fail(m))
    }
}

/// Reads a [`Node`] (the seed), reporting failures through the context.
struct Read<'c, 'p, N> {
    ctx: &'c Ctx<'p>,
    node: N,
}

impl<'de, N: Node<'de>> DeserializeSeed<'de> for Read<'_, '_, N> {
    type Value = N::Out;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<N::Out, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de, N: Node<'de>> Visitor<'de> for Read<'_, '_, N> {
    type Value = N::Out;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(N::WANT)
    }
    fn visit_unit<E: de::Error>(self) -> Result<N::Out, E> {
        self.node.scalar(Got::Null).map_err(|m| self.ctx.fail(m))
    }
    fn visit_none<E: de::Error>(self) -> Result<N::Out, E> {
        self.visit_unit()
    }
    fn visit_bool<E: de::Error>(self, v: bool) -> Result<N::Out, E> {
        self.node.scalar(Got::Bool(v)).map_err(|m| self.ctx.fail(m))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<N::Out, E> {
        self.node.scalar(Got::U(v)).map_err(|m| self.ctx.fail(m))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<N::Out, E> {
        self.node.scalar(Got::I(v)).map_err(|m| self.ctx.fail(m))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<N::Out, E> {
        self.node.scalar(Got::F(v)).map_err(|m| self.ctx.fail(m))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<N::Out, E> {
        self.node.scalar(Got::Str(v)).map_err(|m| self.ctx.fail(m))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, a: A) -> Result<N::Out, A::Error> {
        self.node.array(self.ctx, a)
    }
    fn visit_map<A: MapAccess<'de>>(self, a: A) -> Result<N::Out, A::Error> {
        self.node.object(self.ctx, a)
    }
}

/// A scalar read by a function of what was found.
struct Scalar<F>(F);

impl<'de, T, F: FnOnce(Got) -> Result<T, String>> Node<'de> for Scalar<F> {
    type Out = T;
    const WANT: &'static str = "a value";
    fn scalar(self, g: Got) -> Result<T, String> {
        (self.0)(g)
    }
}

/// Reads the next element of `a` with `node`, the path showing `[i]` meanwhile; `None` at the
/// end of the array.
fn element<'de, A: SeqAccess<'de>, N: Node<'de>>(
    ctx: &Ctx,
    a: &mut A,
    i: usize,
    node: N,
) -> Result<Option<N::Out>, A::Error> {
    ctx.push(Seg::Index(i));
    let x = a.next_element_seed(Read { ctx, node })?;
    ctx.pop();
    Ok(x)
}

/// Reads the value of the current map entry (field `key`) with `node`.
fn entry<'de, A: MapAccess<'de>, N: Node<'de>>(
    ctx: &Ctx,
    a: &mut A,
    key: &'static str,
    node: N,
) -> Result<N::Out, A::Error> {
    ctx.push(Seg::Key(key));
    let x = a.next_value_seed(Read { ctx, node })?;
    ctx.pop();
    Ok(x)
}

/// An array of scalars, each handed to `f` with its index.
struct Scalars<F>(F);

impl<'de, F: FnMut(usize, Got) -> Result<(), String>> Node<'de> for Scalars<F> {
    type Out = ();
    const WANT: &'static str = "an array";
    fn array<A: SeqAccess<'de>>(mut self, ctx: &Ctx, mut a: A) -> Result<(), A::Error> {
        let mut i = 0;
        while element(ctx, &mut a, i, Scalar(|g: Got| (self.0)(i, g)))?.is_some() {
            i += 1;
        }
        Ok(())
    }
}

/// An array of strings; `null` reads as empty when `null_ok`.
struct Strings {
    null_ok: bool,
}

impl<'de> Node<'de> for Strings {
    type Out = Vec<String>;
    const WANT: &'static str = "an array";
    fn scalar(self, g: Got) -> Result<Vec<String>, String> {
        match g {
            Got::Null if self.null_ok => Ok(Vec::new()),
            other => Err(expected(Self::WANT, other)),
        }
    }
    fn array<A: SeqAccess<'de>>(self, ctx: &Ctx, a: A) -> Result<Vec<String>, A::Error> {
        let mut out = Vec::new();
        Scalars(|_, g: Got| string(g).map(|s| out.push(s))).array(ctx, a)?;
        Ok(out)
    }
}

/// An array of numbers.
struct Numbers;

impl<'de> Node<'de> for Numbers {
    type Out = Vec<f64>;
    const WANT: &'static str = "an array";
    fn array<A: SeqAccess<'de>>(self, ctx: &Ctx, a: A) -> Result<Vec<f64>, A::Error> {
        let mut out = Vec::new();
        Scalars(|_, g: Got| number(g).map(|x| out.push(x))).array(ctx, a)?;
        Ok(out)
    }
}

/// An alphabet: distinct strings.
struct SymbolList {
    key: &'static str,
}

impl<'de> Node<'de> for SymbolList {
    type Out = Symbols;
    const WANT: &'static str = "an array";
    fn array<A: SeqAccess<'de>>(self, ctx: &Ctx, a: A) -> Result<Symbols, A::Error> {
        let mut out = Symbols::default();
        let key = self.key;
        Scalars(|_, g: Got| {
            let s = string(g)?;
            if out.index.contains_key(&s) {
                return Err(format!("symbol `{s}` appears twice in `{key}`"));
            }
            out.index.insert(s.clone(), out.alphabet.len() as u32);
            out.alphabet.insert(s);
            Ok(())
        })
        .array(ctx, a)?;
        Ok(out)
    }
}

/// An edge's provenance: `[[episode, step], ...]`.
struct ProvenanceList;

impl<'de> Node<'de> for ProvenanceList {
    type Out = Vec<Provenance>;
    const WANT: &'static str = "an array";
    fn array<A: SeqAccess<'de>>(self, ctx: &Ctx, mut a: A) -> Result<Vec<Provenance>, A::Error> {
        let mut out = Vec::new();
        while let Some(p) = element(ctx, &mut a, out.len(), Pair)? {
            out.push(p);
        }
        Ok(out)
    }
}

/// One `[episode, step]` pair.
struct Pair;

impl<'de> Node<'de> for Pair {
    type Out = Provenance;
    const WANT: &'static str = "an array";
    fn array<A: SeqAccess<'de>>(self, ctx: &Ctx, mut a: A) -> Result<Provenance, A::Error> {
        let mut xs = [0u64; 2];
        let mut n = 0;
        while let Some(x) = element(ctx, &mut a, n, Scalar(uint))? {
            if n < 2 {
                xs[n] = x;
            }
            n += 1;
        }
        if n != 2 {
            return Err(ctx.fail("expected a pair [episode, step]"));
        }
        let (Ok(episode), Ok(step)) = (u32::try_from(xs[0]), u32::try_from(xs[1])) else {
            return Err(ctx.fail("episode and step must fit in 32 bits"));
        };
        Ok(Provenance { episode, step })
    }
}

/// Reads an object key as its index in `keys` (`None`: a key the reader ignores).
struct KeySeed(&'static [&'static str]);

impl<'de> DeserializeSeed<'de> for KeySeed {
    type Value = Option<usize>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Option<usize>, D::Error> {
        d.deserialize_str(self)
    }
}

impl<'de> Visitor<'de> for KeySeed {
    type Value = Option<usize>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a field name")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Option<usize>, E> {
        Ok(self.0.iter().position(|k| *k == v))
    }
}

/// The model types of the format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Dfa,
    Mealy,
    Moore,
    Pmm,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Dfa => "dfa",
            Kind::Mealy => "mealy",
            Kind::Moore => "moore",
            Kind::Pmm => "pmm",
        }
    }
}

/// An alphabet with a lookup by `&str`.
#[derive(Default)]
struct Symbols {
    alphabet: Alphabet<String>,
    index: HashMap<String, u32>,
}

impl Symbols {
    fn find(&self, g: Got, which: &str) -> Result<u32, String> {
        match g {
            Got::Str(s) => self
                .index
                .get(s)
                .copied()
                .ok_or_else(|| format!("unknown {which} `{s}`: it is not listed in `$.{which}s`")),
            other => Err(expected("a string", other)),
        }
    }
}

/// The states read so far: ids (dense `0..n` without a map, the writer's layout), labels and
/// the type's per-state fields.
#[derive(Default)]
struct States {
    /// `Some` once an id was not the next of `0, 1, 2, ...`.
    index: Option<HashMap<u64, u32>>,
    labels: Vec<String>,
    accepting: Vec<bool>,
    outputs: Vec<SymbolIdx>,
    props: Vec<Vec<String>>,
}

impl States {
    fn add_id(&mut self, id: u64) -> Result<(), String> {
        let n = self.labels.len() as u64;
        if self.index.is_none() && id == n {
            return Ok(());
        }
        let index = self.index.get_or_insert_with(|| (0..n).map(|i| (i, i as u32)).collect());
        if index.insert(id, n as u32).is_some() {
            return Err(format!("state id {id} is used twice"));
        }
        Ok(())
    }
    fn find(&self, id: u64) -> Option<u32> {
        match &self.index {
            None => (id < self.labels.len() as u64).then_some(id as u32),
            Some(m) => m.get(&id).copied(),
        }
    }
    fn resolve(&self, g: Got) -> Result<u32, String> {
        let id = uint(g)?;
        self.find(id).ok_or_else(|| format!("unknown state id {id}: no state in `$.states` has it"))
    }
}

/// No output (a PMM edge with `"output": null`).
const NO_OUTPUT: u32 = u32::MAX;

/// One transition as read, before the tables are built.
struct Raw {
    from: u32,
    input: u32,
    to: u32,
    output: u32,
    prob: f64,
    stats: Option<Box<EdgeStats>>,
}

/// The top-level fields, in the order they are needed.
const FIELDS: &[&str] = &["format", "version", "inputs", "outputs", "episodes", "states", "initial", "transitions"];
const F_FORMAT: usize = 0;
const F_VERSION: usize = 1;
const F_INPUTS: usize = 2;
const F_OUTPUTS: usize = 3;
const F_EPISODES: usize = 4;
const F_STATES: usize = 5;
const F_INITIAL: usize = 6;
const F_TRANSITIONS: usize = 7;

/// Everything read so far.
#[derive(Default)]
struct Builder {
    kind: Option<Kind>,
    seen: [bool; 8],
    initial: Option<u64>,
    inputs: Option<Symbols>,
    outputs: Option<Symbols>,
    episodes: Option<Vec<String>>,
    states: Option<States>,
    transitions: Vec<Raw>,
}

impl Builder {
    /// Whether field `f` can be read now (what it refers to was read before it).
    fn ready(&self, f: usize) -> bool {
        match f {
            F_STATES => self.kind.is_some() && (self.kind != Some(Kind::Moore) || self.outputs.is_some()),
            F_TRANSITIONS => {
                self.kind.is_some()
                    && self.states.is_some()
                    && self.inputs.is_some()
                    && (matches!(self.kind, Some(Kind::Dfa | Kind::Moore)) || self.outputs.is_some())
            }
            _ => true,
        }
    }

    /// Reads top-level field `f` from `d`.
    fn field<'de, D: Deserializer<'de>>(&mut self, ctx: &Ctx, f: usize, d: D) -> Result<(), D::Error> {
        ctx.push(Seg::Key(FIELDS[f]));
        self.seen[f] = true;
        match f {
            F_FORMAT => {
                let kind = Read {
                    ctx,
                    node: Scalar(|g: Got| match g {
                        Got::Str("enap.dfa") => Ok(Kind::Dfa),
                        Got::Str("enap.mealy") => Ok(Kind::Mealy),
                        Got::Str("enap.moore") => Ok(Kind::Moore),
                        Got::Str("enap.pmm") => Ok(Kind::Pmm),
                        Got::Str(other) => Err(format!(
                            "unknown format `{other}`: expected enap.dfa, enap.mealy, enap.moore or enap.pmm"
                        )),
                        other => Err(expected("a string", other)),
                    }),
                }
                .deserialize(d)?;
                self.kind = Some(kind);
            }
            F_VERSION => {
                Read {
                    ctx,
                    node: Scalar(|g: Got| match uint(g)? {
                        FORMAT_VERSION => Ok(()),
                        v => Err(format!("unsupported version {v}: this enap reads version {FORMAT_VERSION}")),
                    }),
                }
                .deserialize(d)?;
            }
            F_INPUTS => self.inputs = Some(Read { ctx, node: SymbolList { key: "inputs" } }.deserialize(d)?),
            F_OUTPUTS => {
                if self.kind == Some(Kind::Dfa) {
                    <IgnoredAny as de::Deserialize>::deserialize(d)?;
                } else {
                    self.outputs = Some(Read { ctx, node: SymbolList { key: "outputs" } }.deserialize(d)?);
                }
            }
            F_EPISODES => self.episodes = Some(Read { ctx, node: Strings { null_ok: true } }.deserialize(d)?),
            F_INITIAL => self.initial = Some(Read { ctx, node: Scalar(uint) }.deserialize(d)?),
            F_STATES => {
                let n = Read { ctx, node: StateList { b: self } }.deserialize(d)?;
                if n == 0 {
                    return Err(ctx.fail("a model needs at least one state"));
                }
            }
            _ => Read { ctx, node: TransitionList { b: self } }.deserialize(d)?,
        }
        ctx.pop();
        Ok(())
    }

    /// The first required field that was not read, in the format's order.
    fn missing(&self, upto: usize) -> Option<&'static str> {
        (0..upto.min(FIELDS.len()))
            .filter(|&f| f != F_EPISODES && !(f == F_OUTPUTS && self.kind == Some(Kind::Dfa)))
            .find(|&f| !self.seen[f])
            .map(|f| FIELDS[f])
    }
}

/// The `states` array.
struct StateList<'b> {
    b: &'b mut Builder,
}

impl<'de> Node<'de> for StateList<'_> {
    type Out = usize;
    const WANT: &'static str = "an array";
    fn array<A: SeqAccess<'de>>(self, ctx: &Ctx, mut a: A) -> Result<usize, A::Error> {
        let b = self.b;
        let mut st = States::default();
        let mut i = 0;
        while element(
            ctx,
            &mut a,
            i,
            StateNode { kind: b.kind.expect("ready"), outputs: b.outputs.as_ref(), st: &mut st },
        )?
        .is_some()
        {
            i += 1;
        }
        b.states = Some(st);
        Ok(i)
    }
}

const STATE_KEYS: &[&str] = &["id", "label", "accepting", "output", "props"];

/// One state object.
struct StateNode<'a> {
    kind: Kind,
    outputs: Option<&'a Symbols>,
    st: &'a mut States,
}

impl<'de> Node<'de> for StateNode<'_> {
    type Out = ();
    const WANT: &'static str = "an object";
    fn object<A: MapAccess<'de>>(self, ctx: &Ctx, mut a: A) -> Result<(), A::Error> {
        let (mut id, mut label, mut accepting, mut output, mut props) = (None, None, None, None, None);
        while let Some(k) = a.next_key_seed(KeySeed(STATE_KEYS))? {
            match (k, self.kind) {
                (Some(0), _) => id = Some(entry(ctx, &mut a, "id", Scalar(uint))?),
                (Some(1), _) => label = Some(entry(ctx, &mut a, "label", Scalar(string))?),
                (Some(2), Kind::Dfa) => accepting = Some(entry(ctx, &mut a, "accepting", Scalar(boolean))?),
                (Some(3), Kind::Moore) => {
                    let outs = self.outputs.expect("ready");
                    output = Some(entry(ctx, &mut a, "output", Scalar(|g: Got| outs.find(g, "output")))?);
                }
                (Some(4), Kind::Pmm) => props = Some(entry(ctx, &mut a, "props", Strings { null_ok: true })?),
                _ => {
                    a.next_value::<IgnoredAny>()?;
                }
            }
        }
        let st = self.st;
        let Some(id) = id else { return Err(ctx.fail_in("id", "missing field `id`")) };
        st.add_id(id).map_err(|m| ctx.fail_in::<A::Error>("id", m))?;
        st.labels.push(label.unwrap_or_else(|| format!("s{id}")));
        match self.kind {
            Kind::Dfa => {
                st.accepting.push(accepting.ok_or_else(|| ctx.fail_in("accepting", "missing field `accepting`"))?)
            }
            Kind::Moore => {
                st.outputs.push(SymbolIdx(output.ok_or_else(|| ctx.fail_in("output", "missing field `output`"))?))
            }
            Kind::Pmm => st.props.push(props.unwrap_or_default()),
            Kind::Mealy => {}
        }
        Ok(())
    }
}

/// The `transitions` array.
struct TransitionList<'b> {
    b: &'b mut Builder,
}

impl<'de> Node<'de> for TransitionList<'_> {
    type Out = ();
    const WANT: &'static str = "an array";
    fn array<A: SeqAccess<'de>>(self, ctx: &Ctx, mut a: A) -> Result<(), A::Error> {
        let b = self.b;
        let (kind, states, inputs) =
            (b.kind.expect("ready"), b.states.as_ref().expect("ready"), b.inputs.as_ref().expect("ready"));
        let outputs = b.outputs.as_ref();
        let mut out = std::mem::take(&mut b.transitions);
        while let Some(t) = element(ctx, &mut a, out.len(), TransitionNode { kind, states, inputs, outputs })? {
            out.push(t);
        }
        b.transitions = out;
        Ok(())
    }
}

const TRANSITION_KEYS: &[&str] =
    &["from", "input", "output", "to", "prob", "count", "action_mean", "action_var", "nis", "provenance"];

/// One transition object.
struct TransitionNode<'a> {
    kind: Kind,
    states: &'a States,
    inputs: &'a Symbols,
    outputs: Option<&'a Symbols>,
}

impl<'de> Node<'de> for TransitionNode<'_> {
    type Out = Raw;
    const WANT: &'static str = "an object";
    fn object<A: MapAccess<'de>>(self, ctx: &Ctx, mut a: A) -> Result<Raw, A::Error> {
        let (kind, states, inputs) = (self.kind, self.states, self.inputs);
        let pmm = kind == Kind::Pmm;
        let (mut from, mut input, mut output, mut to, mut prob) = (None, None, None, None, None);
        let mut learned = false;
        let mut stats = EdgeStats::default();
        let mut has_var = false;
        while let Some(k) = a.next_key_seed(KeySeed(TRANSITION_KEYS))? {
            match k {
                Some(0) => from = Some(entry(ctx, &mut a, "from", Scalar(|g: Got| states.resolve(g)))?),
                Some(1) => input = Some(entry(ctx, &mut a, "input", Scalar(|g: Got| inputs.find(g, "input")))?),
                Some(2) if pmm || kind == Kind::Mealy => {
                    let outs = self.outputs.expect("ready");
                    output = Some(entry(
                        ctx,
                        &mut a,
                        "output",
                        Scalar(|g: Got| match g {
                            Got::Null if pmm => Ok(NO_OUTPUT),
                            g => outs.find(g, "output"),
                        }),
                    )?);
                }
                Some(3) => to = Some(entry(ctx, &mut a, "to", Scalar(|g: Got| states.resolve(g)))?),
                Some(4) if pmm => {
                    let p = entry(
                        ctx,
                        &mut a,
                        "prob",
                        Scalar(|g: Got| {
                            let p = number(g)?;
                            if p > 0.0 && p <= 1.0 + PROB_SUM_TOLERANCE {
                                Ok(p)
                            } else {
                                Err(format!("probability {p} is not in (0, 1]"))
                            }
                        }),
                    )?;
                    prob = Some(p);
                }
                Some(5) if pmm => {
                    learned = true;
                    stats.count = entry(ctx, &mut a, "count", Scalar(uint))?;
                }
                Some(6) if pmm => {
                    learned = true;
                    stats.action_mean = entry(ctx, &mut a, "action_mean", Numbers)?;
                }
                Some(7) if pmm => {
                    learned = true;
                    has_var = true;
                    stats.action_var = entry(ctx, &mut a, "action_var", Numbers)?;
                }
                Some(8) if pmm => {
                    learned = true;
                    let mut nis = Vec::new();
                    entry(
                        ctx,
                        &mut a,
                        "nis",
                        Scalars(|_, g: Got| inputs.find(g, "input").map(|x| nis.push(SymbolIdx(x)))),
                    )?;
                    stats.nis = nis;
                }
                Some(9) if pmm => {
                    learned = true;
                    stats.provenance = entry(ctx, &mut a, "provenance", ProvenanceList)?;
                }
                _ => {
                    a.next_value::<IgnoredAny>()?;
                }
            }
        }
        let missing = |key: &str| ctx.fail_in::<A::Error>(key, format!("missing field `{key}`"));
        let from = from.ok_or_else(|| missing("from"))?;
        let input = input.ok_or_else(|| missing("input"))?;
        let to = to.ok_or_else(|| missing("to"))?;
        let output = match kind {
            Kind::Mealy => output.ok_or_else(|| missing("output"))?,
            _ => output.unwrap_or(NO_OUTPUT),
        };
        let prob = if pmm { prob.ok_or_else(|| missing("prob"))? } else { 1.0 };
        if has_var && !stats.action_var.is_empty() && stats.action_var.len() != stats.action_mean.len() {
            return Err(ctx.fail_in(
                "action_var",
                format!("has {} entries but action_mean has {}", stats.action_var.len(), stats.action_mean.len()),
            ));
        }
        Ok(Raw { from, input, to, output, prob, stats: learned.then(|| Box::new(stats)) })
    }
}

/// The document object, read as it streams by.
struct DocNode<'b> {
    b: &'b mut Builder,
}

/// Reads top-level field `f` with the builder (the seed of a map value).
struct FieldSeed<'b, 'c, 'p> {
    b: &'b mut Builder,
    ctx: &'c Ctx<'p>,
    f: usize,
}

impl<'de> DeserializeSeed<'de> for FieldSeed<'_, '_, '_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        self.b.field(self.ctx, self.f, d)
    }
}

impl<'de> Node<'de> for DocNode<'_> {
    type Out = ();
    const WANT: &'static str = "an object";
    fn object<A: MapAccess<'de>>(self, ctx: &Ctx, mut a: A) -> Result<(), A::Error> {
        let b = self.b;
        while let Some(k) = a.next_key_seed(KeySeed(FIELDS))? {
            let Some(f) = k else {
                a.next_value::<IgnoredAny>()?;
                continue;
            };
            if b.seen[f] || !b.ready(f) {
                // A repeated field, or one that refers to a later one: read the file as a tree.
                *ctx.out_of_order.borrow_mut() = true;
                return Err(de::Error::custom("fields out of order"));
            }
            a.next_value_seed(FieldSeed { b, ctx, f })?;
        }
        Ok(())
    }
}

/// Builds the model once every field is read.
fn finish(ctx: &Ctx, b: Builder) -> Result<AnyModel, IoError> {
    if let Some(key) = b.missing(FIELDS.len()) {
        return Err(ctx.post(format!("$.{key}"), format!("missing field `{key}`")));
    }
    let kind = b.kind.expect("checked");
    let inputs = b.inputs.expect("checked").alphabet;
    let outputs = b.outputs.map(|o| o.alphabet).unwrap_or_default();
    let st = b.states.expect("checked");
    let initial = b.initial.expect("checked");
    let initial =
        StateId(st.find(initial).ok_or_else(|| {
            ctx.post("$.initial", format!("unknown state id {initial}: no state in `$.states` has it"))
        })?);
    let trans = b.transitions;
    let (n, k) = (st.labels.len(), inputs.len());
    crate::io::check_table_size(n, k, trans.len()).map_err(|m| ctx.post("$", m))?;
    let model_err = |e: crate::automata::ModelError| IoError::new(ctx.file, Location::File, e.to_string());
    let cell = |t: &Raw| t.from as usize * k + t.input as usize;

    if kind == Kind::Pmm {
        let episodes = b.episodes.unwrap_or_default();
        if !episodes.is_empty() {
            for (ti, t) in trans.iter().enumerate() {
                let prov = t.stats.as_ref().map_or(&[][..], |s| &s.provenance[..]);
                if let Some((j, p)) = prov.iter().enumerate().find(|(_, p)| p.episode as usize >= episodes.len()) {
                    return Err(ctx.post(
                        format!("$.transitions[{ti}].provenance[{j}]"),
                        format!("episode {} is past the {} ids of `episodes`", p.episode, episodes.len()),
                    ));
                }
            }
        }
        // Sums first, in cell order, so the error names the first bad (state, input).
        let mut sums = vec![0.0f64; n * k];
        let mut sizes = vec![0u32; n * k];
        for t in &trans {
            sums[cell(t)] += t.prob;
            sizes[cell(t)] += 1;
        }
        if let Some(c) = (0..n * k).find(|&c| sizes[c] > 0 && (sums[c] - 1.0).abs() > PROB_SUM_TOLERANCE) {
            let idx: Vec<usize> = (0..trans.len()).filter(|&i| cell(&trans[i]) == c).collect();
            let list: Vec<String> = idx.iter().map(|i| i.to_string()).collect();
            return Err(ctx.post(
                format!("$.transitions[{}].prob", idx[0]),
                format!(
                    "the probabilities of state {} on input `{}` sum to {}, expected 1 (transitions {})",
                    st.labels[c / k],
                    inputs.symbols()[c % k],
                    sums[c],
                    list.join(", ")
                ),
            ));
        }
        drop(sums);
        let mut dist: Vec<Vec<PmmBranch>> = sizes.iter().map(|&c| Vec::with_capacity(c as usize)).collect();
        drop(sizes);
        for t in trans {
            let output = (t.output != NO_OUTPUT).then_some(SymbolIdx(t.output));
            dist[t.from as usize * k + t.input as usize].push(PmmBranch {
                output,
                to: StateId(t.to),
                prob: t.prob,
                stats: t.stats,
            });
        }
        let states: Vec<PmmState> =
            st.labels.into_iter().zip(st.props).map(|(label, props)| PmmState { label, props }).collect();
        return Pmm::from_parts(inputs, outputs, initial, states, dist)
            .map(|m| AnyModel::Pmm(m.with_episode_ids(episodes)))
            .map_err(model_err);
    }

    // Deterministic models: one transition per (state, input).
    let mut table: Vec<Option<(StateId, SymbolIdx)>> = vec![None; n * k];
    for (ti, t) in trans.iter().enumerate() {
        let next = (StateId(t.to), SymbolIdx(if kind == Kind::Mealy { t.output } else { 0 }));
        let slot = &mut table[cell(t)];
        if slot.is_some_and(|prev| prev != next) {
            return Err(ctx.post(
                format!("$.transitions[{ti}]"),
                format!(
                    "state {} already has a transition on input `{}`; a {} must be deterministic",
                    st.labels[t.from as usize],
                    inputs.symbols()[t.input as usize],
                    kind.name()
                ),
            ));
        }
        *slot = Some(next);
    }
    drop(trans);
    let successors = |table: Vec<Option<(StateId, SymbolIdx)>>| table.into_iter().map(|t| t.map(|(t, _)| t)).collect();
    match kind {
        Kind::Dfa => Dfa::from_parts(inputs, initial, st.accepting, successors(table), st.labels)
            .map(AnyModel::Dfa)
            .map_err(model_err),
        Kind::Moore => Moore::from_parts(inputs, outputs, initial, st.outputs, successors(table), st.labels)
            .map(AnyModel::Moore)
            .map_err(model_err),
        _ => Mealy::from_parts(inputs, outputs, initial, table, st.labels).map(AnyModel::Mealy).map_err(model_err),
    }
}

/// What streaming gave: a model or an error, or the news that the fields are out of order.
enum Streamed {
    Done(Box<Result<AnyModel, IoError>>),
    OutOfOrder,
}

/// Reads a model from `de` as it streams by.
fn stream<'de, R: serde_json::de::Read<'de>>(de: &mut serde_json::Deserializer<R>, file: &Path) -> Streamed {
    let ctx = Ctx::new(file);
    let mut b = Builder::default();
    let r = Read { ctx: &ctx, node: DocNode { b: &mut b } }.deserialize(&mut *de).and_then(|()| de.end());
    if *ctx.out_of_order.borrow() {
        return Streamed::OutOfOrder;
    }
    Streamed::Done(Box::new(match r {
        Ok(()) => finish(&ctx, b),
        Err(e) => Err(ctx.error(e)),
    }))
}

/// Reads a model from a parsed tree, visiting the fields in dependency order (for files the
/// stream cannot follow).
fn from_tree(v: &Value, file: &Path) -> Result<AnyModel, IoError> {
    let ctx = Ctx::new(file);
    let Value::Object(doc) = v else {
        let got = match v {
            Value::Null => Got::Null,
            Value::Bool(b) => Got::Bool(*b),
            Value::Number(_) => Got::F(0.0),
            Value::String(_) => Got::Str(""),
            Value::Array(_) => Got::Array,
            Value::Object(_) => Got::Object,
        };
        return Err(ctx.post("$", expected("an object", got)));
    };
    let mut b = Builder::default();
    for (f, key) in FIELDS.iter().enumerate() {
        match doc.get(*key) {
            Some(x) => FieldSeed { b: &mut b, ctx: &ctx, f }.deserialize(x).map_err(|e| ctx.error(e))?,
            None => {
                if let Some(key) = b.missing(f + 1) {
                    return Err(ctx.post(format!("$.{key}"), format!("missing field `{key}`")));
                }
            }
        }
    }
    finish(&ctx, b)
}

fn syntax_error(e: serde_json::Error, file: &Path) -> IoError {
    Ctx::new(file).error(e)
}

/// Reads a model from JSON text; `path` only names the source in errors.
pub fn read_json(src: &str, path: &Path) -> Result<AnyModel, IoError> {
    // A UTF-8 byte-order mark (Windows editors write one) is not part of the text.
    let src = src.strip_prefix('\u{feff}').unwrap_or(src);
    match stream(&mut serde_json::Deserializer::from_str(src), path) {
        Streamed::Done(r) => *r,
        Streamed::OutOfOrder => {
            let v: Value = serde_json::from_str(src).map_err(|e| syntax_error(e, path))?;
            from_tree(&v, path)
        }
    }
}

/// Reads a model from a JSON file as it streams from the disk: the file is never held in
/// memory whole (unless its fields come in an order the stream cannot follow).
pub fn read_json_file(path: &Path) -> Result<AnyModel, IoError> {
    use std::io::BufRead;
    let cannot = |e: std::io::Error| IoError::new(path, Location::File, format!("cannot read the file: {e}"));
    let mut r = std::io::BufReader::with_capacity(1 << 20, std::fs::File::open(path).map_err(cannot)?);
    if r.fill_buf().map_err(cannot)?.starts_with("\u{feff}".as_bytes()) {
        r.consume(3);
    }
    match stream(&mut serde_json::Deserializer::from_reader(r), path) {
        Streamed::Done(res) => *res,
        Streamed::OutOfOrder => {
            let src = std::fs::read_to_string(path).map_err(cannot)?;
            read_json(&src, path)
        }
    }
}
