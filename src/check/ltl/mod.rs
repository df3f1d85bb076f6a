//! LTL model checking over the infinite runs of a model's support graph.
//!
//! [`check_ltl`] negates the formula, translates it to a generalised Büchi automaton
//! ([`buchi`], GPVW tableau), and searches the product with the system for an accepting lasso
//! (SCC-based emptiness). A lasso found is a run violating the formula: a prefix of steps
//! followed by a cycle repeated forever.
//!
//! Only infinite runs count: a state where no input is enabled ends every run through it,
//! and such finite runs are neither checked nor counterexamples (use LTLf for finite runs).
//! A model with no infinite run satisfies every LTL formula vacuously; [`LtlOutcome`]
//! reports whether any infinite run exists so the CLI can say so.

pub mod buchi;
mod product;

use super::nnf::NnfArena;
use super::semantics::eval_positions;
use super::spec::{Atom, Formula, ParsedFormula, Span, SpecError};
use super::system::{Labeller, TransitionSystem};
use super::Run;

/// The verdict of an LTL check.
#[derive(Clone, Debug)]
pub struct LtlOutcome {
    /// Whether every infinite run satisfies the formula.
    pub holds: bool,
    /// A violating run when the formula does not hold.
    pub counterexample: Option<Run>,
    /// Number of states of the Büchi automaton of the negated formula.
    pub buchi_states: usize,
    /// Number of product states explored.
    pub product_states: usize,
}

/// Checks `formula` on every infinite run of `system`.
///
/// Errors are about the formula: an atom the system does not know, or more than 64 atoms or
/// until operators.
pub fn check_ltl(system: &TransitionSystem, formula: &ParsedFormula) -> Result<LtlOutcome, SpecError> {
    check_ltl_labelled(system, formula, &Labeller::new(system, formula)?)
}

/// [`check_ltl`] with atoms already resolved (e.g. by [`Labeller::with_extra`]).
pub fn check_ltl_labelled(
    system: &TransitionSystem,
    formula: &ParsedFormula,
    labeller: &Labeller,
) -> Result<LtlOutcome, SpecError> {
    let mut arena = NnfArena::default();
    let bit_of = |a: &Atom| labeller.bit_of(a).expect("every atom is resolved");
    let root = arena.build(&formula.formula, true, false, &bit_of);
    let aut = buchi::translate(&arena, root).map_err(|e| {
        let why = match e {
            buchi::TranslateError::TooManyUntils(n) => {
                format!("the formula has {n} until/eventually operators; at most 64 are supported")
            }
            buchi::TranslateError::TooLarge => format!(
                "the formula's Büchi automaton passes {} tableau nodes (the translation is exponential in the \
                 formula); split it into smaller properties",
                buchi::TABLEAU_LIMIT
            ),
        };
        formula.error_at(Span { start: 0, end: formula.text.len() }, why)
    })?;
    let result = product::find_accepting_lasso(system, labeller, &aut);
    let counterexample = result.lasso.map(|(prefix, cycle)| Run::lasso(system, prefix, cycle));
    Ok(LtlOutcome {
        holds: counterexample.is_none(),
        counterexample,
        buchi_states: aut.len(),
        product_states: result.explored,
    })
}

/// Evaluates `formula` on the ultimately periodic word `prefix · cycle^ω` of letters (bit *j*
/// of a letter is the atom with bit *j*, see `bit_of`) directly from the semantics, without
/// automata. Used to re-check counterexamples. `cycle` must not be empty.
pub fn eval_on_lasso(formula: &Formula, bit_of: &dyn Fn(&Atom) -> u32, prefix: &[u64], cycle: &[u64]) -> bool {
    assert!(!cycle.is_empty(), "a lasso has a non-empty cycle");
    let letters: Vec<u64> = prefix.iter().chain(cycle).copied().collect();
    let n = letters.len();
    let next = |i: usize| Some(if i + 1 < n { i + 1 } else { prefix.len() });
    eval_positions(formula, bit_of, &letters, &next)[0]
}

/// Re-checks a lasso counterexample of `formula` against the semantics: returns whether the
/// run really violates it.
pub fn lasso_violates(system: &TransitionSystem, formula: &ParsedFormula, run: &Run) -> Result<bool, SpecError> {
    let labeller = Labeller::new(system, formula)?;
    let letters = |steps: &[super::RunStep]| -> Vec<u64> {
        steps.iter().map(|s| labeller.letter(s.from, system.step(s.step))).collect()
    };
    let bit_of = |a: &Atom| labeller.bit_of(a).expect("resolved");
    Ok(!eval_on_lasso(&formula.formula, &bit_of, &letters(&run.prefix), &letters(&run.cycle)))
}
