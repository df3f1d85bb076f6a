//! The one JSON Lines trajectory reader: every episode file enap reads (datasets for the
//! extended L*, Alergia's discrete episodes, LTLf traces) goes through [`parse_episodes`], and
//! the three callers ([`crate::data::Dataset::read`], [`super::traces::read_discrete_episodes`],
//! [`super::traces::read_traces`]) only check which fields they need.
//!
//! One episode per line: `{"id": "ep0", "steps": [{"input": "c0", "action": [0.0, 1.0]}, ...]}`.
//! The rules, the same for every caller:
//!
//! - An episode has `id` (a string or an integer; default: its 0-based index among the
//!   episodes) and `steps` (a non-empty array of step objects). Blank lines are skipped; a UTF-8
//!   byte-order mark is ignored; a file without episodes is an error.
//! - A step may have [`STEP_FIELDS`]: `input`, `output`, `phase` (symbol names: strings or
//!   integers; `output` may be `null`), `action`, `features`, `embedding` (arrays of numbers),
//!   `props` (an array of proposition names).
//! - **Unknown fields are errors** (a misspelt `actoin` must not silently drop the data).
//! - **Non-finite numbers are errors**: Python's `json` writes `NaN`, `Infinity` and
//!   `-Infinity` bare; they are read so that the error names the field, the index and the token.
//! - **Every error names the place**: `file:line:column` for text that is not JSON, otherwise
//!   `file:line: episode ID, step T: ...` ([`Location::Episode`]).

use std::path::Path;

use serde::de::{self, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

use super::{IoError, Location};

/// The fields a step may have.
pub const STEP_FIELDS: [&str; 7] = ["input", "output", "action", "features", "embedding", "phase", "props"];

/// One episode as read, before a caller checks which fields it needs.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeRecord {
    /// The 1-based line of the file it was read from.
    pub line: usize,
    /// The episode id (`id`, or the episode's 0-based index).
    pub id: String,
    /// Its steps (never empty).
    pub steps: Vec<StepRecord>,
}

/// One step as read: every field optional, every number finite.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepRecord {
    /// The input symbol.
    pub input: Option<String>,
    /// The output symbol (`null` reads as none).
    pub output: Option<String>,
    /// The continuous action.
    pub action: Option<Vec<f64>>,
    /// Raw features (to be symbolized).
    pub features: Option<Vec<f64>>,
    /// A history embedding computed elsewhere.
    pub embedding: Option<Vec<f64>>,
    /// The ground-truth phase.
    pub phase: Option<String>,
    /// Extra propositions true at this step (LTLf monitoring).
    pub props: Option<Vec<String>>,
}

impl EpisodeRecord {
    /// An error at step `step` (or the whole episode) of this episode.
    pub fn error(&self, path: &Path, step: Option<usize>, message: impl Into<String>) -> IoError {
        episode_error(path, self.line, &self.id, step, message)
    }
}

fn episode_error(path: &Path, line: usize, id: &str, step: Option<usize>, msg: impl Into<String>) -> IoError {
    IoError::new(path, Location::Episode { line: Some(line), episode: id.to_string(), step }, msg)
}

/// Reads a JSON Lines trajectory file, handing each episode to `each` in file order (its error
/// stops the reading). Returns the number of episodes.
pub fn read_episodes(path: &Path, each: impl FnMut(EpisodeRecord) -> Result<(), IoError>) -> Result<usize, IoError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| IoError::new(path, Location::File, format!("cannot read the file: {e}")))?;
    parse_episodes(&text, path, each)
}

/// [`read_episodes`] on text; `path` names the source in errors.
pub fn parse_episodes(
    text: &str,
    path: &Path,
    mut each: impl FnMut(EpisodeRecord) -> Result<(), IoError>,
) -> Result<usize, IoError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut count = 0;
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        each(parse_line(line, n + 1, count, path)?)?;
        count += 1;
    }
    if count == 0 {
        return Err(IoError::new(path, Location::File, "the file has no episodes (expected one JSON object per line)"));
    }
    Ok(count)
}

fn parse_line(line: &str, line_no: usize, index: usize, path: &Path) -> Result<EpisodeRecord, IoError> {
    let raw: RawLine = match serde_json::from_str(line) {
        Ok(r) => r,
        Err(first) => {
            // Only a line that mentions a non-finite token pays for the rewrite.
            let retry = (line.contains("NaN") || line.contains("Infinity"))
                .then(|| serde_json::from_str(&mark_non_finite(line)).ok())
                .flatten();
            retry.ok_or_else(|| {
                let msg = first.to_string();
                let msg = msg.split(" at line ").next().unwrap_or(&msg).to_string();
                IoError::new(
                    path,
                    Location::Line { line: line_no, column: first.column() },
                    format!("not a JSON episode: {msg}"),
                )
            })?
        }
    };
    let raw = match raw {
        RawLine::Episode(e) => e,
        RawLine::Other(what) => {
            return Err(IoError::new(
                path,
                Location::Line { line: line_no, column: 0 },
                format!("expected an episode object {{\"id\": ..., \"steps\": [...]}}, got {what}"),
            ))
        }
    };
    let fallback = index.to_string();
    let at = |id: &str, step: Option<usize>, m: String| episode_error(path, line_no, id, step, m);
    let id = match raw.id {
        None => fallback,
        Some(v) => v
            .symbol()
            .ok_or_else(|| at(&fallback, None, format!("`id` must be a string or an integer, got {}", v.describe())))?,
    };
    let at = |step: Option<usize>, m: String| at(&id, step, m);
    if let Some(k) = raw.unknown {
        return Err(at(None, format!("unknown field `{k}`: an episode has `id` and `steps`")));
    }
    if let Some(k) = raw.duplicate {
        return Err(at(None, format!("duplicate field `{k}`")));
    }
    let steps = match raw.steps {
        None => return Err(at(None, "missing field `steps`".into())),
        Some(List::Items(s)) => s,
        Some(List::Not(v)) => return Err(at(None, format!("`steps` must be an array, got {}", v.describe()))),
    };
    if steps.is_empty() {
        return Err(at(None, "the episode has no steps".into()));
    }
    let mut out = Vec::with_capacity(steps.len());
    for (t, s) in steps.into_iter().enumerate() {
        let s = match s {
            RawStep::Step(s) => s,
            RawStep::Other(v) => return Err(at(Some(t), format!("expected a step object, got {}", v.describe()))),
        };
        let e = |m: String| at(Some(t), m);
        if let Some(k) = s.unknown {
            return Err(e(format!(
                "unknown field `{k}`: a step has {}",
                STEP_FIELDS.map(|f| format!("`{f}`")).join(", ")
            )));
        }
        if let Some(k) = s.duplicate {
            return Err(e(format!("duplicate field `{k}`")));
        }
        let name = |what: &str, v: Option<Leaf>, nullable: bool| -> Result<Option<String>, IoError> {
            match v {
                None => Ok(None),
                Some(Leaf::Null) if nullable => Ok(None),
                Some(v) => v.symbol().map(Some).ok_or_else(|| {
                    e(format!("`{what}` must be a symbol name (a string or an integer), got {}", v.describe()))
                }),
            }
        };
        let numbers = |what: &str, v: Option<List<Leaf>>| -> Result<Option<Vec<f64>>, IoError> {
            match v {
                None => Ok(None),
                Some(List::Not(v)) => Err(e(format!("`{what}` must be an array of numbers, got {}", v.describe()))),
                Some(List::Items(xs)) => xs
                    .into_iter()
                    .enumerate()
                    .map(|(i, x)| match x {
                        Leaf::Number(f) if f.is_finite() => Ok(f),
                        Leaf::Int(i) => Ok(i.parse::<f64>().expect("an integer is a number")),
                        other => Err(e(format!("`{what}[{i}]` is {}: expected a finite number", other.describe()))),
                    })
                    .collect::<Result<Vec<f64>, IoError>>()
                    .map(Some),
            }
        };
        let props = match s.props {
            None => None,
            Some(List::Items(xs)) => Some(
                xs.into_iter()
                    .enumerate()
                    .map(|(i, x)| match x {
                        Leaf::Text(p) => Ok(p),
                        other => Err(e(format!(
                            "`props[{i}]` is {}: expected a proposition name (a string)",
                            other.describe()
                        ))),
                    })
                    .collect::<Result<Vec<String>, IoError>>()?,
            ),
            Some(List::Not(Leaf::Null)) => None,
            Some(List::Not(v)) => {
                return Err(e(format!("`props` must be an array of proposition names, got {}", v.describe())))
            }
        };
        out.push(StepRecord {
            input: name("input", s.input, false)?,
            output: name("output", s.output, true)?,
            phase: name("phase", s.phase, false)?,
            action: numbers("action", s.action)?,
            features: numbers("features", s.features)?,
            embedding: numbers("embedding", s.embedding)?,
            props,
        });
    }
    Ok(EpisodeRecord { line: line_no, id, steps: out })
}

// ---------------------------------------------------------------------------------------------
// Non-finite tokens

/// What a marked non-finite token reads as after parsing ...
const NON_FINITE_MARK: &str = "\u{1}enap-non-finite:";
/// ... and how it is written into the JSON text (a control character must be escaped).
const NON_FINITE_MARK_JSON: &str = "\\u0001enap-non-finite:";

/// Replaces the bare tokens `NaN`, `Infinity`, `-Infinity` outside strings (Python's `json`
/// writes them) by marked strings, so the line parses and the value is reported by step.
fn mark_non_finite(line: &str) -> String {
    let mut out = String::with_capacity(line.len() + 64);
    let (mut in_str, mut escaped) = (false, false);
    let mut rest = line;
    while let Some(c) = rest.chars().next() {
        if in_str {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_str = false;
            }
            rest = &rest[c.len_utf8()..];
            continue;
        }
        if c == '"' {
            in_str = true;
        }
        if let Some(t) = ["-Infinity", "Infinity", "NaN"].into_iter().find(|t| rest.starts_with(t)) {
            out.push('"');
            out.push_str(NON_FINITE_MARK_JSON);
            out.push_str(t);
            out.push('"');
            rest = &rest[t.len()..];
        } else {
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Lenient typed parsing: the shape is parsed in one pass without a `Value` tree, and a value of
// the wrong type is kept (described) so the error can name its episode and step.

/// A scalar, or what else was there.
enum Leaf {
    Text(String),
    Int(String),
    Number(f64),
    NonFinite(String),
    Null,
    Other(&'static str),
}

impl Leaf {
    fn symbol(&self) -> Option<String> {
        match self {
            Leaf::Text(s) | Leaf::Int(s) => Some(s.clone()),
            _ => None,
        }
    }

    fn describe(&self) -> String {
        match self {
            Leaf::Text(s) if s.chars().count() > 40 => format!("{:?}...", s.chars().take(40).collect::<String>()),
            Leaf::Text(s) => format!("{s:?}"),
            Leaf::Int(s) => s.clone(),
            Leaf::Number(f) => f.to_string(),
            Leaf::NonFinite(t) => t.clone(),
            Leaf::Null => "null".into(),
            Leaf::Other(w) => (*w).into(),
        }
    }
}

struct LeafVisitor;

impl<'de> Visitor<'de> for LeafVisitor {
    type Value = Leaf;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E: de::Error>(self, _: bool) -> Result<Leaf, E> {
        Ok(Leaf::Other("a boolean"))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Leaf, E> {
        Ok(Leaf::Int(v.to_string()))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Leaf, E> {
        Ok(Leaf::Int(v.to_string()))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Leaf, E> {
        Ok(Leaf::Number(v))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Leaf, E> {
        Ok(match v.strip_prefix(NON_FINITE_MARK) {
            Some(t) => Leaf::NonFinite(t.to_string()),
            None => Leaf::Text(v.to_string()),
        })
    }
    fn visit_string<E: de::Error>(self, v: String) -> Result<Leaf, E> {
        if v.starts_with(NON_FINITE_MARK) {
            return self.visit_str(&v);
        }
        Ok(Leaf::Text(v))
    }
    fn visit_unit<E: de::Error>(self) -> Result<Leaf, E> {
        Ok(Leaf::Null)
    }
    fn visit_none<E: de::Error>(self) -> Result<Leaf, E> {
        Ok(Leaf::Null)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Leaf, A::Error> {
        while a.next_element::<IgnoredAny>()?.is_some() {}
        Ok(Leaf::Other("an array"))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Leaf, A::Error> {
        while a.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
        Ok(Leaf::Other("an object"))
    }
}

impl<'de> Deserialize<'de> for Leaf {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(LeafVisitor)
    }
}

/// An array of `T`, or the scalar found instead.
enum List<T> {
    Items(Vec<T>),
    Not(Leaf),
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for List<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = List<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON value")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<List<T>, A::Error> {
                let mut v = Vec::with_capacity(a.size_hint().unwrap_or(0).min(4096));
                while let Some(x) = a.next_element()? {
                    v.push(x);
                }
                Ok(List::Items(v))
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<List<T>, E> {
                LeafVisitor.visit_bool(v).map(List::Not)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<List<T>, E> {
                LeafVisitor.visit_i64(v).map(List::Not)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<List<T>, E> {
                LeafVisitor.visit_u64(v).map(List::Not)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<List<T>, E> {
                LeafVisitor.visit_f64(v).map(List::Not)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<List<T>, E> {
                LeafVisitor.visit_str(v).map(List::Not)
            }
            fn visit_unit<E: de::Error>(self) -> Result<List<T>, E> {
                Ok(List::Not(Leaf::Null))
            }
            fn visit_none<E: de::Error>(self) -> Result<List<T>, E> {
                Ok(List::Not(Leaf::Null))
            }
            fn visit_map<A: MapAccess<'de>>(self, a: A) -> Result<List<T>, A::Error> {
                LeafVisitor.visit_map(a).map(List::Not)
            }
        }
        d.deserialize_any(V(std::marker::PhantomData))
    }
}

/// A line: an episode object, or a description of what else it held.
enum RawLine {
    Episode(RawEpisode),
    Other(String),
}

#[derive(Default)]
struct RawEpisode {
    id: Option<Leaf>,
    steps: Option<List<RawStep>>,
    unknown: Option<String>,
    duplicate: Option<&'static str>,
}

enum RawStep {
    Step(Box<RawStepFields>),
    Other(Leaf),
}

#[derive(Default)]
struct RawStepFields {
    input: Option<Leaf>,
    output: Option<Leaf>,
    phase: Option<Leaf>,
    action: Option<List<Leaf>>,
    features: Option<List<Leaf>>,
    embedding: Option<List<Leaf>>,
    props: Option<List<Leaf>>,
    unknown: Option<String>,
    duplicate: Option<&'static str>,
}

/// A key: one of the known names (no allocation), or an unknown one.
enum Key {
    Known(&'static str),
    Unknown(String),
}

impl<'de> Deserialize<'de> for Key {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Key;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a field name")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Key, E> {
                Ok(["id", "steps"]
                    .into_iter()
                    .chain(STEP_FIELDS)
                    .find(|k| *k == v)
                    .map_or_else(|| Key::Unknown(v.to_string()), Key::Known))
            }
        }
        d.deserialize_identifier(V)
    }
}

/// Stores `value` in `slot`, noting a duplicate key.
fn put<T>(slot: &mut Option<T>, value: T, key: &'static str, duplicate: &mut Option<&'static str>) {
    if slot.is_some() {
        duplicate.get_or_insert(key);
    }
    *slot = Some(value);
}

impl<'de> Deserialize<'de> for RawLine {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawLine;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an episode object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<RawLine, A::Error> {
                let mut e = RawEpisode::default();
                while let Some(k) = a.next_key::<Key>()? {
                    match k {
                        Key::Known("id") => {
                            let v = a.next_value()?;
                            put(&mut e.id, v, "id", &mut e.duplicate)
                        }
                        Key::Known("steps") => {
                            let v = a.next_value()?;
                            put(&mut e.steps, v, "steps", &mut e.duplicate)
                        }
                        Key::Known(k) => {
                            a.next_value::<IgnoredAny>()?;
                            e.unknown.get_or_insert_with(|| k.to_string());
                        }
                        Key::Unknown(k) => {
                            a.next_value::<IgnoredAny>()?;
                            e.unknown.get_or_insert(k);
                        }
                    }
                }
                Ok(RawLine::Episode(e))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, a: A) -> Result<RawLine, A::Error> {
                LeafVisitor.visit_seq(a).map(|l| RawLine::Other(l.describe()))
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<RawLine, E> {
                LeafVisitor.visit_bool(v).map(|l| RawLine::Other(l.describe()))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawLine, E> {
                LeafVisitor.visit_i64(v).map(|l| RawLine::Other(l.describe()))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawLine, E> {
                LeafVisitor.visit_u64(v).map(|l| RawLine::Other(l.describe()))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawLine, E> {
                LeafVisitor.visit_f64(v).map(|l| RawLine::Other(l.describe()))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawLine, E> {
                LeafVisitor.visit_str(v).map(|l| RawLine::Other(l.describe()))
            }
            fn visit_unit<E: de::Error>(self) -> Result<RawLine, E> {
                Ok(RawLine::Other("null".into()))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for RawStep {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawStep;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a step object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<RawStep, A::Error> {
                let mut s = RawStepFields::default();
                let dup = &mut s.duplicate;
                while let Some(k) = a.next_key::<Key>()? {
                    match k {
                        Key::Known(k @ "input") => put(&mut s.input, a.next_value()?, k, dup),
                        Key::Known(k @ "output") => put(&mut s.output, a.next_value()?, k, dup),
                        Key::Known(k @ "phase") => put(&mut s.phase, a.next_value()?, k, dup),
                        Key::Known(k @ "action") => put(&mut s.action, a.next_value()?, k, dup),
                        Key::Known(k @ "features") => put(&mut s.features, a.next_value()?, k, dup),
                        Key::Known(k @ "embedding") => put(&mut s.embedding, a.next_value()?, k, dup),
                        Key::Known(k @ "props") => put(&mut s.props, a.next_value()?, k, dup),
                        Key::Known(k) => {
                            a.next_value::<IgnoredAny>()?;
                            s.unknown.get_or_insert_with(|| k.to_string());
                        }
                        Key::Unknown(k) => {
                            a.next_value::<IgnoredAny>()?;
                            s.unknown.get_or_insert(k);
                        }
                    }
                }
                Ok(RawStep::Step(Box::new(s)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, a: A) -> Result<RawStep, A::Error> {
                LeafVisitor.visit_seq(a).map(RawStep::Other)
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<RawStep, E> {
                LeafVisitor.visit_bool(v).map(RawStep::Other)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawStep, E> {
                LeafVisitor.visit_i64(v).map(RawStep::Other)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawStep, E> {
                LeafVisitor.visit_u64(v).map(RawStep::Other)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawStep, E> {
                LeafVisitor.visit_f64(v).map(RawStep::Other)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawStep, E> {
                LeafVisitor.visit_str(v).map(RawStep::Other)
            }
            fn visit_unit<E: de::Error>(self) -> Result<RawStep, E> {
                Ok(RawStep::Other(Leaf::Null))
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<EpisodeRecord>, IoError> {
        let mut v = Vec::new();
        parse_episodes(text, Path::new("t.jsonl"), |e| {
            v.push(e);
            Ok(())
        })?;
        Ok(v)
    }

    fn err(text: &str) -> String {
        parse(text).expect_err("invalid").to_string()
    }

    #[test]
    fn non_finite_tokens_are_marked_only_outside_strings() {
        let s = mark_non_finite(r#"{"id": "NaN", "a": [NaN, -Infinity, 1]}"#);
        assert_eq!(s, format!(r#"{{"id": "NaN", "a": ["{m}NaN", "{m}-Infinity", 1]}}"#, m = NON_FINITE_MARK_JSON));
    }

    #[test]
    fn every_field_reads() {
        let eps = parse(
            "\u{feff}{\"id\": 7, \"steps\": [{\"input\": \"a\", \"output\": null, \"action\": [1, 2.5], \
             \"features\": [0.5], \"embedding\": [1e-3], \"phase\": 2, \"props\": [\"p\"]}]}\n\n{\"steps\": \
             [{\"input\": 3, \"output\": \"x\"}]}\n",
        )
        .unwrap();
        assert_eq!(eps.len(), 2);
        assert_eq!((eps[0].line, eps[0].id.as_str(), eps[1].line, eps[1].id.as_str()), (1, "7", 3, "1"));
        let s = &eps[0].steps[0];
        assert_eq!(s.input.as_deref(), Some("a"));
        assert_eq!(s.output, None);
        assert_eq!(s.action.as_deref(), Some(&[1.0, 2.5][..]));
        assert_eq!(s.features.as_deref(), Some(&[0.5][..]));
        assert_eq!(s.embedding.as_deref(), Some(&[1e-3][..]));
        assert_eq!(s.phase.as_deref(), Some("2"));
        assert_eq!(s.props.as_deref(), Some(&["p".to_string()][..]));
        assert_eq!(eps[1].steps[0].input.as_deref(), Some("3"));
        assert_eq!(eps[1].steps[0].output.as_deref(), Some("x"));
    }

    #[test]
    fn errors_name_file_line_episode_step() {
        let two = "{\"id\": \"a\", \"steps\": [{\"input\": \"c\"}]}\n";
        let cases = [
            ("", "t.jsonl: the file has no episodes (expected one JSON object per line)"),
            ("{\"steps\": [\n", "t.jsonl:1:11: not a JSON episode: EOF while parsing a list"),
            ("[1]\n", "t.jsonl:1: expected an episode object {\"id\": ..., \"steps\": [...]}, got an array"),
            (
                "{\"id\": true, \"steps\": []}",
                "t.jsonl:1: episode 0: `id` must be a string or an integer, got a boolean",
            ),
            ("{\"id\": \"a\"}", "t.jsonl:1: episode a: missing field `steps`"),
            ("{\"id\": \"a\", \"steps\": []}", "t.jsonl:1: episode a: the episode has no steps"),
            ("{\"id\": \"a\", \"steps\": 3}", "t.jsonl:1: episode a: `steps` must be an array, got 3"),
            ("{\"id\": \"a\", \"steps\": [1]}", "t.jsonl:1: episode a, step 0: expected a step object, got 1"),
            (
                "{\"id\": \"a\", \"steps\": [{}], \"x\": 1}",
                "t.jsonl:1: episode a: unknown field `x`: an episode has `id` and `steps`",
            ),
            (
                "{\"id\": \"a\", \"steps\": [{\"input\": 1}], \"id\": \"b\"}",
                "t.jsonl:1: episode b: duplicate field `id`",
            ),
            (
                "{\"id\": \"a\", \"steps\": [{\"actoin\": [1]}]}",
                "t.jsonl:1: episode a, step 0: unknown field `actoin`: a step has `input`, `output`, `action`, \
                 `features`, `embedding`, `phase`, `props`",
            ),
            (
                "{\"id\": \"a\", \"steps\": [{\"input\": [1]}]}",
                "t.jsonl:1: episode a, step 0: `input` must be a symbol name (a string or an integer), got an array",
            ),
            (
                "{\"id\": \"a\", \"steps\": [{\"action\": [1, NaN]}]}",
                "t.jsonl:1: episode a, step 0: `action[1]` is NaN: expected a finite number",
            ),
            (
                "{\"id\": \"a\", \"steps\": [{\"embedding\": [-Infinity]}]}",
                "t.jsonl:1: episode a, step 0: `embedding[0]` is -Infinity: expected a finite number",
            ),
            (
                "{\"id\": \"a\", \"steps\": [{\"features\": [null]}]}",
                "t.jsonl:1: episode a, step 0: `features[0]` is null: expected a finite number",
            ),
            (
                "{\"id\": \"a\", \"steps\": [{\"action\": [\"NaN\"]}]}",
                "t.jsonl:1: episode a, step 0: `action[0]` is \"NaN\": expected a finite number",
            ),
            (
                "{\"id\": \"a\", \"steps\": [{\"action\": 1}]}",
                "t.jsonl:1: episode a, step 0: `action` must be an array of numbers, got 1",
            ),
            (
                "{\"id\": \"a\", \"steps\": [{\"props\": [1]}]}",
                "t.jsonl:1: episode a, step 0: `props[0]` is 1: expected a proposition name (a string)",
            ),
        ];
        for (text, want) in cases {
            assert_eq!(err(text), want, "{text}");
        }
        let second = format!("{two}\n{{\"id\": \"b\", \"steps\": [{{\"input\": \"c\"}}, {{\"input\": NaN}}]}}");
        assert_eq!(
            err(&second),
            "t.jsonl:3: episode b, step 1: `input` must be a symbol name (a string or an integer), got NaN"
        );
    }
}
