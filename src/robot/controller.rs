//! The PMM as a reactive controller: the predict-act-update cycle of the ENAP paper
//! ("PMM as a Reactive Controller").
//!
//! At time t, in state q_t with grounded input c_t:
//!
//! 1. **predict**: a_base = E[λ(·|q_t, c_t)], the count-weighted mean action of the edges of
//!    (q_t, c_t) (equivalently Σ_q′ δ(q′|q_t,c_t) · mean(q_t, c_t, q′));
//! 2. **act**: the caller executes a_base (plus its residual policy) and observes c_{t+1};
//! 3. **update**: q_{t+1} = argmax over q′ with δ(q′|q_t,c_t) > 0 of
//!    𝟙[c_{t+1} ∈ NIS(q_t –c_t→ q′)] + ε·δ(q′|q_t,c_t): successors whose edge was followed by
//!    c_{t+1} in the data come first, ties go to the more probable one, then to the lower state id.
//!    When c_{t+1} is unknown (the last step) δ alone decides. The NIS of an edge is its learned
//!    next-input set; for edges without statistics, the inputs enabled in q′.
//!
//! **Fallback for an unseen (q_t, c_t)** (the input is not enabled in q_t): the controller
//! *re-localises* — it continues from the state that has c_t enabled with the most demonstration
//! steps on c_t (for models without statistics, the highest total probability mass, i.e. the
//! first such state in id order), reports `fallback = true` on that step, and runs the cycle
//! from there. An input enabled in no state at all is an error ([`ControllerError::NeverSeen`]).

use std::fmt;

use crate::automata::{Pmm, StateId, SymbolIdx};

/// Why a step could not be taken.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ControllerError {
    /// The input index is outside the model's input alphabet.
    UnknownInput(SymbolIdx),
    /// No state of the model has this input enabled (it never occurred in the data).
    NeverSeen(String),
}

impl fmt::Display for ControllerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControllerError::UnknownInput(i) => write!(f, "input index {} is not in the model's alphabet", i.0),
            ControllerError::NeverSeen(s) => {
                write!(f, "input `{s}` is enabled in no state of the model (it never occurred in the data)")
            }
        }
    }
}

impl std::error::Error for ControllerError {}

/// One predict-act-update cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlStep {
    /// The state the step was taken from (after re-localisation, if any).
    pub state: StateId,
    /// The grounded input c_t.
    pub input: SymbolIdx,
    /// The action prior a_base (`None` when the model carries no action statistics).
    pub a_base: Option<Vec<f64>>,
    /// q_{t+1}.
    pub next: StateId,
    /// Whether (q_t, c_t) was unseen and the controller re-localised.
    pub fallback: bool,
}

/// Runs a PMM as a reactive controller (see the module docs).
#[derive(Clone, Debug)]
pub struct PmmController<'m> {
    pmm: &'m Pmm,
    state: StateId,
}

impl<'m> PmmController<'m> {
    /// A controller in the initial state of `pmm`.
    pub fn new(pmm: &'m Pmm) -> Self {
        Self { pmm, state: pmm.initial() }
    }

    /// A controller of `pmm` in `state` (to resume a run, or to step from a state the caller
    /// keeps itself).
    pub fn at(pmm: &'m Pmm, state: StateId) -> Self {
        Self { pmm, state }
    }

    /// The current state q_t.
    pub fn state(&self) -> StateId {
        self.state
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        self.state = self.pmm.initial();
    }

    fn check(&self, input: SymbolIdx) -> Result<(), ControllerError> {
        if input.index() >= self.pmm.inputs().len() {
            Err(ControllerError::UnknownInput(input))
        } else {
            Ok(())
        }
    }

    /// Demonstration steps behind (q, c), or its probability mass for models without statistics.
    fn weight(&self, q: StateId, c: SymbolIdx) -> f64 {
        self.pmm.distribution(q, c).iter().map(|b| b.stats.as_ref().map_or(b.prob, |s| s.count as f64)).sum()
    }

    /// The state the step on `input` is taken from: q_t if (q_t, c_t) was seen, otherwise the
    /// re-localised state (and `true`).
    pub fn localize(&self, input: SymbolIdx) -> Result<(StateId, bool), ControllerError> {
        self.check(input)?;
        if !self.pmm.distribution(self.state, input).is_empty() {
            return Ok((self.state, false));
        }
        let mut best: Option<(StateId, f64)> = None;
        for q in self.pmm.state_ids() {
            let w = self.weight(q, input);
            if w > 0.0 && best.is_none_or(|(_, bw)| w > bw) {
                best = Some((q, w));
            }
        }
        match best {
            Some((q, _)) => Ok((q, true)),
            None => Err(ControllerError::NeverSeen(self.pmm.inputs().symbol(input).clone())),
        }
    }

    /// a_base for (q, c): the count-weighted mean action of its edges (`None` without statistics
    /// or when (q, c) has no edges).
    pub fn action_prior_at(&self, q: StateId, input: SymbolIdx) -> Option<Vec<f64>> {
        let dist = self.pmm.distribution(q, input);
        let mut sum: Option<Vec<f64>> = None;
        let mut total = 0.0;
        for b in dist {
            let st = b.stats.as_ref()?;
            let w = st.count as f64;
            let acc = sum.get_or_insert_with(|| vec![0.0; st.action_mean.len()]);
            if acc.len() != st.action_mean.len() {
                return None;
            }
            for (a, m) in acc.iter_mut().zip(&st.action_mean) {
                *a += w * m;
            }
            total += w;
        }
        let mut s = sum?;
        if total > 0.0 {
            s.iter_mut().for_each(|x| *x /= total);
        }
        Some(s)
    }

    /// The successor of (q, c) given the next observed input (see the module docs).
    pub fn successor(&self, q: StateId, input: SymbolIdx, next_input: Option<SymbolIdx>) -> Option<StateId> {
        let marginal = self.pmm.next_state_marginal(q, input);
        let in_nis = |to: StateId| -> bool {
            let Some(c) = next_input else { return false };
            let dist = self.pmm.distribution(q, input);
            dist.iter().filter(|b| b.to == to).any(|b| match &b.stats {
                Some(st) => st.nis.contains(&c),
                None => !self.pmm.distribution(to, c).is_empty(),
            })
        };
        let mut best: Option<(bool, f64, StateId)> = None;
        for (to, p) in marginal {
            let key = (in_nis(to), p);
            // Strictly better only: equal scores keep the lower state id (marginal is sorted).
            if best.is_none_or(|(bi, bp, _)| key.0 && !bi || key.0 == bi && p > bp) {
                best = Some((key.0, key.1, to));
            }
        }
        best.map(|(_, _, to)| to)
    }

    /// One cycle: predict a_base for `input` from the current state, then move to the successor
    /// chosen with `next_input` (c_{t+1}, `None` if unknown).
    pub fn step(&mut self, input: SymbolIdx, next_input: Option<SymbolIdx>) -> Result<ControlStep, ControllerError> {
        if let Some(c) = next_input {
            self.check(c)?;
        }
        let (q, fallback) = self.localize(input)?;
        let a_base = self.action_prior_at(q, input);
        let next = self.successor(q, input, next_input).expect("localize returns a state with the input enabled");
        self.state = next;
        Ok(ControlStep { state: q, input, a_base, next, fallback })
    }

    /// Runs a whole input sequence from the current state, using each next symbol as c_{t+1}.
    pub fn run(&mut self, inputs: &[SymbolIdx]) -> Result<Vec<ControlStep>, ControllerError> {
        (0..inputs.len()).map(|t| self.step(inputs[t], inputs.get(t + 1).copied())).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automata::{Alphabet, EdgeStats, PmmBranch, PmmState};

    fn edge(to: u32, prob: f64, count: u64, mean: f64, nis: &[u32]) -> PmmBranch {
        PmmBranch {
            output: None,
            to: StateId(to),
            prob,
            stats: Some(EdgeStats {
                count,
                action_mean: vec![mean],
                action_var: vec![0.0],
                nis: nis.iter().map(|&i| SymbolIdx(i)).collect(),
                provenance: Vec::new(),
            }),
        }
    }

    /// q0 -a-> {q1 (0.75, then b), q2 (0.25, then c)}; q1 -b-> q0; q2 -c-> q0.
    fn pmm() -> Pmm {
        let inputs = Alphabet::new(["a", "b", "c"].map(String::from));
        let states = (0..3).map(|i| PmmState { label: format!("q{i}"), props: vec![] }).collect();
        let mut dist = vec![Vec::new(); 9];
        dist[0] = vec![edge(1, 0.75, 3, 1.0, &[1]), edge(2, 0.25, 1, 5.0, &[2])];
        dist[3 + 1] = vec![edge(0, 1.0, 3, -1.0, &[0])];
        dist[6 + 2] = vec![edge(0, 1.0, 1, -2.0, &[0])];
        Pmm::from_parts(inputs, Alphabet::default(), StateId(0), states, dist).unwrap()
    }

    #[test]
    fn a_base_is_the_count_weighted_mean() {
        let m = pmm();
        let c = PmmController::new(&m);
        assert_eq!(c.action_prior_at(StateId(0), SymbolIdx(0)), Some(vec![(3.0 + 5.0) / 4.0]));
    }

    #[test]
    fn next_input_picks_the_successor_and_delta_breaks_ties() {
        let m = pmm();
        let mut c = PmmController::new(&m);
        let s = c.step(SymbolIdx(0), Some(SymbolIdx(2))).unwrap();
        assert_eq!(s.next, StateId(2), "c follows only the edge to q2, although it is less likely");
        c.reset();
        assert_eq!(c.step(SymbolIdx(0), None).unwrap().next, StateId(1), "no lookahead: δ decides");
        c.reset();
        assert_eq!(c.step(SymbolIdx(0), Some(SymbolIdx(0))).unwrap().next, StateId(1), "neither NIS: δ decides");
    }

    #[test]
    fn unseen_input_relocalises_to_the_best_supported_state() {
        let m = pmm();
        let mut c = PmmController::new(&m);
        let s = c.step(SymbolIdx(1), None).unwrap();
        assert!(s.fallback);
        assert_eq!((s.state, s.next), (StateId(1), StateId(0)));
        assert_eq!(s.a_base, Some(vec![-1.0]));
    }

    #[test]
    fn trace_over_a_sequence() {
        let m = pmm();
        let mut c = PmmController::new(&m);
        let tr = c.run(&[SymbolIdx(0), SymbolIdx(2), SymbolIdx(0), SymbolIdx(1)]).unwrap();
        let states: Vec<u32> = tr.iter().map(|s| s.next.0).collect();
        assert_eq!(states, vec![2, 0, 1, 0]);
        assert!(tr.iter().all(|s| !s.fallback));
        assert_eq!(c.step(SymbolIdx(7), None), Err(ControllerError::UnknownInput(SymbolIdx(7))));
    }
}
