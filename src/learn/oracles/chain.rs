//! Several equivalence oracles asked in turn.

use crate::automata::Symbol;
use crate::learn::traits::{Counterexample, EquivalenceOracle, MembershipOracle, OracleError};

/// Asks its equivalence oracles in order and returns the first counterexample found.
///
/// Put cheap, often-successful oracles first (random Wp) and an exhaustive one last (Wp with a
/// bound), so most rounds end early and the last round is still checked thoroughly.
pub struct OracleChain<'a, H, O: Symbol> {
    oracles: Vec<Box<dyn EquivalenceOracle<H, Output = O> + 'a>>,
    name: Option<String>,
}

impl<'a, H, O: Symbol> OracleChain<'a, H, O> {
    /// An empty chain (which never finds a counterexample).
    pub fn new() -> Self {
        Self { oracles: Vec::new(), name: None }
    }

    /// Names the chain in statistics (by default its oracles' names joined by ` then `).
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = Some(name.into());
        self
    }

    /// Appends an oracle to the chain.
    pub fn push(&mut self, oracle: impl EquivalenceOracle<H, Output = O> + 'a) {
        self.oracles.push(Box::new(oracle));
    }

    /// Appends an oracle to the chain (builder style).
    pub fn with(mut self, oracle: impl EquivalenceOracle<H, Output = O> + 'a) -> Self {
        self.push(oracle);
        self
    }

    /// Appends a boxed oracle.
    pub fn push_boxed(&mut self, oracle: Box<dyn EquivalenceOracle<H, Output = O> + 'a>) {
        self.oracles.push(oracle);
    }

    /// Number of oracles in the chain.
    pub fn len(&self) -> usize {
        self.oracles.len()
    }

    /// Whether the chain is empty.
    pub fn is_empty(&self) -> bool {
        self.oracles.is_empty()
    }
}

impl<H, O: Symbol> Default for OracleChain<'_, H, O> {
    fn default() -> Self {
        Self::new()
    }
}

impl<H, O: Symbol> EquivalenceOracle<H> for OracleChain<'_, H, O> {
    type Output = O;

    fn name(&self) -> String {
        match &self.name {
            Some(name) => name.clone(),
            None => self.oracles.iter().map(|o| o.name()).collect::<Vec<_>>().join(" then "),
        }
    }

    fn find_counterexample(
        &mut self,
        hypothesis: &H,
        system: &mut dyn MembershipOracle<Output = O>,
    ) -> Result<Option<Counterexample<O>>, OracleError> {
        for oracle in &mut self.oracles {
            if let Some(cex) = oracle.find_counterexample(hypothesis, system)? {
                return Ok(Some(cex));
            }
        }
        Ok(None)
    }
}
