//! Turning a learner's dense tables into a [`Dfa`], [`Mealy`] or [`Moore`] machine.
//!
//! Learners (L#, KV) work over dense indices: states `0..n` (state 0 initial), inputs as
//! [`SymbolIdx`], outputs interned in an [`Alphabet`] in order of first observation.
//! [`LearnedMachine`] is the one place that knows how each machine kind is assembled.

use crate::automata::{Alphabet, DetMachine, Dfa, Mealy, Moore, StateId, Symbol, SymbolIdx};

/// A deterministic machine type a learner can produce from dense tables.
pub trait LearnedMachine: DetMachine + Sized {
    /// Whether outputs belong to states (DFA, Moore) rather than to transitions (Mealy).
    ///
    /// With state outputs, the learner also distinguishes states by their own output (the
    /// output observed on entering them, [`crate::learn::MembershipOracle::initial_output`]
    /// for the initial state).
    const STATE_OUTPUTS: bool;

    /// Builds the machine: state 0 is initial, `succ[s * k + i]` is the successor of state `s`
    /// on input `i`, `trans_out[s * k + i]` the transition output (used for Mealy machines),
    /// `state_out[s]` the state output (used for DFA and Moore). Output values index `outputs`.
    fn from_learned(
        inputs: &Alphabet<Self::Input>,
        outputs: &Alphabet<Self::Output>,
        succ: &[u32],
        trans_out: &[u32],
        state_out: &[u32],
    ) -> Self;
}

impl<I: Symbol, O: Symbol> LearnedMachine for Mealy<I, O> {
    const STATE_OUTPUTS: bool = false;
    fn from_learned(
        inputs: &Alphabet<I>,
        outputs: &Alphabet<O>,
        succ: &[u32],
        trans_out: &[u32],
        _state_out: &[u32],
    ) -> Self {
        let transitions = succ.iter().zip(trans_out).map(|(&t, &o)| Some((StateId(t), SymbolIdx(o)))).collect();
        Mealy::from_parts(inputs.clone(), outputs.clone(), StateId(0), transitions, Vec::new())
            .expect("learned tables are complete and in range")
    }
}

impl<I: Symbol, O: Symbol> LearnedMachine for Moore<I, O> {
    const STATE_OUTPUTS: bool = true;
    fn from_learned(
        inputs: &Alphabet<I>,
        outputs: &Alphabet<O>,
        succ: &[u32],
        _trans_out: &[u32],
        state_out: &[u32],
    ) -> Self {
        let transitions = succ.iter().map(|&t| Some(StateId(t))).collect();
        let state_outputs = state_out.iter().map(|&o| SymbolIdx(o)).collect();
        Moore::from_parts(inputs.clone(), outputs.clone(), StateId(0), state_outputs, transitions, Vec::new())
            .expect("learned tables are complete and in range")
    }
}

impl<I: Symbol> LearnedMachine for Dfa<I> {
    const STATE_OUTPUTS: bool = true;
    fn from_learned(
        inputs: &Alphabet<I>,
        outputs: &Alphabet<bool>,
        succ: &[u32],
        _trans_out: &[u32],
        state_out: &[u32],
    ) -> Self {
        let transitions = succ.iter().map(|&t| Some(StateId(t))).collect();
        let accepting = state_out.iter().map(|&o| *outputs.symbol(SymbolIdx(o))).collect();
        Dfa::from_parts(inputs.clone(), StateId(0), accepting, transitions, Vec::new())
            .expect("learned tables are complete and in range")
    }
}

/// Interns a system's outputs, turning an answer into output indices.
pub(crate) fn intern<O: Symbol>(outputs: &mut Alphabet<O>, answer: &[O]) -> Vec<u32> {
    answer.iter().map(|o| outputs.index_of(o).unwrap_or_else(|| outputs.insert(o.clone())).0).collect()
}
