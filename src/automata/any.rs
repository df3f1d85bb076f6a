//! [`AnyModel`]: one model of any kind, what a file holds and what `check` takes.

use super::{Dfa, MachineKind, Mealy, Moore, Pmm};

/// A model of any kind (as read from a file, or to be checked).
#[derive(Clone, Debug, PartialEq)]
pub enum AnyModel {
    /// A DFA.
    Dfa(Dfa),
    /// A Mealy machine.
    Mealy(Mealy),
    /// A Moore machine.
    Moore(Moore),
    /// A probabilistic Mealy machine (also MDPs and stochastic Mealy machines).
    Pmm(Pmm),
}

impl AnyModel {
    /// Which kind of model this is.
    pub fn kind(&self) -> MachineKind {
        match self {
            AnyModel::Dfa(_) => MachineKind::Dfa,
            AnyModel::Mealy(_) => MachineKind::Mealy,
            AnyModel::Moore(_) => MachineKind::Moore,
            AnyModel::Pmm(_) => MachineKind::Pmm,
        }
    }
}
