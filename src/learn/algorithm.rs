//! Choosing a learner and an equivalence oracle by name, as `enap learn active` does.
//!
//! [`Algorithm`] names a learner (`lstar`, `kv`, `lsharp`) and builds it for any
//! [`LearnedMachine`] kind; [`OracleSpec`] parses the `--oracle` strings (`perfect`, `w:K`,
//! `wp:K`, `random-wp:N`, `random-walk:N`, `random-words:N`, `state-prefix:N`) and builds the
//! oracle. It depends on the learners; none of them depends on it.

use std::fmt;
use std::str::FromStr;

use crate::automata::{Alphabet, DetMachine};

use super::eq::{
    PerfectOracle, RandomWalkOracle, RandomWordsOracle, RandomWpOracle, StatePrefixOracle, WMethodOracle,
    WpMethodOracle,
};
use super::hypothesis::LearnedMachine;
use super::kv::{Kv, KvConfig};
use super::lsharp::{LSharp, LSharpConfig};
use super::lstar::{LStar, LStarConfig};
use super::oracles::OracleChain;
use super::traits::{EquivalenceOracle, Learner, ShowTable};

/// A [`Learner`] that can [`ShowTable`]: what [`Algorithm::learner`] returns.
pub trait DynLearner: Learner + ShowTable {}
impl<T: Learner + ShowTable> DynLearner for T {}

/// Settings shared by every learner [`Algorithm::learner`] builds.
#[derive(Clone, Debug, Default)]
#[non_exhaustive]
pub struct LearnerConfig {
    /// L* settings (counterexample processing, closing strategy, initial suffixes).
    pub lstar: LStarConfig,
    /// Kearns–Vazirani settings.
    pub kv: KvConfig,
    /// L# settings (separation and extension rules).
    pub lsharp: LSharpConfig,
}

/// A learning algorithm, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Algorithm {
    /// Angluin's L* with an observation table (`lstar`).
    LStar,
    /// Kearns–Vazirani with a classification tree (`kv`).
    Kv,
    /// L# with an observation tree and apartness (`lsharp`).
    LSharp,
}

impl Algorithm {
    /// Every algorithm, in the order the help text lists them.
    pub const ALL: &'static [Algorithm] = &[Algorithm::LStar, Algorithm::Kv, Algorithm::LSharp];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::LStar => "lstar",
            Algorithm::Kv => "kv",
            Algorithm::LSharp => "lsharp",
        }
    }

    /// A fresh learner of this algorithm for machines of type `H` over `inputs`.
    pub fn learner<H>(
        self,
        inputs: Alphabet<H::Input>,
        config: &LearnerConfig,
    ) -> Box<dyn DynLearner<Hypothesis = H, Output = H::Output>>
    where
        H: LearnedMachine + Clone + 'static,
    {
        match self {
            Algorithm::LStar => Box::new(LStar::<H>::new(inputs, config.lstar.clone())),
            Algorithm::Kv => Box::new(Kv::<H>::new(inputs, config.kv)),
            Algorithm::LSharp => Box::new(LSharp::<H>::new(inputs, config.lsharp)),
        }
    }
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Algorithm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL.iter().copied().find(|a| a.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|a| a.name()).collect();
            format!("unknown algorithm `{s}`: expected one of {}", names.join(", "))
        })
    }
}

/// Random Wp tests per hypothesis state in the default oracle.
pub const DEFAULT_RANDOM_WP_TESTS_PER_STATE: usize = 100;
/// Most extra states the default oracle's final Wp-method assumes.
pub const DEFAULT_WP_MAX_EXTRA_STATES: usize = 2;
/// Test budget from which the default oracle's Wp-method derives its bound.
pub const DEFAULT_WP_BUDGET: usize = 100_000;

/// An equivalence oracle, as written after `--oracle`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OracleSpec {
    /// `perfect`: the white-box shortest counterexample.
    Perfect,
    /// `w:K`: W-method with K extra states.
    W(usize),
    /// `wp:K`: Wp-method with K extra states.
    Wp(usize),
    /// `random-wp:N`: N random Wp tests per query.
    RandomWp(usize),
    /// `random-walk:N`: N random steps per query (reset probability 0.09).
    RandomWalk(usize),
    /// `random-words:N`: N random words of 10–30 symbols per query.
    RandomWords(usize),
    /// `state-prefix:N`: N random walks of 12 steps after each state's access sequence.
    StatePrefix(usize),
    /// The default (no `--oracle`), see [`default_oracle`].
    Default,
}

impl OracleSpec {
    /// The name written to the statistics.
    pub fn describe(&self) -> String {
        match self {
            OracleSpec::Perfect => "perfect".into(),
            OracleSpec::W(k) => format!("w:{k}"),
            OracleSpec::Wp(k) => format!("wp:{k}"),
            OracleSpec::RandomWp(n) => format!("random-wp:{n}"),
            OracleSpec::RandomWalk(n) => format!("random-walk:{n}"),
            OracleSpec::RandomWords(n) => format!("random-words:{n}"),
            OracleSpec::StatePrefix(n) => format!("state-prefix:{n}"),
            OracleSpec::Default => format!(
                "default: random-wp:{DEFAULT_RANDOM_WP_TESTS_PER_STATE}/state then wp:0-{DEFAULT_WP_MAX_EXTRA_STATES} within {DEFAULT_WP_BUDGET} tests"
            ),
        }
    }

    /// Builds the oracle for hypotheses of type `H`. `target` is only read by `perfect`;
    /// `seed` seeds the random ones. Its [`EquivalenceOracle::name`] is [`OracleSpec::describe`].
    pub fn build<'a, H, M>(&self, target: &'a M, seed: u64) -> Box<dyn EquivalenceOracle<H, Output = H::Output> + 'a>
    where
        H: LearnedMachine + 'a,
        M: DetMachine<Output = H::Output>,
    {
        match self.build_black_box::<H>(seed) {
            Some(oracle) => oracle,
            None => Box::new(PerfectOracle::symbols(target)),
        }
    }

    /// Builds the oracle for a true black box, a system with no model to compare with (a
    /// user's own `Sul`, a Python object): every oracle but `perfect`, for which it returns
    /// `None`. `seed` seeds the random ones.
    pub fn build_black_box<'a, H>(&self, seed: u64) -> Option<Box<dyn EquivalenceOracle<H, Output = H::Output> + 'a>>
    where
        H: LearnedMachine + 'a,
    {
        Some(match *self {
            OracleSpec::Perfect => return None,
            OracleSpec::W(k) => Box::new(WMethodOracle::new(k)),
            OracleSpec::Wp(k) => Box::new(WpMethodOracle::new(k)),
            OracleSpec::RandomWp(n) => Box::new(RandomWpOracle::new(n, seed)),
            OracleSpec::RandomWalk(n) => Box::new(RandomWalkOracle::new(n, seed)),
            OracleSpec::RandomWords(n) => Box::new(RandomWordsOracle::new(n, seed)),
            OracleSpec::StatePrefix(n) => Box::new(StatePrefixOracle::new(n, 12, seed)),
            OracleSpec::Default => Box::new(default_oracle::<H>(seed)),
        })
    }
}

/// The default equivalence oracle: [`DEFAULT_RANDOM_WP_TESTS_PER_STATE`] random Wp tests per
/// hypothesis state (cheap, finds most counterexamples), then the Wp-method with a bound
/// derived from the hypothesis: as many extra states, from 0 to
/// [`DEFAULT_WP_MAX_EXTRA_STATES`], as fit in about [`DEFAULT_WP_BUDGET`] tests (0 — every
/// transition checked, exact if the system has no more states than the hypothesis — even when
/// that alone passes the budget). Small hypotheses, whose missing states random tests rarely
/// reach, are thus tested deeper; on large alphabets the suite stays linear in the alphabet.
pub fn default_oracle<'a, H: LearnedMachine + 'a>(seed: u64) -> OracleChain<'a, H, H::Output> {
    OracleChain::new()
        .with(RandomWpOracle::per_state(DEFAULT_RANDOM_WP_TESTS_PER_STATE, seed))
        .with(WpMethodOracle::budgeted(DEFAULT_WP_BUDGET, DEFAULT_WP_MAX_EXTRA_STATES))
        .named(OracleSpec::Default.describe())
}

impl fmt::Display for OracleSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe())
    }
}

impl FromStr for OracleSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let expected = "expected perfect, w:K, wp:K, random-wp:N, random-walk:N, random-words:N or state-prefix:N \
                        (K extra states, N tests; whole numbers)";
        if s == "perfect" {
            return Ok(OracleSpec::Perfect);
        }
        let Some((name, arg)) = s.split_once(':') else {
            return Err(format!("unknown oracle `{s}`: {expected}"));
        };
        let number = |what: &str| -> Result<usize, String> {
            arg.parse::<usize>()
                .map_err(|_| format!("oracle `{s}`: `{arg}` is not a whole number of {what}; {expected}"))
        };
        let positive = |what: &str| -> Result<usize, String> {
            match number(what)? {
                0 => Err(format!("oracle `{s}`: the number of {what} must be at least 1")),
                n => Ok(n),
            }
        };
        match name {
            "w" => Ok(OracleSpec::W(number("extra states")?)),
            "wp" => Ok(OracleSpec::Wp(number("extra states")?)),
            "random-wp" => Ok(OracleSpec::RandomWp(positive("tests")?)),
            "random-walk" => Ok(OracleSpec::RandomWalk(positive("steps")?)),
            "random-words" => Ok(OracleSpec::RandomWords(positive("words")?)),
            "state-prefix" => Ok(OracleSpec::StatePrefix(positive("walks per state")?)),
            _ => Err(format!("unknown oracle `{s}`: {expected}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oracle_strings_parse_or_say_what_was_expected() {
        assert_eq!("perfect".parse(), Ok(OracleSpec::Perfect));
        assert_eq!("wp:2".parse(), Ok(OracleSpec::Wp(2)));
        assert_eq!("w:0".parse(), Ok(OracleSpec::W(0)));
        assert_eq!("random-wp:500".parse(), Ok(OracleSpec::RandomWp(500)));
        assert_eq!("random-walk:1000".parse(), Ok(OracleSpec::RandomWalk(1000)));
        assert_eq!("random-words:10".parse(), Ok(OracleSpec::RandomWords(10)));
        assert_eq!("state-prefix:25".parse(), Ok(OracleSpec::StatePrefix(25)));
        let e = "wp:two".parse::<OracleSpec>().unwrap_err();
        assert!(e.contains("`two` is not a whole number of extra states"), "{e}");
        let e = "magic".parse::<OracleSpec>().unwrap_err();
        assert!(e.starts_with("unknown oracle `magic`: expected perfect, w:K"), "{e}");
        assert!("random-wp:0".parse::<OracleSpec>().unwrap_err().contains("at least 1"));
        assert!("wp".parse::<OracleSpec>().is_err());
        for spec in ["perfect", "w:1", "wp:2", "random-wp:5", "random-walk:5", "random-words:5", "state-prefix:5"] {
            assert_eq!(spec.parse::<OracleSpec>().unwrap().describe(), spec);
        }
    }

    #[test]
    fn built_oracles_are_named_as_written() {
        let target = crate::automata::ops::random_mealy(3, 2, 2, 1).unwrap();
        for spec in ["perfect", "w:1", "wp:2", "random-wp:5", "random-walk:5", "random-words:5", "state-prefix:5"] {
            let spec: OracleSpec = spec.parse().unwrap();
            assert_eq!(spec.build::<crate::automata::Mealy, _>(&target, 0).name(), spec.describe());
        }
        let default = OracleSpec::Default.build::<crate::automata::Mealy, _>(&target, 0);
        assert_eq!(default.name(), OracleSpec::Default.describe());
        let learner =
            Algorithm::Kv.learner::<crate::automata::Mealy>(target.inputs().clone(), &LearnerConfig::default());
        assert_eq!(learner.name(), "kv");
        assert!(learner.hypothesis().is_none(), "no hypothesis before start, and no panic");
    }

    #[test]
    fn algorithm_names_round_trip() {
        for a in Algorithm::ALL {
            assert_eq!(a.name().parse::<Algorithm>(), Ok(*a));
        }
        assert!("dfs".parse::<Algorithm>().unwrap_err().contains("expected one of lstar"));
    }
}
