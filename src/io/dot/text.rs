//! Text-level helpers of the DOT reader: the HTML-label pre-pass, unquoting, finding the line
//! of a statement for error messages, and the natural order used for alphabets.

use std::cmp::Ordering;

/// Marks a quoted string that stands in for an HTML label (a private-use character that never
/// appears in real labels).
pub(crate) const HTML_MARK: char = '\u{E000}';

/// An HTML label that the pre-pass found, with its line (for errors).
#[derive(Clone, Debug)]
pub(crate) struct HtmlLabel {
    /// The decoded text: `<br/>` becomes a newline, other tags are dropped, entities decoded.
    pub text: String,
}

/// A `<` … `>` label that never closes: the 1-based line and column where it opens.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct UnclosedHtml {
    pub line: usize,
    pub column: usize,
}

/// Rewrites every HTML label `<...>` (with nested tags) to a quoted placeholder string
/// `"\u{E000}N"` so that graphviz-rust's grammar (which only knows `<<...>>`) accepts it.
///
/// Lines are kept: the placeholder is padded with spaces to the token's length on its last
/// line and the token's newlines are kept, so parse errors later in the file point at the
/// right line and (for tokens at least as long as the placeholder) the right column.
pub(crate) fn rewrite_html_labels(src: &str) -> Result<(String, Vec<HtmlLabel>), UnclosedHtml> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut labels = Vec::new();
    let (mut line, mut col) = (1usize, 1usize);
    let mut i = 0;
    let advance = |c: char, line: &mut usize, col: &mut usize| {
        if c == '\n' {
            *line += 1;
            *col = 1;
        } else {
            *col += 1;
        }
    };
    while i < chars.len() {
        let c = chars[i];
        match c {
            '"' => {
                // A quoted string: copy through, honouring backslash escapes.
                out.push(c);
                advance(c, &mut line, &mut col);
                i += 1;
                while i < chars.len() {
                    let d = chars[i];
                    out.push(d);
                    advance(d, &mut line, &mut col);
                    i += 1;
                    if d == '\\' && i < chars.len() {
                        out.push(chars[i]);
                        advance(chars[i], &mut line, &mut col);
                        i += 1;
                    } else if d == '"' {
                        break;
                    }
                }
            }
            '/' if chars.get(i + 1) == Some(&'*') => {
                while i < chars.len() && !(chars[i] == '*' && chars.get(i + 1) == Some(&'/')) {
                    out.push(chars[i]);
                    advance(chars[i], &mut line, &mut col);
                    i += 1;
                }
                for _ in 0..2 {
                    if i < chars.len() {
                        out.push(chars[i]);
                        advance(chars[i], &mut line, &mut col);
                        i += 1;
                    }
                }
            }
            '#' | '/' if c == '#' || chars.get(i + 1) == Some(&'/') => {
                while i < chars.len() && chars[i] != '\n' {
                    out.push(chars[i]);
                    advance(chars[i], &mut line, &mut col);
                    i += 1;
                }
            }
            '<' => {
                let (start_line, start_col) = (line, col);
                let mut depth = 0usize;
                let mut j = i;
                let mut end = None;
                while j < chars.len() {
                    match chars[j] {
                        // An edge arrow is not the end of a label: a label that never closes
                        // would otherwise swallow the next edge statement.
                        '-' if chars.get(j + 1) == Some(&'>') => j += 1,
                        '<' => depth += 1,
                        '>' => {
                            depth -= 1;
                            if depth == 0 {
                                end = Some(j);
                                break;
                            }
                        }
                        _ => {}
                    }
                    j += 1;
                }
                let Some(end) = end else {
                    return Err(UnclosedHtml { line: start_line, column: start_col });
                };
                let token: String = chars[i..=end].iter().collect();
                let inner: String = chars[i + 1..end].iter().collect();
                labels.push(HtmlLabel { text: decode_html(&inner) });
                let placeholder = format!("\"{HTML_MARK}{}\"", labels.len() - 1);
                out.push_str(&placeholder);
                let newlines = token.matches('\n').count();
                let tail_len = match token.rfind('\n') {
                    Some(p) => token[p + 1..].chars().count(),
                    None => token.chars().count(),
                };
                let used = if newlines == 0 { placeholder.chars().count() } else { 0 };
                for _ in 0..newlines {
                    out.push('\n');
                }
                for _ in used..tail_len {
                    out.push(' ');
                }
                for &d in &chars[i..=end] {
                    advance(d, &mut line, &mut col);
                }
                i = end + 1;
            }
            _ => {
                out.push(c);
                advance(c, &mut line, &mut col);
                i += 1;
            }
        }
    }
    Ok((out, labels))
}

/// Decodes the inside of an HTML label to plain text: `<br/>` (any case, any spacing) is a
/// newline, other tags are dropped, the five XML entities and numeric entities are decoded,
/// and each line is trimmed.
pub(crate) fn decode_html(inner: &str) -> String {
    let mut text = String::new();
    let mut rest = inner;
    while let Some(p) = rest.find('<') {
        text.push_str(&rest[..p]);
        let after = &rest[p + 1..];
        let close = after.find('>').unwrap_or(after.len());
        let tag = after[..close].trim().trim_start_matches('/').trim_end_matches('/').trim();
        if tag.eq_ignore_ascii_case("br") {
            text.push('\n');
        }
        rest = after.get(close + 1..).unwrap_or("");
    }
    text.push_str(rest);
    let text = decode_entities(&text);
    text.lines().map(str::trim).collect::<Vec<_>>().join("\n")
}

fn decode_entities(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(p) = rest.find('&') {
        out.push_str(&rest[..p]);
        let after = &rest[p..];
        let semi = after.find(';').filter(|&q| q <= 10);
        let decoded = semi.and_then(|q| {
            let name = &after[1..q];
            let ch = match name {
                "lt" => Some('<'),
                "gt" => Some('>'),
                "amp" => Some('&'),
                "quot" => Some('"'),
                "apos" => Some('\''),
                "nbsp" => Some(' '),
                _ if name.starts_with("#x") || name.starts_with("#X") => {
                    u32::from_str_radix(&name[2..], 16).ok().and_then(char::from_u32)
                }
                _ if name.starts_with('#') => name[1..].parse::<u32>().ok().and_then(char::from_u32),
                _ => None,
            };
            ch.map(|c| (c, q))
        });
        match decoded {
            Some((c, q)) => {
                out.push(c);
                rest = &after[q + 1..];
            }
            None => {
                out.push('&');
                rest = &after[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// The text of a quoted DOT string without its quotes: `\"` becomes `"`, `\\` becomes `\`,
/// a backslash-newline continuation is removed; other escapes are kept as written.
pub(crate) fn unquote(quoted: &str) -> String {
    let inner = quoted.strip_prefix('"').and_then(|s| s.strip_suffix('"')).unwrap_or(quoted);
    let mut out = String::with_capacity(inner.len());
    let mut it = inner.chars().peekable();
    while let Some(c) = it.next() {
        if c == '\\' {
            match it.peek() {
                Some('"') => {
                    out.push('"');
                    it.next();
                }
                Some('\\') => {
                    out.push('\\');
                    it.next();
                }
                Some('\n') => {
                    it.next();
                }
                Some('\r') => {
                    it.next();
                    if it.peek() == Some(&'\n') {
                        it.next();
                    }
                }
                _ => out.push('\\'),
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// Quotes `s` as a DOT string (escaping `"` and `\`).
pub(crate) fn quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            _ => out.push(c),
        }
    }
    out.push('"');
    out
}

const KEYWORDS: [&str; 6] = ["node", "edge", "graph", "digraph", "subgraph", "strict"];

/// `s` as a DOT identifier: bare when it is a plain identifier or number that graphviz-rust
/// and Graphviz both read back unchanged, quoted otherwise.
pub(crate) fn dot_id(s: &str) -> String {
    let is_word = |c: char| c.is_ascii_alphabetic() || c == '_';
    let plain_word = s.chars().next().is_some_and(is_word)
        && s.chars().all(|c| is_word(c) || c.is_ascii_digit())
        && !KEYWORDS.iter().any(|k| k.eq_ignore_ascii_case(s));
    let plain_number = !s.is_empty() && s.chars().all(|c| c.is_ascii_digit()) && (s == "0" || !s.starts_with('0'));
    if plain_word || plain_number {
        s.to_string()
    } else {
        quote(s)
    }
}

/// Whether `tok` occurs in `line` as a whole identifier (not inside a longer one).
fn contains_token(line: &str, tok: &str) -> bool {
    if tok.is_empty() {
        return false;
    }
    let is_ident = |c: char| c.is_alphanumeric() || c == '_' || c == '.';
    let mut start = 0;
    while let Some(p) = line[start..].find(tok) {
        let a = start + p;
        let b = a + tok.len();
        let before_ok = line[..a].chars().next_back().is_none_or(|c| !is_ident(c));
        let after_ok = line[b..].chars().next().is_none_or(|c| !is_ident(c));
        if before_ok && after_ok {
            return true;
        }
        start = a + tok.len().max(1);
        if start >= line.len() {
            break;
        }
    }
    false
}

/// The 1-based line of the edge `from -> to` whose line also contains `label_fragment`
/// (the first such line; the first `from -> to` line if none has the fragment).
pub(crate) fn edge_line(src: &str, from: &str, to: &str, label_fragment: &str) -> Option<usize> {
    let mut fallback = None;
    for (n, line) in src.lines().enumerate() {
        let Some(arrow) = line.find("->") else { continue };
        if contains_token(&line[..arrow], from) && contains_token(&line[arrow + 2..], to) {
            if label_fragment.is_empty() || label_starts_with(line, label_fragment) {
                return Some(n + 1);
            }
            fallback.get_or_insert(n + 1);
        }
    }
    fallback
}

/// Whether some `label = ...` attribute on `line` starts with `fragment` (after an optional
/// opening quote or angle bracket).
fn label_starts_with(line: &str, fragment: &str) -> bool {
    line.match_indices("label").any(|(p, _)| {
        let rest = line[p + 5..].trim_start();
        let Some(rest) = rest.strip_prefix('=') else { return false };
        let rest = rest.trim_start();
        let rest = rest.strip_prefix(['"', '<']).unwrap_or(rest);
        rest.starts_with(fragment)
    })
}

/// The 1-based line where node `id` is declared with attributes (first line that starts with
/// the id and has no `->`), or else the first line that mentions it.
pub(crate) fn node_line(src: &str, id: &str) -> Option<usize> {
    let mut fallback = None;
    for (n, line) in src.lines().enumerate() {
        if !contains_token(line, id) {
            continue;
        }
        let t = line.trim_start().trim_start_matches('"');
        if !line.contains("->") && t.starts_with(id) {
            return Some(n + 1);
        }
        fallback.get_or_insert(n + 1);
    }
    fallback
}

/// Natural order of symbol names: runs of digits compare by value (`2 < 10`), the rest by
/// characters; ties fall back to plain string order so the order is total.
pub(crate) fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut x, mut y) = (a, b);
    loop {
        match (x.chars().next(), y.chars().next()) {
            (None, None) => return a.cmp(b),
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(c), Some(d)) if c.is_ascii_digit() && d.is_ascii_digit() => {
                let lx = x.find(|c: char| !c.is_ascii_digit()).unwrap_or(x.len());
                let ly = y.find(|c: char| !c.is_ascii_digit()).unwrap_or(y.len());
                let (nx, ny) = (x[..lx].trim_start_matches('0'), y[..ly].trim_start_matches('0'));
                let ord = nx.len().cmp(&ny.len()).then_with(|| nx.cmp(ny));
                if ord != Ordering::Equal {
                    return ord;
                }
                x = &x[lx..];
                y = &y[ly..];
            }
            (Some(c), Some(d)) => {
                if c != d {
                    return c.cmp(&d);
                }
                x = &x[c.len_utf8()..];
                y = &y[d.len_utf8()..];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn html_labels_become_placeholders_on_the_same_lines() {
        let src = "a -> b [label=<x<br />y>];\nc -> d [label=<p\nq>];\ne;";
        let (out, labels) = rewrite_html_labels(src).unwrap();
        assert_eq!(labels.len(), 2);
        assert_eq!(labels[0].text, "x\ny");
        assert_eq!(labels[1].text, "p\nq");
        assert_eq!(out.lines().count(), src.lines().count());
        assert_eq!(out.lines().nth(3), Some("e;"));
        // Same length on a one-line token: columns after it are kept.
        assert_eq!(out.lines().next().unwrap().chars().count(), src.lines().next().unwrap().chars().count());
    }

    #[test]
    fn angle_brackets_inside_strings_and_comments_are_left_alone() {
        let src = "a [label=\"<b>\"]; // <c\n/* <d */ e;";
        let (out, labels) = rewrite_html_labels(src).unwrap();
        assert!(labels.is_empty());
        assert_eq!(out, src);
    }

    #[test]
    fn unclosed_html_label_is_reported_where_it_opens() {
        let err = rewrite_html_labels("a;\nb [label=<x<br/>];").unwrap_err();
        assert_eq!(err, UnclosedHtml { line: 2, column: 10 });
        let err = rewrite_html_labels("a -> b [label=<x<br/>y];\nc -> d;").unwrap_err();
        assert_eq!(err, UnclosedHtml { line: 1, column: 15 });
    }

    #[test]
    fn entities_and_tags_decode() {
        assert_eq!(decode_html("a &lt; b<B>c</B><BR/>&#65;&amp;"), "a < bc\nA&");
    }

    #[test]
    fn quote_and_unquote_are_inverse() {
        for s in ["a/b", "x\"y", "back\\slash", "", "s|1"] {
            assert_eq!(unquote(&quote(s)), s);
        }
    }

    #[test]
    fn ids_are_bare_only_when_safe() {
        assert_eq!(dot_id("s0"), "s0");
        assert_eq!(dot_id("12"), "12");
        assert_eq!(dot_id("012"), "\"012\"");
        assert_eq!(dot_id("a b"), "\"a b\"");
        assert_eq!(dot_id("node"), "\"node\"");
    }

    #[test]
    fn natural_order() {
        let mut v = vec!["s10", "s2", "s1", "a", "s02"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, vec!["a", "s1", "s02", "s2", "s10"]);
    }

    #[test]
    fn edge_lines_match_whole_ids() {
        let src = "s10 -> s1 [label=\"a\"];\ns1 -> s1 [label=\"a\"];\ns1 -> s1 [label=\"b\"];";
        assert_eq!(edge_line(src, "s1", "s1", "b"), Some(3));
        assert_eq!(edge_line(src, "s1", "s1", "a"), Some(2));
        assert_eq!(node_line(src, "s10"), Some(1));
    }
}
