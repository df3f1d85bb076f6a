//! The formula syntax tree shared by LTL and LTLf, and its printing.

use std::fmt;

/// An atomic proposition, as written in a formula.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Atom {
    /// `in = x`: the input of the step taken at this position is `x`.
    Input(String),
    /// `out = y`: the output of the step (Mealy/PMM) or of the state (Moore) is `y`.
    Output(String),
    /// `state = s3`: the position's state has this name.
    State(String),
    /// `"unsafe"` or `unsafe`: a state proposition (PMM `props`, `accepting` for a DFA).
    Prop(String),
}

impl fmt::Display for Atom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Atom::Input(x) => write!(f, "in = {}", quote_if_needed(x)),
            Atom::Output(x) => write!(f, "out = {}", quote_if_needed(x)),
            Atom::State(x) => write!(f, "state = {}", quote_if_needed(x)),
            Atom::Prop(x) => write!(f, "\"{}\"", x.replace('\\', "\\\\").replace('"', "\\\"")),
        }
    }
}

fn quote_if_needed(x: &str) -> String {
    let plain = !x.is_empty() && x.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.');
    if plain {
        x.to_string()
    } else {
        format!("\"{}\"", x.replace('\\', "\\\\").replace('"', "\\\""))
    }
}

/// A temporal formula (LTL on infinite runs, LTLf on finite ones).
///
/// The same tree serves both logics; only the meaning of `X` at the last position of a
/// finite run differs: in LTLf `X` is the strong next (false at the last position) and
/// [`Formula::WeakNext`] the weak one (true there). On infinite runs both are the same.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Formula {
    /// `true`.
    True,
    /// `false`.
    False,
    /// An atomic proposition.
    Atom(Atom),
    /// `!f`.
    Not(Box<Formula>),
    /// `f & g`.
    And(Box<Formula>, Box<Formula>),
    /// `f | g`.
    Or(Box<Formula>, Box<Formula>),
    /// `f -> g`.
    Implies(Box<Formula>, Box<Formula>),
    /// `f <-> g`.
    Iff(Box<Formula>, Box<Formula>),
    /// `X f`: (strong) next.
    Next(Box<Formula>),
    /// `WX f` or `N f`: weak next.
    WeakNext(Box<Formula>),
    /// `F f`: eventually.
    Finally(Box<Formula>),
    /// `G f`: always.
    Globally(Box<Formula>),
    /// `f U g`: strong until.
    Until(Box<Formula>, Box<Formula>),
    /// `f R g`: release (dual of until).
    Release(Box<Formula>, Box<Formula>),
    /// `f W g`: weak until (`f U g | G f`).
    WeakUntil(Box<Formula>, Box<Formula>),
}

impl Formula {
    /// Every atom in the formula, sorted and without repetitions.
    pub fn atoms(&self) -> Vec<Atom> {
        let mut out = Vec::new();
        self.visit_atoms(&mut |a| out.push(a.clone()));
        out.sort();
        out.dedup();
        out
    }

    fn visit_atoms(&self, f: &mut impl FnMut(&Atom)) {
        use Formula::*;
        match self {
            True | False => {}
            Atom(a) => f(a),
            Not(a) | Next(a) | WeakNext(a) | Finally(a) | Globally(a) => a.visit_atoms(f),
            And(a, b) | Or(a, b) | Implies(a, b) | Iff(a, b) | Until(a, b) | Release(a, b) | WeakUntil(a, b) => {
                a.visit_atoms(f);
                b.visit_atoms(f);
            }
        }
    }

    /// `!self`, as a new formula.
    pub fn negated(&self) -> Formula {
        Formula::Not(Box::new(self.clone()))
    }

    /// Number of nodes in the tree.
    pub fn size(&self) -> usize {
        use Formula::*;
        match self {
            True | False | Atom(_) => 1,
            Not(a) | Next(a) | WeakNext(a) | Finally(a) | Globally(a) => 1 + a.size(),
            And(a, b) | Or(a, b) | Implies(a, b) | Iff(a, b) | Until(a, b) | Release(a, b) | WeakUntil(a, b) => {
                1 + a.size() + b.size()
            }
        }
    }
}

impl fmt::Display for Formula {
    /// Fully parenthesised; the parser reads it back to the same tree.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use Formula::*;
        match self {
            True => f.write_str("true"),
            False => f.write_str("false"),
            Atom(a) => write!(f, "({a})"),
            Not(a) => write!(f, "!{a}"),
            Next(a) => write!(f, "X {a}"),
            WeakNext(a) => write!(f, "WX {a}"),
            Finally(a) => write!(f, "F {a}"),
            Globally(a) => write!(f, "G {a}"),
            And(a, b) => write!(f, "({a} & {b})"),
            Or(a, b) => write!(f, "({a} | {b})"),
            Implies(a, b) => write!(f, "({a} -> {b})"),
            Iff(a, b) => write!(f, "({a} <-> {b})"),
            Until(a, b) => write!(f, "({a} U {b})"),
            Release(a, b) => write!(f, "({a} R {b})"),
            WeakUntil(a, b) => write!(f, "({a} W {b})"),
        }
    }
}
