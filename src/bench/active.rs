//! The active-learning benchmark: learn deterministic models with a learner and an oracle by
//! name, check the result against the model, and tabulate what each run cost (`enap bench
//! active` runs it over a folder of models).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::automata::ops::{equivalent, minimize};
use crate::automata::AnyModel;
use crate::automata::{Dfa, Mealy, Moore, SymbolIdx};
use crate::learn::hypothesis::with_output_indices;
use crate::learn::{
    Algorithm, Experiment, LearnedMachine, LearnerConfig, LearningStats, MachineOracle, OracleError, OracleSpec,
};

/// One measured run.
#[derive(Clone, Debug)]
pub struct Row {
    /// The model's name (its path under the suite).
    pub model: String,
    /// `dfa`, `mealy` or `moore`.
    pub kind: &'static str,
    /// States of the model as given.
    pub target_states: usize,
    /// States of its minimal form.
    pub minimal_states: usize,
    /// Whether the learned machine is equivalent to the model.
    pub equivalent: bool,
    /// What the run cost.
    pub stats: LearningStats,
}

/// Appends every `.dot`, `.gv` and `.json` file under `dir` (recursively) to `out`.
pub fn collect_models(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            collect_models(&path, out)?;
        } else if matches!(path.extension().and_then(|e| e.to_str()), Some("dot" | "gv" | "json")) {
            out.push(path);
        }
    }
    Ok(())
}

/// A model to learn, with Mealy and Moore outputs replaced by their indices (the system
/// answers with ids, not fresh strings).
pub enum Target {
    /// A DFA.
    Dfa(Dfa),
    /// A Mealy machine.
    Mealy(Mealy<String, SymbolIdx>),
    /// A Moore machine.
    Moore(Moore<String, SymbolIdx>),
}

impl Target {
    /// The model as a target; `None` for a PMM (not deterministic).
    pub fn new(model: AnyModel) -> Option<Self> {
        match model {
            AnyModel::Dfa(m) => Some(Target::Dfa(m)),
            AnyModel::Mealy(m) => Some(Target::Mealy(with_output_indices(&m))),
            AnyModel::Moore(m) => Some(Target::Moore(with_output_indices(&m))),
            AnyModel::Pmm(_) => None,
        }
    }

    /// Learns the model once with `algorithm` and `oracle` (seeded by `seed`) and checks the
    /// result against it; `name` labels the row.
    pub fn measure(&self, name: &str, algorithm: Algorithm, oracle: OracleSpec, seed: u64) -> Result<Row, OracleError> {
        match self {
            Target::Dfa(m) => measure(name, "dfa", m, algorithm, oracle, seed),
            Target::Mealy(m) => measure(name, "mealy", m, algorithm, oracle, seed),
            Target::Moore(m) => measure(name, "moore", m, algorithm, oracle, seed),
        }
    }
}

fn measure<H>(
    name: &str,
    kind: &'static str,
    target: &H,
    algorithm: Algorithm,
    oracle: OracleSpec,
    seed: u64,
) -> Result<Row, OracleError>
where
    H: LearnedMachine + Clone + 'static,
    H: crate::automata::ops::Quotient,
{
    let learner = algorithm.learner::<H>(target.inputs().clone(), &LearnerConfig::default());
    let outcome =
        Experiment::builder(learner, oracle.build::<H, H>(target, seed)).run(MachineOracle::symbols(target))?;
    let is_equivalent = equivalent(&outcome.hypothesis, target).unwrap_or(false);
    let mut stats = outcome.stats;
    stats.equivalent_to_target = Some(is_equivalent);
    Ok(Row {
        model: name.to_string(),
        kind,
        target_states: target.num_states(),
        minimal_states: minimize(target).num_states(),
        equivalent: is_equivalent,
        stats,
    })
}

/// The rows as an aligned text table (what `enap bench active` prints).
pub fn table(rows: &[Row]) -> String {
    let header = [
        "model",
        "algorithm",
        "states",
        "equivalent",
        "membership_queries",
        "membership_symbols",
        "equivalence_queries",
        "seconds",
    ];
    let cells: Vec<[String; 8]> = rows
        .iter()
        .map(|r| {
            [
                r.model.clone(),
                r.stats.algorithm.clone(),
                r.stats.states.to_string(),
                r.equivalent.to_string(),
                r.stats.membership_queries.to_string(),
                r.stats.membership_symbols.to_string(),
                r.stats.equivalence_queries.to_string(),
                format!("{:.4}", r.stats.total_seconds),
            ]
        })
        .collect();
    let mut width = header.map(str::len);
    for c in &cells {
        for (w, s) in width.iter_mut().zip(c) {
            *w = (*w).max(s.chars().count());
        }
    }
    let mut out = String::new();
    let line = |out: &mut String, c: &[&str]| {
        for (j, (s, w)) in c.iter().zip(&width).enumerate() {
            if j == 0 || j == 1 {
                let _ = write!(out, "{s:<w$}  ");
            } else {
                let _ = write!(out, "{s:>w$}  ");
            }
        }
        out.truncate(out.trim_end().len());
        out.push('\n');
    };
    line(&mut out, &header);
    for c in &cells {
        line(&mut out, &c.iter().map(String::as_str).collect::<Vec<_>>());
    }
    out
}

/// The rows as CSV, every statistics field (what `--csv` writes).
pub fn csv(rows: &[Row]) -> String {
    let mut out = String::from(
        "model,type,target_states,minimal_states,algorithm,oracle,states,equivalent,learning_rounds,\
         membership_queries,membership_symbols,cache_hits,equivalence_queries,eq_oracle_queries,eq_oracle_symbols,\
         learning_seconds,total_seconds\n",
    );
    for r in rows {
        let s = &r.stats;
        let quote =
            |x: &str| if x.contains([',', '"']) { format!("\"{}\"", x.replace('"', "\"\"")) } else { x.to_string() };
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.6},{:.6}",
            quote(&r.model),
            r.kind,
            r.target_states,
            r.minimal_states,
            s.algorithm,
            quote(&s.oracle),
            s.states,
            r.equivalent,
            s.learning_rounds,
            s.membership_queries,
            s.membership_symbols,
            s.cache_hits,
            s.equivalence_queries,
            s.eq_oracle_queries,
            s.eq_oracle_symbols,
            s.learning_seconds,
            s.total_seconds
        );
    }
    out
}
