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

/// PRISM's explicit files: a `.tra` transition file, a `.lab` label file beside it (same
/// stem) and, when present, a `.sta` file of state variable values.
///
/// `.tra` is `N M` then `s t p` lines (a DTMC; a fourth column names the action) or `N C M`
/// then `s a t p [action]` lines (an MDP; `a` numbers the choices of `s`); Storm's variant, a
/// first line `dtmc` or `mdp` without counts, is read too. `.lab` is `0="init" 1="goal"` then
/// `s: 0 1` lines, or Storm's `#DECLARATION … #END` then `s init goal`. `.sta` is `(x,y)` then
/// `s:(0,1)` lines; a state is then named `x=0,y=1`. The labels and actions follow
/// [`crate::io::explicit`]; a DTMC's one input is its action name, or `step` when the file
/// names none.
pub mod explicit {
    use std::collections::HashMap;
    use std::io::{self, BufRead, Write};
    use std::path::{Path, PathBuf};

    use crate::automata::PmmState;
    use crate::io::drn::Prob;
    use crate::io::explicit::{
        check_init_label, default_name, explicit_view, labels_of, ExplicitBuilder, DEADLOCK_ACTION, INIT_LABEL,
    };
    use crate::io::{AnyModel, IoError, Location};

    /// The input of a DTMC whose file names no action.
    pub const CHAIN_INPUT: &str = "step";

    /// The `.lab` and `.sta` files that go with `tra`.
    pub fn companions(tra: &Path) -> (PathBuf, PathBuf) {
        (tra.with_extension("lab"), tra.with_extension("sta"))
    }

    fn at(path: &Path, line: usize, m: impl Into<String>) -> IoError {
        IoError::new(path, if line == 0 { Location::File } else { Location::Line { line, column: 0 } }, m)
    }

    fn open(path: &Path) -> Result<io::BufReader<std::fs::File>, IoError> {
        std::fs::File::open(path)
            .map(|f| io::BufReader::with_capacity(1 << 20, f))
            .map_err(|e| IoError::new(path, Location::File, format!("cannot read the file: {e}")))
    }

    /// Reads `tra` with its `.lab` (required: it marks the initial state) and `.sta` (optional).
    /// `normalize` divides each distribution by its sum.
    pub fn read_prism_explicit_file(tra: &Path, normalize: bool) -> Result<AnyModel, IoError> {
        let (lab, sta) = companions(tra);
        let mut b = ExplicitBuilder::default();
        read_tra(open(tra)?, tra, &mut b)?;
        if lab.exists() {
            read_lab(open(&lab)?, &lab, &mut b)?;
        } else {
            return Err(IoError::new(
                tra,
                Location::File,
                format!("the label file {} is missing (it marks the initial state with `init`)", lab.display()),
            ));
        }
        if sta.exists() {
            read_sta(open(&sta)?, &sta, &mut b)?;
        }
        b.build(normalize).map(AnyModel::Pmm).map_err(|(line, m)| at(tra, line, m))
    }

    fn lines<'a, R: BufRead + 'a>(r: R, path: &'a Path) -> impl Iterator<Item = Result<(usize, String), IoError>> + 'a {
        r.lines().enumerate().map(move |(i, l)| {
            l.map(|l| (i + 1, l.trim_start_matches('\u{feff}').trim().to_string()))
                .map_err(|e| at(path, i + 1, format!("cannot read the line: {e}")))
        })
    }

    fn num<T: std::str::FromStr>(tok: Option<&str>, path: &Path, line: usize, what: &str) -> Result<T, IoError> {
        let tok = tok.ok_or_else(|| at(path, line, format!("expected {what}, found the end of the line")))?;
        tok.parse().map_err(|_| at(path, line, format!("expected {what}, found `{tok}`")))
    }

    fn read_tra(r: impl BufRead, path: &Path, b: &mut ExplicitBuilder) -> Result<(), IoError> {
        let mut it = lines(r, path).filter(|l| !matches!(l, Ok((_, s)) if s.is_empty()));
        let Some(first) = it.next() else { return Err(at(path, 0, "the file is empty")) };
        let (line, head) = first?;
        let head: Vec<&str> = head.split_whitespace().collect();
        // `None`: counts not given (Storm's variant).
        let (mdp, n, declared) = match head.as_slice() {
            ["dtmc"] => (false, None, None),
            ["mdp"] => (true, None, None),
            [n, m] => (
                false,
                Some(num::<u64>(Some(n), path, line, "the number of states")?),
                Some(num::<u64>(Some(m), path, line, "the number of transitions")?),
            ),
            [n, _c, m] => (
                true,
                Some(num::<u64>(Some(n), path, line, "the number of states")?),
                Some(num::<u64>(Some(m), path, line, "the number of transitions")?),
            ),
            _ => return Err(at(
                path,
                line,
                "expected the header `STATES TRANSITIONS` (DTMC), `STATES CHOICES TRANSITIONS` (MDP), `dtmc` or `mdp`",
            )),
        };
        let limit = n.unwrap_or(u32::MAX as u64 / 2);
        let mut count = 0u64;
        let mut last: Option<(u32, u32)> = None;
        let mut max_state = 0u32;
        for l in it {
            let (line, text) = l?;
            let mut tok = text.split_whitespace();
            let s: u64 = num(tok.next(), path, line, "a state number")?;
            let a: Option<u32> = if mdp { Some(num(tok.next(), path, line, "a choice number")?) } else { None };
            let t: u64 = num(tok.next(), path, line, "a target state number")?;
            let ptok = tok.next();
            let p = ptok
                .and_then(crate::io::explicit::parse_prob)
                .filter(|&p| p > 0.0 && p <= 1.0 + crate::automata::PROB_SUM_TOLERANCE);
            let Some(p) = p else {
                return Err(at(
                    path,
                    line,
                    format!("expected a probability in (0, 1], found `{}`", ptok.unwrap_or("")),
                ));
            };
            let action = tok.next();
            if let Some(extra) = tok.next() {
                return Err(at(path, line, format!("unexpected `{extra}` after the action")));
            }
            for x in [s, t] {
                if x >= limit {
                    return Err(at(path, line, format!("state {x} is past the {limit} states of the header")));
                }
            }
            let (s, t) = (s as u32, t as u32);
            let key = (s, a.unwrap_or(0));
            if last.is_some_and(|l| key < l) {
                return Err(at(path, line, "transitions must come sorted by state (and choice)"));
            }
            if last != Some(key) {
                let name = match (action, a) {
                    (Some(name), _) => name.to_string(),
                    (None, Some(a)) => a.to_string(),
                    (None, None) => CHAIN_INPUT.to_string(),
                };
                if !mdp && last.is_some_and(|l| l.0 == s) {
                    return Err(at(path, line, "a DTMC state's transitions must come together"));
                }
                b.choice(s, &name, line);
                last = Some(key);
            }
            b.branch(t, p);
            max_state = max_state.max(s).max(t);
            count += 1;
        }
        if let Some(m) = declared.filter(|&m| m != count) {
            return Err(at(path, 0, format!("the header declares {m} transitions, but the file has {count}")));
        }
        let n = n.map_or(max_state as usize + 1, |n| n as usize);
        b.states = (0..n).map(|s| PmmState { label: default_name(s), props: Vec::new() }).collect();
        Ok(())
    }

    fn read_lab(r: impl BufRead, path: &Path, b: &mut ExplicitBuilder) -> Result<(), IoError> {
        let n = b.states.len();
        let mut names: HashMap<String, String> = HashMap::new();
        let mut storm = false;
        let mut header_done = false;
        for l in lines(r, path) {
            let (line, text) = l?;
            if text.is_empty() {
                continue;
            }
            if !header_done {
                if text == "#DECLARATION" {
                    storm = true;
                    continue;
                }
                if storm {
                    if text == "#END" {
                        header_done = true;
                    } else {
                        for name in text.split_whitespace() {
                            names.insert(name.to_string(), name.to_string());
                        }
                    }
                    continue;
                }
                for decl in text.split_whitespace() {
                    let (i, name) = decl
                        .split_once('=')
                        .filter(|(_, q)| q.len() >= 2 && q.starts_with('"') && q.ends_with('"'))
                        .ok_or_else(|| {
                            at(path, line, format!("expected `INDEX=\"NAME\"` declarations, found `{decl}`"))
                        })?;
                    names.insert(i.to_string(), name[1..name.len() - 1].to_string());
                }
                header_done = true;
                continue;
            }
            let (s, rest) = if storm {
                text.split_once(char::is_whitespace).unwrap_or((&text, ""))
            } else {
                text.split_once(':')
                    .ok_or_else(|| at(path, line, format!("expected `STATE: LABELS`, found `{text}`")))?
            };
            let s: usize = num(Some(s.trim()), path, line, "a state number")?;
            if s >= n {
                return Err(at(path, line, format!("state {s} is past the {n} states of the transition file")));
            }
            for key in rest.split_whitespace() {
                let name = names.get(key).ok_or_else(|| at(path, line, format!("label `{key}` is not declared")))?;
                if name == INIT_LABEL {
                    b.initial.push(s as u32);
                } else if !b.states[s].props.contains(name) {
                    b.states[s].props.push(name.clone());
                }
            }
        }
        Ok(())
    }

    fn read_sta(r: impl BufRead, path: &Path, b: &mut ExplicitBuilder) -> Result<(), IoError> {
        let n = b.states.len();
        let mut vars: Vec<String> = Vec::new();
        for l in lines(r, path) {
            let (line, text) = l?;
            if text.is_empty() {
                continue;
            }
            let tuple = |t: &str| -> Option<Vec<String>> {
                let inner = t.trim().strip_prefix('(')?.strip_suffix(')')?;
                Some(inner.split(',').map(|x| x.trim().to_string()).collect())
            };
            if line == 1 || vars.is_empty() {
                vars = tuple(&text)
                    .ok_or_else(|| at(path, line, format!("expected the variables `(x,y,…)`, found `{text}`")))?;
                continue;
            }
            let (s, vals) = text
                .split_once(':')
                .ok_or_else(|| at(path, line, format!("expected `STATE:(values)`, found `{text}`")))?;
            let s: usize = num(Some(s.trim()), path, line, "a state number")?;
            let vals = tuple(vals).filter(|v| v.len() == vars.len()).ok_or_else(|| {
                at(path, line, format!("expected {} values in parentheses, found `{}`", vars.len(), vals.trim()))
            })?;
            if s >= n {
                return Err(at(path, line, format!("state {s} is past the {n} states of the transition file")));
            }
            b.states[s].label = vars.iter().zip(&vals).map(|(x, v)| format!("{x}={v}")).collect::<Vec<_>>().join(",");
        }
        Ok(())
    }

    /// Writes `model` as `tra` plus its `.lab` (each atomically).
    ///
    /// # Errors
    /// `InvalidInput` when the files cannot hold the model (as for DRN; also a label with white
    /// space or a quote), else the I/O error.
    pub fn write_prism_explicit_files(model: &AnyModel, tra: &Path) -> io::Result<()> {
        let invalid = |m: String| io::Error::new(io::ErrorKind::InvalidInput, m);
        let p = explicit_view(model, "PRISM's explicit format").map_err(invalid)?;
        check_init_label(&p, "PRISM's explicit format").map_err(invalid)?;
        let inputs = p.inputs().symbols();
        if let Some(a) = inputs.iter().find(|a| a.is_empty() || a.chars().any(char::is_whitespace)) {
            return Err(invalid(format!(
                "the action {a:?} is empty or contains white space, which a .tra file cannot hold"
            )));
        }
        let labels = labels_of(&p);
        if let Some((l, _)) =
            labels.iter().find(|(l, _)| l.is_empty() || l.contains('"') || l.chars().any(char::is_whitespace))
        {
            return Err(invalid(format!(
                "the label {l:?} is empty or contains a quote or white space, which a .lab file cannot hold"
            )));
        }
        let chain = inputs.len() == 1;
        let n = p.num_states();
        let choices: usize = p.state_ids().map(|s| p.enabled(s).count().max(1)).sum();
        let branches: usize =
            p.state_ids().map(|s| p.enabled(s).map(|i| p.distribution(s, i).len()).sum::<usize>().max(1)).sum();
        crate::io::write_atomic_with(tra, |w| {
            if chain {
                writeln!(w, "{n} {branches}")?;
            } else {
                writeln!(w, "{n} {choices} {branches}")?;
            }
            for s in p.state_ids() {
                let mut k = 0;
                for i in p.enabled(s) {
                    for b in p.distribution(s, i) {
                        if chain {
                            writeln!(w, "{} {} {} {}", s.0, b.to.0, Prob(b.prob), inputs[i.index()])?;
                        } else {
                            writeln!(w, "{} {k} {} {} {}", s.0, b.to.0, Prob(b.prob), inputs[i.index()])?;
                        }
                    }
                    k += 1;
                }
                if k == 0 {
                    if chain {
                        writeln!(w, "{0} {0} 1 {DEADLOCK_ACTION}", s.0)?;
                    } else {
                        writeln!(w, "{0} 0 {0} 1 {DEADLOCK_ACTION}", s.0)?;
                    }
                }
            }
            Ok(())
        })?;
        let (lab, _) = companions(tra);
        crate::io::write_atomic_with(&lab, |w| {
            let mut decl = vec![format!("0=\"{INIT_LABEL}\"")];
            decl.extend(labels.iter().enumerate().map(|(j, (l, _))| format!("{}=\"{l}\"", j + 1)));
            writeln!(w, "{}", decl.join(" "))?;
            let mut per_state: Vec<Vec<usize>> = vec![Vec::new(); n];
            per_state[p.initial().index()].push(0);
            for (j, (_, states)) in labels.iter().enumerate() {
                for &s in states {
                    per_state[s as usize].push(j + 1);
                }
            }
            for (s, ls) in per_state.iter().enumerate().filter(|(_, ls)| !ls.is_empty()) {
                let ls: Vec<String> = ls.iter().map(|x| x.to_string()).collect();
                writeln!(w, "{s}: {}", ls.join(" "))?;
            }
            Ok(())
        })
    }
}
