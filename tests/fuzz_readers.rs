//! Fuzzing every reader and formula parser (issue 17): random and mutated inputs, seeded from
//! the corpus in `tests/data/fuzz/`, must give a value or a typed error — never a panic, a stack
//! overflow or a runaway allocation. proptest shrinks a failing input to a small one.
//!
//! The case count is bounded (`CASES` per reader) so this stays a few seconds in a debug build;
//! `PROPTEST_CASES=10000 cargo test --test fuzz_readers` runs longer.

mod support;

use std::io::Write;
use std::path::{Path, PathBuf};

use proptest::prelude::*;

use enap::check::prob::parse_query;
use enap::check::spec::{parse_formula, parse_spec_file};
use enap::io::dataset::{npy_bytes, parse_jsonl, read_npz, MAX_NPZ_ARRAY_BYTES};
use enap::io::dot::{read_dot, DotReadOptions};
use enap::io::json::read_json;

const CASES: u32 = 96;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(CASES);
    ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() }
}

fn corpus(name: &str) -> String {
    std::fs::read_to_string(support::root().join("tests/data/fuzz").join(name)).expect("fuzz corpus file")
}

/// Fragments that hostile inputs are made of: structure characters, numbers at the edges,
/// escapes, markers, deep nesting.
const FRAGMENTS: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    "(",
    ")",
    "\"",
    "\\",
    "\n",
    ":",
    "/",
    "|",
    "<",
    ">",
    ",",
    ";",
    "->",
    "=",
    "!",
    "&",
    "U",
    "X",
    "G",
    "F",
    "R",
    "W",
    "<=",
    "=?",
    "1e-9999999",
    "18446744073709551615",
    "-1",
    "NaN",
    "inf",
    "0.5",
    "1e308",
    "",
    "__start0",
    "subgraph {",
    "label=",
    "shape=record",
    "\u{feff}",
    "\u{0}",
    "é",
    "null",
    "true",
    "[[[[",
    "((((",
    "\"steps\": []",
    "\"input\": 9223372036854775807",
    "<br/>",
    "&amp;",
];

/// Edits applied to a seed: insert a fragment, delete a range, duplicate a range, truncate.
#[derive(Clone, Debug)]
enum Edit {
    Insert(usize, usize),
    Delete(usize, usize),
    Duplicate(usize, usize, u8),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 0..FRAGMENTS.len()).prop_map(|(p, f)| Edit::Insert(p, f)),
        (any::<usize>(), 0..16usize).prop_map(|(p, n)| Edit::Delete(p, n)),
        (any::<usize>(), 1..24usize, 1..40u8).prop_map(|(p, n, k)| Edit::Duplicate(p, n, k)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(seed: &str, edits: &[Edit]) -> String {
    let mut s: Vec<char> = seed.chars().collect();
    for e in edits {
        let at = |p: usize, len: usize| if len == 0 { 0 } else { p % (len + 1) };
        match *e {
            Edit::Insert(p, f) => {
                let p = at(p, s.len());
                s.splice(p..p, FRAGMENTS[f].chars());
            }
            Edit::Delete(p, n) => {
                let p = at(p, s.len());
                let end = (p + n).min(s.len());
                s.drain(p..end);
            }
            Edit::Duplicate(p, n, k) => {
                let p = at(p, s.len());
                let end = (p + n).min(s.len());
                let piece: Vec<char> = s[p..end].to_vec();
                for _ in 0..k {
                    s.splice(p..p, piece.iter().copied());
                }
            }
            Edit::Truncate(p) => {
                let p = at(p, s.len());
                s.truncate(p);
            }
        }
    }
    s.into_iter().collect()
}

/// A seed from `seeds`, mutated, or plain random text.
fn text(seeds: Vec<String>) -> impl Strategy<Value = String> {
    let n = seeds.len();
    prop_oneof![
        4 => (0..n, prop::collection::vec(edit(), 0..8)).prop_map(move |(i, e)| apply(&seeds[i], &e)),
        1 => "\\PC{0,200}",
    ]
}

fn lines(file: &str) -> Vec<String> {
    corpus(file).lines().map(str::to_string).collect()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn dot_reader(src in text(vec![corpus("mealy.dot"), corpus("moore.dot"), corpus("mdp.dot")])) {
        let _ = read_dot(&src, Path::new("fuzz.dot"), &DotReadOptions::default());
    }

    #[test]
    fn json_model_reader(src in text(vec![corpus("chain.json"), corpus("mealy.json")])) {
        let _ = read_json(&src, Path::new("fuzz.json"));
    }

    #[test]
    fn jsonl_dataset_reader(src in text(vec![corpus("episodes.jsonl")])) {
        let _ = parse_jsonl(&src, "fuzz.jsonl");
    }

    #[test]
    fn trace_reader(src in text(vec![corpus("traces.jsonl")])) {
        let _ = enap::io::traces::parse_traces(Path::new("fuzz.jsonl"), &src);
    }

    #[test]
    fn spec_file_parser(src in text(vec![corpus("spec.spec")])) {
        let _ = parse_spec_file("fuzz.spec", &src);
    }

    #[test]
    fn formula_parser(src in text(lines("formulas.txt"))) {
        if let Ok(f) = parse_formula(&src) {
            // What is printed parses back to the same tree.
            let again = parse_formula(&f.formula.to_string()).expect("printed formulas parse");
            prop_assert_eq!(again.formula, f.formula);
        }
    }

    #[test]
    fn query_parser(src in text(lines("queries.txt"))) {
        let _ = parse_query(&src);
    }

    #[test]
    fn input_distribution_reader(src in text(vec![corpus("dist.json")])) {
        let _ = enap::io::input_dist::parse_input_dist(&src, "fuzz.json");
    }

    #[test]
    fn npz_reader(member in 0..3usize, edits in prop::collection::vec((any::<usize>(), any::<u8>()), 0..6), cut in any::<usize>()) {
        let mut arrays = good_arrays();
        let bytes = &mut arrays[member].1;
        for (p, b) in edits {
            let p = p % bytes.len();
            bytes[p] = b;
        }
        if cut % 4 == 0 {
            let keep = cut % (bytes.len() + 1);
            bytes.truncate(keep);
        }
        let dir = support::TempDir::new("fuzz");
        let path = write_npz(&dir, &arrays);
        let _ = read_npz(&path);
    }
}

/// The members of an `.npz`: name and `.npy` bytes.
type Arrays = Vec<(&'static str, Vec<u8>)>;

fn good_arrays() -> Arrays {
    let actions: Vec<u8> = [0.0f64, 1.0, 1.0, 0.0, 0.5, 0.5].iter().flat_map(|x| x.to_le_bytes()).collect();
    let inputs: Vec<u8> = [0i64, 1, 0].iter().flat_map(|x| x.to_le_bytes()).collect();
    let starts: Vec<u8> = [0i64, 2].iter().flat_map(|x| x.to_le_bytes()).collect();
    vec![
        ("actions", npy_bytes("<f8", &[3, 2], &actions)),
        ("inputs", npy_bytes("<i8", &[3], &inputs)),
        ("episode_starts", npy_bytes("<i8", &[2], &starts)),
    ]
}

fn write_npz(dir: &support::TempDir, arrays: &[(&str, Vec<u8>)]) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let p = dir.join(&format!("{}.npz", N.fetch_add(1, Ordering::Relaxed)));
    let mut z = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, bytes) in arrays {
        z.start_file(format!("{name}.npy"), opts).unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap();
    p
}

#[test]
fn the_good_npz_of_the_fuzzer_reads() {
    let dir = support::TempDir::new("fuzz");
    let p = write_npz(&dir, &good_arrays());
    let d = read_npz(&p).unwrap();
    assert_eq!((d.num_episodes(), d.num_steps()), (2, 3));
    std::fs::remove_file(&p).unwrap();
}

#[test]
fn npz_headers_are_checked_against_the_data() {
    let cases: Vec<(Arrays, &str)> = {
        let good = good_arrays;
        let mut v = Vec::new();
        let mut a = good();
        a[0].1 = npy_bytes("<f8", &[1099511627776, 2], &a[0].1[128..]);
        v.push((a, "the header declares shape [1099511627776, 2] of <f8 (17592186044416 bytes), more than the 4294967296 bytes an array may hold"));
        let mut a = good();
        a[0].1.extend_from_slice(&[0; 8]);
        v.push((a, "array `actions`: extra data after the 48 bytes"));
        let mut a = good();
        a[0].1[1] = b'X';
        v.push((a, "array `actions`: not a .npy array (bad magic bytes"));
        let mut a = good();
        a[0].1[6] = 9;
        v.push((a, "array `actions`: .npy format version 9.0 is not supported"));
        let mut a = good();
        a[1].1 =
            npy_bytes("<i8", &[3], &[i64::MAX, 0, 0].iter().flat_map(|x: &i64| x.to_le_bytes()).collect::<Vec<u8>>());
        v.push((a, "symbol id 9223372036854775807 is too large"));
        let mut a = good();
        a[1].1 =
            npy_bytes("<i8", &[3], &[100_000_000i64, 0, 0].iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>());
        v.push((a, "symbol id 100000000 is too large"));
        let mut a = good();
        a[2].1 = npy_bytes("<u8", &[2], &[0u64, u64::MAX].iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>());
        v.push((a, "episode_starts[1] = 18446744073709551615 is past the last step"));
        let mut a = good();
        a.push(("input_names", npy_bytes("<U2", &[4611686018427387904], &[0; 8])));
        v.push((a, "array `input_names`: the header declares shape [4611686018427387904] of <U2, more bytes than any file holds"));
        v
    };
    let dir = support::TempDir::new("fuzz");
    for (arrays, words) in cases {
        let p = write_npz(&dir, &arrays);
        let err = read_npz(&p).unwrap_err().to_string();
        assert!(err.contains(words), "expected `{words}` in: {err}");
        std::fs::remove_file(&p).unwrap();
    }
}

/// A zip bomb: an entry whose zip headers declare a small size but whose deflate stream holds
/// 64 MiB of zeros. The reader stops at the declared size (it never decompresses the rest), and
/// a shape beyond [`MAX_NPZ_ARRAY_BYTES`] is refused before anything is read.
#[test]
fn npz_reading_is_bounded_by_the_declared_entry_size() {
    const BOMB: usize = 64 << 20;
    let dir = support::TempDir::new("fuzz");
    let mut arrays = good_arrays();
    // `actions` as a [BOMB/16, 2] f64 array, all zeros, deflated (about 64 KiB on disk).
    let mut bomb = npy_bytes("<f8", &[BOMB / 16, 2], &[]);
    bomb.resize(bomb.len() + BOMB, 0);
    arrays[0].1 = bomb;
    let p = dir.join("bomb.npz");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes) in &arrays {
        z.start_file(format!("{name}.npy"), opts).unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap();
    // Make both zip headers of `actions.npy` declare 176 bytes (the npy header and 48 data bytes).
    let mut zip_bytes = std::fs::read(&p).unwrap();
    assert!(zip_bytes.len() < BOMB / 100, "the crafted archive is small: {} bytes", zip_bytes.len());
    let declared = 176u32.to_le_bytes();
    let patch = |b: &mut Vec<u8>, sig: &[u8; 4], size_at: usize| {
        let at = b.windows(4).position(|w| w == sig).expect("zip header");
        b[at + size_at..at + size_at + 4].copy_from_slice(&declared);
    };
    patch(&mut zip_bytes, b"PK\x03\x04", 22); // local file header: uncompressed size
    patch(&mut zip_bytes, b"PK\x01\x02", 24); // central directory: uncompressed size
    std::fs::write(&p, &zip_bytes).unwrap();
    let err = read_npz(&p).unwrap_err().to_string();
    assert!(
        err.contains("array `actions`: truncated data: the header declares shape [4194304, 2] of <f8 (67108864 bytes), the zip entry holds 48"),
        "{err}"
    );
    // Headers that agree on more than the limit are refused before reading.
    let mut arrays = good_arrays();
    let rows = (MAX_NPZ_ARRAY_BYTES / 16 + 1) as usize;
    arrays[0].1 = npy_bytes("<f8", &[rows, 2], &[]);
    let p = write_npz(&dir, &arrays);
    let err = read_npz(&p).unwrap_err().to_string();
    assert!(err.contains("bytes an array may hold"), "{err}");
}
