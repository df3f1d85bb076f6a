//! JSON for every model type, the format other tools (Python notebooks, web viewers) read.
//!
//! Every document starts with `"format"` (`enap.dfa`, `enap.mealy`, `enap.moore`, `enap.pmm`)
//! and `"version"` (currently 1), then `initial`, the alphabets, `states` and `transitions`,
//! always in this field order. The PMM schema is the one in the book's *Models and file formats* chapter; learned edges add
//! `count`, `action_mean`, `action_var`, `nis` and `provenance` (`[[episode, step], ...]`).
//! Transitions refer to states by their `id`; ids need not be `0..n`, but the writer uses that.
//!
//! The reader validates everything and names the offending place as a JSON path such as
//! `$.transitions[3].prob`.

use std::collections::HashMap;
use std::fmt::Display;
use std::path::Path;

use serde_json::{json, Map, Value};

use super::{AnyModel, IoError, Location};
use crate::automata::{
    Alphabet, DetMachine, Dfa, EdgeStats, MachineKind, Mealy, Moore, Pmm, PmmBranch, PmmState, Provenance, StateId,
    Symbol, SymbolIdx, PROB_SUM_TOLERANCE,
};

/// The version written in the `"version"` field, and the only one the reader accepts.
pub const FORMAT_VERSION: u64 = 1;

fn header(format: &str, initial: StateId) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("format".into(), json!(format));
    m.insert("version".into(), json!(FORMAT_VERSION));
    m.insert("initial".into(), json!(initial.0));
    m
}

fn strings<S: Display>(a: &[S]) -> Value {
    Value::Array(a.iter().map(|s| Value::String(s.to_string())).collect())
}

/// A DFA as JSON: states carry `accepting`.
pub fn dfa_to_json<I: Symbol + Display>(m: &Dfa<I>) -> Value {
    det_to_json(m, "enap.dfa", Some(("accepting", &|s| json!(m.is_accepting(s)))))
}

/// A Mealy machine as JSON: transitions carry `output`.
pub fn mealy_to_json<I: Symbol + Display, O: Symbol + Display>(m: &Mealy<I, O>) -> Value {
    det_to_json(m, "enap.mealy", None)
}

/// A Moore machine as JSON: states carry `output`.
pub fn moore_to_json<I: Symbol + Display, O: Symbol + Display>(m: &Moore<I, O>) -> Value {
    det_to_json(m, "enap.moore", Some(("output", &|s| json!(m.outputs().symbol(m.output_of(s)).to_string()))))
}

/// The document of a deterministic machine, written once for the three types: each state gets
/// `id`, `label` and the optional `state_field` (its key and value); each transition gets
/// `from`, `input`, its `output` when the machine has transition outputs (Mealy), and `to`.
/// A DFA has no `outputs` alphabet.
fn det_to_json<M>(m: &M, format: &str, state_field: Option<(&str, &dyn Fn(StateId) -> Value)>) -> Value
where
    M: DetMachine,
    M::Input: Display,
    M::Output: Display,
{
    let mut doc = header(format, m.initial());
    doc.insert("inputs".into(), strings(m.inputs().symbols()));
    if m.kind() != MachineKind::Dfa {
        doc.insert("outputs".into(), strings(m.outputs().symbols()));
    }
    let states = m.states().map(|s| {
        let mut st = Map::new();
        st.insert("id".into(), json!(s.0));
        st.insert("label".into(), json!(m.state_name(s)));
        if let Some((key, value)) = state_field {
            st.insert(key.into(), value(s));
        }
        Value::Object(st)
    });
    doc.insert("states".into(), Value::Array(states.collect()));
    let mut tr = Vec::new();
    for s in m.states() {
        for (i, sym) in m.inputs().iter() {
            let Some(t) = m.successor(s, i) else { continue };
            let mut e = Map::new();
            e.insert("from".into(), json!(s.0));
            e.insert("input".into(), json!(sym.to_string()));
            if let Some(o) = m.transition_output(s, i) {
                e.insert("output".into(), json!(m.outputs().symbol(o).to_string()));
            }
            e.insert("to".into(), json!(t.0));
            tr.push(Value::Object(e));
        }
    }
    doc.insert("transitions".into(), Value::Array(tr));
    Value::Object(doc)
}

/// A PMM as JSON, in the schema of the book's *Models and file formats* chapter (`output` is null for continuous outputs;
/// learned edges add `count`, `action_mean`, `action_var`, `nis`, `provenance`).
pub fn pmm_to_json<I: Symbol + Display, O: Symbol + Display>(m: &Pmm<I, O>) -> Value {
    let mut doc = header("enap.pmm", m.initial());
    doc.insert("inputs".into(), strings(m.inputs().symbols()));
    doc.insert("outputs".into(), strings(m.outputs().symbols()));
    let states = m.state_ids().map(|s| {
        let st = m.state(s);
        json!({"id": s.0, "label": st.label, "props": st.props})
    });
    doc.insert("states".into(), Value::Array(states.collect()));
    let mut tr = Vec::new();
    for s in m.state_ids() {
        for (i, sym) in m.inputs().iter() {
            for b in m.distribution(s, i) {
                let mut e = Map::new();
                e.insert("from".into(), json!(s.0));
                e.insert("input".into(), json!(sym.to_string()));
                e.insert("output".into(), b.output.map_or(Value::Null, |o| json!(m.outputs().symbol(o).to_string())));
                e.insert("to".into(), json!(b.to.0));
                e.insert("prob".into(), json!(b.prob));
                if let Some(st) = &b.stats {
                    e.insert("count".into(), json!(st.count));
                    e.insert("action_mean".into(), json!(st.action_mean));
                    e.insert("action_var".into(), json!(st.action_var));
                    let nis: Vec<String> = st.nis.iter().map(|&x| m.inputs().symbol(x).to_string()).collect();
                    e.insert("nis".into(), json!(nis));
                    let prov: Vec<[u32; 2]> = st.provenance.iter().map(|p| [p.episode, p.step]).collect();
                    e.insert("provenance".into(), json!(prov));
                }
                tr.push(Value::Object(e));
            }
        }
    }
    doc.insert("transitions".into(), Value::Array(tr));
    if !m.episode_ids().is_empty() {
        doc.insert("episodes".into(), strings(m.episode_ids()));
    }
    Value::Object(doc)
}

/// Any model as a JSON value.
pub fn to_json_value(model: &AnyModel) -> Value {
    match model {
        AnyModel::Dfa(m) => dfa_to_json(m),
        AnyModel::Mealy(m) => mealy_to_json(m),
        AnyModel::Moore(m) => moore_to_json(m),
        AnyModel::Pmm(m) => pmm_to_json(m),
    }
}

/// Any model as pretty-printed JSON text (ending in a newline).
pub fn to_json_string(model: &AnyModel) -> String {
    let mut s = serde_json::to_string_pretty(&to_json_value(model)).expect("a JSON value always serialises");
    s.push('\n');
    s
}

/// The reader's cursor: the file and the JSON path of the value at hand.
struct Reader<'a> {
    file: &'a Path,
}

impl Reader<'_> {
    fn err(&self, at: &str, msg: impl Into<String>) -> IoError {
        IoError::new(self.file, Location::JsonPath(at.to_string()), msg)
    }
    fn obj<'v>(&self, v: &'v Value, at: &str) -> Result<&'v Map<String, Value>, IoError> {
        v.as_object().ok_or_else(|| self.err(at, format!("expected an object, found {}", kind_of(v))))
    }
    fn field<'v>(&self, o: &'v Map<String, Value>, key: &str, at: &str) -> Result<(&'v Value, String), IoError> {
        let p = format!("{at}.{key}");
        o.get(key).map(|v| (v, p.clone())).ok_or_else(|| self.err(&p, format!("missing field `{key}`")))
    }
    fn array<'v>(&self, v: &'v Value, at: &str) -> Result<&'v Vec<Value>, IoError> {
        v.as_array().ok_or_else(|| self.err(at, format!("expected an array, found {}", kind_of(v))))
    }
    fn string<'v>(&self, v: &'v Value, at: &str) -> Result<&'v str, IoError> {
        v.as_str().ok_or_else(|| self.err(at, format!("expected a string, found {}", kind_of(v))))
    }
    fn uint(&self, v: &Value, at: &str) -> Result<u64, IoError> {
        v.as_u64().ok_or_else(|| self.err(at, format!("expected a non-negative integer, found {}", kind_of(v))))
    }
    fn boolean(&self, v: &Value, at: &str) -> Result<bool, IoError> {
        v.as_bool().ok_or_else(|| self.err(at, format!("expected a boolean, found {}", kind_of(v))))
    }
    fn number(&self, v: &Value, at: &str) -> Result<f64, IoError> {
        v.as_f64().ok_or_else(|| self.err(at, format!("expected a number, found {}", kind_of(v))))
    }
    fn numbers(&self, v: &Value, at: &str) -> Result<Vec<f64>, IoError> {
        self.list(v, at, |x, p| self.number(x, p))
    }
    /// An array read item by item; `item` gets each element and its path (`{at}[i]`).
    fn list<T>(
        &self,
        v: &Value,
        at: &str,
        mut item: impl FnMut(&Value, &str) -> Result<T, IoError>,
    ) -> Result<Vec<T>, IoError> {
        self.array(v, at)?.iter().enumerate().map(|(i, x)| item(x, &format!("{at}[{i}]"))).collect()
    }
    /// An optional field of `o` read with `read` (given the value and its path), or `None`.
    fn optional<T>(
        &self,
        o: &Map<String, Value>,
        key: &str,
        at: &str,
        read: impl FnOnce(&Value, &str) -> Result<T, IoError>,
    ) -> Result<Option<T>, IoError> {
        o.get(key).map(|v| read(v, &format!("{at}.{key}"))).transpose()
    }
    fn alphabet(&self, o: &Map<String, Value>, key: &str) -> Result<Alphabet<String>, IoError> {
        let (v, at) = self.field(o, key, "$")?;
        let mut a = Alphabet::default();
        for (i, x) in self.array(v, &at)?.iter().enumerate() {
            let p = format!("{at}[{i}]");
            let s = self.string(x, &p)?;
            if a.contains(&s.to_string()) {
                return Err(self.err(&p, format!("symbol `{s}` appears twice in `{key}`")));
            }
            a.insert(s.to_string());
        }
        Ok(a)
    }
    /// The symbol in field `key` (`input` or `output`) of `o`, which must be listed in `a`.
    fn symbol_field(
        &self,
        a: &Alphabet<String>,
        o: &Map<String, Value>,
        key: &str,
        at: &str,
    ) -> Result<SymbolIdx, IoError> {
        let (v, p) = self.field(o, key, at)?;
        self.symbol(a, v, &p, key)
    }
    fn symbol(&self, a: &Alphabet<String>, v: &Value, at: &str, which: &str) -> Result<SymbolIdx, IoError> {
        let s = self.string(v, at)?;
        a.index_of(&s.to_string())
            .ok_or_else(|| self.err(at, format!("unknown {which} `{s}`: it is not listed in `$.{which}s`")))
    }
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// States: the id → index map, the labels, and each state's object with its path.
struct States<'v> {
    index: HashMap<u64, StateId>,
    labels: Vec<String>,
    items: Vec<(&'v Map<String, Value>, String)>,
}

fn read_states<'v>(r: &Reader, doc: &'v Map<String, Value>) -> Result<States<'v>, IoError> {
    let (v, at) = r.field(doc, "states", "$")?;
    let arr = r.array(v, &at)?;
    if arr.is_empty() {
        return Err(r.err(&at, "a model needs at least one state"));
    }
    let mut st = States { index: HashMap::new(), labels: Vec::new(), items: Vec::new() };
    for (i, x) in arr.iter().enumerate() {
        let p = format!("{at}[{i}]");
        let o = r.obj(x, &p)?;
        let (idv, idp) = r.field(o, "id", &p)?;
        let id = r.uint(idv, &idp)?;
        if st.index.insert(id, StateId(i as u32)).is_some() {
            return Err(r.err(&idp, format!("state id {id} is used twice")));
        }
        let label = match o.get("label") {
            Some(l) => r.string(l, &format!("{p}.label"))?.to_string(),
            None => format!("s{id}"),
        };
        st.labels.push(label);
        st.items.push((o, p));
    }
    Ok(st)
}

/// The required field `key` of every state (`accepting`, a Moore state's `output`), in state order.
fn state_fields<T>(
    r: &Reader,
    states: &States,
    key: &str,
    read: impl Fn(&Value, &str) -> Result<T, IoError>,
) -> Result<Vec<T>, IoError> {
    states.items.iter().map(|(o, p)| r.field(o, key, p).and_then(|(v, at)| read(v, &at))).collect()
}

/// One `[episode, step]` pair of an edge's `provenance`; the episode must have one of
/// `episodes` (the file's ids) when the file gives them.
fn provenance(r: &Reader, v: &Value, at: &str, episodes: &[String]) -> Result<Provenance, IoError> {
    let pair = r.array(v, at)?;
    if pair.len() != 2 {
        return Err(r.err(at, "expected a pair [episode, step]"));
    }
    let episode = r.uint(&pair[0], &format!("{at}[0]"))?;
    let step = r.uint(&pair[1], &format!("{at}[1]"))?;
    let (Ok(episode), Ok(step)) = (u32::try_from(episode), u32::try_from(step)) else {
        return Err(r.err(at, "episode and step must fit in 32 bits"));
    };
    if !episodes.is_empty() && episode as usize >= episodes.len() {
        return Err(r.err(at, format!("episode {episode} is past the {} ids of `episodes`", episodes.len())));
    }
    Ok(Provenance { episode, step })
}

/// The state that field `key` of `o` (at path `at`) refers to by id.
fn referenced_state(r: &Reader, st: &States, o: &Map<String, Value>, key: &str, at: &str) -> Result<StateId, IoError> {
    let (v, p) = r.field(o, key, at)?;
    state_ref(r, st, v, &p)
}

fn state_ref(r: &Reader, st: &States, v: &Value, at: &str) -> Result<StateId, IoError> {
    let id = r.uint(v, at)?;
    st.index.get(&id).copied().ok_or_else(|| r.err(at, format!("unknown state id {id}: no state in `$.states` has it")))
}

/// Reads a model from JSON text; `path` only names the source in errors.
pub fn read_json(src: &str, path: &Path) -> Result<AnyModel, IoError> {
    // A UTF-8 byte-order mark (Windows editors write one) is not part of the text.
    let src = src.strip_prefix('\u{feff}').unwrap_or(src);
    let value: Value = serde_json::from_str(src).map_err(|e| {
        let what = if e.is_eof() { "the file ends too early (is it truncated?)" } else { "invalid JSON" };
        IoError::new(path, Location::Line { line: e.line(), column: e.column() }, format!("{what}: {e}"))
    })?;
    let r = Reader { file: path };
    let doc = r.obj(&value, "$")?;
    let (fv, fp) = r.field(doc, "format", "$")?;
    let format = r.string(fv, &fp)?;
    let (vv, vp) = r.field(doc, "version", "$")?;
    let version = r.uint(vv, &vp)?;
    if version != FORMAT_VERSION {
        return Err(r.err(&vp, format!("unsupported version {version}: this enap reads version {FORMAT_VERSION}")));
    }
    let kind = match format {
        "enap.dfa" | "enap.mealy" | "enap.moore" | "enap.pmm" => format,
        other => {
            return Err(
                r.err(&fp, format!("unknown format `{other}`: expected enap.dfa, enap.mealy, enap.moore or enap.pmm"))
            )
        }
    };
    let inputs = r.alphabet(doc, "inputs")?;
    let outputs = if kind == "enap.dfa" { Alphabet::default() } else { r.alphabet(doc, "outputs")? };
    let states = read_states(&r, doc)?;
    let initial = referenced_state(&r, &states, doc, "initial", "$")?;
    let (tv, tp) = r.field(doc, "transitions", "$")?;
    let trans = r.array(tv, &tp)?;
    let (n, k) = (states.labels.len(), inputs.len());
    crate::io::check_table_size(n, k, trans.len()).map_err(|m| r.err("$", m))?;
    let model_err = |e: crate::automata::ModelError| IoError::new(path, Location::File, e.to_string());

    if kind == "enap.pmm" {
        // Read first: provenance must index these ids.
        let episodes = match doc.get("episodes") {
            None | Some(Value::Null) => Vec::new(),
            Some(v) => r.list(v, "$.episodes", |x, xp| r.string(x, xp).map(str::to_string))?,
        };
        let mut pstates = Vec::with_capacity(n);
        for (o, p) in &states.items {
            let props = match o.get("props") {
                None | Some(Value::Null) => Vec::new(),
                Some(v) => r.list(v, &format!("{p}.props"), |x, xp| r.string(x, xp).map(str::to_string))?,
            };
            pstates.push(PmmState { label: states.labels[pstates.len()].clone(), props });
        }
        let mut dist: Vec<Vec<PmmBranch>> = vec![Vec::new(); n * k];
        let mut cells: Vec<Vec<usize>> = vec![Vec::new(); n * k];
        for (ti, t) in trans.iter().enumerate() {
            let p = format!("{tp}[{ti}]");
            let o = r.obj(t, &p)?;
            let from = referenced_state(&r, &states, o, "from", &p)?;
            let input = r.symbol_field(&inputs, o, "input", &p)?;
            let output = match o.get("output") {
                None | Some(Value::Null) => None,
                Some(v) => Some(r.symbol(&outputs, v, &format!("{p}.output"), "output")?),
            };
            let to = referenced_state(&r, &states, o, "to", &p)?;
            let (v, at) = r.field(o, "prob", &p)?;
            let prob = r.number(v, &at)?;
            if !(prob > 0.0 && prob <= 1.0 + PROB_SUM_TOLERANCE) {
                return Err(r.err(&at, format!("probability {prob} is not in (0, 1]")));
            }
            let learned =
                ["count", "action_mean", "action_var", "nis", "provenance"].iter().any(|f| o.contains_key(*f));
            let stats = if learned {
                let count = r.optional(o, "count", &p, |v, at| r.uint(v, at))?.unwrap_or(0);
                let action_mean = r.optional(o, "action_mean", &p, |v, at| r.numbers(v, at))?.unwrap_or_default();
                let action_var = r.optional(o, "action_var", &p, |v, at| r.numbers(v, at))?.unwrap_or_default();
                if !action_var.is_empty() && action_var.len() != action_mean.len() {
                    return Err(r.err(
                        &format!("{p}.action_var"),
                        format!("has {} entries but action_mean has {}", action_var.len(), action_mean.len()),
                    ));
                }
                let nis = r
                    .optional(o, "nis", &p, |v, at| r.list(v, at, |x, xp| r.symbol(&inputs, x, xp, "input")))?
                    .unwrap_or_default();
                let provenance = r
                    .optional(o, "provenance", &p, |v, at| r.list(v, at, |x, xp| provenance(&r, x, xp, &episodes)))?
                    .unwrap_or_default();
                Some(EdgeStats { count, action_mean, action_var, nis, provenance })
            } else {
                None
            };
            let cell = from.index() * k + input.index();
            dist[cell].push(PmmBranch { output, to, prob, stats });
            cells[cell].push(ti);
        }
        for (cell, d) in dist.iter().enumerate() {
            let sum: f64 = d.iter().map(|b| b.prob).sum();
            if !d.is_empty() && (sum - 1.0).abs() > PROB_SUM_TOLERANCE {
                let idx: Vec<String> = cells[cell].iter().map(|i| i.to_string()).collect();
                return Err(r.err(
                    &format!("{tp}[{}].prob", cells[cell][0]),
                    format!(
                        "the probabilities of state {} on input `{}` sum to {sum}, expected 1 (transitions {})",
                        states.labels[cell / k],
                        inputs.symbols()[cell % k],
                        idx.join(", ")
                    ),
                ));
            }
        }
        return Pmm::from_parts(inputs, outputs, initial, pstates, dist)
            .map(|m| AnyModel::Pmm(m.with_episode_ids(episodes)))
            .map_err(model_err);
    }

    // Deterministic models: one transition per (state, input).
    let mut table: Vec<Option<(StateId, SymbolIdx)>> = vec![None; n * k];
    for (ti, t) in trans.iter().enumerate() {
        let p = format!("{tp}[{ti}]");
        let o = r.obj(t, &p)?;
        let from = referenced_state(&r, &states, o, "from", &p)?;
        let input = r.symbol_field(&inputs, o, "input", &p)?;
        let to = referenced_state(&r, &states, o, "to", &p)?;
        let output = if kind == "enap.mealy" { r.symbol_field(&outputs, o, "output", &p)? } else { SymbolIdx(0) };
        let slot = &mut table[from.index() * k + input.index()];
        if let Some(prev) = slot {
            if *prev != (to, output) {
                return Err(r.err(
                    &p,
                    format!(
                        "state {} already has a transition on input `{}`; a {} must be deterministic",
                        states.labels[from.index()],
                        inputs.symbols()[input.index()],
                        kind.trim_start_matches("enap.")
                    ),
                ));
            }
        }
        *slot = Some((to, output));
    }
    let names = states.labels.clone();
    let successors = |table: Vec<Option<(StateId, SymbolIdx)>>| table.into_iter().map(|t| t.map(|(t, _)| t)).collect();
    match kind {
        "enap.dfa" => {
            let accepting = state_fields(&r, &states, "accepting", |v, at| r.boolean(v, at))?;
            Dfa::from_parts(inputs, initial, accepting, successors(table), names).map(AnyModel::Dfa).map_err(model_err)
        }
        "enap.moore" => {
            let outs = state_fields(&r, &states, "output", |v, at| r.symbol(&outputs, v, at, "output"))?;
            Moore::from_parts(inputs, outputs, initial, outs, successors(table), names)
                .map(AnyModel::Moore)
                .map_err(model_err)
        }
        _ => Mealy::from_parts(inputs, outputs, initial, table, names).map(AnyModel::Mealy).map_err(model_err),
    }
}

/// Reads a model from a JSON file.
pub fn read_json_file(path: &Path) -> Result<AnyModel, IoError> {
    let src = std::fs::read_to_string(path)
        .map_err(|e| IoError::new(path, Location::File, format!("cannot read the file: {e}")))?;
    read_json(&src, path)
}
