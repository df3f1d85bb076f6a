//! A streaming DOT parser: one pass over the text, statements handed to a [`Sink`] as they
//! are read, no syntax tree. Memory stays proportional to what the sink keeps (interned names,
//! one small record per edge), not to the file.
//!
//! The grammar is Graphviz's (`strict`, `digraph`, `graph`/`node`/`edge` attribute statements,
//! `ID = ID`, node and edge statements with ports, subgraphs, `//`, `/* */` and `#` comments,
//! quoted strings with `+` concatenation, HTML strings `<...>`). Quoted strings keep their text
//! exactly: `\"` is a quote, `\\` a backslash, a backslash before a line break continues the
//! line, every other character (a raw newline too) is itself.

use std::borrow::Cow;

use super::text::decode_html;
use super::MAX_DOT_NESTING;

/// A place in the text: 1-based line and column (in characters).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) struct Pos {
    pub line: u32,
    pub col: u32,
}

/// A syntax error: where, and what was expected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct SyntaxError {
    pub pos: Pos,
    pub msg: String,
}

/// One `name = value` attribute.
pub(crate) type Attr<'a> = (Cow<'a, str>, Cow<'a, str>);

/// Receives the statements of a DOT file in order.
pub(crate) trait Sink {
    /// The error type of the sink's own checks.
    type Error: From<SyntaxError>;
    /// A graph attribute (`key = value` at statement level, or `graph [key=value]`).
    fn graph_attr(&mut self, key: &str, value: &str, pos: Pos) -> Result<(), Self::Error>;
    /// `node [...]` or `edge [...]`: defaults for later statements of this (sub)graph.
    fn defaults(&mut self, edge: bool, attrs: &[Attr<'_>]) -> Result<(), Self::Error>;
    /// A subgraph opens (its defaults start as a copy of the enclosing ones) or closes.
    fn subgraph(&mut self, open: bool);
    /// A node statement.
    fn node(&mut self, id: &str, attrs: &[Attr<'_>], pos: Pos) -> Result<(), Self::Error>;
    /// An edge statement `a -> b -> c [attrs]`: each end point with its place.
    fn edge(&mut self, ends: &[(Cow<'_, str>, Pos)], attrs: &[Attr<'_>]) -> Result<(), Self::Error>;
}

#[derive(Clone, Debug, PartialEq)]
enum Tok<'a> {
    /// An identifier, numeral, quoted or HTML string; `bare` for identifiers and numerals
    /// (only those can be keywords).
    Id {
        text: Cow<'a, str>,
        bare: bool,
    },
    LBrace,
    RBrace,
    LBracket,
    RBracket,
    Eq,
    Semi,
    Comma,
    Colon,
    Arrow,
    Undirected,
    Eof,
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Id { text, bare: true } => format!("`{}`", text),
        Tok::Id { .. } => "a string".to_string(),
        Tok::LBrace => "`{`".into(),
        Tok::RBrace => "`}`".into(),
        Tok::LBracket => "`[`".into(),
        Tok::RBracket => "`]`".into(),
        Tok::Eq => "`=`".into(),
        Tok::Semi => "`;`".into(),
        Tok::Comma => "`,`".into(),
        Tok::Colon => "`:`".into(),
        Tok::Arrow => "`->`".into(),
        Tok::Undirected => "`--`".into(),
        Tok::Eof => "the end of the file".into(),
    }
}

struct Lexer<'a> {
    src: &'a str,
    bytes: &'a [u8],
    at: usize,
    line: u32,
    col: u32,
}

fn is_id_start(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_' || b >= 0x80
}

impl<'a> Lexer<'a> {
    fn new(src: &'a str) -> Self {
        Self { src, bytes: src.as_bytes(), at: 0, line: 1, col: 1 }
    }
    fn pos(&self) -> Pos {
        Pos { line: self.line, col: self.col }
    }
    fn peek_byte(&self, k: usize) -> Option<u8> {
        self.bytes.get(self.at + k).copied()
    }
    /// Moves past one byte, counting lines and (character) columns.
    fn bump(&mut self) {
        let b = self.bytes[self.at];
        self.at += 1;
        if b == b'\n' {
            self.line = self.line.saturating_add(1);
            self.col = 1;
        } else if b & 0xC0 != 0x80 {
            self.col = self.col.saturating_add(1);
        }
    }
    fn err(&self, pos: Pos, msg: impl Into<String>) -> SyntaxError {
        SyntaxError { pos, msg: msg.into() }
    }
    fn eof_err(&self, what: &str) -> SyntaxError {
        self.err(self.pos(), format!("the file ends too early (is it truncated? a `}}` or `]` may be missing): {what}"))
    }

    fn skip_space(&mut self) -> Result<(), SyntaxError> {
        while let Some(b) = self.peek_byte(0) {
            match b {
                b' ' | b'\t' | b'\r' | b'\n' | 0x0b | 0x0c => self.bump(),
                // Graphviz skips `#` lines (preprocessor output); `#` starts no token, so it is
                // read as a line comment wherever it appears.
                b'#' => {
                    while self.peek_byte(0).is_some_and(|b| b != b'\n') {
                        self.bump();
                    }
                }
                b'/' if self.peek_byte(1) == Some(b'/') => {
                    while self.peek_byte(0).is_some_and(|b| b != b'\n') {
                        self.bump();
                    }
                }
                b'/' if self.peek_byte(1) == Some(b'*') => {
                    let start = self.pos();
                    self.bump();
                    self.bump();
                    loop {
                        match self.peek_byte(0) {
                            None => return Err(self.err(start, "a comment `/* ... */` is never closed")),
                            Some(b'*') if self.peek_byte(1) == Some(b'/') => {
                                self.bump();
                                self.bump();
                                break;
                            }
                            Some(_) => self.bump(),
                        }
                    }
                }
                _ => break,
            }
        }
        Ok(())
    }

    fn next(&mut self) -> Result<(Tok<'a>, Pos), SyntaxError> {
        self.skip_space()?;
        let pos = self.pos();
        let Some(b) = self.peek_byte(0) else { return Ok((Tok::Eof, pos)) };
        let single = match b {
            b'{' => Some(Tok::LBrace),
            b'}' => Some(Tok::RBrace),
            b'[' => Some(Tok::LBracket),
            b']' => Some(Tok::RBracket),
            b'=' => Some(Tok::Eq),
            b';' => Some(Tok::Semi),
            b',' => Some(Tok::Comma),
            b':' => Some(Tok::Colon),
            _ => None,
        };
        if let Some(t) = single {
            self.bump();
            return Ok((t, pos));
        }
        match b {
            b'-' if self.peek_byte(1) == Some(b'>') => {
                self.bump();
                self.bump();
                Ok((Tok::Arrow, pos))
            }
            b'-' if self.peek_byte(1) == Some(b'-') => {
                self.bump();
                self.bump();
                Ok((Tok::Undirected, pos))
            }
            b'"' => self.quoted(pos),
            b'<' => self.html(pos),
            b'-' | b'.' | b'0'..=b'9' => {
                let start = self.at;
                self.bump();
                while self.peek_byte(0).is_some_and(|b| b.is_ascii_digit() || b == b'.') {
                    self.bump();
                }
                let text = &self.src[start..self.at];
                if !text.bytes().any(|b| b.is_ascii_digit()) || text.matches('.').count() > 1 {
                    return Err(self.err(pos, format!("`{text}` is not a number or an identifier")));
                }
                Ok((Tok::Id { text: Cow::Borrowed(text), bare: true }, pos))
            }
            b if is_id_start(b) => {
                let start = self.at;
                while self.peek_byte(0).is_some_and(|b| is_id_start(b) || b.is_ascii_digit()) {
                    self.bump();
                }
                Ok((Tok::Id { text: Cow::Borrowed(&self.src[start..self.at]), bare: true }, pos))
            }
            _ => {
                let c = self.src[self.at..].chars().next().unwrap_or('?');
                Err(self.err(pos, format!("unexpected character `{}`", c.escape_debug())))
            }
        }
    }

    /// A quoted string, and any `+ "more"` concatenated to it.
    fn quoted(&mut self, pos: Pos) -> Result<(Tok<'a>, Pos), SyntaxError> {
        let mut text = self.one_quoted(pos)?;
        loop {
            // Look ahead for `+ "..."` without consuming anything else.
            let save = (self.at, self.line, self.col);
            self.skip_space()?;
            if self.peek_byte(0) == Some(b'+') {
                self.bump();
                self.skip_space()?;
                if self.peek_byte(0) == Some(b'"') {
                    let p = self.pos();
                    let more = self.one_quoted(p)?;
                    text.to_mut().push_str(&more);
                    continue;
                }
                return Err(self.err(self.pos(), "expected a quoted string after `+`"));
            }
            (self.at, self.line, self.col) = save;
            break;
        }
        Ok((Tok::Id { text, bare: false }, pos))
    }

    fn one_quoted(&mut self, pos: Pos) -> Result<Cow<'a, str>, SyntaxError> {
        self.bump(); // the opening quote
        let start = self.at;
        let mut owned: Option<String> = None;
        loop {
            let Some(b) = self.peek_byte(0) else {
                return Err(self.err(pos, "a quoted string is never closed (missing `\"`; is the file truncated?)"));
            };
            match b {
                b'"' => {
                    let end = self.at;
                    self.bump();
                    return Ok(match owned {
                        Some(s) => Cow::Owned(s),
                        None => Cow::Borrowed(&self.src[start..end]),
                    });
                }
                b'\\' => {
                    let seg_end = self.at;
                    let buf = owned.get_or_insert_with(|| self.src[start..seg_end].to_string());
                    self.bump();
                    match self.peek_byte(0) {
                        Some(b'"') => {
                            buf.push('"');
                            self.bump();
                        }
                        Some(b'\\') => {
                            buf.push('\\');
                            self.bump();
                        }
                        Some(b'\n') => self.bump(),
                        Some(b'\r') if self.peek_byte(1) == Some(b'\n') => {
                            self.bump();
                            self.bump();
                        }
                        _ => buf.push('\\'),
                    }
                }
                _ => {
                    let len = utf8_len(b);
                    if let Some(buf) = owned.as_mut() {
                        buf.push_str(&self.src[self.at..self.at + len]);
                    }
                    for _ in 0..len {
                        self.bump();
                    }
                }
            }
        }
    }

    /// An HTML string `<...>` with nested `<...>`; its text is decoded (see [`decode_html`]).
    fn html(&mut self, pos: Pos) -> Result<(Tok<'a>, Pos), SyntaxError> {
        let start = self.at;
        let mut depth = 0usize;
        loop {
            match self.peek_byte(0) {
                None => {
                    return Err(
                        self.err(pos, "an HTML label `<...>` is never closed (missing `>`; is the file truncated?)")
                    )
                }
                // An edge arrow is not the end of a label: a label that never closes would
                // otherwise swallow the next edge statement.
                Some(b'-') if self.peek_byte(1) == Some(b'>') => {
                    self.bump();
                    self.bump();
                }
                Some(b'<') => {
                    depth += 1;
                    self.bump();
                }
                Some(b'>') => {
                    depth -= 1;
                    self.bump();
                    if depth == 0 {
                        let inner = &self.src[start + 1..self.at - 1];
                        return Ok((Tok::Id { text: Cow::Owned(decode_html(inner)), bare: false }, pos));
                    }
                }
                Some(_) => self.bump(),
            }
        }
    }
}

fn utf8_len(first: u8) -> usize {
    match first {
        0xF0..=0xFF => 4,
        0xE0..=0xEF => 3,
        0xC0..=0xDF => 2,
        _ => 1,
    }
}

fn keyword(t: &Tok, kw: &str) -> bool {
    matches!(t, Tok::Id { text, bare: true } if text.eq_ignore_ascii_case(kw))
}

/// The parser: one token of look-ahead.
struct Parser<'a, 's, S: Sink> {
    lex: Lexer<'a>,
    tok: Tok<'a>,
    pos: Pos,
    sink: &'s mut S,
    /// Reused buffer for attribute lists.
    attrs: Vec<Attr<'a>>,
}

impl<'a, S: Sink> Parser<'a, '_, S> {
    fn advance(&mut self) -> Result<(), SyntaxError> {
        let (t, p) = self.lex.next()?;
        self.tok = t;
        self.pos = p;
        Ok(())
    }
    fn unexpected(&self, expected: &str) -> SyntaxError {
        if self.tok == Tok::Eof {
            self.lex.eof_err(&format!("expected {expected}"))
        } else {
            SyntaxError {
                pos: self.pos,
                msg: format!("DOT syntax error: expected {expected}, found {}", describe(&self.tok)),
            }
        }
    }
    fn id(&mut self, expected: &str) -> Result<(Cow<'a, str>, Pos), SyntaxError> {
        match std::mem::replace(&mut self.tok, Tok::Eof) {
            Tok::Id { text, .. } => {
                let pos = self.pos;
                self.advance()?;
                Ok((text, pos))
            }
            other => {
                self.tok = other;
                Err(self.unexpected(expected))
            }
        }
    }

    fn graph(&mut self) -> Result<(), S::Error> {
        if self.tok == Tok::Eof {
            return Err(SyntaxError {
                pos: self.pos,
                msg: "the file is empty: expected `digraph NAME { ... }`".into(),
            }
            .into());
        }
        if keyword(&self.tok, "strict") {
            self.advance()?;
        }
        if keyword(&self.tok, "graph") {
            return Err(SyntaxError {
                pos: self.pos,
                msg: "this is an undirected `graph`; automata are read from a `digraph`".into(),
            }
            .into());
        }
        if !keyword(&self.tok, "digraph") {
            return Err(self.unexpected("`digraph NAME { ... }`").into());
        }
        self.advance()?;
        if matches!(self.tok, Tok::Id { .. }) {
            self.advance()?;
        }
        if self.tok != Tok::LBrace {
            return Err(self.unexpected("`{`").into());
        }
        self.body(1)?;
        if self.tok != Tok::Eof {
            return Err(self.unexpected("the end of the file (one graph per file)").into());
        }
        Ok(())
    }

    /// `{ stmt_list }` at nesting `depth` (the graph's own body is 1); the current token is `{`.
    fn body(&mut self, depth: usize) -> Result<(), S::Error> {
        if depth > MAX_DOT_NESTING {
            return Err(SyntaxError {
                pos: self.pos,
                msg: format!(
                    "subgraphs `{{ ... }}` nest deeper than {MAX_DOT_NESTING} levels; enap reads at most that many"
                ),
            }
            .into());
        }
        self.advance()?;
        loop {
            match &self.tok {
                Tok::RBrace => {
                    self.advance()?;
                    return Ok(());
                }
                Tok::Eof => return Err(self.lex.eof_err("expected `}`").into()),
                Tok::Semi => self.advance()?,
                _ => self.stmt(depth)?,
            }
        }
    }

    fn stmt(&mut self, depth: usize) -> Result<(), S::Error> {
        if self.tok == Tok::LBrace || keyword(&self.tok, "subgraph") {
            return self.subgraph(depth);
        }
        for (kw, which) in [("graph", 0), ("node", 1), ("edge", 2)] {
            if keyword(&self.tok, kw) {
                self.advance()?;
                if self.tok != Tok::LBracket {
                    return Err(self.unexpected("an attribute list `[...]`").into());
                }
                let start = self.attrs.len();
                self.attr_lists()?;
                let list: Vec<Attr<'a>> = self.attrs.drain(start..).collect();
                if which == 0 {
                    for (k, v) in &list {
                        self.sink.graph_attr(k, v, self.pos)?;
                    }
                } else {
                    self.sink.defaults(which == 2, &list)?;
                }
                return Ok(());
            }
        }
        let (first, first_pos) = self.id("a statement (a node id, an edge, `subgraph` or an attribute)")?;
        if self.tok == Tok::Eq {
            self.advance()?;
            let (value, _) = self.id("a value after `=`")?;
            self.sink.graph_attr(&first, &value, first_pos)?;
            return Ok(());
        }
        self.port()?;
        if self.tok == Tok::Arrow || self.tok == Tok::Undirected {
            let mut ends = vec![(first, first_pos)];
            while self.tok == Tok::Arrow || self.tok == Tok::Undirected {
                if self.tok == Tok::Undirected {
                    return Err(SyntaxError {
                        pos: self.pos,
                        msg: "an undirected edge `--`; automata are read from a `digraph` with `->` edges".into(),
                    }
                    .into());
                }
                self.advance()?;
                if self.tok == Tok::LBrace || keyword(&self.tok, "subgraph") {
                    return Err(SyntaxError {
                        pos: self.pos,
                        msg: "an edge has a subgraph as an end point; enap reads edges between single states only"
                            .into(),
                    }
                    .into());
                }
                ends.push(self.id("a node id")?);
                self.port()?;
            }
            let start = self.attrs.len();
            if self.tok == Tok::LBracket {
                self.attr_lists()?;
            }
            let res = self.sink.edge(&ends, &self.attrs[start..]);
            self.attrs.truncate(start);
            return res;
        }
        let start = self.attrs.len();
        if self.tok == Tok::LBracket {
            self.attr_lists()?;
        }
        let res = self.sink.node(&first, &self.attrs[start..], first_pos);
        self.attrs.truncate(start);
        res
    }

    /// An optional port `:id[:compass]` after a node id (read and ignored).
    fn port(&mut self) -> Result<(), SyntaxError> {
        for _ in 0..2 {
            if self.tok != Tok::Colon {
                break;
            }
            self.advance()?;
            self.id("a port name after `:`")?;
        }
        Ok(())
    }

    fn subgraph(&mut self, depth: usize) -> Result<(), S::Error> {
        if keyword(&self.tok, "subgraph") {
            self.advance()?;
            if matches!(self.tok, Tok::Id { .. }) {
                self.advance()?;
            }
        }
        if self.tok != Tok::LBrace {
            return Err(self.unexpected("`{`").into());
        }
        self.sink.subgraph(true);
        let res = self.body(depth + 1);
        self.sink.subgraph(false);
        res?;
        if self.tok == Tok::Arrow || self.tok == Tok::Undirected {
            return Err(SyntaxError {
                pos: self.pos,
                msg: "an edge has a subgraph as an end point; enap reads edges between single states only".into(),
            }
            .into());
        }
        Ok(())
    }

    /// `[a=b, c=d] [e=f]...`, appended to `self.attrs`; the current token is `[`.
    fn attr_lists(&mut self) -> Result<(), SyntaxError> {
        while self.tok == Tok::LBracket {
            self.advance()?;
            loop {
                match self.tok {
                    Tok::RBracket => {
                        self.advance()?;
                        break;
                    }
                    Tok::Comma | Tok::Semi => self.advance()?,
                    _ => {
                        let (k, _) = self.id("an attribute `name=value`")?;
                        if self.tok != Tok::Eq {
                            return Err(self.unexpected("`=` and a value"));
                        }
                        self.advance()?;
                        let (v, _) = self.id("a value after `=`")?;
                        self.attrs.push((k, v));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Parses `src`, handing every statement to `sink`.
pub(crate) fn parse<S: Sink>(src: &str, sink: &mut S) -> Result<(), S::Error> {
    let mut lex = Lexer::new(src);
    let (tok, pos) = lex.next()?;
    let mut p = Parser { lex, tok, pos, sink, attrs: Vec::new() };
    p.graph()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct Record(Vec<String>);

    impl Sink for Record {
        type Error = SyntaxError;
        fn graph_attr(&mut self, key: &str, value: &str, _: Pos) -> Result<(), SyntaxError> {
            self.0.push(format!("G {key}={value}"));
            Ok(())
        }
        fn defaults(&mut self, edge: bool, attrs: &[Attr<'_>]) -> Result<(), SyntaxError> {
            self.0.push(format!("D{} {attrs:?}", if edge { "e" } else { "n" }));
            Ok(())
        }
        fn subgraph(&mut self, open: bool) {
            self.0.push(if open { "{".into() } else { "}".into() });
        }
        fn node(&mut self, id: &str, attrs: &[Attr<'_>], pos: Pos) -> Result<(), SyntaxError> {
            self.0.push(format!("N {id} {attrs:?} {}:{}", pos.line, pos.col));
            Ok(())
        }
        fn edge(&mut self, ends: &[(Cow<'_, str>, Pos)], attrs: &[Attr<'_>]) -> Result<(), SyntaxError> {
            let e: Vec<String> = ends.iter().map(|(n, p)| format!("{n}@{}:{}", p.line, p.col)).collect();
            self.0.push(format!("E {} {attrs:?}", e.join(" ")));
            Ok(())
        }
    }

    fn run(src: &str) -> Result<Vec<String>, SyntaxError> {
        let mut r = Record::default();
        parse(src, &mut r).map(|_| r.0)
    }

    #[test]
    fn statements_come_in_order_with_places() {
        let got = run("strict digraph g {\n rankdir=LR; node [shape=circle]\n a:n -> \"b c\" -> 1.5 [label=\"x\" + \"y\"][k=v];\n subgraph s { a } # no\n}\n").unwrap();
        assert_eq!(
            got,
            vec![
                "G rankdir=LR",
                "Dn [(\"shape\", \"circle\")]",
                "E a@3:2 b c@3:9 1.5@3:18 [(\"label\", \"xy\"), (\"k\", \"v\")]",
                "{",
                "N a [] 4:15",
                "}",
            ]
        );
    }

    #[test]
    fn quoted_strings_are_exact() {
        let got = run("digraph { a [l=\"q\\\"b\\\\s\\n\\\nc\nd\"] }").unwrap();
        assert_eq!(got, vec!["N a [(\"l\", \"q\\\"b\\\\s\\\\ncnd\")] 1:11".replace("cnd", "c\\nd")]);
    }

    #[test]
    fn html_strings_decode() {
        let got = run("digraph { a -> b [label=<x<br/>y &amp; z>] }").unwrap();
        assert_eq!(got, vec!["E a@1:11 b@1:16 [(\"label\", \"x\\ny & z\")]"]);
    }

    #[test]
    fn errors_name_the_place() {
        let e = run("digraph g {\ns0 -> [label=\"a\"];\n}").unwrap_err();
        assert_eq!(e.pos, Pos { line: 2, col: 7 });
        assert!(e.msg.contains("expected a node id"), "{}", e.msg);
        let e = run("digraph g {\ns0 -> s1 [label=\"a").unwrap_err();
        assert_eq!(e.pos, Pos { line: 2, col: 17 });
        let e = run("digraph g {\ns0 -> s1 [label=a").unwrap_err();
        assert!(e.msg.contains("ends too early"), "{}", e.msg);
        assert_eq!(e.pos, Pos { line: 2, col: 18 });
        let e = run(&format!("digraph {}", "{".repeat(200))).unwrap_err();
        assert!(e.msg.contains("nest deeper than 100"), "{}", e.msg);
        assert!(run("graph { a }").unwrap_err().msg.contains("undirected"));
        assert!(run("").unwrap_err().msg.contains("empty"));
    }
}
