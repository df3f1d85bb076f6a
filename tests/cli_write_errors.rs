//! Where a command writes a model: an extension enap cannot write is bad input (exit 2), a
//! write that fails is a failure (exit 3), the same for every command.

mod support;

const MISSING_DIR: &str = "/nonexistent-enap-dir/model";

#[test]
fn every_writer_tells_bad_extensions_from_failed_writes() {
    let random = ["random", "--type", "mealy", "--states", "3", "--inputs", "2", "--outputs", "2", "--seed", "1", "-o"];
    let minimize = ["minimize", "examples/models/tcp_linux_client.dot", "-o"];
    let learn_pmm = ["learn", "pmm", "--data", "examples/data/frozenlake.jsonl", "--encoder", "window:1", "--out"];
    let alergia = ["learn", "alergia", "--data", "examples/data/frozenlake.jsonl", "--out"];
    for cmd in [&random[..], &minimize[..], &learn_pmm[..], &alergia[..]] {
        let (code, _, err) = support::run_enap_in(support::root(), &[cmd, &["model.txt"]].concat());
        assert_eq!(code, 2, "{cmd:?}: {err}");
        assert!(err.contains("model.txt: unknown file extension"), "{cmd:?}: {err}");
        let target = format!("{MISSING_DIR}.json");
        let (code, _, err) = support::run_enap_in(support::root(), &[cmd, &[target.as_str()]].concat());
        assert_eq!(code, 3, "{cmd:?}: {err}");
        assert!(err.contains("cannot write the file"), "{cmd:?}: {err}");
    }
}
