//! Storm's explicit DRN format (`.drn`), read and written, so models travel between enap and
//! Storm (`storm --explicit-drn m.drn`, `stormpy.build_model_from_drn`).
//!
//! A DRN file is a header (`@type: DTMC` or `MDP`, `@value_type`, `@parameters`,
//! `@reward_models`, `@nr_states`, `@nr_choices`) and, after `@model`, one block per state in
//! order: `state N [rewards] labels…`, then per choice `\taction NAME [rewards]` and its
//! branches `\t\tTARGET : PROB`. Probabilities are decimals or fractions `p/q`; reward models
//! are read and dropped (enap has no reward properties); parametric, interval and
//! continuous-time models are refused. The labels follow [`crate::io::explicit`]: `init` marks
//! the initial state, the others become propositions, action names become inputs.
//!
//! The writer adds what Storm ignores but enap needs for an exact round trip: a comment
//! `// enap-inputs: [...]` with the input alphabet (order and unused inputs), and a comment
//! line `//"NAME"` after a state whose name is not `sN` (Storm writes state valuations there,
//! which the reader takes as the state's name). A PMM with one input is written as a DTMC.
//! Probabilities are written in Rust's shortest form that reads back to the same `f64`.

use std::io::{self, BufRead, Write};
use std::path::Path;

use super::explicit::{
    check_init_label, default_name, explicit_view, parse_prob, ExplicitBuilder, DEADLOCK_ACTION, INIT_LABEL,
};
use super::{AnyModel, IoError, Location};
use crate::automata::PmmState;

/// The header comment that declares the input alphabet.
const INPUTS_COMMENT: &str = "// enap-inputs: ";

/// Writes `model` as DRN.
///
/// # Errors
/// `InvalidInput` when DRN cannot hold the model (transition outputs that are not state labels,
/// a Mealy machine, a proposition `init` on another state than the initial one, an action
/// name with white space, a label with a quote), else the error of `w`.
pub fn write_drn(model: &AnyModel, w: &mut impl Write) -> io::Result<()> {
    let invalid = |m: String| io::Error::new(io::ErrorKind::InvalidInput, m);
    let p = explicit_view(model, "DRN").map_err(invalid)?;
    check_init_label(&p, "DRN").map_err(invalid)?;
    let inputs = p.inputs().symbols();
    if let Some(a) = inputs.iter().find(|a| a.is_empty() || a.chars().any(char::is_whitespace)) {
        return Err(invalid(format!("the action {a:?} is empty or contains white space, which DRN cannot hold")));
    }
    for s in p.state_ids() {
        if let Some(l) = p.state(s).props.iter().find(|l| l.is_empty() || l.contains('"') || l.starts_with('[')) {
            return Err(invalid(format!(
                "the proposition {l:?} of state {} is empty, contains a quote or starts with `[`, which DRN cannot hold",
                p.state(s).label
            )));
        }
    }
    let chain = inputs.len() == 1;
    let choices: usize = p.state_ids().map(|s| p.enabled(s).count().max(1)).sum();
    let mut w = io::BufWriter::with_capacity(1 << 20, w);
    writeln!(w, "// Exported by enap: {} states, {} actions", p.num_states(), inputs.len())?;
    writeln!(w, "{INPUTS_COMMENT}{}", serde_json::to_string(inputs).expect("strings serialise"))?;
    writeln!(w, "@type: {}", if chain { "DTMC" } else { "MDP" })?;
    writeln!(w, "@value_type: double")?;
    writeln!(w, "@parameters\n\n@reward_models\n")?;
    writeln!(w, "@nr_states\n{}\n@nr_choices\n{choices}\n@model", p.num_states())?;
    for s in p.state_ids() {
        let st = p.state(s);
        write!(w, "state {}", s.0)?;
        if s == p.initial() {
            write!(w, " {INIT_LABEL}")?;
        }
        for l in st.props.iter().filter(|l| *l != INIT_LABEL) {
            if l.chars().any(char::is_whitespace) {
                write!(w, " \"{l}\"")?;
            } else {
                write!(w, " {l}")?;
            }
        }
        writeln!(w)?;
        if st.label != default_name(s.index()) {
            writeln!(w, "//{}", serde_json::to_string(&st.label).expect("strings serialise"))?;
        }
        let mut any = false;
        for i in p.enabled(s) {
            any = true;
            writeln!(w, "\taction {}", inputs[i.index()])?;
            for b in p.distribution(s, i) {
                writeln!(w, "\t\t{} : {}", b.to.0, Prob(b.prob))?;
            }
        }
        if !any {
            writeln!(w, "\taction {DEADLOCK_ACTION}\n\t\t{} : 1", s.0)?;
        }
    }
    w.flush()
}

/// A probability in the shortest decimal that reads back to the same `f64` (exponent form
/// below 1e-5).
pub(crate) struct Prob(pub(crate) f64);

impl std::fmt::Display for Prob {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0 != 0.0 && self.0.abs() < 1e-5 {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// Reads a DRN model from `r`; `path` names the source in errors. `normalize` divides each
/// distribution by its sum (for files written with few digits, as Storm does by default).
///
/// # Errors
/// An [`IoError`] naming the line: a header line enap does not know, a model type other than
/// DTMC and MDP, state ids out of order, a branch outside a choice, a bad probability, a target
/// past `@nr_states`, counts that disagree with the header, a distribution that does not sum to 1.
pub fn read_drn(r: impl BufRead, path: &Path, normalize: bool) -> Result<AnyModel, IoError> {
    let mut lines = Lines { r, line: 0, path };
    let mut buf = String::new();
    let mut next_buf = String::new();
    let err = |line: usize, m: String| {
        IoError::new(path, if line == 0 { Location::File } else { Location::Line { line, column: 0 } }, m)
    };
    // Header.
    let mut chain = None;
    let (mut nr_states, mut nr_choices) = (None, None);
    let mut b = ExplicitBuilder::default();
    loop {
        if !lines.next(&mut buf)? {
            return Err(err(lines.line, "the file ends before `@model`".into()));
        }
        let at = lines.line;
        let line = buf.trim_end();
        if line.is_empty() {
            continue;
        }
        if let Some(decl) = line.strip_prefix(INPUTS_COMMENT) {
            let names: Vec<String> = serde_json::from_str(decl)
                .map_err(|e| err(at, format!("`enap-inputs` must be a JSON array of strings: {e}")))?;
            for n in names {
                if b.inputs.index_of(&n).is_some() {
                    return Err(err(at, format!("`enap-inputs` lists `{n}` twice")));
                }
                b.inputs.insert(n);
            }
            continue;
        }
        if line.starts_with("//") {
            continue;
        }
        if let Some(t) = line.strip_prefix("@type:") {
            chain = Some(match t.trim() {
                "DTMC" => true,
                "MDP" => false,
                other => {
                    return Err(err(at, format!("enap reads DTMC and MDP models, not `{other}`")));
                }
            });
            continue;
        }
        if let Some(t) = line.strip_prefix("@value_type:") {
            match t.trim() {
                "double" | "rational" => continue,
                other => return Err(err(at, format!("enap reads `double` and `rational` values, not `{other}`"))),
            }
        }
        match line {
            "@parameters" => {
                let at = lines.line + 1;
                if lines.next(&mut next_buf)? && !next_buf.trim().is_empty() {
                    return Err(err(
                        at,
                        "parametric models are not supported (the `@parameters` line is not empty)".into(),
                    ));
                }
            }
            "@reward_models" => {
                lines.next(&mut next_buf)?;
            }
            "@placeholders" => return Err(err(at, "placeholders (parametric models) are not supported".into())),
            "@nr_states" | "@nr_choices" => {
                let at = lines.line + 1;
                let v = if lines.next(&mut next_buf)? { next_buf.trim().parse::<u64>().ok() } else { None };
                let Some(v) = v else { return Err(err(at, format!("expected the number after `{line}`"))) };
                if line == "@nr_states" {
                    nr_states = Some(v);
                } else {
                    nr_choices = Some(v);
                }
            }
            "@model" => break,
            _ => {
                return Err(err(
                    at,
                    format!(
                        "expected a header line (`@type: DTMC|MDP`, `@value_type`, `@parameters`, `@reward_models`, \
                         `@nr_states`, `@nr_choices`, `@model`), found `{line}`"
                    ),
                ))
            }
        }
    }
    let header_at = lines.line;
    let Some(chain) = chain else { return Err(err(header_at, "`@type` must come before `@model`".into())) };
    let Some(nr_states) = nr_states else {
        return Err(err(header_at, "`@nr_states` must come before `@model`".into()));
    };
    // Body.
    let mut name_line = false;
    let mut choices_here = 0usize;
    while lines.next(&mut buf)? {
        let at = lines.line;
        let line = buf.as_str();
        if let Some(c) = line.strip_prefix("//") {
            // The comment right after a state line names the state.
            if name_line {
                let name = if c.starts_with('"') {
                    serde_json::from_str::<String>(c).map_err(|e| err(at, format!("bad state name {c}: {e}")))?
                } else {
                    c.trim().to_string()
                };
                b.states.last_mut().expect("a state was read").label = name;
            }
            name_line = false;
            continue;
        }
        name_line = false;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(rest) = line.strip_prefix("state ") {
            let (id, rest) = rest.split_once(' ').unwrap_or((rest, ""));
            let expected = b.states.len();
            match id.parse::<u64>() {
                Ok(v) if v == expected as u64 => {}
                _ => {
                    return Err(err(
                        at,
                        format!("expected state {expected} (states come in order, without gaps), found `{id}`"),
                    ))
                }
            }
            if expected as u64 >= nr_states {
                return Err(err(at, format!("more states than the {nr_states} of `@nr_states`")));
            }
            let mut st = PmmState { label: default_name(expected), props: Vec::new() };
            let rest = skip_rewards(rest.trim_start()).map_err(|m| err(at, m))?;
            for l in labels(rest).map_err(|m| err(at, m))? {
                if l == INIT_LABEL {
                    b.initial.push(expected as u32);
                } else if !st.props.contains(&l) {
                    st.props.push(l);
                }
            }
            b.states.push(st);
            name_line = true;
            choices_here = 0;
        } else if let Some(rest) = line.strip_prefix("action ") {
            if b.states.is_empty() {
                return Err(err(at, "an action before the first state".into()));
            }
            let name = rest.split_whitespace().next().unwrap_or("");
            skip_rewards(rest[name.len()..].trim_start()).map_err(|m| err(at, m))?;
            choices_here += 1;
            if chain && choices_here > 1 {
                return Err(err(at, format!("state {} of a DTMC has a second action", b.states.len() - 1)));
            }
            b.choice(b.states.len() as u32 - 1, name, at);
        } else {
            let Some((t, p)) = line.split_once(':') else {
                return Err(err(at, format!("expected `state N …`, `action NAME` or `TARGET : PROB`, found `{line}`")));
            };
            if !b.in_choice() || b.choice_owner() != Some(b.states.len() as u32 - 1) || choices_here == 0 {
                return Err(err(at, "a transition outside an action (expected `action NAME` first)".into()));
            }
            let t = t.trim();
            let to = match t.parse::<u64>() {
                Ok(v) if v < nr_states => v as u32,
                Ok(v) => {
                    return Err(err(at, format!("target state {v} is past the {nr_states} states of `@nr_states`")))
                }
                Err(_) => return Err(err(at, format!("expected a target state number, found `{t}`"))),
            };
            let p = p.trim();
            match parse_prob(p) {
                Some(x) if x > 0.0 && x <= 1.0 + crate::automata::PROB_SUM_TOLERANCE => b.branch(to, x),
                _ => return Err(err(at, format!("expected a probability in (0, 1], found `{p}`"))),
            }
        }
    }
    if b.states.len() as u64 != nr_states {
        return Err(err(
            lines.line,
            format!("`@nr_states` is {nr_states}, but the file has {} states", b.states.len()),
        ));
    }
    if let Some(c) = nr_choices.filter(|&c| c != 0 && c != b.num_choices() as u64) {
        return Err(err(lines.line, format!("`@nr_choices` is {c}, but the file has {} actions", b.num_choices())));
    }
    b.build(normalize).map(AnyModel::Pmm).map_err(|(line, m)| err(line, m))
}

/// Reads a DRN file (see [`read_drn`]).
pub fn read_drn_file(path: &Path, normalize: bool) -> Result<AnyModel, IoError> {
    let f = std::fs::File::open(path)
        .map_err(|e| IoError::new(path, Location::File, format!("cannot read the file: {e}")))?;
    read_drn(io::BufReader::with_capacity(1 << 20, f), path, normalize)
}

/// Lines with their 1-based numbers.
struct Lines<'p, R> {
    r: R,
    line: usize,
    path: &'p Path,
}

impl<R: BufRead> Lines<'_, R> {
    /// Reads the next line into `buf` without its line break; `false` at the end.
    fn next(&mut self, buf: &mut String) -> Result<bool, IoError> {
        buf.clear();
        let n = self.r.read_line(buf).map_err(|e| {
            IoError::new(
                self.path,
                Location::Line { line: self.line + 1, column: 0 },
                format!("cannot read the line: {e}"),
            )
        })?;
        if n == 0 {
            return Ok(false);
        }
        self.line += 1;
        while buf.ends_with(['\n', '\r']) {
            buf.pop();
        }
        if self.line == 1 && buf.starts_with('\u{feff}') {
            buf.drain(..3);
        }
        Ok(true)
    }
}

/// The text after a `[r1, r2]` reward list (rewards are dropped).
fn skip_rewards(s: &str) -> Result<&str, String> {
    match s.strip_prefix('[') {
        Some(r) => match r.find(']') {
            Some(end) => Ok(r[end + 1..].trim_start()),
            None => Err("a reward list `[…` without its `]`".into()),
        },
        None => Ok(s),
    }
}

/// State labels: bare words, or `"quoted words"`.
fn labels(mut s: &str) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    loop {
        s = s.trim_start();
        if s.is_empty() {
            return Ok(out);
        }
        if let Some(r) = s.strip_prefix('"') {
            let end = r.find('"').ok_or("a label `\"…` without its closing quote")?;
            out.push(r[..end].to_string());
            s = &r[end + 1..];
        } else {
            let end = s.find(char::is_whitespace).unwrap_or(s.len());
            out.push(s[..end].to_string());
            s = &s[end..];
        }
    }
}
