//! What Storm's DRN and PRISM's explicit `.tra`/`.lab`/`.sta` files share: a model as states,
//! each with numbered choices (an action name and a distribution over successor states), and
//! labels on states. `ExplicitBuilder` turns what a reader collects into a [`Pmm`];
//! `explicit_view` gives the writers a model in that shape.
//!
//! Conventions (both formats): an action name becomes a PMM input (inputs in order of first
//! appearance, unless the file declares them); the state label `init` marks the initial state
//! (exactly one) and is not kept as a proposition, since enap's `"init"` already holds there;
//! every other label becomes a proposition. A state whose only choice is the action
//! [`DEADLOCK_ACTION`] looping to itself with probability 1 has no enabled input (the writers
//! add that loop because Storm and PRISM give every state a choice).

use std::borrow::Cow;
use std::collections::HashMap;

use crate::automata::{Alphabet, AnyModel, Pmm, PmmBranch, PmmState, StateId, SymbolIdx, PROB_SUM_TOLERANCE};

/// The action of the self-loop the writers give a state without enabled inputs (Storm's name
/// for a choice without a label).
pub const DEADLOCK_ACTION: &str = "__NOLABEL__";

/// The label of the initial state.
pub const INIT_LABEL: &str = "init";

/// Collects states, choices and branches as a reader finds them, then builds the PMM.
#[derive(Debug, Default)]
pub(crate) struct ExplicitBuilder {
    /// Inputs, declared or in order of first appearance.
    pub inputs: Alphabet<String>,
    /// Per state: its name and propositions (without `init`).
    pub states: Vec<PmmState>,
    /// States labelled `init`.
    pub initial: Vec<u32>,
    /// Per choice: owner state and input.
    choice_state: Vec<u32>,
    choice_input: Vec<u32>,
    /// `choice_start[c]..choice_start[c + 1]` (with a final entry added by `build`).
    choice_start: Vec<u32>,
    /// The line each choice starts on, for errors.
    choice_line: Vec<u32>,
    succ: Vec<u32>,
    prob: Vec<f64>,
}

impl ExplicitBuilder {
    /// Starts choice of `input` in `state` (the choice's branches follow), read at `line`.
    pub fn choice(&mut self, state: u32, input: &str, line: usize) {
        let i = match self.inputs.index_of(&input.to_string()) {
            Some(i) => i,
            None => self.inputs.insert(input.to_string()),
        };
        self.choice_state.push(state);
        self.choice_input.push(i.0);
        self.choice_start.push(self.succ.len() as u32);
        self.choice_line.push(line as u32);
    }
    /// Whether a choice is open (a branch has somewhere to go).
    pub fn in_choice(&self) -> bool {
        !self.choice_state.is_empty()
    }
    /// The state of the open choice.
    pub fn choice_owner(&self) -> Option<u32> {
        self.choice_state.last().copied()
    }
    /// Adds a branch to the open choice.
    pub fn branch(&mut self, to: u32, prob: f64) {
        self.succ.push(to);
        self.prob.push(prob);
    }
    /// Number of choices so far.
    pub fn num_choices(&self) -> usize {
        self.choice_state.len()
    }

    /// Builds the PMM. `normalize` divides every distribution by its sum (for files written with
    /// few digits); otherwise a sum off 1 by more than the tolerance is an error. Errors name the
    /// line of the choice (`(line, message)`).
    pub fn build(mut self, normalize: bool) -> Result<Pmm, (usize, String)> {
        let n = self.states.len();
        let initial = match self.initial.as_slice() {
            [s] => StateId(*s),
            [] if n > 0 => StateId(0),
            [] => return Err((0, "the model has no states".into())),
            [a, b, ..] => {
                return Err((
                    0,
                    format!("states {a} and {b} are both labelled `init`; enap's models have one initial state"),
                ))
            }
        };
        self.choice_start.push(self.succ.len() as u32);
        let k = self.inputs.len();
        crate::io::check_table_size(n, k, self.succ.len()).map_err(|m| (0, m))?;
        let mut dist: Vec<Vec<PmmBranch>> = vec![Vec::new(); n * k];
        let nolabel = self.inputs.index_of(&DEADLOCK_ACTION.to_string());
        let choices_of = {
            let mut count = vec![0u32; n];
            for &s in &self.choice_state {
                count[s as usize] += 1;
            }
            count
        };
        for c in 0..self.choice_state.len() {
            let (s, i) = (self.choice_state[c] as usize, self.choice_input[c] as usize);
            let line = self.choice_line[c] as usize;
            let range = self.choice_start[c] as usize..self.choice_start[c + 1] as usize;
            if range.is_empty() {
                return Err((
                    line,
                    format!("the choice `{}` of state {s} has no transitions", self.inputs.symbols()[i]),
                ));
            }
            // The writers' loop on a state without enabled inputs.
            if Some(SymbolIdx(i as u32)) == nolabel
                && choices_of[s] == 1
                && range.len() == 1
                && self.succ[range.start] as usize == s
                && self.prob[range.start] == 1.0
            {
                continue;
            }
            let cell = &mut dist[s * k + i];
            if !cell.is_empty() {
                return Err((
                    line,
                    format!(
                        "state {s} has two choices `{}`; enap's models have one distribution per (state, action)",
                        self.inputs.symbols()[i]
                    ),
                ));
            }
            let sum: f64 = self.prob[range.clone()].iter().sum();
            if !normalize && (sum - 1.0).abs() > PROB_SUM_TOLERANCE {
                return Err((
                    line,
                    format!(
                        "the probabilities of state {s}, action `{}` sum to {sum}, expected 1 (use --normalize to divide by the sum)",
                        self.inputs.symbols()[i]
                    ),
                ));
            }
            let scale = if normalize { sum } else { 1.0 };
            cell.reserve_exact(range.len());
            for b in range {
                let to = self.succ[b];
                // Repeated successors are merged: a PMM branch is an (output, next state) pair.
                match cell.iter_mut().find(|x| x.to.0 == to) {
                    Some(x) => x.prob += self.prob[b] / scale,
                    None => {
                        cell.push(PmmBranch { output: None, to: StateId(to), prob: self.prob[b] / scale, stats: None })
                    }
                }
            }
        }
        // The alphabet keeps the deadlock action only if a real choice uses it.
        let used_nolabel = nolabel.is_some_and(|x| (0..n).any(|s| !dist[s * k + x.index()].is_empty()));
        let (inputs, dist) = match nolabel {
            Some(x) if !used_nolabel => {
                let inputs: Alphabet<String> =
                    self.inputs.symbols().iter().filter(|s| s.as_str() != DEADLOCK_ACTION).cloned().collect();
                let dist: Vec<Vec<PmmBranch>> =
                    dist.into_iter().enumerate().filter(|(c, _)| c % k != x.index()).map(|(_, d)| d).collect();
                (inputs, dist)
            }
            _ => (self.inputs, dist),
        };
        Pmm::from_parts(inputs, Alphabet::default(), initial, self.states, dist).map_err(|e| (0, e.to_string()))
    }
}

/// A model as the explicit writers see it: a PMM without transition outputs.
pub(crate) fn explicit_view<'a>(model: &'a AnyModel, format: &str) -> Result<Cow<'a, Pmm>, String> {
    let strip = |p: Pmm| -> Pmm {
        let (ins, _, init, states, dist) = p.into_parts();
        let dist = dist.into_iter().map(|d| d.into_iter().map(|b| PmmBranch { output: None, ..b }).collect()).collect();
        Pmm::from_parts(ins, Alphabet::default(), init, states, dist).expect("dropping outputs keeps a valid PMM")
    };
    let pmm = match model {
        AnyModel::Pmm(p) => {
            if p.outputs().is_empty()
                && p.state_ids().all(|s| p.enabled(s).all(|i| p.distribution(s, i).iter().all(|b| b.output.is_none())))
            {
                return Ok(Cow::Borrowed(p));
            }
            // Outputs that are the label of the state entered (AALpy's MDPs) are already there.
            let outs = p.outputs().symbols();
            let state_labelled = p.state_ids().all(|s| {
                p.enabled(s).all(|i| {
                    p.distribution(s, i)
                        .iter()
                        .all(|b| b.output.is_some_and(|o| outs[o.index()] == p.state(b.to).props.join("__")))
                })
            });
            if !state_labelled {
                return Err(format!(
                    "{format} holds no transition outputs, and this PMM's outputs are not the labels of the states \
                     they enter; write it as JSON, or as a PRISM model (--to prism), which keeps the last output in a \
                     variable"
                ));
            }
            strip(p.clone())
        }
        AnyModel::Dfa(m) => strip(crate::check::prob::pmm_from_det(m)),
        AnyModel::Moore(m) => strip(crate::check::prob::pmm_from_det(m)),
        AnyModel::Mealy(_) => {
            return Err(format!(
                "{format} holds no transition outputs, so a Mealy machine cannot be written as {format}; write it as \
                 a PRISM model (--to prism), which keeps the last output in a variable"
            ))
        }
    };
    Ok(Cow::Owned(pmm))
}

/// Checks that `p` can be written with `init` marking its initial state: no other state may
/// carry the proposition `init`.
pub(crate) fn check_init_label(p: &Pmm, format: &str) -> Result<(), String> {
    match p.state_ids().find(|&s| s != p.initial() && p.state(s).props.iter().any(|x| x == INIT_LABEL)) {
        Some(s) => Err(format!(
            "state {} carries the proposition `init`, which {format} reserves for the initial state",
            p.state(s).label
        )),
        None => Ok(()),
    }
}

/// The name of state `s` when the file gives none (`s3`).
pub(crate) fn default_name(s: usize) -> String {
    format!("s{s}")
}

/// Parses a probability as Storm and PRISM write them: a decimal (`0.25`, `1e-05`) or a
/// fraction `p/q`.
pub(crate) fn parse_prob(s: &str) -> Option<f64> {
    let x = match s.split_once('/') {
        Some((p, q)) => {
            let (p, q): (num_bigint::BigInt, num_bigint::BigInt) = (p.trim().parse().ok()?, q.trim().parse().ok()?);
            if q == num_bigint::BigInt::from(0) {
                return None;
            }
            num_traits::ToPrimitive::to_f64(&num_rational::BigRational::new(p, q))?
        }
        None => s.parse::<f64>().ok()?,
    };
    x.is_finite().then_some(x)
}

/// A lookup from a model's state labels to the states carrying them, in order of first use.
pub(crate) fn labels_of(p: &Pmm) -> Vec<(String, Vec<u32>)> {
    let mut index: HashMap<&str, usize> = HashMap::new();
    let mut out: Vec<(String, Vec<u32>)> = Vec::new();
    for s in p.state_ids() {
        for prop in &p.state(s).props {
            let i = *index.entry(prop.as_str()).or_insert_with(|| {
                out.push((prop.clone(), Vec::new()));
                out.len() - 1
            });
            out[i].1.push(s.0);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probabilities_parse_as_decimals_and_fractions() {
        assert_eq!(parse_prob("0.25"), Some(0.25));
        assert_eq!(parse_prob("1e-05"), Some(1e-5));
        assert_eq!(parse_prob("1/3"), Some(1.0 / 3.0));
        assert_eq!(parse_prob("1/0"), None);
        assert_eq!(parse_prob("nan"), None);
        assert_eq!(parse_prob("x"), None);
    }
}
