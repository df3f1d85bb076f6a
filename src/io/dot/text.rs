//! Text-level helpers of the DOT reader and writer: decoding HTML labels, quoting, and the
//! natural order used for alphabets.

use std::cmp::Ordering;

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

/// Quotes `s` as a DOT string: `"` and `\` are escaped, every other character (a newline
/// too) is written as itself, so the reader gives back `s` exactly.
pub(crate) fn quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            _ => out.push(c),
        }
    }
    out.push('"');
    out
}

const KEYWORDS: [&str; 6] = ["node", "edge", "graph", "digraph", "subgraph", "strict"];

/// `s` as a DOT identifier: bare when it is a plain identifier or number that DOT readers
/// (AALpy's pydot, Graphviz) read back unchanged, quoted otherwise.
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
    fn entities_and_tags_decode() {
        assert_eq!(decode_html("a &lt; b<B>c</B><BR/>&#65;&amp;"), "a < bc\nA&");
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
}
