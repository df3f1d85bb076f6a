//! Specifications: LTL and LTLf formulas over a model's runs, and specification files.
//!
//! Use [`parse_formula`] for one formula and [`parse_spec_file`] for a file of properties.
//! Atomic propositions talk about one position of a run (see the book's *Specifications* chapter, "Positions
//! and atomic propositions"): `in = grasp` (the input of the step), `out = fail` (its output; for a Moore
//! machine the state's output), `state = s3` (the state's name), and state propositions
//! written `"unsafe"` or as a bare identifier (`unsafe`): the `props` of a PMM state, or
//! `accepting` for a DFA.
//!
//! A specification file holds one property per line: `ltl: FORMULA`, `ltlf: FORMULA` or
//! `prob: QUERY`, optionally named (`safe: ltl: G !"unsafe"`); `#` starts a comment. The
//! syntax is documented in `book/src/specifications.md`.

mod formula;
mod parse;

use std::fmt;

pub use formula::{Atom, Formula};
pub use parse::{parse_formula, ParsedFormula, Span, MAX_FORMULA_DEPTH};

/// A formula or specification file could not be read: where, and what was expected.
///
/// Its `Display` shows the offending line with a caret under the column:
/// ```text
/// specs/tcp.spec:3:17: expected a formula, found `)`
///   G (in = SYN -> )
///                  ^
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpecError {
    origin: Option<String>,
    line: Option<usize>,
    text: String,
    column: usize,
    width: usize,
    message: String,
}

impl SpecError {
    /// An error in `text` covering bytes `start..end`.
    pub fn at(text: &str, start: usize, end: usize, message: impl Into<String>) -> Self {
        let start = start.min(text.len());
        let end = end.clamp(start, text.len());
        let width = text[start..end].chars().count().max(1);
        Self {
            origin: None,
            line: None,
            text: text.to_string(),
            column: parse::column_of(text, start),
            width,
            message: message.into(),
        }
    }

    /// Places the error in a file (or another origin such as `--ltl`) at `line`, shifting the
    /// column by `column_offset` characters (where the formula starts in that line).
    pub fn in_file(
        mut self,
        origin: impl Into<String>,
        line: Option<usize>,
        line_text: &str,
        column_offset: usize,
    ) -> Self {
        self.origin = Some(origin.into());
        self.line = line;
        self.column += column_offset;
        self.text = line_text.to_string();
        self
    }

    /// Names the origin (`--ltl`, a file name) without moving the column.
    pub fn with_origin(mut self, origin: impl Into<String>) -> Self {
        self.origin = Some(origin.into());
        self
    }

    /// The 1-based character column.
    pub fn column(&self) -> usize {
        self.column
    }
    /// The 1-based line, when the formula came from a file.
    pub fn line(&self) -> Option<usize> {
        self.line
    }
    /// What went wrong.
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.origin, self.line) {
            (Some(o), Some(l)) => write!(f, "{o}:{l}:{}: ", self.column)?,
            (Some(o), None) => write!(f, "{o}, column {}: ", self.column)?,
            (None, Some(l)) => write!(f, "line {l}, column {}: ", self.column)?,
            (None, None) => write!(f, "column {}: ", self.column)?,
        }
        writeln!(f, "{}", self.message)?;
        writeln!(f, "  {}", self.text)?;
        write!(f, "  {}{}", " ".repeat(self.column - 1), "^".repeat(self.width))
    }
}

impl std::error::Error for SpecError {}

/// Which logic a property is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PropertyKind {
    /// LTL over infinite runs.
    Ltl,
    /// LTLf over finite runs.
    Ltlf,
    /// A probabilistic query (`P<=0.01 [ F "unsafe" ]`), parsed by [`crate::check::prob`].
    Prob,
}

impl PropertyKind {
    /// The keyword used in specification files (`ltl`, `ltlf`, `prob`).
    pub fn keyword(self) -> &'static str {
        match self {
            PropertyKind::Ltl => "ltl",
            PropertyKind::Ltlf => "ltlf",
            PropertyKind::Prob => "prob",
        }
    }
    fn from_keyword(s: &str) -> Option<Self> {
        match s {
            "ltl" => Some(PropertyKind::Ltl),
            "ltlf" => Some(PropertyKind::Ltlf),
            "prob" => Some(PropertyKind::Prob),
            _ => None,
        }
    }
}

/// The body of a property.
#[derive(Clone, Debug, PartialEq)]
pub enum PropertyBody {
    /// An LTL or LTLf formula (see [`Property::kind`]).
    Temporal(ParsedFormula),
    /// A probabilistic query, kept as text for the probabilistic parser.
    Prob(String),
}

/// One property of a specification file (or given on the command line).
#[derive(Clone, Debug, PartialEq)]
pub struct Property {
    /// The name given in the file (`safe: ltl: ...`), if any.
    pub name: Option<String>,
    /// The logic.
    pub kind: PropertyKind,
    /// The formula or query.
    pub body: PropertyBody,
    /// Where it was written: origin (file or option), line (1-based), the whole line, and the
    /// character column where the formula starts (0-based offset).
    pub origin: Origin,
}

/// Where a property was written, to place errors found after parsing (unknown propositions).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Origin {
    /// File name or command-line option.
    pub source: String,
    /// Line in the file (None for a command-line option).
    pub line: Option<usize>,
    /// The full line text.
    pub line_text: String,
    /// Characters before the formula in that line.
    pub column_offset: usize,
}

impl Origin {
    /// Moves an error from formula coordinates to this origin's coordinates.
    pub fn place(&self, err: SpecError) -> SpecError {
        // An error that already names its origin (`--ends-in`) is about that text, not this one.
        if err.origin.is_some() {
            return err;
        }
        err.in_file(self.source.clone(), self.line, &self.line_text, self.column_offset)
    }
}

impl Property {
    /// The formula or query text as written.
    pub fn text(&self) -> &str {
        match &self.body {
            PropertyBody::Temporal(p) => &p.text,
            PropertyBody::Prob(q) => q,
        }
    }

    /// A property from a command-line option (`--ltl`, `--ltlf`, `--prob`).
    pub fn from_option(kind: PropertyKind, text: &str) -> Result<Property, SpecError> {
        let origin = Origin {
            source: format!("--{}", kind.keyword()),
            line: None,
            line_text: text.to_string(),
            column_offset: 0,
        };
        let body = match kind {
            PropertyKind::Prob => PropertyBody::Prob(text.trim().to_string()),
            _ => PropertyBody::Temporal(parse_formula(text).map_err(|e| origin.place(e))?),
        };
        Ok(Property { name: None, kind, body, origin })
    }
}

/// Parses a specification file's text; `origin` names it in errors.
///
/// ```
/// use enap::check::spec::{parse_spec_file, PropertyKind};
/// let props = parse_spec_file("spec", "# a comment\nsafe: ltl: G !\"unsafe\"\nltlf: F goal\n").unwrap();
/// assert_eq!(props.len(), 2);
/// assert_eq!(props[0].name.as_deref(), Some("safe"));
/// assert_eq!(props[1].kind, PropertyKind::Ltlf);
/// ```
pub fn parse_spec_file(origin: &str, text: &str) -> Result<Vec<Property>, SpecError> {
    // A UTF-8 byte-order mark (Windows editors write one) is not part of the text.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out: Vec<Property> = Vec::new();
    for (lineno, line) in text.lines().enumerate() {
        let lineno = lineno + 1;
        let content = strip_comment(line);
        if content.trim().is_empty() {
            continue;
        }
        let place = |start: usize, end: usize, msg: String| {
            SpecError::at(line, start, end, msg).in_file(origin, Some(lineno), line, 0)
        };
        let Some(first_colon) = content.find(':') else {
            let start = content.len() - content.trim_start().len();
            return Err(place(
                start,
                content.trim_end().len(),
                "expected `ltl: FORMULA`, `ltlf: FORMULA`, `prob: QUERY` or `NAME: KIND: ...`".into(),
            ));
        };
        let head = content[..first_colon].trim();
        let head_start = content.len() - content.trim_start().len();
        let (name, kind, body_start) = if let Some(kind) = PropertyKind::from_keyword(head) {
            (None, kind, first_colon + 1)
        } else {
            if head.is_empty() || !head.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.') {
                return Err(place(
                    head_start,
                    first_colon.max(head_start + 1),
                    format!("expected a kind (`ltl`, `ltlf`, `prob`) or a property name, found `{head}`"),
                ));
            }
            let rest = &content[first_colon + 1..];
            let kind_start = first_colon + 1 + (rest.len() - rest.trim_start().len());
            let kind_word = rest.split(':').next().unwrap_or("").trim();
            let Some(kind) = PropertyKind::from_keyword(kind_word).filter(|_| rest.contains(':')) else {
                return Err(place(
                    kind_start,
                    kind_start + kind_word.len().max(1),
                    format!("expected `ltl:`, `ltlf:` or `prob:` after the name `{head}`"),
                ));
            };
            if out.iter().any(|p| p.name.as_deref() == Some(head)) {
                return Err(place(head_start, first_colon, format!("the property name `{head}` is used twice")));
            }
            let second = first_colon + 1 + rest.find(':').expect("checked above");
            (Some(head.to_string()), kind, second + 1)
        };
        let raw = &content[body_start..];
        let lead = raw.len() - raw.trim_start().len();
        let body_text = raw.trim();
        let start = body_start + lead;
        if body_text.is_empty() {
            return Err(place(
                start,
                start + 1,
                format!(
                    "expected a {} after `{}:`",
                    if kind == PropertyKind::Prob { "query" } else { "formula" },
                    kind.keyword()
                ),
            ));
        }
        let origin_rec = Origin {
            source: origin.to_string(),
            line: Some(lineno),
            line_text: line.to_string(),
            column_offset: line[..start].chars().count(),
        };
        let body = match kind {
            PropertyKind::Prob => PropertyBody::Prob(body_text.to_string()),
            _ => PropertyBody::Temporal(parse_formula(body_text).map_err(|e| origin_rec.place(e))?),
        };
        out.push(Property { name, kind, body, origin: origin_rec });
    }
    Ok(out)
}

/// Cuts a `#` comment, ignoring `#` inside double quotes.
fn strip_comment(line: &str) -> &str {
    let mut in_str = false;
    let mut escaped = false;
    for (i, c) in line.char_indices() {
        match c {
            _ if escaped => escaped = false,
            '\\' if in_str => escaped = true,
            '"' => in_str = !in_str,
            '#' if !in_str => return &line[..i],
            _ => {}
        }
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(s: &str) -> String {
        parse_formula(s).unwrap().formula.to_string()
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(round_trip("a -> b -> c"), r#"(("a") -> (("b") -> ("c")))"#);
        assert_eq!(round_trip("a & b | c"), r#"((("a") & ("b")) | ("c"))"#);
        assert_eq!(round_trip("!a U b"), r#"(!("a") U ("b"))"#);
        assert_eq!(round_trip("a U b U c"), r#"(("a") U (("b") U ("c")))"#);
        assert_eq!(round_trip("G F a <-> X WX N b"), r#"(G F ("a") <-> X WX WX ("b"))"#);
        assert_eq!(round_trip("in = req && out != ack"), "((in = req) & !(out = ack))");
        assert_eq!(round_trip(r#""F" R state = s3"#), r#"(("F") R (state = s3))"#);
        assert_eq!(round_trip("a & b -> c | d <-> e"), r#"(((("a") & ("b")) -> (("c") | ("d"))) <-> ("e"))"#);
    }

    #[test]
    fn printing_parses_back_to_the_same_tree() {
        for s in ["G (in = req -> F out = ack)", "a W (b R !c) <-> X true", "\"a b\" U in = \"ACK+PSH(V,V,0)\""] {
            let f = parse_formula(s).unwrap().formula;
            assert_eq!(parse_formula(&f.to_string()).unwrap().formula, f, "{s}");
        }
    }

    #[test]
    fn errors_point_at_the_column() {
        let e = parse_formula("G (a -> )").unwrap_err();
        assert_eq!(e.column(), 9);
        assert_eq!(e.to_string(), "column 9: expected a formula, found `)`\n  G (a -> )\n          ^");
        assert_eq!(parse_formula("G (a & b").unwrap_err().column(), 9);
        assert_eq!(parse_formula("a b").unwrap_err().column(), 3);
        assert_eq!(parse_formula("in x").unwrap_err().column(), 4);
        assert_eq!(parse_formula("a $ b").unwrap_err().column(), 3);
        assert_eq!(parse_formula("\"open").unwrap_err().column(), 1);
        assert_eq!(parse_formula("G U a").unwrap_err().column(), 3);
        assert_eq!(parse_formula("  ").unwrap_err().message(), "empty formula");
    }

    #[test]
    fn spec_files() {
        let text = "# header\n\nltl: G (in = a -> X out = b)  # trailing\nok: ltlf: F \"goal#1\"\nrisk: prob: P<=0.01 [ F \"unsafe\" ]\n";
        let props = parse_spec_file("t.spec", text).unwrap();
        assert_eq!(props.len(), 3);
        assert_eq!(props[0].text(), "G (in = a -> X out = b)");
        assert_eq!(props[1].text(), "F \"goal#1\"");
        assert_eq!(props[2].kind, PropertyKind::Prob);
        assert_eq!(props[2].text(), "P<=0.01 [ F \"unsafe\" ]");
        assert_eq!(props[1].origin.column_offset, 10);
    }

    #[test]
    fn spec_file_errors_name_line_and_column() {
        let e = parse_spec_file("t.spec", "ltl: G a\nltl: G (a ->\n").unwrap_err();
        assert_eq!((e.line(), e.column()), (Some(2), 13));
        assert!(e.to_string().starts_with("t.spec:2:13: "), "{e}");
        let e = parse_spec_file("t.spec", "G a\n").unwrap_err();
        assert_eq!((e.line(), e.column()), (Some(1), 1));
        let e = parse_spec_file("t.spec", "x: ltk: G a\n").unwrap_err();
        assert_eq!(e.column(), 4);
        let e = parse_spec_file("t.spec", "ltl:\n").unwrap_err();
        assert!(e.message().contains("expected a formula"));
        let e = parse_spec_file("t.spec", "a: ltl: G x\na: ltl: G y\n").unwrap_err();
        assert!(e.message().contains("used twice"));
    }
}
