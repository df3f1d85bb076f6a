//! The experiment loop: start, then {hypothesis → equivalence query → refine} until no
//! counterexample is found, with the statistics `enap learn active --stats` writes.

use std::time::{Duration, Instant};

use crate::automata::{DetMachine, SymbolIdx};

use super::hypothesis::NumberedMachine;
use super::oracles::{CachedOracle, CountingOracle, QueryCounts};
use super::sul::InterningOracle;
use super::traits::{Counterexample, EquivalenceOracle, Learner, MembershipOracle, OracleError, Sul};

/// What one learning run cost, as written by `enap learn active --stats` (field names are
/// part of the CLI contract, see the book's *Design and architecture* chapter).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct LearningStats {
    /// The learner (`lstar`, `kv`, `lsharp`).
    pub algorithm: String,
    /// The equivalence oracle, as given on the command line (or the default's description).
    pub oracle: String,
    /// States of the final hypothesis.
    pub states: usize,
    /// Hypotheses built (one per equivalence query).
    pub learning_rounds: u64,
    /// Queries the learner sent that reached the system (after the cache; not counting the
    /// equivalence oracle's).
    pub membership_queries: u64,
    /// Input symbols in those queries.
    pub membership_symbols: u64,
    /// Learner queries answered by the cache.
    pub cache_hits: u64,
    /// Equivalence queries asked.
    pub equivalence_queries: u64,
    /// Test queries of the equivalence oracle that reached the system (after the cache).
    pub eq_oracle_queries: u64,
    /// Input symbols in those test queries.
    pub eq_oracle_symbols: u64,
    /// Time spent in the learner (building and refining hypotheses, with its queries).
    pub learning_seconds: f64,
    /// Wall-clock time of the whole run.
    pub total_seconds: f64,
    /// Whether the result is equivalent to the target (an exact check made by the caller who
    /// knows the target; `null` for a true black box).
    pub equivalent_to_target: Option<bool>,
}

/// One round of a run: the hypothesis size and the counterexample that ended it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Round {
    /// Round number, from 1.
    pub number: usize,
    /// States of the hypothesis of this round.
    pub hypothesis_states: usize,
    /// The counterexample found (input indices), `None` in the last round.
    pub counterexample: Option<Vec<SymbolIdx>>,
}

/// The result of a run: the final hypothesis, the statistics and the rounds.
#[derive(Clone, Debug)]
pub struct Outcome<H> {
    /// The final hypothesis.
    pub hypothesis: H,
    /// What it cost.
    pub stats: LearningStats,
    /// Round by round.
    pub rounds: Vec<Round>,
}

/// Runs a learner against a system with an equivalence oracle, counting everything.
///
/// Build one with [`Experiment::builder`]`(learner, oracle)` (either by value or `&mut`),
/// then [`Experiment::run`] it on a system. The statistics are labelled with the learner's and
/// the oracle's [`Learner::name`] and [`EquivalenceOracle::name`] unless
/// [`Experiment::names`] says otherwise, and the input alphabet is the learner's.
///
/// The system is wrapped in a counter and a [`CachedOracle`]. The equivalence oracle's tests
/// go through the cache (answered from it when the learner already asked, checked against it
/// for non-determinism) but are not remembered, so memory stays proportional to the learner's
/// queries. The counter is read around each phase so learning and testing are counted apart.
///
/// # Example
/// ```
/// use enap::automata::{DetMachine, Mealy, MealyBuilder};
/// use enap::learn::{Experiment, LStar, LStarConfig, MachineOracle, PerfectOracle};
/// let mut b = MealyBuilder::<String, String>::new();
/// b.add_transition("s0", "a", "x", "s1").unwrap();
/// b.add_transition("s1", "a", "y", "s0").unwrap();
/// let target = b.build("s0").unwrap();
/// let learner = LStar::<Mealy>::new(target.inputs().clone(), LStarConfig::default());
/// let outcome = Experiment::builder(learner, PerfectOracle::symbols(&target))
///     .run(MachineOracle::symbols(&target))
///     .unwrap();
/// assert_eq!(outcome.stats.states, 2);
/// assert_eq!((outcome.stats.algorithm.as_str(), outcome.stats.oracle.as_str()), ("lstar", "perfect"));
/// ```
#[derive(Debug)]
pub struct Experiment<L, E> {
    learner: L,
    oracle: E,
    cache: bool,
    algorithm: Option<String>,
    oracle_name: Option<String>,
}

impl<L, E> Experiment<L, E>
where
    L: Learner,
    L::Hypothesis: Clone,
    E: EquivalenceOracle<L::Hypothesis, Output = L::Output>,
{
    /// An experiment of `learner` (which also gives the input alphabet) tested by `oracle`.
    pub fn builder(learner: L, oracle: E) -> Self {
        Self { learner, oracle, cache: true, algorithm: None, oracle_name: None }
    }

    /// Whether the learner's answers are remembered (default `true`). Without the cache every
    /// query of the learner reaches the system (answers are still checked within a batch).
    pub fn cache(mut self, cache: bool) -> Self {
        self.cache = cache;
        self
    }

    /// Labels the statistics with these names instead of the learner's and the oracle's own.
    pub fn names(mut self, algorithm: impl Into<String>, oracle: impl Into<String>) -> Self {
        self.algorithm = Some(algorithm.into());
        self.oracle_name = Some(oracle.into());
        self
    }

    /// The learner (as given: a `&mut` stays usable after the run).
    pub fn learner(&self) -> &L {
        &self.learner
    }

    /// Learns until the equivalence oracle finds no counterexample.
    pub fn run<S>(self, system: S) -> Result<Outcome<L::Hypothesis>, OracleError>
    where
        S: MembershipOracle<Output = L::Output>,
    {
        self.run_observed(system, |_, _| {})
    }

    /// Learns a Mealy or Moore [`Sul`] with any input and output types, through an
    /// [`InterningOracle`]: the outputs are numbered as the system gives them, the learner
    /// (of `Mealy<I, SymbolIdx>` or `Moore<I, SymbolIdx>`), the cache and `oracle` work on the
    /// numbers, and the outcome's hypothesis is the machine with the system's own symbols.
    /// The queries are those [`Experiment::run`] asks through a [`SulOracle`]; only the
    /// symbols are not cloned, compared and stored on the way. A
    /// [`OracleError::NonDeterministic`] error names the system's outputs.
    ///
    /// # Example
    /// ```
    /// use enap::automata::{Alphabet, DetMachine, Mealy, SymbolIdx};
    /// use enap::learn::{Experiment, LStar, LStarConfig, Sul, SulError, WpMethodOracle};
    /// /// A light switch: `press` toggles it and answers the new state.
    /// struct Switch(bool);
    /// impl Sul for Switch {
    ///     type Input = String;
    ///     type Output = String;
    ///     fn pre(&mut self) {
    ///         self.0 = false;
    ///     }
    ///     fn step(&mut self, input: &String) -> Result<String, SulError> {
    ///         self.0 ^= input == "press";
    ///         Ok(if self.0 { "on" } else { "off" }.to_string())
    ///     }
    /// }
    /// let inputs: Alphabet<String> = ["press", "look"].map(String::from).into_iter().collect();
    /// let learner = LStar::<Mealy<String, SymbolIdx>>::new(inputs, LStarConfig::default());
    /// let outcome = Experiment::builder(learner, WpMethodOracle::new(1)).run_sul(Switch(false)).unwrap();
    /// let model: Mealy<String, String> = outcome.hypothesis;
    /// assert_eq!(model.num_states(), 2);
    /// assert_eq!(model.outputs().symbols(), &["on".to_string(), "off".to_string()]);
    /// ```
    ///
    /// [`Sul`]: crate::learn::Sul
    /// [`SulOracle`]: crate::learn::SulOracle
    pub fn run_sul<S, H>(self, sul: S) -> Result<Outcome<H>, OracleError>
    where
        L: Learner<Output = SymbolIdx>,
        S: Sul<Input = <L::Hypothesis as DetMachine>::Input>,
        L::Hypothesis: NumberedMachine<S::Output, Symbols = H>,
    {
        let mut system = InterningOracle::new(sul, self.learner.inputs().clone());
        let outcome = self.run(&mut system).map_err(|e| system.name_outputs(e))?;
        Ok(Outcome { hypothesis: system.decode(&outcome.hypothesis), stats: outcome.stats, rounds: outcome.rounds })
    }

    /// Like [`Experiment::run`], calling `observe(learner, round)` after each hypothesis is
    /// built (before it is tested), e.g. to print the observation table.
    pub fn run_observed<S>(
        mut self,
        system: S,
        mut observe: impl FnMut(&L, usize),
    ) -> Result<Outcome<L::Hypothesis>, OracleError>
    where
        S: MembershipOracle<Output = L::Output>,
    {
        let algorithm = self.algorithm.take().unwrap_or_else(|| self.learner.name());
        let oracle_name = self.oracle_name.take().unwrap_or_else(|| self.oracle.name());
        let (learner, equivalence) = (&mut self.learner, &mut self.oracle);
        let total = Instant::now();
        let mut cache = CachedOracle::new(CountingOracle::new(system), learner.inputs());
        cache.set_recording(self.cache);
        let mut learning = Duration::ZERO;
        let mut learn_counts = QueryCounts::default();
        let mut eq_counts = QueryCounts::default();
        let mut learn_hits = 0u64;
        let mut rounds = Vec::new();

        let phase = |cache: &mut CachedOracle<CountingOracle<S>>| (cache.inner().counts(), cache.hits());
        let (c0, h0) = phase(&mut cache);
        let t = Instant::now();
        learner.start(&mut cache)?;
        learning += t.elapsed();
        let (c1, h1) = phase(&mut cache);
        learn_counts += c1 - c0;
        learn_hits += h1 - h0;

        loop {
            let number = rounds.len() + 1;
            observe(learner, number);
            let hypothesis = learner.hypothesis().ok_or_else(no_hypothesis)?;
            let (c0, _) = phase(&mut cache);
            cache.set_recording(false);
            let cex: Option<Counterexample<L::Output>> = equivalence.find_counterexample(hypothesis, &mut cache)?;
            cache.set_recording(self.cache);
            let (c1, _) = phase(&mut cache);
            eq_counts += c1 - c0;
            rounds.push(Round {
                number,
                hypothesis_states: hypothesis.num_states(),
                counterexample: cex.as_ref().map(|c| c.input.clone()),
            });
            let Some(mut cex) = cex else { break };
            let (c0, h0) = phase(&mut cache);
            let t = Instant::now();
            // The learner takes the counterexample's outputs from the system, through the
            // cache, as AALpy's learners do: free when the oracle found it by testing, one
            // learning query when it did not ask the system (the perfect oracle).
            if self.cache {
                cache.adopt_tested(&cex.input, &cex.output);
            }
            cex.output = if cex.input.is_empty() { Vec::new() } else { cache.answer_one(&cex.input)? };
            let changed = learner.refine(&cex, &mut cache)?;
            learning += t.elapsed();
            let (c1, h1) = phase(&mut cache);
            learn_counts += c1 - c0;
            learn_hits += h1 - h0;
            if !changed {
                return Err(OracleError::UnusableCounterexample {
                    input: cex.input.iter().map(|i| i.0).collect(),
                    round: number,
                });
            }
        }
        let hypothesis = learner.hypothesis().ok_or_else(no_hypothesis)?.clone();
        let stats = LearningStats {
            algorithm,
            oracle: oracle_name,
            states: hypothesis.num_states(),
            learning_rounds: rounds.len() as u64,
            membership_queries: learn_counts.queries,
            membership_symbols: learn_counts.symbols,
            cache_hits: learn_hits,
            equivalence_queries: rounds.len() as u64,
            eq_oracle_queries: eq_counts.queries,
            eq_oracle_symbols: eq_counts.symbols,
            learning_seconds: learning.as_secs_f64(),
            total_seconds: total.elapsed().as_secs_f64(),
            equivalent_to_target: None,
        };
        Ok(Outcome { hypothesis, stats, rounds })
    }
}

fn no_hypothesis() -> OracleError {
    OracleError::NoHypothesis
}
