//! `enap bench active`: learn every deterministic model of a folder (or one seeded random
//! Mealy machine) with each chosen learner, and print what it cost.
//!
//! One row per (model, algorithm): the states learned, whether the result is equivalent to the
//! model, the membership queries and symbols that reached the system (after the cache), the
//! equivalence queries, and the seconds of the learning run in-process (the fastest of
//! `--repeat` runs; model loading and the final equivalence check are outside the clock).
//! `--csv` writes every statistics field.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::super::CliError;
use crate::automata::ops::{equivalent, minimize, random_mealy};
use crate::automata::{Dfa, Mealy, Moore, Symbol, SymbolIdx};
use crate::io::{load_model, AnyModel};
use crate::learn::hypothesis::with_output_indices;
use crate::learn::{
    ActiveLearner, Algorithm, Counterexample, EquivalenceOracle, Experiment, LearnedMachine, Learner, LearnerConfig,
    LearningStats, MachineOracle, MembershipOracle, OracleError, OracleSpec,
};

/// Arguments of `enap bench active`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Every .dot/.json model under --suite (recursively, in path order) that is a DFA, Mealy or Moore
machine is learned by each algorithm; other models (MDPs, stochastic or non-deterministic
machines) are skipped and counted on standard error. --random-mealy N instead learns one seeded
random minimal Mealy machine with N states. Queries are counted after the cache, as in
`enap learn active --stats`. The system answers with output numbers (Mealy and Moore outputs
are replaced by their indices before learning); seconds are the learning run in-process
(learner, cache and equivalence oracle; no model loading), the fastest of --repeat runs.

Examples:
  enap bench active --suite examples/models/aalpy --algorithms lstar,kv,lsharp --oracle perfect
  enap bench active --suite models/ --oracle wp:2 --csv results.csv
  enap bench active --suite models/ --repeat 10 --csv times.csv
  enap bench active --random-mealy 1000 --inputs 5 --outputs 5 --seed 1 --algorithms lsharp")]
pub struct Args {
    /// Folder of models to learn (searched recursively).
    #[arg(long, value_name = "DIR", required_unless_present = "random_mealy", conflicts_with = "random_mealy")]
    pub suite: Option<PathBuf>,
    /// Learn one random minimal Mealy machine with this many states instead of a suite.
    #[arg(long, value_name = "STATES")]
    pub random_mealy: Option<usize>,
    /// With --random-mealy: number of inputs of the random machine.
    #[arg(long, default_value_t = 5, requires = "random_mealy")]
    pub inputs: usize,
    /// With --random-mealy: number of outputs of the random machine.
    #[arg(long, default_value_t = 5, requires = "random_mealy")]
    pub outputs: usize,
    /// Comma-separated learners: lstar, kv, lsharp.
    #[arg(long, default_value = "lstar,kv,lsharp", value_delimiter = ',')]
    pub algorithms: Vec<String>,
    /// Equivalence oracle: perfect, w:K, wp:K (K: extra states), random-wp:N, random-walk:N,
    /// random-words:N or state-prefix:N (N: tests, or steps, per query), as in `enap learn
    /// active`.
    #[arg(long, default_value = "perfect")]
    pub oracle: String,
    /// Seed of the random machine and of random equivalence oracles.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Also write every statistics field, one row per (model, algorithm), to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Learn each (model, algorithm) this many times and report the fastest run's seconds
    /// (query counts are the same every time), so that microsecond runs are not noise.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
}

/// One measured run.
#[derive(Clone, Debug)]
struct Row {
    model: String,
    kind: &'static str,
    target_states: usize,
    minimal_states: usize,
    equivalent: bool,
    stats: LearningStats,
}

/// Runs `enap bench active`.
pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let algorithms: Vec<Algorithm> = args
        .algorithms
        .iter()
        .map(|a| a.trim().parse::<Algorithm>().map_err(|e| CliError::bad_input(format!("--algorithms: {e}"))))
        .collect::<Result<_, _>>()?;
    if algorithms.is_empty() {
        return Err(CliError::bad_input("--algorithms: name at least one of lstar, kv, lsharp"));
    }
    let oracle: OracleSpec = args.oracle.parse().map_err(|e| CliError::bad_input(format!("--oracle: {e}")))?;

    let mut models: Vec<(String, AnyModel)> = Vec::new();
    let mut skipped = Vec::new();
    if let Some(n) = args.random_mealy {
        let m = random_mealy(n, args.inputs, args.outputs, args.seed).map_err(CliError::bad_input)?;
        models.push((format!("random-mealy-{n}x{}-seed{}", args.inputs, args.seed), AnyModel::Mealy(m)));
    } else if let Some(dir) = &args.suite {
        if !dir.is_dir() {
            return Err(CliError::bad_input(format!("--suite {}: not a folder", dir.display())));
        }
        let mut files = Vec::new();
        collect_models(dir, &mut files).map_err(|e| CliError::bad_input(format!("--suite {}: {e}", dir.display())))?;
        files.sort();
        for f in files {
            let name = f.strip_prefix(dir).unwrap_or(&f).display().to_string();
            match load_model(&f) {
                Ok(AnyModel::Pmm(_)) => skipped.push(format!("{name}: not deterministic")),
                Ok(m) => models.push((name, m)),
                Err(e) => skipped.push(format!("{name}: {e}")),
            }
        }
    }

    // Outputs are learned as output indices (the system answers with ids, not fresh strings),
    // built here, before any clock starts.
    let models: Vec<(String, Target)> = models
        .into_iter()
        .map(|(name, m)| {
            let t = match m {
                AnyModel::Dfa(m) => Target::Dfa(m),
                AnyModel::Mealy(m) => Target::Mealy(with_output_indices(&m)),
                AnyModel::Moore(m) => Target::Moore(with_output_indices(&m)),
                AnyModel::Pmm(_) => unreachable!("probabilistic models were skipped"),
            };
            (name, t)
        })
        .collect();
    let total = models.len() * algorithms.len();
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let mut rows = Vec::with_capacity(total);
    for (name, model) in &models {
        for &algorithm in &algorithms {
            if let Some(b) = &bar {
                b.set_message(format!("{name} / {algorithm}"));
            }
            let run = |model: &Target| match model {
                Target::Dfa(m) => measure(name, "dfa", m, algorithm, oracle, args.seed),
                Target::Mealy(m) => measure(name, "mealy", m, algorithm, oracle, args.seed),
                Target::Moore(m) => measure(name, "moore", m, algorithm, oracle, args.seed),
            };
            let failed = |e: OracleError| CliError::failure(format!("{name} / {algorithm}: {e}"));
            let mut row = run(model).map_err(failed)?;
            for _ in 1..args.repeat {
                let again = run(model).map_err(failed)?;
                row.stats.learning_seconds = row.stats.learning_seconds.min(again.stats.learning_seconds);
                row.stats.total_seconds = row.stats.total_seconds.min(again.stats.total_seconds);
            }
            rows.push(row);
            if let Some(b) = &bar {
                b.inc(1);
            }
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    print!("{}", table(&rows));
    for s in &skipped {
        eprintln!("skipped {s}");
    }
    if let Some(path) = &args.csv {
        std::fs::write(path, csv(&rows))
            .map_err(|e| CliError::failure(format!("cannot write {}: {e}", path.display())))?;
    }
    Ok(ExitCode::SUCCESS)
}

fn collect_models(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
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

/// A model to learn, with Mealy and Moore outputs replaced by their indices.
enum Target {
    Dfa(Dfa),
    Mealy(Mealy<String, SymbolIdx>),
    Moore(Moore<String, SymbolIdx>),
}

/// A boxed learner, as a sized [`Learner`].
struct Boxed<H: LearnedMachine>(Box<dyn ActiveLearner<Hypothesis = H, Output = H::Output>>);

impl<H: LearnedMachine> Learner for Boxed<H> {
    type Hypothesis = H;
    type Output = H::Output;
    fn start(&mut self, oracle: &mut dyn MembershipOracle<Output = H::Output>) -> Result<(), OracleError> {
        self.0.start(oracle)
    }
    fn refine(
        &mut self,
        cex: &Counterexample<H::Output>,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<bool, OracleError> {
        self.0.refine(cex, oracle)
    }
    fn hypothesis(&self) -> &H {
        self.0.hypothesis()
    }
}

/// A boxed equivalence oracle, as a sized [`EquivalenceOracle`].
struct BoxedEq<'a, H, O>(Box<dyn EquivalenceOracle<H, Output = O> + 'a>);

impl<H, O: Symbol> EquivalenceOracle<H> for BoxedEq<'_, H, O> {
    type Output = O;
    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        system: &mut dyn MembershipOracle<Output = O>,
    ) -> Result<Option<Counterexample<O>>, OracleError> {
        self.0.find_counterexample(hypothesis, system)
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
    let mut learner = Boxed(algorithm.learner::<H>(target.inputs().clone(), &LearnerConfig::default()));
    let mut eq = BoxedEq(oracle.build::<H, H>(target, seed));
    let outcome = Experiment::new(algorithm.name(), oracle.describe()).run(
        &mut learner,
        &mut eq,
        MachineOracle::symbols(target),
        target.inputs(),
    )?;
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

fn table(rows: &[Row]) -> String {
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

fn csv(rows: &[Row]) -> String {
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
