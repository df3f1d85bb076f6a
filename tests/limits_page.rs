//! Every limit `book/src/limits.md` names is a public constant under that path, with the value
//! the page gives (issue 17).

mod support;

use std::collections::BTreeSet;

#[test]
fn every_constant_the_limits_page_names_is_public_with_its_value() {
    let known: &[(&str, u128)] = &[
        ("check::spec::MAX_FORMULA_DEPTH", enap::check::spec::MAX_FORMULA_DEPTH as u128),
        ("check::ltl::buchi::TABLEAU_LIMIT", enap::check::ltl::buchi::TABLEAU_LIMIT as u128),
        ("check::prob::query::MAX_DECIMAL_DIGITS", enap::check::prob::query::MAX_DECIMAL_DIGITS as u128),
        ("check::prob::EXACT_BOUNDED_ROUNDS", enap::check::prob::EXACT_BOUNDED_ROUNDS as u128),
        ("io::dot::MAX_DOT_NESTING", enap::io::dot::MAX_DOT_NESTING as u128),
        ("io::MAX_SPARSE_TABLE_CELLS", enap::io::MAX_SPARSE_TABLE_CELLS as u128),
        ("io::dataset::MAX_UNNAMED_SYMBOLS", enap::io::dataset::MAX_UNNAMED_SYMBOLS as u128),
        ("io::dataset::MAX_NPZ_ARRAY_BYTES", enap::io::dataset::MAX_NPZ_ARRAY_BYTES as u128),
        ("automata::ops::MAX_RANDOM_CELLS", enap::automata::ops::MAX_RANDOM_CELLS as u128),
    ];
    let expected: &[u128] = &[500, 100_000, 1000, 1000, 100, 1 << 24, 1 << 16, 1 << 32, 1 << 26];
    for ((name, value), want) in known.iter().zip(expected) {
        assert_eq!(value, want, "{name}");
    }
    let page = std::fs::read_to_string(support::root().join("book/src/limits.md")).unwrap();
    // Every `module::UPPER_CASE` in back quotes (not a primitive's `u64::MAX`).
    let named: BTreeSet<&str> = page
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|s| !["u64::", "u32::", "i64::", "usize::", "f64::"].iter().any(|p| s.starts_with(p)))
        .filter(|s| {
            s.contains("::")
                && s.rsplit("::").next().is_some_and(|c| c.chars().all(|c| c.is_ascii_uppercase() || c == '_'))
        })
        .collect();
    let listed: BTreeSet<&str> = known.iter().map(|(n, _)| *n).collect();
    assert_eq!(named, listed, "the page and this test must name the same constants");
}
