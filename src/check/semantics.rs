//! Formulas evaluated straight from their semantics on one word, without automata.
//!
//! The model checkers translate formulas into automata; these evaluators are the independent
//! second opinion that re-checks every counterexample they print (and the reference in tests).
//! One evaluator serves both logics: a word is its letters plus, for every position, the
//! position after it — the next one on a finite word (none after the last), and the start of
//! the cycle after the last position of a lasso.

use super::spec::{Atom, Formula};

/// Truth value of `f` at every position of the word `letters` (bit `bit_of(a)` of a letter is
/// atom `a`), where position `i` is followed by `next(i)`, or by nothing when `next(i)` is
/// `None` (the end of a finite word: strong next and the eventualities are false there, weak
/// next and the invariants true).
///
/// Temporal operators are fixed points over the positions: least for `F` and `U`, greatest for
/// `G`, `R` and `W`, found by sweeping the positions backwards until nothing changes (one
/// sweep, plus the one that confirms it, on a finite word).
pub(crate) fn eval_positions(
    f: &Formula,
    bit_of: &dyn Fn(&Atom) -> u32,
    letters: &[u64],
    next: &dyn Fn(usize) -> Option<usize>,
) -> Vec<bool> {
    use Formula as F;
    let n = letters.len();
    let ev = |g: &Formula| eval_positions(g, bit_of, letters, next);
    // The value after position i, with `past_end` after the last position of a finite word.
    let after = |v: &[bool], i: usize, past_end: bool| next(i).map_or(past_end, |j| v[j]);
    // v = step(i, value after i), from `extreme` (false: least fixed point, true: greatest);
    // `extreme` is also the value past the end of a finite word.
    let fix = |extreme: bool, step: &dyn Fn(usize, bool) -> bool| {
        let mut v = vec![extreme; n];
        loop {
            let mut changed = false;
            for i in (0..n).rev() {
                let x = step(i, after(&v, i, extreme));
                if x != v[i] {
                    v[i] = x;
                    changed = true;
                }
            }
            if !changed {
                return v;
            }
        }
    };
    match f {
        F::True => vec![true; n],
        F::False => vec![false; n],
        F::Atom(a) => {
            let b = bit_of(a);
            letters.iter().map(|l| l >> b & 1 == 1).collect()
        }
        F::Not(a) => ev(a).into_iter().map(|x| !x).collect(),
        F::And(a, b) => ev(a).into_iter().zip(ev(b)).map(|(x, y)| x && y).collect(),
        F::Or(a, b) => ev(a).into_iter().zip(ev(b)).map(|(x, y)| x || y).collect(),
        F::Implies(a, b) => ev(a).into_iter().zip(ev(b)).map(|(x, y)| !x || y).collect(),
        F::Iff(a, b) => ev(a).into_iter().zip(ev(b)).map(|(x, y)| x == y).collect(),
        F::Next(a) => {
            let v = ev(a);
            (0..n).map(|i| after(&v, i, false)).collect()
        }
        F::WeakNext(a) => {
            let v = ev(a);
            (0..n).map(|i| after(&v, i, true)).collect()
        }
        F::Finally(a) => {
            let v = ev(a);
            fix(false, &|i, nx| v[i] || nx)
        }
        F::Globally(a) => {
            let v = ev(a);
            fix(true, &|i, nx| v[i] && nx)
        }
        F::Until(a, b) => {
            let (x, y) = (ev(a), ev(b));
            fix(false, &|i, nx| y[i] || (x[i] && nx))
        }
        F::Release(a, b) => {
            let (x, y) = (ev(a), ev(b));
            fix(true, &|i, nx| y[i] && (x[i] || nx))
        }
        F::WeakUntil(a, b) => {
            let (x, y) = (ev(a), ev(b));
            fix(true, &|i, nx| y[i] || (x[i] && nx))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::spec::parse_formula;
    use super::*;

    /// Bit 0 is `"p"`, bit 1 is `"q"`.
    fn bit_of(a: &Atom) -> u32 {
        match a {
            Atom::Prop(p) if p == "p" => 0,
            Atom::Prop(p) if p == "q" => 1,
            other => unreachable!("only p and q: {other:?}"),
        }
    }

    fn on_trace(f: &str, letters: &[u64]) -> Vec<bool> {
        let next = |i: usize| (i + 1 < letters.len()).then_some(i + 1);
        eval_positions(&parse_formula(f).unwrap().formula, &bit_of, letters, &next)
    }

    fn on_lasso(f: &str, prefix: &[u64], cycle: &[u64]) -> Vec<bool> {
        let letters: Vec<u64> = prefix.iter().chain(cycle).copied().collect();
        let next = |i: usize| Some(if i + 1 < letters.len() { i + 1 } else { prefix.len() });
        eval_positions(&parse_formula(f).unwrap().formula, &bit_of, &letters, &next)
    }

    #[test]
    fn finite_words_end_strong_next_and_eventualities() {
        // p, q, p&q
        let w = [1, 2, 3];
        assert_eq!(on_trace("X \"q\"", &w), [true, true, false], "strong next is false at the end");
        assert_eq!(on_trace("WX \"q\"", &w), [true, true, true], "weak next is true at the end");
        assert_eq!(on_trace("F (\"p\" & \"q\")", &w), [true, true, true]);
        assert_eq!(on_trace("G \"p\"", &w), [false, false, true]);
        assert_eq!(on_trace("\"p\" U \"q\"", &w), [true, true, true]);
        assert_eq!(on_trace("\"q\" W \"p\"", &[2, 2]), [true, true], "weak until: q until the end");
        assert_eq!(on_trace("\"q\" U \"p\"", &[2, 2]), [false, false], "strong until needs p");
        assert_eq!(on_trace("\"p\" R \"q\"", &[2, 3, 0]), [true, true, false]);
    }

    #[test]
    fn lassos_loop_back_to_the_cycle() {
        // prefix p; cycle q, nothing: q holds infinitely often, p never again.
        let (prefix, cycle) = ([1], [2, 0]);
        assert_eq!(on_lasso("G F \"q\"", &prefix, &cycle), [true, true, true]);
        assert_eq!(on_lasso("F G \"q\"", &prefix, &cycle), [false, false, false]);
        assert_eq!(on_lasso("F \"p\"", &prefix, &cycle), [true, false, false]);
        // From 0, three steps reach position 3 = the cycle's q again; from 1, its empty letter.
        assert_eq!(on_lasso("X X X \"q\"", &prefix, &cycle), [true, false, true]);
        assert_eq!(on_lasso("G (\"q\" -> X !\"q\")", &prefix, &cycle), [true, true, true]);
        assert_eq!(on_lasso("!\"p\" W \"q\"", &prefix, &cycle), [false, true, true]);
        assert_eq!(on_lasso("\"q\" R !\"p\"", &prefix, &cycle), [false, true, true]);
    }
}
