//! Counterexamples people can read: a [`Run`] as input/output words, as a step table, as JSON,
//! and as a DOT picture of the model with the violating path highlighted. For a learned PMM,
//! each step lists the demonstration episodes and steps behind its edge
//! ([`EdgeStats::provenance`](crate::automata::EdgeStats)).

use std::fmt::Write as _;

use serde_json::{json, Value};

use super::system::TransitionSystem;
use super::{Run, RunStep};
use crate::automata::{Pmm, Provenance, StateId};

/// How many provenance entries a step shows in the table (JSON lists them all).
const EVIDENCE_SHOWN: usize = 5;

/// The demonstration steps behind a run step's edge (empty unless the model is a learned PMM).
pub fn evidence(system: &TransitionSystem, pmm: Option<&Pmm>, step: &RunStep) -> Vec<Provenance> {
    let Some(pmm) = pmm else { return Vec::new() };
    let st = system.step(step.step);
    pmm.distribution(step.from, st.input)
        .get(st.branch as usize)
        .and_then(|b| b.stats.as_ref())
        .map(|s| s.provenance.clone())
        .unwrap_or_default()
}

fn step_json(system: &TransitionSystem, pmm: Option<&Pmm>, s: &RunStep) -> Value {
    let st = system.step(s.step);
    let mut obj = json!({
        "state": system.state_name(s.from),
        "input": system.input_name(st.input),
        "output": system.step_output(st),
        "to": system.state_name(st.to),
    });
    if let Some(m) = pmm {
        obj["prob"] = json!(st.prob);
        let ev: Vec<Value> = evidence(system, pmm, s)
            .iter()
            .map(|p| {
                let mut e = json!({"episode": p.episode, "step": p.step});
                if !m.episode_ids().is_empty() {
                    e["id"] = json!(m.episode_name(p.episode));
                }
                e
            })
            .collect();
        obj["evidence"] = Value::Array(ev);
    }
    obj
}

/// The run as JSON: `kind` (`lasso` or `finite`), `inputs`/`outputs` of the prefix,
/// `cycle_inputs`/`cycle_outputs` (lasso only), `end` (the cycle's or the run's last state),
/// and `steps`/`cycle` with every step (`state`, `input`, `output`, `to`; for a PMM also `prob`
/// and `evidence`).
pub fn to_json(system: &TransitionSystem, pmm: Option<&Pmm>, run: &Run) -> Value {
    let (pi, ci) = run.inputs(system);
    let (po, co) = run.outputs(system);
    let mut v = json!({
        "kind": if run.is_lasso() { "lasso" } else { "finite" },
        "inputs": pi,
        "outputs": po,
    });
    if run.is_lasso() {
        v["cycle_inputs"] = json!(ci);
        v["cycle_outputs"] = json!(co);
    }
    v["end"] = json!(system.state_name(run.end));
    v["steps"] = Value::Array(run.prefix.iter().map(|s| step_json(system, pmm, s)).collect());
    if run.is_lasso() {
        v["cycle"] = Value::Array(run.cycle.iter().map(|s| step_json(system, pmm, s)).collect());
    }
    v
}

/// The run as a step table, e.g.
/// ```text
///   step  state  input  output  next
///   0     s0     a      x       s1
/// ↻ 1     s1     b      y       s1
/// ```
/// (`↻` marks the cycle; a finite run ends with its last state.)
pub fn to_table(system: &TransitionSystem, pmm: Option<&Pmm>, run: &Run) -> String {
    let mut out = table(system, pmm, run, None);
    if run.is_lasso() {
        let _ = writeln!(out, "(the ↻ steps repeat forever from state {})", system.state_name(run.end));
    } else {
        let _ = writeln!(out, "(the run ends in state {})", system.state_name(run.end));
    }
    out
}

/// A finite run as a step table with two more columns: each step's probability `p` and the
/// `cumulative` probability of the run up to it (`probs[i]` for step `i`), e.g. for a witness
/// path of a probabilistic query. No closing line: the caller says how the run ends.
/// ```text
///   step  state  input  output  next  p       cumulative
///   0     q3     c9     -       q5    0.5000  0.5000      from tau2 step 3
/// ```
pub fn to_table_with_probabilities(
    system: &TransitionSystem,
    pmm: Option<&Pmm>,
    run: &Run,
    probs: &[(f64, f64)],
) -> String {
    table(system, pmm, run, Some(probs))
}

/// A probability for a table: four decimals, or scientific notation when that would show 0.
pub fn format_probability(p: f64) -> String {
    if p == 0.0 || p >= 1e-3 {
        format!("{p:.4}")
    } else {
        format!("{p:.3e}")
    }
}

fn table(system: &TransitionSystem, pmm: Option<&Pmm>, run: &Run, probs: Option<&[(f64, f64)]>) -> String {
    let mut header: Vec<String> =
        ["", "step", "state", "input", "output", "next"].iter().map(|s| s.to_string()).collect();
    if probs.is_some() {
        header.extend(["p".to_string(), "cumulative".to_string()]);
    }
    let mut rows: Vec<Vec<String>> = vec![header];
    let mut evid: Vec<String> = vec![String::new()];
    for (i, s) in run.prefix.iter().chain(&run.cycle).enumerate() {
        let st = system.step(s.step);
        let out = system.step_output(st).unwrap_or("-");
        let mark = if i >= run.prefix.len() { "↻" } else { " " };
        let mut row = vec![
            mark.into(),
            i.to_string(),
            system.state_name(s.from).into(),
            system.input_name(st.input).into(),
            out.into(),
            system.state_name(st.to).into(),
        ];
        if let Some(probs) = probs {
            let (p, cumulative) = probs.get(i).copied().unwrap_or((st.prob, f64::NAN));
            row.extend([format_probability(p), format_probability(cumulative)]);
        }
        rows.push(row);
        let ev = evidence(system, pmm, s);
        let mut e = String::new();
        if let Some(m) = pmm {
            if probs.is_none() {
                let _ = write!(e, "p={:.4}", st.prob);
            }
            if !ev.is_empty() {
                let shown: Vec<String> = ev
                    .iter()
                    .take(EVIDENCE_SHOWN)
                    .map(|p| format!("{} step {}", m.episode_name(p.episode), p.step))
                    .collect();
                let sep = if e.is_empty() { "" } else { "  " };
                let _ = write!(e, "{sep}from {}", shown.join(", "));
                if ev.len() > EVIDENCE_SHOWN {
                    let _ = write!(e, " (+{} more)", ev.len() - EVIDENCE_SHOWN);
                }
            }
        }
        evid.push(e);
    }
    let columns = rows[0].len();
    let widths: Vec<usize> =
        (0..columns).map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0)).collect();
    let mut out = String::new();
    for (r, e) in rows.iter().zip(&evid) {
        let mut line = String::new();
        for (c, cell) in r.iter().enumerate() {
            let pad = widths[c] - cell.chars().count();
            let _ = write!(line, "{cell}{}  ", " ".repeat(pad));
        }
        line.push_str(e);
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// A one-line summary: `prefix a/x b/y, then (c/z)^ω` or `a/x b/y, ending in s3`.
pub fn to_words(system: &TransitionSystem, run: &Run) -> String {
    let (pi, ci) = run.inputs(system);
    let (po, co) = run.outputs(system);
    let word = |i: &[String], o: &[Option<String>]| {
        i.iter()
            .zip(o)
            .map(|(i, o)| match o {
                Some(o) => format!("{i}/{o}"),
                None => i.clone(),
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let p = if pi.is_empty() { "ε".to_string() } else { word(&pi, &po) };
    if run.is_lasso() {
        format!("{p}, then ({})^ω", word(&ci, &co))
    } else {
        format!("{p}, ending in {}", system.state_name(run.end))
    }
}

fn dot_id(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The model as DOT with the run's edges drawn red and bold (numbered by step) and its states
/// filled. Models with more than `max_states` states show only the states on the run and the
/// edges between them.
pub fn to_dot(system: &TransitionSystem, run: &Run, max_states: usize) -> String {
    let on_run: Vec<&RunStep> = run.prefix.iter().chain(&run.cycle).collect();
    let mut path_states = std::collections::BTreeSet::from([system.initial()]);
    for s in &on_run {
        path_states.insert(s.from);
        path_states.insert(system.step(s.step).to);
    }
    let shown: Vec<StateId> = if system.num_states() <= max_states {
        system.state_ids().collect()
    } else {
        path_states.iter().copied().collect()
    };
    let shown_set: std::collections::BTreeSet<StateId> = shown.iter().copied().collect();
    let mut out = String::from("digraph counterexample {\n  rankdir=LR;\n  node [shape=circle];\n");
    for &s in &shown {
        let mut attrs = vec![format!("label={}", dot_id(system.state_name(s)))];
        if let Some(o) = system.state_output(s) {
            attrs[0] = format!("label={}", dot_id(&format!("{}|{o}", system.state_name(s))));
        }
        let props: Vec<&str> = system.props_of(s).collect();
        if !props.is_empty() {
            attrs.push(format!("xlabel={}", dot_id(&props.join(","))));
        }
        if path_states.contains(&s) {
            attrs.push("style=filled, fillcolor=\"#ffe0e0\", color=red".into());
        }
        let _ = writeln!(out, "  {} [{}];", dot_id(system.state_name(s)), attrs.join(", "));
    }
    let _ = writeln!(
        out,
        "  __start0 [label=\"\", shape=none];\n  __start0 -> {};",
        dot_id(system.state_name(system.initial()))
    );
    for &s in &shown {
        for id in system.step_range(s) {
            let st = system.step(id);
            if !shown_set.contains(&st.to) {
                continue;
            }
            let mut label = system.input_name(st.input).to_string();
            if let Some(o) = st.output.map(|o| system.output_name(o)) {
                label = format!("{label}/{o}");
            }
            if system.kind() == crate::automata::MachineKind::Pmm {
                label = format!("{label}:{}", st.prob);
            }
            let idx: Vec<String> = on_run
                .iter()
                .enumerate()
                .filter(|(_, r)| r.step == id && r.from == s)
                .map(|(i, _)| i.to_string())
                .collect();
            let attrs = if idx.is_empty() {
                format!("label={}", dot_id(&label))
            } else {
                format!(
                    "label={}, color=red, fontcolor=red, penwidth=2.5",
                    dot_id(&format!("{label} [{}]", idx.join(",")))
                )
            };
            let _ =
                writeln!(out, "  {} -> {} [{attrs}];", dot_id(system.state_name(s)), dot_id(system.state_name(st.to)));
        }
    }
    out.push_str("}\n");
    out
}
