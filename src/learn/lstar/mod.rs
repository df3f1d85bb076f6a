//! Angluin's L* for DFA, Mealy and Moore machines.
//!
//! L* keeps an [`ObservationTable`]: rows are prefixes (the upper part S are state
//! candidates, the lower part S·Σ their one-symbol extensions), columns are suffixes E, cells
//! the system's output. It makes the table *closed* (every lower row equals an upper row:
//! otherwise that row becomes a state) and *consistent* (equal upper rows stay equal after
//! one more symbol: otherwise a new column separates them), builds a hypothesis, and
//! processes counterexamples with the strategy chosen in [`LStarConfig`] (see
//! [`CexProcessing`]).
//!
//! Use L* for teaching and for small alphabets; for large systems prefer KV or L#, which ask
//! fewer queries. `enap learn active --algorithm lstar --show-table` prints the table after
//! every round, in the layout of the ENAP paper's appendix.
//!
//! Details that make this L* ask few queries: cells hold the *last* output of
//! `prefix · suffix`, so one query answers a cell and all cells of its prefixes; Mealy tables
//! start with no columns at all (the transition outputs come from the rows themselves) and
//! gain columns only from counterexamples and inconsistencies; every round's missing cells go
//! out as one batch, longest words first, through the cache.

mod table;

pub use table::ObservationTable;

use std::fmt;
use std::str::FromStr;

use crate::automata::{Alphabet, SymbolIdx};
use crate::learn::hypothesis::{first_difference, LearnedMachine};
use crate::learn::symbol_text;
use crate::learn::traits::{Counterexample, Learner, MembershipOracle, OracleError, ShowTable};

use table::NO_ROW;

/// How a counterexample is turned into new rows or columns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CexProcessing {
    /// Rivest–Schapire: binary search for one distinguishing suffix (`rs`).
    #[default]
    RivestSchapire,
    /// Angluin: every prefix of the counterexample becomes a row (`angluin`).
    Angluin,
    /// Maler–Pnueli: every suffix becomes a column (`maler-pnueli`).
    MalerPnueli,
    /// Shahbaz–Groz: the suffixes after the longest prefix already in the table (`longest-prefix`).
    LongestPrefix,
}

impl CexProcessing {
    /// Every strategy, in the order the help text lists them.
    pub const ALL: [CexProcessing; 4] = [
        CexProcessing::RivestSchapire,
        CexProcessing::Angluin,
        CexProcessing::MalerPnueli,
        CexProcessing::LongestPrefix,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            CexProcessing::RivestSchapire => "rs",
            CexProcessing::Angluin => "angluin",
            CexProcessing::MalerPnueli => "maler-pnueli",
            CexProcessing::LongestPrefix => "longest-prefix",
        }
    }
}

impl fmt::Display for CexProcessing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for CexProcessing {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL.into_iter().find(|c| c.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|c| c.name()).collect();
            format!("unknown counterexample processing `{s}`: expected one of {}", names.join(", "))
        })
    }
}

/// Which unclosed rows move to S at each closing step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ClosingStrategy {
    /// One row for each distinct unclosed row content, in table order (fewer rounds).
    #[default]
    AllDistinct,
    /// Only the first unclosed row in table order (as in the paper's walkthrough).
    FirstUnclosed,
}

/// The columns a Mealy table starts with (DFA and Moore tables always start with ε).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum InitialSuffixes {
    /// No columns: they come from counterexamples and inconsistencies (fewest queries).
    #[default]
    None,
    /// One column per input symbol (as in AALpy and LearnLib).
    Inputs,
}

/// Settings of [`LStar`], kept apart from the learner so they can be stored and compared.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct LStarConfig {
    /// Counterexample processing.
    pub cex: CexProcessing,
    /// Closing strategy.
    pub closing: ClosingStrategy,
    /// Initial columns of Mealy tables.
    pub mealy_suffixes: InitialSuffixes,
}

impl LStarConfig {
    /// The configuration of the paper's walkthrough: Angluin's counterexample processing
    /// (every prefix becomes a row), closing one row at a time.
    pub fn angluin() -> Self {
        Self { cex: CexProcessing::Angluin, closing: ClosingStrategy::FirstUnclosed, ..Self::default() }
    }

    /// With another counterexample processing.
    pub fn with_cex(mut self, cex: CexProcessing) -> Self {
        self.cex = cex;
        self
    }
}

/// The L* learner for machines of type `H` (`Dfa<I>`, `Mealy<I, O>` or `Moore<I, O>`).
///
/// # Example
/// ```
/// use enap::automata::{DetMachine, DfaBuilder, Dfa};
/// use enap::learn::{Experiment, LStar, LStarConfig, MachineOracle, PerfectOracle};
/// let mut b = DfaBuilder::<char>::new();
/// b.set_accepting("even", true);
/// b.add_transition("even", 'a', "odd").unwrap();
/// b.add_transition("odd", 'a', "even").unwrap();
/// let target = b.build("even").unwrap();
/// let learner = LStar::<Dfa<char>>::new(target.inputs().clone(), LStarConfig::default());
/// let out = Experiment::builder(learner, PerfectOracle::symbols(&target))
///     .run(MachineOracle::symbols(&target))
///     .unwrap();
/// assert_eq!(out.hypothesis.num_states(), 2);
/// ```
#[derive(Clone, Debug)]
pub struct LStar<H: LearnedMachine> {
    inputs: Alphabet<H::Input>,
    input_names: Vec<String>,
    config: LStarConfig,
    table: ObservationTable<H::Output>,
    hypothesis: Option<H>,
    /// The representative row of each hypothesis state.
    representatives: Vec<u32>,
}

impl<H: LearnedMachine> LStar<H> {
    /// A learner over `inputs` with `config`. Call [`Learner::start`] before anything else.
    pub fn new(inputs: Alphabet<H::Input>, config: LStarConfig) -> Self {
        let k = inputs.len();
        let mealy = !H::outputs_on_states();
        let suffixes = if mealy {
            match config.mealy_suffixes {
                InitialSuffixes::None => Vec::new(),
                InitialSuffixes::Inputs => (0..k as u32).map(|i| vec![SymbolIdx(i)]).collect(),
            }
        } else {
            vec![Vec::new()]
        };
        let input_names = inputs.symbols().iter().map(symbol_text).collect();
        Self {
            inputs,
            input_names,
            config,
            table: ObservationTable::new(k, mealy, suffixes),
            hypothesis: None,
            representatives: Vec::new(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &LStarConfig {
        &self.config
    }

    /// The observation table.
    pub fn table(&self) -> &ObservationTable<H::Output> {
        &self.table
    }

    /// Fills the initial table (row ε, its extensions, the initial columns) without closing
    /// it: the first step of [`Learner::start`], exposed to show the very first table.
    pub fn initialize(&mut self, oracle: &mut dyn MembershipOracle<Output = H::Output>) -> Result<(), OracleError> {
        self.table.fill(oracle)
    }

    /// Closes the table and makes it consistent (asking what is missing), then builds the
    /// hypothesis: the second step of [`Learner::start`].
    pub fn stabilize(&mut self, oracle: &mut dyn MembershipOracle<Output = H::Output>) -> Result<(), OracleError> {
        loop {
            self.table.fill(oracle)?;
            let unclosed = self.table.unclosed(self.config.closing == ClosingStrategy::FirstUnclosed);
            if !unclosed.is_empty() {
                for r in unclosed {
                    self.table.promote(r);
                }
                continue;
            }
            if let Some(suffix) = self.table.inconsistency() {
                self.table.add_suffix(suffix);
                continue;
            }
            break;
        }
        self.build_hypothesis();
        Ok(())
    }

    /// The table as the paper prints it, titled `title`.
    pub fn render_table(&self, title: &str) -> String {
        let dfa = H::KIND == crate::automata::MachineKind::Dfa;
        let text = |o: &H::Output| {
            let t = symbol_text(o);
            if dfa {
                match t.as_str() {
                    "true" => "1".to_string(),
                    "false" => "0".to_string(),
                    _ => t,
                }
            } else {
                t
            }
        };
        self.table.render(title, &self.input_names, &text)
    }

    /// The round the table is in (1 after `start`, one more per counterexample).
    pub fn round(&self) -> u32 {
        self.table.round
    }

    fn build_hypothesis(&mut self) {
        let t = &self.table;
        let k = self.inputs.len();
        let mut state_of_class = vec![u32::MAX; t.num_classes()];
        let mut reps = Vec::new();
        for &r in &t.upper {
            let c = t.rows[r as usize].class as usize;
            if state_of_class[c] == u32::MAX {
                state_of_class[c] = reps.len() as u32;
                reps.push(r);
            }
        }
        let mut succ = Vec::with_capacity(reps.len() * k);
        let mut state_out = Vec::new();
        let mut trans_out = Vec::new();
        for &r in &reps {
            let row = &t.rows[r as usize];
            if H::outputs_on_states() {
                state_out.push(row.cells[0].clone());
            }
            for &to in &row.succ {
                let target = &t.rows[to as usize];
                succ.push(state_of_class[target.class as usize]);
                if !H::outputs_on_states() {
                    trans_out.push(target.last.clone().expect("filled"));
                }
            }
        }
        // The last round's machine goes first: the new one, a little larger, reuses its memory
        // instead of fresh pages.
        self.hypothesis = None;
        self.hypothesis = Some(H::assemble(&self.inputs, &succ, &state_out, &trans_out));
        self.representatives = reps;
    }

    fn hyp(&self) -> &H {
        self.hypothesis.as_ref().expect("start() builds the first hypothesis")
    }

    /// The access sequence of the hypothesis state reached by `word`.
    fn access_of(&self, word: &[SymbolIdx]) -> Vec<SymbolIdx> {
        let h = self.hyp();
        let s = h.walk(h.initial(), word).expect("hypotheses are complete");
        self.table.rows[self.representatives[s.index()] as usize].word.clone()
    }

    /// Rivest–Schapire: binary search for the position where swapping the prefix for the
    /// access sequence of its state changes the outcome; the rest (and its prefixes) become
    /// columns.
    fn rivest_schapire(
        &mut self,
        word: &[SymbolIdx],
        observed: &H::Output,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<bool, OracleError> {
        let m = word.len();
        let last_of = |q: Vec<SymbolIdx>, oracle: &mut dyn MembershipOracle<Output = H::Output>| {
            if q.is_empty() {
                return oracle.initial_output()?.ok_or(OracleError::NoInitialOutput);
            }
            let a = oracle.answer_one(&q)?;
            Ok(a.last().cloned().expect("non-empty"))
        };
        // beta(i): last output of access(δ(word[..i])) · word[i..].
        let beta = |i: usize, this: &Self, oracle: &mut dyn MembershipOracle<Output = H::Output>| {
            let mut q = this.access_of(&word[..i]);
            q.extend_from_slice(&word[i..]);
            last_of(q, oracle)
        };
        let end = if H::outputs_on_states() { m } else { m - 1 };
        let mut lo = 0usize;
        let mut hi = end;
        let beta_hi = beta(hi, self, oracle)?;
        if &beta_hi == observed || hi == 0 {
            return Ok(false); // the system answers differently than before: not deterministic
        }
        let mut b_hi = beta_hi;
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            let b = beta(mid, self, oracle)?;
            if b != b_hi {
                lo = mid;
            } else {
                hi = mid;
                b_hi = b;
            }
        }
        let suffix = word[lo + 1..].to_vec();
        if suffix.is_empty() {
            return Ok(false);
        }
        // The suffix's prefixes come free: the answer to `u · v` holds the outputs after each
        // prefix of `v`, so these columns cost no queries and separate rows sooner.
        let mut added = false;
        for l in 1..=suffix.len() {
            added |= self.table.add_suffix(suffix[..l].to_vec());
        }
        Ok(added)
    }

    fn angluin(&mut self, word: &[SymbolIdx]) -> bool {
        let mut changed = false;
        let mut parent = self.table.row_of(&[]).expect("ε is a row");
        for j in 1..=word.len() {
            let r = match self.table.row_of(&word[..j]) {
                Some(r) => r,
                None => self
                    .table
                    .add_row(word[..j].to_vec(), if self.table.rows[parent as usize].upper { parent } else { NO_ROW }),
            };
            if !self.table.rows[r as usize].upper {
                self.table.promote(r);
                changed = true;
            }
            parent = r;
        }
        changed
    }

    fn all_suffixes(&mut self, word: &[SymbolIdx]) -> bool {
        let mut changed = false;
        for start in (0..word.len()).rev() {
            changed |= self.table.add_suffix(word[start..].to_vec());
        }
        changed
    }

    fn longest_prefix(&mut self, word: &[SymbolIdx]) -> bool {
        let keep = (0..=word.len()).rev().find(|&j| self.table.row_of(&word[..j]).is_some()).unwrap_or(0);
        self.all_suffixes(&word[keep..])
    }
}

impl<H: LearnedMachine> Learner for LStar<H> {
    type Hypothesis = H;
    type Output = H::Output;

    fn name(&self) -> String {
        "lstar".into()
    }

    fn inputs(&self) -> &Alphabet<H::Input> {
        &self.inputs
    }

    fn start(&mut self, oracle: &mut dyn MembershipOracle<Output = H::Output>) -> Result<(), OracleError> {
        self.initialize(oracle)?;
        self.stabilize(oracle)
    }

    fn refine(
        &mut self,
        counterexample: &Counterexample<H::Output>,
        oracle: &mut dyn MembershipOracle<Output = H::Output>,
    ) -> Result<bool, OracleError> {
        let Some(pos) = first_difference(self.hyp(), &counterexample.input, &counterexample.output) else {
            return Ok(false);
        };
        let word = counterexample.input[..=pos].to_vec();
        let output = counterexample.output[..=pos].to_vec();
        self.table.round += 1;
        let mut changed = false;
        // Repeat while the word is still a counterexample (a strategy may need several steps).
        loop {
            let mut progressed = match self.config.cex {
                CexProcessing::RivestSchapire => self.rivest_schapire(&word, &output[pos], oracle)?,
                CexProcessing::Angluin => self.angluin(&word),
                CexProcessing::MalerPnueli => self.all_suffixes(&word),
                CexProcessing::LongestPrefix => self.longest_prefix(&word),
            };
            if !progressed && self.config.cex != CexProcessing::RivestSchapire {
                progressed = self.rivest_schapire(&word, &output[pos], oracle)?;
            }
            if !progressed {
                break;
            }
            self.stabilize(oracle)?;
            changed = true;
            if first_difference(self.hyp(), &word, &output).is_none() {
                break;
            }
        }
        Ok(changed)
    }

    fn hypothesis(&self) -> Option<&H> {
        self.hypothesis.as_ref()
    }
}

impl<H: LearnedMachine> ShowTable for LStar<H> {
    fn show_table(&self) -> String {
        self.render_table(&format!("T{}", self.table.round))
    }
}

#[cfg(test)]
mod cex_tests {
    use super::CexProcessing;

    #[test]
    fn cex_names_round_trip() {
        for c in CexProcessing::ALL {
            assert_eq!(c.name().parse::<CexProcessing>(), Ok(c));
        }
        assert!("x".parse::<CexProcessing>().unwrap_err().contains("rs, angluin, maler-pnueli, longest-prefix"));
    }
}
