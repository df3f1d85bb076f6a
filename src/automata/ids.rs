//! Small index newtypes.

use std::fmt;

/// The dense index of a state in a machine (`0..num_states()`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct StateId(pub u32);

impl StateId {
    /// The index as a `usize`, for indexing arrays.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for StateId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "q{}", self.0)
    }
}

/// Which kind of machine a model is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum MachineKind {
    /// Deterministic finite automaton (accepting states).
    Dfa,
    /// Deterministic Mealy machine (outputs on transitions).
    Mealy,
    /// Deterministic Moore machine (outputs on states).
    Moore,
    /// Probabilistic Mealy machine (per state and input a distribution over output and next state).
    Pmm,
}

impl MachineKind {
    /// Lower-case name as used on the command line and in JSON (`dfa`, `mealy`, `moore`, `pmm`).
    pub fn name(self) -> &'static str {
        match self {
            MachineKind::Dfa => "dfa",
            MachineKind::Mealy => "mealy",
            MachineKind::Moore => "moore",
            MachineKind::Pmm => "pmm",
        }
    }
}

impl fmt::Display for MachineKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
