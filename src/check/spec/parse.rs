//! The formula parser: a hand-written lexer and recursive descent with the usual precedence.
//!
//! Binding, loosest first: `<->`, `->` (right associative), `|`, `&`, the binary temporal
//! operators `U`, `R`, `W` (right associative), then the unary `!`, `X`, `WX`/`N`, `F`, `G`.
//! Aliases: `&&`, `||`, `=>`, `<=>`, `~`.

use super::formula::{Atom, Formula};
use super::SpecError;

/// A byte range in the formula text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

/// A parsed formula with the text it came from and where each atom was written (for
/// "unknown proposition" errors that point at the column).
#[derive(Clone, Debug, PartialEq)]
pub struct ParsedFormula {
    /// The formula text as written.
    pub text: String,
    /// The syntax tree.
    pub formula: Formula,
    /// Each atom occurrence with its place in `text`, in order of appearance.
    pub atoms: Vec<(Atom, Span)>,
}

impl ParsedFormula {
    /// An error at `span` of this formula's text.
    pub fn error_at(&self, span: Span, message: impl Into<String>) -> SpecError {
        SpecError::at(&self.text, span.start, span.end, message)
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    Str(String),
    Num(String),
    LParen,
    RParen,
    Not,
    And,
    Or,
    Implies,
    Iff,
    Eq,
    Neq,
    End,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Str(s) => format!("\"{s}\""),
            Tok::Num(s) => format!("`{s}`"),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
            Tok::Not => "`!`".into(),
            Tok::And => "`&`".into(),
            Tok::Or => "`|`".into(),
            Tok::Implies => "`->`".into(),
            Tok::Iff => "`<->`".into(),
            Tok::Eq => "`=`".into(),
            Tok::Neq => "`!=`".into(),
            Tok::End => "the end of the formula".into(),
        }
    }
}

fn lex(text: &str) -> Result<Vec<(Tok, Span)>, SpecError> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        let two = |s: &str| text[i..].starts_with(s);
        let tok = if c.is_ascii_whitespace() {
            i += 1;
            continue;
        } else if two("<->") || two("<=>") {
            i += 3;
            Tok::Iff
        } else if two("->") || two("=>") {
            i += 2;
            Tok::Implies
        } else if two("&&") || two("||") {
            i += 2;
            if c == b'&' {
                Tok::And
            } else {
                Tok::Or
            }
        } else if two("!=") {
            i += 2;
            Tok::Neq
        } else {
            match c {
                b'(' => {
                    i += 1;
                    Tok::LParen
                }
                b')' => {
                    i += 1;
                    Tok::RParen
                }
                b'!' | b'~' => {
                    i += 1;
                    Tok::Not
                }
                b'&' => {
                    i += 1;
                    Tok::And
                }
                b'|' => {
                    i += 1;
                    Tok::Or
                }
                b'=' => {
                    i += if two("==") { 2 } else { 1 };
                    Tok::Eq
                }
                b'"' => {
                    i += 1;
                    let mut s = String::new();
                    loop {
                        match text[i..].chars().next() {
                            None => return Err(SpecError::at(text, start, text.len(), "unterminated string")),
                            Some('"') => {
                                i += 1;
                                break;
                            }
                            Some('\\') => {
                                let esc = text[i + 1..].chars().next();
                                match esc {
                                    Some(e @ ('"' | '\\')) => {
                                        s.push(e);
                                        i += 2;
                                    }
                                    _ => {
                                        return Err(SpecError::at(
                                            text,
                                            i,
                                            i + 1,
                                            "unknown escape in string (use \\\" or \\\\)",
                                        ))
                                    }
                                }
                            }
                            Some(ch) => {
                                s.push(ch);
                                i += ch.len_utf8();
                            }
                        }
                    }
                    Tok::Str(s)
                }
                c if c.is_ascii_alphabetic() || c == b'_' => {
                    while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                        i += 1;
                    }
                    Tok::Ident(text[start..i].to_string())
                }
                c if c.is_ascii_digit() => {
                    while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_' || bytes[i] == b'.')
                    {
                        i += 1;
                    }
                    Tok::Num(text[start..i].to_string())
                }
                _ => {
                    let ch = text[i..].chars().next().expect("in bounds");
                    return Err(SpecError::at(
                        text,
                        i,
                        i + ch.len_utf8(),
                        format!("unexpected character `{ch}` (quote propositions and symbols that are not identifiers: \"...\")"),
                    ));
                }
            }
        };
        out.push((tok, Span { start, end: i }));
    }
    out.push((Tok::End, Span { start: text.len(), end: text.len() }));
    Ok(out)
}

const UNARY: &[&str] = &["X", "WX", "N", "F", "G"];
const BINARY: &[&str] = &["U", "R", "W"];
const RESERVED: &[&str] = &["X", "WX", "N", "F", "G", "U", "R", "W", "true", "false", "in", "out", "state"];

/// The deepest formula [`parse_formula`] reads: nested parentheses and unary operators, and
/// chained binary operators, each count one level. Deeper formulas are refused instead of
/// overflowing the stack (here or in the checkers, which recurse over the formula).
pub const MAX_FORMULA_DEPTH: usize = 500;

struct Parser<'a> {
    text: &'a str,
    toks: Vec<(Tok, Span)>,
    pos: usize,
    atoms: Vec<(Atom, Span)>,
    /// Nesting levels open, against [`MAX_FORMULA_DEPTH`].
    depth: usize,
}

/// Parses an LTL/LTLf formula.
///
/// # Example
/// ```
/// use enap::check::spec::parse_formula;
/// let f = parse_formula("G (in = req -> F out = ack)").unwrap();
/// assert_eq!(f.formula.to_string(), "G ((in = req) -> F (out = ack))");
/// let err = parse_formula("G (in = req -> )").unwrap_err();
/// assert_eq!(err.column(), 16);
/// ```
pub fn parse_formula(text: &str) -> Result<ParsedFormula, SpecError> {
    let toks = lex(text)?;
    let mut p = Parser { text, toks, pos: 0, atoms: Vec::new(), depth: 0 };
    if p.peek() == &Tok::End {
        return Err(SpecError::at(text, 0, text.len(), "empty formula"));
    }
    let formula = p.iff()?;
    if p.peek() != &Tok::End {
        let (tok, span) = p.toks[p.pos].clone();
        return Err(SpecError::at(
            text,
            span.start,
            span.end,
            format!("expected an operator or the end of the formula, found {}", tok.describe()),
        ));
    }
    Ok(ParsedFormula { text: text.to_string(), formula, atoms: p.atoms })
}

impl Parser<'_> {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].0
    }
    fn span(&self) -> Span {
        self.toks[self.pos].1
    }
    fn bump(&mut self) -> (Tok, Span) {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }
    fn err_here(&self, expected: &str) -> SpecError {
        let (tok, span) = &self.toks[self.pos];
        SpecError::at(
            self.text,
            span.start,
            span.end.max(span.start + 1),
            format!("expected {expected}, found {}", tok.describe()),
        )
    }
    /// Opens `levels` nesting levels; an error past [`MAX_FORMULA_DEPTH`].
    fn deeper(&mut self, levels: usize) -> Result<(), SpecError> {
        self.depth += levels;
        if self.depth > MAX_FORMULA_DEPTH {
            let span = self.span();
            return Err(SpecError::at(
                self.text,
                span.start,
                span.end.max(span.start + 1),
                format!("the formula nests deeper than {MAX_FORMULA_DEPTH} levels (parentheses, operators)"),
            ));
        }
        Ok(())
    }
    fn is_ident(&self, names: &[&str]) -> bool {
        matches!(self.peek(), Tok::Ident(s) if names.contains(&s.as_str()))
    }

    fn iff(&mut self) -> Result<Formula, SpecError> {
        let mut lhs = self.implies()?;
        let depth = self.depth;
        while self.peek() == &Tok::Iff {
            self.bump();
            self.deeper(1)?;
            let rhs = self.implies()?;
            lhs = Formula::Iff(Box::new(lhs), Box::new(rhs));
        }
        self.depth = depth;
        Ok(lhs)
    }
    fn implies(&mut self) -> Result<Formula, SpecError> {
        let lhs = self.or()?;
        if self.peek() == &Tok::Implies {
            self.bump();
            self.deeper(1)?;
            let rhs = self.implies()?;
            self.depth -= 1;
            return Ok(Formula::Implies(Box::new(lhs), Box::new(rhs)));
        }
        Ok(lhs)
    }
    fn or(&mut self) -> Result<Formula, SpecError> {
        let mut lhs = self.and()?;
        let depth = self.depth;
        while self.peek() == &Tok::Or {
            self.bump();
            self.deeper(1)?;
            let rhs = self.and()?;
            lhs = Formula::Or(Box::new(lhs), Box::new(rhs));
        }
        self.depth = depth;
        Ok(lhs)
    }
    fn and(&mut self) -> Result<Formula, SpecError> {
        let mut lhs = self.until()?;
        let depth = self.depth;
        while self.peek() == &Tok::And {
            self.bump();
            self.deeper(1)?;
            let rhs = self.until()?;
            lhs = Formula::And(Box::new(lhs), Box::new(rhs));
        }
        self.depth = depth;
        Ok(lhs)
    }
    fn until(&mut self) -> Result<Formula, SpecError> {
        let lhs = self.unary()?;
        if self.is_ident(BINARY) {
            let (Tok::Ident(op), _) = self.bump() else { unreachable!("checked by is_ident") };
            self.deeper(1)?;
            let rhs = self.until()?;
            self.depth -= 1;
            let (a, b) = (Box::new(lhs), Box::new(rhs));
            return Ok(match op.as_str() {
                "U" => Formula::Until(a, b),
                "R" => Formula::Release(a, b),
                _ => Formula::WeakUntil(a, b),
            });
        }
        Ok(lhs)
    }
    fn unary(&mut self) -> Result<Formula, SpecError> {
        if self.peek() == &Tok::Not {
            self.bump();
            self.deeper(1)?;
            let a = self.unary()?;
            self.depth -= 1;
            return Ok(Formula::Not(Box::new(a)));
        }
        if self.is_ident(UNARY) {
            let (Tok::Ident(op), _) = self.bump() else { unreachable!("checked by is_ident") };
            self.deeper(1)?;
            let a = Box::new(self.unary()?);
            self.depth -= 1;
            return Ok(match op.as_str() {
                "X" => Formula::Next(a),
                "WX" | "N" => Formula::WeakNext(a),
                "F" => Formula::Finally(a),
                _ => Formula::Globally(a),
            });
        }
        self.primary()
    }
    fn primary(&mut self) -> Result<Formula, SpecError> {
        let (tok, span) = self.toks[self.pos].clone();
        match tok {
            Tok::LParen => {
                self.bump();
                self.deeper(1)?;
                let f = self.iff()?;
                self.depth -= 1;
                if self.peek() != &Tok::RParen {
                    let here = self.span();
                    let (tok, _) = &self.toks[self.pos];
                    return Err(SpecError::at(
                        self.text,
                        here.start,
                        here.end.max(here.start + 1),
                        format!("expected `)` to close the `(` at column {}, found {}", column_of(self.text, span.start), tok.describe()),
                    ));
                }
                self.bump();
                Ok(f)
            }
            Tok::Str(s) => {
                self.bump();
                let a = Atom::Prop(s);
                self.atoms.push((a.clone(), span));
                Ok(Formula::Atom(a))
            }
            Tok::Ident(name) => match name.as_str() {
                "true" => {
                    self.bump();
                    Ok(Formula::True)
                }
                "false" => {
                    self.bump();
                    Ok(Formula::False)
                }
                "in" | "out" | "state" => {
                    self.bump();
                    let negate = match self.peek() {
                        Tok::Eq => false,
                        Tok::Neq => true,
                        _ => return Err(self.err_here(&format!("`=` or `!=` after `{name}`"))),
                    };
                    self.bump();
                    let (vtok, vspan) = self.toks[self.pos].clone();
                    let value = match vtok {
                        Tok::Ident(v) | Tok::Str(v) | Tok::Num(v) => v,
                        _ => return Err(self.err_here(&format!("a symbol after `{name} =`"))),
                    };
                    self.bump();
                    let atom = match name.as_str() {
                        "in" => Atom::Input(value),
                        "out" => Atom::Output(value),
                        _ => Atom::State(value),
                    };
                    self.atoms.push((atom.clone(), Span { start: span.start, end: vspan.end }));
                    let f = Formula::Atom(atom);
                    Ok(if negate { Formula::Not(Box::new(f)) } else { f })
                }
                _ if RESERVED.contains(&name.as_str()) => Err(SpecError::at(
                    self.text,
                    span.start,
                    span.end,
                    format!("expected a formula, found the operator `{name}` (quote it, \"{name}\", to use it as a proposition)"),
                )),
                _ => {
                    self.bump();
                    let a = Atom::Prop(name);
                    self.atoms.push((a.clone(), span));
                    Ok(Formula::Atom(a))
                }
            },
            _ => Err(self.err_here("a formula")),
        }
    }
}

/// The 1-based character column of byte offset `at` in `text`.
pub(crate) fn column_of(text: &str, at: usize) -> usize {
    text[..at.min(text.len())].chars().count() + 1
}
