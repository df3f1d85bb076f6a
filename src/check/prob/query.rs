//! Probabilistic queries: syntax, parser and the formulas they contain.
//!
//! The syntax follows PRISM/Storm:
//!
//! ```text
//! query  := ("P" | "Pmax" | "Pmin") ( "=?" | cmp NUMBER ) "[" path "]"
//! cmp    := "<=" | "<" | ">=" | ">"
//! path   := "F" bound? state | "G" bound? state | state "U" bound? state
//! bound  := "<=" INT | "<" INT
//! state  := or ("=>" state)?          or := and ("|" and)*      and := not ("&" not)*
//! not    := "!" not | atom
//! atom   := "true" | "false" | "\"label\"" | label | "(" state ")"
//!         | ("in" | "out") ("=" | "!=") (name | "\"name\"")
//! ```
//!
//! State formulas speak about one *position* of a run (see the design notes): the atomic
//! propositions of the state the step starts in, the input chosen there (`in = x`) and the
//! output emitted (`out = y`). Use [`parse_query`] to read a query; errors carry the column.

use std::fmt;

use num_bigint::BigInt;
use num_rational::BigRational;

use crate::check::spec::MAX_FORMULA_DEPTH;

/// Which probability a query asks about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantifier {
    /// `P`: the probability under the input distribution (Markov chain); in MDP semantics a
    /// threshold `P<=b` means "for every adversary" (so it uses `Pmax`), `P>=b` uses `Pmin`.
    Any,
    /// `Pmax`: the supremum over adversaries (schedulers that pick the inputs).
    Max,
    /// `Pmin`: the infimum over adversaries.
    Min,
}

/// A comparison in a threshold query.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Comparison {
    /// `<=`
    Le,
    /// `<`
    Lt,
    /// `>=`
    Ge,
    /// `>`
    Gt,
}

impl Comparison {
    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        match self {
            Comparison::Le => "<=",
            Comparison::Lt => "<",
            Comparison::Ge => ">=",
            Comparison::Gt => ">",
        }
    }
    /// Whether the comparison bounds the probability from above (`<=`, `<`).
    pub fn is_upper(self) -> bool {
        matches!(self, Comparison::Le | Comparison::Lt)
    }
}

/// A probability bound, kept both as written, as `f64` and as an exact rational.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The bound as written in the query.
    pub text: String,
    /// The bound as a float.
    pub value: f64,
    /// The bound as an exact rational (decimal notation is read exactly).
    pub exact: BigRational,
}

/// What a query asks: a value or a threshold test.
#[derive(Clone, Debug, PartialEq)]
pub enum QueryKind {
    /// `P=? [...]`, `Pmax=? [...]`, `Pmin=? [...]`.
    Value,
    /// `P<=0.01 [...]` and friends.
    Threshold {
        /// The comparison.
        cmp: Comparison,
        /// The bound.
        bound: Bound,
    },
}

/// A state formula over one position of a run.
#[derive(Clone, Debug, PartialEq)]
pub enum StateFormula {
    /// `true`.
    True,
    /// `false`.
    False,
    /// An atomic proposition of the state (`"unsafe"` or `unsafe`).
    Prop {
        /// The proposition's name.
        name: String,
        /// 1-based column in the query text.
        column: usize,
    },
    /// `in = x` (or `in != x` when `negated`).
    Input {
        /// The input symbol.
        name: String,
        /// Whether this is `!=`.
        negated: bool,
        /// 1-based column in the query text.
        column: usize,
    },
    /// `out = y` (or `out != y` when `negated`).
    Output {
        /// The output symbol.
        name: String,
        /// Whether this is `!=`.
        negated: bool,
        /// 1-based column in the query text.
        column: usize,
    },
    /// `!φ`.
    Not(Box<StateFormula>),
    /// `φ & ψ`.
    And(Box<StateFormula>, Box<StateFormula>),
    /// `φ | ψ`.
    Or(Box<StateFormula>, Box<StateFormula>),
    /// `φ => ψ`.
    Implies(Box<StateFormula>, Box<StateFormula>),
}

impl StateFormula {
    /// Whether the formula mentions `in` or `out` (and so depends on the step, not only the state).
    pub fn mentions_step(&self) -> bool {
        match self {
            StateFormula::True | StateFormula::False | StateFormula::Prop { .. } => false,
            StateFormula::Input { .. } | StateFormula::Output { .. } => true,
            StateFormula::Not(a) => a.mentions_step(),
            StateFormula::And(a, b) | StateFormula::Or(a, b) | StateFormula::Implies(a, b) => {
                a.mentions_step() || b.mentions_step()
            }
        }
    }

    fn precedence(&self) -> u8 {
        match self {
            StateFormula::Implies(..) => 0,
            StateFormula::Or(..) => 1,
            StateFormula::And(..) => 2,
            _ => 3,
        }
    }

    fn fmt_prec(&self, f: &mut fmt::Formatter<'_>, min: u8) -> fmt::Result {
        let paren = self.precedence() < min;
        if paren {
            f.write_str("(")?;
        }
        match self {
            StateFormula::True => f.write_str("true")?,
            StateFormula::False => f.write_str("false")?,
            StateFormula::Prop { name, .. } => write!(f, "{name:?}")?,
            StateFormula::Input { name, negated, .. } => {
                write!(f, "in {} {}", if *negated { "!=" } else { "=" }, quote_if_needed(name))?
            }
            StateFormula::Output { name, negated, .. } => {
                write!(f, "out {} {}", if *negated { "!=" } else { "=" }, quote_if_needed(name))?
            }
            StateFormula::Not(a) => {
                f.write_str("!")?;
                // `!out = x` parses the same, but reads as `(!out) = x`.
                let min = if matches!(**a, StateFormula::Input { .. } | StateFormula::Output { .. }) { 4 } else { 3 };
                a.fmt_prec(f, min)?;
            }
            StateFormula::And(a, b) => {
                a.fmt_prec(f, 2)?;
                f.write_str(" & ")?;
                b.fmt_prec(f, 3)?;
            }
            StateFormula::Or(a, b) => {
                a.fmt_prec(f, 1)?;
                f.write_str(" | ")?;
                b.fmt_prec(f, 2)?;
            }
            StateFormula::Implies(a, b) => {
                a.fmt_prec(f, 1)?;
                f.write_str(" => ")?;
                b.fmt_prec(f, 0)?;
            }
        }
        if paren {
            f.write_str(")")?;
        }
        Ok(())
    }
}

fn quote_if_needed(name: &str) -> String {
    if !name.is_empty() && name.chars().all(is_ident_char) && !name.starts_with(|c: char| c.is_ascii_digit()) {
        name.to_string()
    } else {
        format!("{name:?}")
    }
}

impl fmt::Display for StateFormula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.fmt_prec(f, 0)
    }
}

/// A path formula: what must happen along a run.
#[derive(Clone, Debug, PartialEq)]
pub enum PathFormula {
    /// `hold U goal` (and `F goal` = `true U goal`); `steps` bounds the position of `goal`.
    Until {
        /// The formula that must hold at every position before `goal`.
        hold: StateFormula,
        /// The formula to reach.
        goal: StateFormula,
        /// `Some(k)`: `goal` must hold at some position `i <= k`.
        steps: Option<u64>,
    },
    /// `G inv`: `inv` holds at every position (up to `k` when bounded); computed as
    /// `1 - P(F !inv)` with max and min exchanged.
    Globally {
        /// The invariant.
        inv: StateFormula,
        /// `Some(k)`: positions `0..=k`.
        steps: Option<u64>,
    },
}

impl fmt::Display for PathFormula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let b = |s: &Option<u64>| s.map(|k| format!("<={k}")).unwrap_or_default();
        match self {
            PathFormula::Until { hold: StateFormula::True, goal, steps } => write!(f, "F{} {goal}", b(steps)),
            PathFormula::Until { hold, goal, steps } => {
                write!(f, "{} U{} ", Paren(hold), b(steps))?;
                write!(f, "{}", Paren(goal))
            }
            PathFormula::Globally { inv, steps } => write!(f, "G{} {inv}", b(steps)),
        }
    }
}

struct Paren<'a>(&'a StateFormula);
impl fmt::Display for Paren<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.precedence() < 3 {
            write!(f, "({})", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// A parsed probabilistic query.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbQuery {
    /// `P`, `Pmax` or `Pmin`.
    pub quantifier: Quantifier,
    /// Value or threshold.
    pub kind: QueryKind,
    /// The path formula inside the brackets.
    pub path: PathFormula,
}

impl fmt::Display for ProbQuery {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let q = match self.quantifier {
            Quantifier::Any => "P",
            Quantifier::Max => "Pmax",
            Quantifier::Min => "Pmin",
        };
        match &self.kind {
            QueryKind::Value => write!(f, "{q}=? [ {} ]", self.path),
            QueryKind::Threshold { cmp, bound } => write!(f, "{q}{}{} [ {} ]", cmp.symbol(), bound.text, self.path),
        }
    }
}

impl std::str::FromStr for ProbQuery {
    type Err = QueryError;
    fn from_str(s: &str) -> Result<Self, QueryError> {
        parse_query(s)
    }
}

/// A query could not be parsed (or names something the model does not have).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct QueryError {
    /// The query text.
    pub text: String,
    /// 1-based column (in characters) where the problem is.
    pub column: usize,
    /// What was expected or what is wrong.
    pub message: String,
}

impl QueryError {
    /// An error at `column` of `text`.
    pub fn new(text: &str, column: usize, message: impl Into<String>) -> Self {
        Self { text: text.to_string(), column, message: message.into() }
    }
}

impl fmt::Display for QueryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "column {}: {}", self.column, self.message)?;
        writeln!(f, "  {}", self.text)?;
        write!(f, "  {}^", " ".repeat(self.column.saturating_sub(1)))
    }
}

impl std::error::Error for QueryError {}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    Str(String),
    Number(String),
    Sym(&'static str),
    End,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Str(s) => format!("{s:?}"),
            Tok::Number(s) => format!("number {s}"),
            Tok::Sym(s) => format!("`{s}`"),
            Tok::End => "end of query".to_string(),
        }
    }
}

fn is_ident_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_' || c == '.'
}

fn tokenize(text: &str) -> Result<Vec<(Tok, usize)>, QueryError> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        if c == '"' {
            let mut s = String::new();
            i += 1;
            loop {
                match chars.get(i) {
                    None => return Err(QueryError::new(text, col, "unterminated string: add the closing `\"`")),
                    Some('"') => break,
                    Some(&ch) => s.push(ch),
                }
                i += 1;
            }
            i += 1;
            out.push((Tok::Str(s), col));
            continue;
        }
        if c.is_ascii_digit() || (c == '.' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit())) {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let save = i;
                i += 1;
                if i < chars.len() && (chars[i] == '-' || chars[i] == '+') {
                    i += 1;
                }
                if i < chars.len() && chars[i].is_ascii_digit() {
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                } else {
                    i = save;
                }
            }
            out.push((Tok::Number(chars[start..i].iter().collect()), col));
            continue;
        }
        if is_ident_char(c) {
            let start = i;
            while i < chars.len() && is_ident_char(chars[i]) {
                i += 1;
            }
            out.push((Tok::Ident(chars[start..i].iter().collect()), col));
            continue;
        }
        let two: String = chars[i..(i + 2).min(chars.len())].iter().collect();
        let sym2 = ["<=", ">=", "=?", "!=", "=>", "&&", "||"].into_iter().find(|s| *s == two);
        if let Some(s) = sym2 {
            let s = match s {
                "&&" => "&",
                "||" => "|",
                s => s,
            };
            out.push((Tok::Sym(s), col));
            i += 2;
            continue;
        }
        let sym1 = ["<", ">", "=", "[", "]", "(", ")", "!", "&", "|"].into_iter().find(|s| s.starts_with(c));
        match sym1 {
            Some(s) => {
                out.push((Tok::Sym(s), col));
                i += 1;
            }
            None => return Err(QueryError::new(text, col, format!("unexpected character `{c}`"))),
        }
    }
    out.push((Tok::End, chars.len() + 1));
    Ok(out)
}

struct Parser<'a> {
    text: &'a str,
    toks: Vec<(Tok, usize)>,
    pos: usize,
    /// Nesting levels open, against [`MAX_FORMULA_DEPTH`].
    depth: usize,
}

impl Parser<'_> {
    /// Opens one nesting level; an error past [`MAX_FORMULA_DEPTH`].
    fn deeper(&mut self) -> Result<(), QueryError> {
        self.depth += 1;
        if self.depth > MAX_FORMULA_DEPTH {
            return self.err(format!(
                "the state formula nests deeper than {MAX_FORMULA_DEPTH} levels (parentheses, operators)"
            ));
        }
        Ok(())
    }
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].0
    }
    fn col(&self) -> usize {
        self.toks[self.pos].1
    }
    fn bump(&mut self) -> (Tok, usize) {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }
    fn err<T>(&self, msg: impl Into<String>) -> Result<T, QueryError> {
        Err(QueryError::new(self.text, self.col(), msg))
    }
    fn expected<T>(&self, what: &str) -> Result<T, QueryError> {
        self.err(format!("expected {what}, found {}", self.peek().describe()))
    }
    fn eat_sym(&mut self, s: &'static str) -> bool {
        if *self.peek() == Tok::Sym(s) {
            self.bump();
            true
        } else {
            false
        }
    }
    fn expect_sym(&mut self, s: &'static str, what: &str) -> Result<(), QueryError> {
        if self.eat_sym(s) {
            Ok(())
        } else {
            self.expected(what)
        }
    }

    fn query(&mut self) -> Result<ProbQuery, QueryError> {
        let quantifier = match self.peek() {
            Tok::Ident(s) if s == "P" => Quantifier::Any,
            Tok::Ident(s) if s == "Pmax" => Quantifier::Max,
            Tok::Ident(s) if s == "Pmin" => Quantifier::Min,
            _ => return self.expected("`P`, `Pmax` or `Pmin`"),
        };
        self.bump();
        let kind = if self.eat_sym("=?") {
            QueryKind::Value
        } else {
            let cmp = match self.peek() {
                Tok::Sym("<=") => Comparison::Le,
                Tok::Sym("<") => Comparison::Lt,
                Tok::Sym(">=") => Comparison::Ge,
                Tok::Sym(">") => Comparison::Gt,
                _ => return self.expected("`=?` or a comparison (`<=`, `<`, `>=`, `>`)"),
            };
            self.bump();
            let col = self.col();
            let text = match self.bump().0 {
                Tok::Number(n) => n,
                t => {
                    return Err(QueryError::new(
                        self.text,
                        col,
                        format!("expected a probability, found {}", t.describe()),
                    ))
                }
            };
            // The float first: its range check is cheap, the exact rational is not.
            let value: f64 =
                text.parse().map_err(|_| QueryError::new(self.text, col, format!("`{text}` is not a number")))?;
            if !(0.0..=1.0).contains(&value) {
                return Err(QueryError::new(self.text, col, format!("probability bound {text} is not in [0, 1]")));
            }
            let exact = parse_decimal(&text).ok_or_else(|| {
                QueryError::new(
                    self.text,
                    col,
                    format!(
                        "probability bound `{text}` has more than {MAX_DECIMAL_DIGITS} digits or a power of ten \
                         beyond 1e±{MAX_DECIMAL_DIGITS}; write it with fewer digits"
                    ),
                )
            })?;
            QueryKind::Threshold { cmp, bound: Bound { text, value, exact } }
        };
        self.expect_sym("[", "`[` before the path formula")?;
        let path = self.path()?;
        self.expect_sym("]", "`]` after the path formula")?;
        if *self.peek() != Tok::End {
            return self.expected("end of query");
        }
        Ok(ProbQuery { quantifier, kind, path })
    }

    fn step_bound(&mut self) -> Result<Option<u64>, QueryError> {
        let strict = match self.peek() {
            Tok::Sym("<=") => false,
            Tok::Sym("<") => true,
            _ => return Ok(None),
        };
        self.bump();
        let col = self.col();
        match self.bump().0 {
            Tok::Number(n) => {
                let k: u64 = n.parse().map_err(|_| {
                    QueryError::new(self.text, col, format!("step bound `{n}` is not a non-negative integer"))
                })?;
                if !strict && k == u64::MAX {
                    return Err(QueryError::new(
                        self.text,
                        col,
                        format!("step bound `{n}` is too large (at most {})", u64::MAX - 1),
                    ));
                }
                if strict {
                    if k == 0 {
                        return Err(QueryError::new(self.text, col, "`<0` allows no step; use `<=0` or more"));
                    }
                    Ok(Some(k - 1))
                } else {
                    Ok(Some(k))
                }
            }
            t => {
                Err(QueryError::new(self.text, col, format!("expected a step bound (integer), found {}", t.describe())))
            }
        }
    }

    fn path(&mut self) -> Result<PathFormula, QueryError> {
        match self.peek() {
            Tok::Ident(s) if s == "F" => {
                self.bump();
                let steps = self.step_bound()?;
                let goal = self.state()?;
                Ok(PathFormula::Until { hold: StateFormula::True, goal, steps })
            }
            Tok::Ident(s) if s == "G" => {
                self.bump();
                let steps = self.step_bound()?;
                let inv = self.state()?;
                Ok(PathFormula::Globally { inv, steps })
            }
            Tok::Ident(s) if s == "X" => self.err("the next operator `X` is not supported in probabilistic queries"),
            _ => {
                let hold = self.state()?;
                match self.peek() {
                    Tok::Ident(s) if s == "U" => {
                        self.bump();
                    }
                    _ => return self.expected("`U` (or start the path formula with `F` or `G`)"),
                }
                let steps = self.step_bound()?;
                let goal = self.state()?;
                Ok(PathFormula::Until { hold, goal, steps })
            }
        }
    }

    fn state(&mut self) -> Result<StateFormula, QueryError> {
        let lhs = self.or()?;
        if self.eat_sym("=>") {
            self.deeper()?;
            let rhs = self.state()?;
            self.depth -= 1;
            return Ok(StateFormula::Implies(Box::new(lhs), Box::new(rhs)));
        }
        Ok(lhs)
    }
    fn or(&mut self) -> Result<StateFormula, QueryError> {
        let mut lhs = self.and()?;
        let depth = self.depth;
        while self.eat_sym("|") {
            self.deeper()?;
            let rhs = self.and()?;
            lhs = StateFormula::Or(Box::new(lhs), Box::new(rhs));
        }
        self.depth = depth;
        Ok(lhs)
    }
    fn and(&mut self) -> Result<StateFormula, QueryError> {
        let mut lhs = self.not()?;
        let depth = self.depth;
        while self.eat_sym("&") {
            self.deeper()?;
            let rhs = self.not()?;
            lhs = StateFormula::And(Box::new(lhs), Box::new(rhs));
        }
        self.depth = depth;
        Ok(lhs)
    }
    fn not(&mut self) -> Result<StateFormula, QueryError> {
        if self.eat_sym("!") {
            self.deeper()?;
            let a = self.not()?;
            self.depth -= 1;
            return Ok(StateFormula::Not(Box::new(a)));
        }
        self.atom()
    }
    fn atom(&mut self) -> Result<StateFormula, QueryError> {
        let col = self.col();
        match self.peek().clone() {
            Tok::Sym("(") => {
                self.bump();
                self.deeper()?;
                let f = self.state()?;
                self.depth -= 1;
                self.expect_sym(")", "`)`")?;
                Ok(f)
            }
            Tok::Str(s) => {
                self.bump();
                Ok(StateFormula::Prop { name: s, column: col })
            }
            Tok::Ident(s) if s == "true" => {
                self.bump();
                Ok(StateFormula::True)
            }
            Tok::Ident(s) if s == "false" => {
                self.bump();
                Ok(StateFormula::False)
            }
            Tok::Ident(s) if s == "in" || s == "out" => {
                self.bump();
                let negated = match self.peek() {
                    Tok::Sym("=") => false,
                    Tok::Sym("!=") => true,
                    _ => return self.expected(&format!("`=` or `!=` after `{s}`")),
                };
                self.bump();
                let ncol = self.col();
                let name = match self.bump().0 {
                    Tok::Ident(n) | Tok::Str(n) | Tok::Number(n) => n,
                    t => {
                        return Err(QueryError::new(
                            self.text,
                            ncol,
                            format!("expected a symbol name after `{s} =`, found {}", t.describe()),
                        ))
                    }
                };
                Ok(if s == "in" {
                    StateFormula::Input { name, negated, column: col }
                } else {
                    StateFormula::Output { name, negated, column: col }
                })
            }
            Tok::Ident(s) if ["F", "G", "U", "X"].contains(&s.as_str()) => self.err(format!(
                "`{s}` is a temporal operator here; nested temporal operators are not supported (quote a label named {s}: \"{s}\")"
            )),
            Tok::Ident(s) => {
                self.bump();
                Ok(StateFormula::Prop { name: s, column: col })
            }
            _ => self.expected("a state formula (a label such as \"goal\", `in = x`, `out = y`, `true`, `!`, `(`)"),
        }
    }
}

/// The most digits, and the largest power of ten, that [`parse_decimal`] reads: the exact
/// rational of a longer number costs time and memory without bound (`1e-9999999` needs a
/// ten-million-digit denominator).
pub const MAX_DECIMAL_DIGITS: usize = 1000;

/// Reads a decimal (`0.25`, `1e-3`, `.5`) as an exact rational; `None` when it is not one, or has
/// more than [`MAX_DECIMAL_DIGITS`] digits or a power of ten beyond that.
pub fn parse_decimal(text: &str) -> Option<BigRational> {
    let (mantissa, exp) = match text.find(['e', 'E']) {
        Some(p) => (&text[..p], text[p + 1..].parse::<i64>().ok()?),
        None => (text, 0),
    };
    let (int, frac) = match mantissa.find('.') {
        Some(p) => (&mantissa[..p], &mantissa[p + 1..]),
        None => (mantissa, ""),
    };
    if int.is_empty() && frac.is_empty() || !int.chars().chain(frac.chars()).all(|c| c.is_ascii_digit()) {
        return None;
    }
    if int.len() + frac.len() > MAX_DECIMAL_DIGITS {
        return None;
    }
    let scale = exp.checked_sub(frac.len() as i64)?;
    if scale.unsigned_abs() > MAX_DECIMAL_DIGITS as u64 {
        return None;
    }
    let digits: BigInt = format!("{int}{frac}").parse().ok()?;
    let ten = BigInt::from(10);
    let pow = num_traits::pow(ten, scale.unsigned_abs() as usize);
    Some(if scale >= 0 { BigRational::from_integer(digits * pow) } else { BigRational::new(digits, pow) })
}

/// Parses a probabilistic query such as `Pmax=? [ F<=20 "goal" ]`.
///
/// # Errors
/// A [`QueryError`] with the column of the first token that does not fit the grammar.
///
/// # Example
/// ```
/// use enap::check::prob::query::{parse_query, Quantifier};
/// let q = parse_query("Pmin=? [ !\"unsafe\" U \"goal\" ]").unwrap();
/// assert_eq!(q.quantifier, Quantifier::Min);
/// assert_eq!(q.to_string(), "Pmin=? [ !\"unsafe\" U \"goal\" ]");
/// let e = parse_query("P<=0.1 [ F ]").unwrap_err();
/// assert_eq!(e.column, 12);
/// ```
pub fn parse_query(text: &str) -> Result<ProbQuery, QueryError> {
    let toks = tokenize(text)?;
    Parser { text, toks, pos: 0, depth: 0 }.query()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(s: &str) -> ProbQuery {
        parse_query(s).unwrap_or_else(|e| panic!("{s}: {e}"))
    }

    #[test]
    fn parses_the_issue_examples_and_prints_them_back() {
        for (src, back) in [
            ("P<=0.01 [ F \"unsafe\" ]", "P<=0.01 [ F \"unsafe\" ]"),
            ("Pmax=? [ F<=20 \"goal\" ]", "Pmax=? [ F<=20 \"goal\" ]"),
            ("Pmin=? [ !\"unsafe\" U \"goal\" ]", "Pmin=? [ !\"unsafe\" U \"goal\" ]"),
            ("P>=0.9 [ G !\"crash\" ]", "P>=0.9 [ G !\"crash\" ]"),
            ("P=? [ (a | b) & !c U<=3 out = fail ]", "P=? [ ((\"a\" | \"b\") & !\"c\") U<=3 out = fail ]"),
            ("Pmax=?[F<5 in=grasp&&\"x\"]", "Pmax=? [ F<=4 in = grasp & \"x\" ]"),
            ("P>0.5 [ F a => b | c ]", "P>0.5 [ F \"a\" => \"b\" | \"c\" ]"),
            ("Pmax=? [ !out = o1 U out = o0 ]", "Pmax=? [ !(out = o1) U out = o0 ]"),
        ] {
            let q = ok(src);
            assert_eq!(q.to_string(), back);
            assert_eq!(ok(back).to_string(), back, "{back} reparses to the same query");
        }
    }

    #[test]
    fn bounds_are_read_exactly() {
        let q = ok("P<=0.1 [ F goal ]");
        let QueryKind::Threshold { cmp, bound } = q.kind else { panic!() };
        assert_eq!(cmp, Comparison::Le);
        assert_eq!(bound.exact, BigRational::new(1.into(), 10.into()));
        assert_eq!(parse_decimal("1e-3").unwrap(), BigRational::new(1.into(), 1000.into()));
        assert_eq!(parse_decimal(".25").unwrap(), BigRational::new(1.into(), 4.into()));
        assert_eq!(parse_decimal("2.5e1").unwrap(), BigRational::from_integer(25.into()));
    }

    #[test]
    fn errors_point_at_the_column() {
        for (src, col, needle) in [
            ("P<=0.1 [ F ]", 12, "expected a state formula"),
            ("Q=? [ F a ]", 1, "expected `P`"),
            ("P=? F a", 5, "expected `[`"),
            ("P<=1.5 [ F a ]", 4, "not in [0, 1]"),
            ("P=? [ F<=x a ]", 10, "step bound"),
            ("P=? [ a ]", 9, "expected `U`"),
            ("P=? [ F \"a ]", 9, "unterminated"),
            ("P=? [ F a ] extra", 13, "end of query"),
            ("P=? [ F (a | b ]", 16, "`)`"),
            ("P=? [ F F a ]", 9, "nested temporal"),
            ("P=? [ F in grasp ]", 12, "`=` or `!=`"),
            ("P=? [ F a # ]", 11, "unexpected character"),
            ("P=? [ X a ]", 7, "not supported"),
        ] {
            let e = parse_query(src).unwrap_err();
            assert_eq!(e.column, col, "{src}: {e}");
            assert!(e.message.contains(needle), "{src}: {e}");
        }
        let shown = parse_query("P<=0.1 [ F ]").unwrap_err().to_string();
        assert_eq!(shown, "column 12: expected a state formula (a label such as \"goal\", `in = x`, `out = y`, `true`, `!`, `(`), found `]`\n  P<=0.1 [ F ]\n             ^");
    }
}
