//! Printing symbols for people: tables, error messages.

use std::fmt::Debug;

/// A symbol as text: its `Debug` form without the quotes of strings and chars, so `"ack"`
/// prints as `ack` and `'a'` as `a`.
pub fn symbol_text<S: Debug>(symbol: &S) -> String {
    let s = format!("{symbol:?}");
    let quoted = |q: char| s.len() >= 2 && s.starts_with(q) && s.ends_with(q);
    if quoted('"') || quoted('\'') {
        s[1..s.len() - 1].to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::symbol_text;

    #[test]
    fn strings_and_chars_lose_their_quotes() {
        assert_eq!(symbol_text(&"ack".to_string()), "ack");
        assert_eq!(symbol_text(&'a'), "a");
        assert_eq!(symbol_text(&true), "true");
        assert_eq!(symbol_text(&7u8), "7");
    }
}
