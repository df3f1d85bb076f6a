//! Trajectory datasets: JSON Lines and `.npz` reading, and one test per validation error.

mod support;

use std::io::Write;
use std::path::{Path, PathBuf};

use enap::automata::SymbolIdx;
use enap::io::dataset::Dataset;
use enap::io::{IoError, Location};
use ndarray::{arr1, arr2, Array1, Array2};
use ndarray_npy::NpzWriter;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/datasets").join(name)
}

fn read_err(name: &str) -> IoError {
    Dataset::read(fixture(name)).expect_err("the fixture is invalid")
}

fn at(e: &IoError) -> (String, Option<usize>) {
    match e.location() {
        Location::Episode { episode, step, .. } => (episode.clone(), *step),
        other => panic!("expected an episode location, got {other:?} ({e})"),
    }
}

#[test]
fn good_jsonl_reads_columns_in_order() {
    let d = Dataset::read(fixture("good.jsonl")).unwrap();
    assert_eq!(d.num_episodes(), 2);
    assert_eq!(d.num_steps(), 3);
    assert_eq!(d.action_dim(), 2);
    assert_eq!(d.inputs().symbols(), &["c0".to_string(), "c4".to_string()]);
    assert_eq!(d.symbols().unwrap(), &[SymbolIdx(0), SymbolIdx(1), SymbolIdx(1)]);
    assert_eq!(d.action(2), &[1.0, 0.0]);
    assert_eq!(d.episode(1).id(), "ep1");
    assert_eq!(d.embeddings().unwrap().row(1), &[0.0, 1.0]);
    assert_eq!(d.locate(2), (1, 0));
    // Writing and reading back gives the same dataset.
    let dir = support::TempDir::new("ds");
    let p = dir.join("round.jsonl");
    d.write_jsonl(&p).unwrap();
    let back = Dataset::read(&p).unwrap();
    assert_eq!(back.to_episodes(), d.to_episodes());
}

#[test]
fn nan_names_episode_and_step() {
    let e = read_err("nan.jsonl");
    assert_eq!(at(&e), ("ep1".into(), Some(1)));
    assert_eq!(e.message(), "`action[0]` is NaN: expected a finite number");
    assert!(e.to_string().contains("nan.jsonl:2: episode ep1, step 1: "), "{e}");
}

#[test]
fn infinity_in_embedding_is_reported() {
    let e = read_err("infinity.jsonl");
    assert_eq!(at(&e), ("ep0".into(), Some(0)));
    assert!(e.message().contains("embedding[0]"), "{e}");
}

#[test]
fn ragged_actions_name_the_step_and_the_first_shape() {
    let e = read_err("ragged.jsonl");
    assert_eq!(at(&e), ("ep1".into(), Some(2)));
    assert!(e.message().contains("action has 3 dimensions, expected 2 (as in episode ep0, step 0)"), "{e}");
}

#[test]
fn missing_action_is_reported() {
    // The fixture misspells `action`: an unknown field is an error, not silently dropped data.
    let e = read_err("missing_action.jsonl");
    assert_eq!(at(&e), ("ep0".into(), Some(1)));
    assert!(e.message().contains("unknown field `actoin`: a step has `input`, `output`, `action`"), "{e}");
    let text = "{\"id\": \"e\", \"steps\": [{\"input\": \"a\", \"action\": [0.0]}, {\"input\": \"a\"}]}\n";
    let e = enap::io::dataset::parse_jsonl(text, "m.jsonl").unwrap_err();
    assert_eq!(e.to_string(), "m.jsonl:1: episode e, step 1: missing field `action`");
}

#[test]
fn missing_steps_is_reported() {
    let e = read_err("missing_steps.jsonl");
    assert_eq!(at(&e), ("ep1".into(), None));
    assert!(e.message().contains("missing field `steps`"), "{e}");
}

#[test]
fn missing_input_is_reported() {
    let e = read_err("missing_input.jsonl");
    assert_eq!(at(&e), ("ep0".into(), Some(1)));
    assert!(e.message().contains("missing field `input` (or `features`)"), "{e}");
}

#[test]
fn empty_episode_is_reported() {
    let e = read_err("empty_episode.jsonl");
    assert_eq!(at(&e), ("ep7".into(), None));
    assert!(e.message().contains("no steps"), "{e}");
}

#[test]
fn empty_dataset_is_reported() {
    let e = read_err("empty.jsonl");
    assert_eq!(e.location(), &Location::File);
    assert!(e.message().contains("no episodes"), "{e}");
}

#[test]
fn bad_json_names_line_and_column() {
    let e = read_err("bad_json.jsonl");
    assert!(matches!(e.location(), Location::Line { line: 2, column } if *column > 0), "{e}");
}

#[test]
fn missing_file_is_an_error_not_a_panic() {
    let e = read_err("does-not-exist.jsonl");
    assert!(e.message().contains("cannot read"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// .npz

struct Npz {
    actions: Option<Array2<f64>>,
    inputs: Option<Array1<i64>>,
    names: Option<Vec<&'static str>>,
    embeddings: Option<Array2<f32>>,
    starts: Option<Array1<i64>>,
}

fn good_npz() -> Npz {
    Npz {
        actions: Some(arr2(&[[0.0, 1.0], [1.0, 0.0], [0.5, 0.5], [0.0, 0.0]])),
        inputs: Some(arr1(&[0, 1, 0, 2])),
        names: Some(vec!["c0", "c4", "c15"]),
        embeddings: Some(arr2(&[[1.0f32, 0.0], [0.0, 1.0], [1.0, 1.0], [2.0, 0.0]])),
        starts: Some(arr1(&[0, 2])),
    }
}

fn write_npz(dir: &support::TempDir, name: &str, z: &Npz) -> PathBuf {
    let p = dir.join(name);
    let f = std::fs::File::create(&p).unwrap();
    let mut w = NpzWriter::new(f);
    if let Some(a) = &z.actions {
        w.add_array("actions", a).unwrap();
    }
    if let Some(a) = &z.inputs {
        w.add_array("inputs", a).unwrap();
    }
    if let Some(a) = &z.embeddings {
        w.add_array("embeddings", a).unwrap();
    }
    if let Some(a) = &z.starts {
        w.add_array("episode_starts", a).unwrap();
    }
    w.finish().unwrap();
    if let Some(names) = &z.names {
        // Append the string array to the archive (ndarray-npy writes numbers only).
        let f = std::fs::OpenOptions::new().read(true).write(true).open(&p).unwrap();
        let mut zw = zip::ZipWriter::new_append(f).unwrap();
        zw.start_file("input_names.npy", zip::write::SimpleFileOptions::default()).unwrap();
        zw.write_all(&enap::io::dataset::npy_string_bytes(names)).unwrap();
        zw.finish().unwrap();
    }
    p
}

#[test]
fn good_npz_reads_with_names_and_embeddings() {
    let dir = support::TempDir::new("npz");
    let p = write_npz(&dir, "good.npz", &good_npz());
    let d = Dataset::read(&p).unwrap();
    assert_eq!(d.num_episodes(), 2);
    assert_eq!(d.num_steps(), 4);
    assert_eq!(d.episode_range(1), 2..4);
    assert_eq!(d.inputs().symbols(), &["c0".to_string(), "c4".into(), "c15".into()]);
    assert_eq!(d.symbols().unwrap()[3], SymbolIdx(2));
    assert_eq!(d.action(1), &[1.0, 0.0]);
    assert_eq!(d.embeddings().unwrap().row(2), &[1.0, 1.0]);
    assert_eq!(d.episode(0).id(), "0");
}

#[test]
fn npz_without_names_uses_ids() {
    let dir = support::TempDir::new("npz");
    let p = write_npz(&dir, "nonames.npz", &Npz { names: None, ..good_npz() });
    let d = Dataset::read(&p).unwrap();
    assert_eq!(d.inputs().symbols(), &["0".to_string(), "1".into(), "2".into()]);
}

#[test]
fn npz_unknown_symbol_names_episode_and_step() {
    let dir = support::TempDir::new("npz");
    let p = write_npz(&dir, "unknown.npz", &Npz { inputs: Some(arr1(&[0, 1, 0, 3])), ..good_npz() });
    let e = Dataset::read(&p).unwrap_err();
    assert_eq!(at(&e), ("1".into(), Some(1)));
    assert!(e.message().contains("unknown symbol 3: `input_names` has 3 names"), "{e}");
}

#[test]
fn npz_negative_symbol_is_unknown() {
    let dir = support::TempDir::new("npz");
    let p = write_npz(&dir, "negative.npz", &Npz { inputs: Some(arr1(&[0, -1, 0, 0])), names: None, ..good_npz() });
    let e = Dataset::read(&p).unwrap_err();
    assert_eq!(at(&e), ("0".into(), Some(1)));
}

#[test]
fn npz_nan_action_names_episode_and_step() {
    let dir = support::TempDir::new("npz");
    let mut z = good_npz();
    z.actions.as_mut().unwrap()[[2, 1]] = f64::NAN;
    let p = write_npz(&dir, "nan.npz", &z);
    let e = Dataset::read(&p).unwrap_err();
    assert_eq!(at(&e), ("1".into(), Some(0)));
    assert_eq!(e.message(), "`action[1]` is NaN: expected a finite number");
}

#[test]
fn npz_inf_embedding_is_reported() {
    let dir = support::TempDir::new("npz");
    let mut z = good_npz();
    z.embeddings.as_mut().unwrap()[[3, 0]] = f32::INFINITY;
    let e = Dataset::read(write_npz(&dir, "inf.npz", &z)).unwrap_err();
    assert_eq!(at(&e), ("1".into(), Some(1)));
}

#[test]
fn npz_empty_episode_is_reported() {
    let dir = support::TempDir::new("npz");
    let p = write_npz(&dir, "emptyep.npz", &Npz { starts: Some(arr1(&[0, 2, 2])), ..good_npz() });
    let e = Dataset::read(&p).unwrap_err();
    assert_eq!(at(&e), ("1".into(), None));
    assert!(e.message().contains("no steps"), "{e}");
}

#[test]
fn npz_missing_actions_is_reported() {
    let dir = support::TempDir::new("npz");
    let e = Dataset::read(write_npz(&dir, "noactions.npz", &Npz { actions: None, ..good_npz() })).unwrap_err();
    assert_eq!(e.location(), &Location::File);
    assert!(e.message().contains("missing array `actions`"), "{e}");
}

#[test]
fn npz_missing_episode_starts_is_reported() {
    let dir = support::TempDir::new("npz");
    let e = Dataset::read(write_npz(&dir, "nostarts.npz", &Npz { starts: None, ..good_npz() })).unwrap_err();
    assert!(e.message().contains("missing array `episode_starts`"), "{e}");
}

#[test]
fn npz_missing_inputs_and_features_is_reported() {
    let dir = support::TempDir::new("npz");
    let e =
        Dataset::read(write_npz(&dir, "noinputs.npz", &Npz { inputs: None, names: None, ..good_npz() })).unwrap_err();
    assert!(e.message().contains("missing array `inputs`"), "{e}");
}

#[test]
fn npz_ragged_rows_are_reported() {
    let dir = support::TempDir::new("npz");
    let p = write_npz(&dir, "ragged.npz", &Npz { inputs: Some(arr1(&[0, 1, 0])), ..good_npz() });
    let e = Dataset::read(&p).unwrap_err();
    assert!(e.message().contains("`inputs` has 3 entries, `actions` has 4 rows"), "{e}");
}

#[test]
fn npz_empty_dataset_is_reported() {
    let dir = support::TempDir::new("npz");
    let z = Npz {
        actions: Some(Array2::zeros((0, 2))),
        inputs: Some(Array1::zeros(0)),
        names: None,
        embeddings: None,
        starts: Some(Array1::zeros(0)),
    };
    let e = Dataset::read(write_npz(&dir, "empty.npz", &z)).unwrap_err();
    assert!(e.message().contains("no episodes"), "{e}");
}
