//! JSON for every model type, the format other tools (Python notebooks, web viewers) read.
//!
//! Every document starts with `"format"` (`enap.dfa`, `enap.mealy`, `enap.moore`, `enap.pmm`)
//! and `"version"` (currently 1), then `initial`, the alphabets, `states` and `transitions`,
//! always in this field order. The PMM schema is the one in DESIGN.md; learned edges add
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
    Alphabet, DetMachine, Dfa, EdgeStats, Mealy, Moore, Pmm, PmmBranch, PmmState, Provenance, StateId, Symbol,
    SymbolIdx, PROB_SUM_TOLERANCE,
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
    let mut doc = header("enap.dfa", m.initial());
    doc.insert("inputs".into(), strings(m.inputs().symbols()));
    let states = m.states().map(|s| json!({"id": s.0, "label": m.state_name(s), "accepting": m.is_accepting(s)}));
    doc.insert("states".into(), Value::Array(states.collect()));
    let mut tr = Vec::new();
    for s in m.states() {
        for (i, sym) in m.inputs().iter() {
            if let Some(t) = m.successor(s, i) {
                tr.push(json!({"from": s.0, "input": sym.to_string(), "to": t.0}));
            }
        }
    }
    doc.insert("transitions".into(), Value::Array(tr));
    Value::Object(doc)
}

/// A Mealy machine as JSON: transitions carry `output`.
pub fn mealy_to_json<I: Symbol + Display, O: Symbol + Display>(m: &Mealy<I, O>) -> Value {
    let mut doc = header("enap.mealy", m.initial());
    doc.insert("inputs".into(), strings(m.inputs().symbols()));
    doc.insert("outputs".into(), strings(m.outputs().symbols()));
    let states = m.states().map(|s| json!({"id": s.0, "label": m.state_name(s)}));
    doc.insert("states".into(), Value::Array(states.collect()));
    let mut tr = Vec::new();
    for s in m.states() {
        for (i, sym) in m.inputs().iter() {
            if let Some((t, o)) = m.transition(s, i) {
                let out = m.outputs().symbol(o).to_string();
                tr.push(json!({"from": s.0, "input": sym.to_string(), "output": out, "to": t.0}));
            }
        }
    }
    doc.insert("transitions".into(), Value::Array(tr));
    Value::Object(doc)
}

/// A Moore machine as JSON: states carry `output`.
pub fn moore_to_json<I: Symbol + Display, O: Symbol + Display>(m: &Moore<I, O>) -> Value {
    let mut doc = header("enap.moore", m.initial());
    doc.insert("inputs".into(), strings(m.inputs().symbols()));
    doc.insert("outputs".into(), strings(m.outputs().symbols()));
    let states = m.states().map(
        |s| json!({"id": s.0, "label": m.state_name(s), "output": m.outputs().symbol(m.output_of(s)).to_string()}),
    );
    doc.insert("states".into(), Value::Array(states.collect()));
    let mut tr = Vec::new();
    for s in m.states() {
        for (i, sym) in m.inputs().iter() {
            if let Some(t) = m.successor(s, i) {
                tr.push(json!({"from": s.0, "input": sym.to_string(), "to": t.0}));
            }
        }
    }
    doc.insert("transitions".into(), Value::Array(tr));
    Value::Object(doc)
}

/// A PMM as JSON, in the schema of DESIGN.md (`output` is null for continuous outputs;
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
    fn number(&self, v: &Value, at: &str) -> Result<f64, IoError> {
        v.as_f64().ok_or_else(|| self.err(at, format!("expected a number, found {}", kind_of(v))))
    }
    fn numbers(&self, v: &Value, at: &str) -> Result<Vec<f64>, IoError> {
        self.array(v, at)?.iter().enumerate().map(|(i, x)| self.number(x, &format!("{at}[{i}]"))).collect()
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

fn state_ref(r: &Reader, st: &States, v: &Value, at: &str) -> Result<StateId, IoError> {
    let id = r.uint(v, at)?;
    st.index.get(&id).copied().ok_or_else(|| r.err(at, format!("unknown state id {id}: no state in `$.states` has it")))
}

/// Reads a model from JSON text; `path` only names the source in errors.
pub fn read_json(src: &str, path: &Path) -> Result<AnyModel, IoError> {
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
    let (iv, ip) = r.field(doc, "initial", "$")?;
    let initial = state_ref(&r, &states, iv, &ip)?;
    let (tv, tp) = r.field(doc, "transitions", "$")?;
    let trans = r.array(tv, &tp)?;
    let (n, k) = (states.labels.len(), inputs.len());
    let model_err = |e: crate::automata::ModelError| IoError::new(path, Location::File, e.to_string());

    if kind == "enap.pmm" {
        let mut pstates = Vec::with_capacity(n);
        for (o, p) in &states.items {
            let props = match o.get("props") {
                None | Some(Value::Null) => Vec::new(),
                Some(v) => {
                    let pp = format!("{p}.props");
                    r.array(v, &pp)?
                        .iter()
                        .enumerate()
                        .map(|(i, x)| r.string(x, &format!("{pp}[{i}]")).map(str::to_string))
                        .collect::<Result<_, _>>()?
                }
            };
            pstates.push(PmmState { label: states.labels[pstates.len()].clone(), props });
        }
        let mut dist: Vec<Vec<PmmBranch>> = vec![Vec::new(); n * k];
        let mut cells: Vec<Vec<usize>> = vec![Vec::new(); n * k];
        for (ti, t) in trans.iter().enumerate() {
            let p = format!("{tp}[{ti}]");
            let o = r.obj(t, &p)?;
            let (v, at) = r.field(o, "from", &p)?;
            let from = state_ref(&r, &states, v, &at)?;
            let (v, at) = r.field(o, "input", &p)?;
            let input = r.symbol(&inputs, v, &at, "input")?;
            let output = match o.get("output") {
                None | Some(Value::Null) => None,
                Some(v) => Some(r.symbol(&outputs, v, &format!("{p}.output"), "output")?),
            };
            let (v, at) = r.field(o, "to", &p)?;
            let to = state_ref(&r, &states, v, &at)?;
            let (v, at) = r.field(o, "prob", &p)?;
            let prob = r.number(v, &at)?;
            if !(prob > 0.0 && prob <= 1.0 + PROB_SUM_TOLERANCE) {
                return Err(r.err(&at, format!("probability {prob} is not in (0, 1]")));
            }
            let learned =
                ["count", "action_mean", "action_var", "nis", "provenance"].iter().any(|f| o.contains_key(*f));
            let stats = if learned {
                let count = match o.get("count") {
                    Some(v) => r.uint(v, &format!("{p}.count"))?,
                    None => 0,
                };
                let action_mean = match o.get("action_mean") {
                    Some(v) => r.numbers(v, &format!("{p}.action_mean"))?,
                    None => Vec::new(),
                };
                let action_var = match o.get("action_var") {
                    Some(v) => r.numbers(v, &format!("{p}.action_var"))?,
                    None => Vec::new(),
                };
                if !action_var.is_empty() && action_var.len() != action_mean.len() {
                    return Err(r.err(
                        &format!("{p}.action_var"),
                        format!("has {} entries but action_mean has {}", action_var.len(), action_mean.len()),
                    ));
                }
                let nis = match o.get("nis") {
                    Some(v) => {
                        let np = format!("{p}.nis");
                        r.array(v, &np)?
                            .iter()
                            .enumerate()
                            .map(|(i, x)| r.symbol(&inputs, x, &format!("{np}[{i}]"), "input"))
                            .collect::<Result<_, _>>()?
                    }
                    None => Vec::new(),
                };
                let provenance = match o.get("provenance") {
                    Some(v) => {
                        let pp = format!("{p}.provenance");
                        let mut out = Vec::new();
                        for (i, x) in r.array(v, &pp)?.iter().enumerate() {
                            let xp = format!("{pp}[{i}]");
                            let pair = r.array(x, &xp)?;
                            if pair.len() != 2 {
                                return Err(r.err(&xp, "expected a pair [episode, step]"));
                            }
                            let ep = r.uint(&pair[0], &format!("{xp}[0]"))?;
                            let step = r.uint(&pair[1], &format!("{xp}[1]"))?;
                            let (Ok(episode), Ok(step)) = (u32::try_from(ep), u32::try_from(step)) else {
                                return Err(r.err(&xp, "episode and step must fit in 32 bits"));
                            };
                            out.push(Provenance { episode, step });
                        }
                        out
                    }
                    None => Vec::new(),
                };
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
        return Pmm::from_parts(inputs, outputs, initial, pstates, dist).map(AnyModel::Pmm).map_err(model_err);
    }

    // Deterministic models: one transition per (state, input).
    let mut table: Vec<Option<(StateId, SymbolIdx)>> = vec![None; n * k];
    for (ti, t) in trans.iter().enumerate() {
        let p = format!("{tp}[{ti}]");
        let o = r.obj(t, &p)?;
        let (v, at) = r.field(o, "from", &p)?;
        let from = state_ref(&r, &states, v, &at)?;
        let (v, at) = r.field(o, "input", &p)?;
        let input = r.symbol(&inputs, v, &at, "input")?;
        let (v, at) = r.field(o, "to", &p)?;
        let to = state_ref(&r, &states, v, &at)?;
        let output = if kind == "enap.mealy" {
            let (v, at) = r.field(o, "output", &p)?;
            r.symbol(&outputs, v, &at, "output")?
        } else {
            SymbolIdx(0)
        };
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
    match kind {
        "enap.dfa" => {
            let mut accepting = Vec::with_capacity(n);
            for (o, p) in &states.items {
                let (v, at) = r.field(o, "accepting", p)?;
                accepting
                    .push(v.as_bool().ok_or_else(|| r.err(&at, format!("expected a boolean, found {}", kind_of(v))))?);
            }
            let tr = table.into_iter().map(|t| t.map(|(t, _)| t)).collect();
            Dfa::from_parts(inputs, initial, accepting, tr, names).map(AnyModel::Dfa).map_err(model_err)
        }
        "enap.moore" => {
            let mut outs = Vec::with_capacity(n);
            for (o, p) in &states.items {
                let (v, at) = r.field(o, "output", p)?;
                outs.push(r.symbol(&outputs, v, &at, "output")?);
            }
            let tr = table.into_iter().map(|t| t.map(|(t, _)| t)).collect();
            Moore::from_parts(inputs, outputs, initial, outs, tr, names).map(AnyModel::Moore).map_err(model_err)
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
