//! The README's and the tutorials' commands run as written, with the exit code each promises.
//!
//! Every ```` ```sh ```` block of the pages in [`PAGES`] is run, page by page in one shell, from
//! an empty checkout-like folder (the repository's `examples/`, `specs/` and `tests/data/` linked
//! into it, nothing else), with the `enap` built for these tests first on the `PATH`. A command
//! (a line, with `\` continuations) must exit 0 unless its comment says `# exits N`.
//! `cargo run --example NAME -- ARGS` runs the example's binary that `cargo test` built (with
//! `cargo test --test book_commands` alone, build them first: `cargo build --examples`); other
//! `cargo` lines are not run here (they build what runs these tests); `dot` lines are skipped when Graphviz is missing; commands
//! with `--engine smt` run when the tests are built with `--features smt` (`.ci/run` does).
//! A ```` ```text ```` block right after a `sh` block is the output of the block's last command
//! (standard output, then standard error) and must be exactly that;
//! `ENAP_UPDATE_BOOK=1 cargo test --test book_commands` rewrites those blocks from what the
//! commands print (then read the diff).
//!
//! Every ```` ```rust ```` block of the book must be an `{{#include}}` of a file in `examples/`
//! (those are built by `cargo test` and run here, each asserting its result), every
//! repository path a page names must exist, and the exit-status table must be the same in the
//! README, in `enap --help` and in the book.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use support::root;

/// The pages whose commands are run (relative to the repository root).
const PAGES: &[&str] = &[
    "README.md",
    "book/src/quickstart.md",
    "book/src/tutorial-sul.md",
    "book/src/tutorial-protocol.md",
    "book/src/tutorial-robot-logs.md",
    "book/src/troubleshooting.md",
];

/// One command of a page.
#[derive(Debug)]
struct Cmd {
    /// 1-based line of the page where the command starts.
    line: usize,
    text: String,
    expected: i32,
}

/// One `sh` block and the `text` block that follows it, if any.
#[derive(Debug)]
struct Block {
    commands: Vec<Cmd>,
    output: Option<(usize, String)>,
}

/// The fenced blocks of a page: (opening line, info string, body).
fn fences(page: &str) -> Vec<(usize, String, String)> {
    let mut out = Vec::new();
    let mut open: Option<(usize, String, String)> = None;
    for (i, line) in page.lines().enumerate() {
        let t = line.trim_start();
        match &mut open {
            None => {
                if let Some(info) = t.strip_prefix("```") {
                    open = Some((i + 1, info.trim().to_string(), String::new()));
                }
            }
            Some((_, _, body)) => {
                if t.starts_with("```") {
                    out.push(open.take().unwrap());
                } else {
                    body.push_str(line);
                    body.push('\n');
                }
            }
        }
    }
    out
}

/// The `sh` blocks of a page, each with the `text` block that directly follows it.
fn blocks(page: &str) -> Vec<Block> {
    let fs = fences(page);
    let lines: Vec<&str> = page.lines().collect();
    let mut out = Vec::new();
    for (k, (start, info, body)) in fs.iter().enumerate() {
        if info != "sh" {
            continue;
        }
        let mut commands = Vec::new();
        let mut pending: Option<Cmd> = None;
        for (j, raw) in body.lines().enumerate() {
            let line_no = start + 1 + j;
            let (code, comment) = split_comment(raw);
            let cmd = pending.get_or_insert_with(|| Cmd { line: line_no, text: String::new(), expected: 0 });
            if let Some(n) = comment.and_then(expected_exit) {
                cmd.expected = n;
            }
            let code = code.trim_end();
            match code.strip_suffix('\\') {
                Some(head) => {
                    cmd.text.push_str(head);
                    cmd.text.push(' ');
                }
                None => {
                    cmd.text.push_str(code);
                    let done = pending.take().unwrap();
                    if !done.text.trim().is_empty() {
                        commands.push(done);
                    }
                }
            }
        }
        assert!(pending.is_none(), "line {start}: a sh block ends in a `\\` continuation");
        // The text block right after this one (only blank lines between).
        let end = fence_end(&lines, *start);
        let output = fs.get(k + 1).and_then(|(s, info, body)| {
            let between = &lines[end..s - 1];
            (info == "text" && between.iter().all(|l| l.trim().is_empty())).then(|| (*s, body.clone()))
        });
        out.push(Block { commands, output });
    }
    out
}

/// The 0-based index of the line after the closing fence of the block opened at 1-based `start`.
fn fence_end(lines: &[&str], start: usize) -> usize {
    let mut i = start;
    while !lines[i].trim_start().starts_with("```") {
        i += 1;
    }
    i + 1
}

/// Splits a shell line at a `#` comment that is outside quotes and starts a word.
fn split_comment(line: &str) -> (&str, Option<&str>) {
    let (mut single, mut double) = (false, false);
    let mut prev = ' ';
    for (i, c) in line.char_indices() {
        match c {
            '\'' if !double => single = !single,
            '"' if !single => double = !double,
            '#' if !single && !double && prev.is_whitespace() => return (&line[..i], Some(&line[i + 1..])),
            _ => {}
        }
        prev = c;
    }
    (line, None)
}

/// `exits N` in a comment.
fn expected_exit(comment: &str) -> Option<i32> {
    let rest = &comment[comment.find("exits ")? + "exits ".len()..];
    rest.chars().next()?.to_digit(10).map(|d| d as i32)
}

fn has_graphviz() -> bool {
    Command::new("dot").arg("-V").output().is_ok_and(|o| o.status.success())
}

/// Whether a command is run here, or why not.
fn skip_reason(cmd: &str) -> Option<&'static str> {
    let first = cmd.split_whitespace().next().unwrap_or("");
    if first == "cargo" && examples_run(cmd).is_none() {
        return Some("cargo (builds what runs these commands)");
    }
    if first == "dot" && !has_graphviz() {
        return Some("Graphviz is not installed");
    }
    if cmd.contains("--engine smt") && !cfg!(feature = "smt") {
        return Some("needs --features smt");
    }
    None
}

/// The example a `cargo run --example NAME -- ARGS` line runs, and the rest of the line after
/// `--` (the example's arguments, and any comment or redirection).
fn examples_run(cmd: &str) -> Option<(String, String)> {
    let rest = cmd.trim_start().strip_prefix("cargo run")?;
    let words: Vec<&str> = rest.split_whitespace().collect();
    let i = words.iter().position(|w| *w == "--example")?;
    let name = words.get(i + 1)?.to_string();
    let args = rest.split_once(" -- ").map_or(String::new(), |(_, a)| a.to_string());
    Some((name, args))
}

/// A folder that looks like a fresh checkout to the commands: the repository's data linked in.
fn checkout(dir: &support::TempDir) -> PathBuf {
    let co = dir.join("enap");
    std::fs::create_dir_all(&co).unwrap();
    for d in ["examples", "specs", "tests"] {
        #[cfg(unix)]
        std::os::unix::fs::symlink(root().join(d), co.join(d)).unwrap();
        #[cfg(not(unix))]
        panic!("the book tests link folders and need a Unix system ({d})");
    }
    co
}

/// Runs every command of `page`; returns the failures, described.
fn run_page(page: &str) -> Vec<String> {
    let text = std::fs::read_to_string(root().join(page)).unwrap();
    let dir = support::TempDir::new("book");
    let co = checkout(&dir);
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_enap"));
    let path = format!("{}:{}", bin.parent().unwrap().display(), std::env::var("PATH").unwrap_or_default());
    let mut failures = Vec::new();
    let mut updates: Vec<(usize, String)> = Vec::new();
    // The shell keeps its working folder from one command to the next (`cd scratch`).
    let mut cwd = co.clone();
    for block in blocks(&text) {
        let mut last: Option<(String, String)> = None;
        for cmd in &block.commands {
            let mut command = cmd.text.clone();
            if let Some((ex, args)) = examples_run(&cmd.text) {
                let exe = bin.parent().unwrap().join("examples").join(&ex);
                if !root().join("examples").join(format!("{ex}.rs")).is_file() {
                    failures.push(format!("{page}:{}: no example `{ex}`", cmd.line));
                    continue;
                } else if !exe.is_file() {
                    failures.push(format!(
                        "{page}:{}: example `{ex}` is not built (`cargo test` builds it; or `cargo build --examples`)",
                        cmd.line
                    ));
                    continue;
                }
                command = format!("{} {args}", exe.display());
            }
            if let Some(why) = skip_reason(&cmd.text) {
                eprintln!("{page}:{}: skipped ({why}): {}", cmd.line, cmd.text.trim());
                last = None;
                continue;
            }
            // Run the command, then print the folder it ended in (for `cd`).
            let marker = "\u{1}cwd:";
            let script = format!("{command}\nrc=$?\nprintf '{marker}%s' \"$PWD\" >&2\nexit $rc\n");
            let out = Command::new("sh")
                .arg("-c")
                .arg(&script)
                .current_dir(&cwd)
                .env("PATH", &path)
                .env_remove("NO_COLOR")
                .output()
                .expect("sh runs");
            let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
            let mut stderr = String::from_utf8_lossy(&out.stderr).into_owned();
            if let Some(at) = stderr.rfind(marker) {
                cwd = PathBuf::from(&stderr[at + marker.len()..]);
                stderr.truncate(at);
            }
            let code = out.status.code().unwrap_or(-1);
            if code != cmd.expected {
                failures.push(format!(
                    "{page}:{}: `{}` exited {code}, the page says {}\n--- stdout\n{stdout}--- stderr\n{stderr}",
                    cmd.line,
                    cmd.text.trim(),
                    cmd.expected
                ));
            }
            last = Some((stdout, stderr));
        }
        if let (Some((line, shown)), Some((stdout, stderr))) = (&block.output, &last) {
            let printed = format!("{stdout}{stderr}");
            if &printed != shown && std::env::var_os("ENAP_UPDATE_BOOK").is_some() {
                updates.push((*line, printed));
            } else if &printed != shown {
                failures.push(format!(
                    "{page}:{line}: the output shown is not what the command prints\n--- shown\n{shown}--- printed\n{printed}"
                ));
            }
        }
    }
    assert!(cwd.starts_with(dir.path()), "{page}: the commands left the scratch checkout");
    if !updates.is_empty() {
        rewrite_outputs(&root().join(page), &text, &updates);
    }
    failures
}

/// Replaces the bodies of the text blocks opened at the given 1-based lines.
fn rewrite_outputs(path: &Path, text: &str, updates: &[(usize, String)]) {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let mut out = String::new();
    let mut i = 0;
    while i < lines.len() {
        out.push_str(lines[i]);
        if let Some((_, body)) = updates.iter().find(|(l, _)| *l == i + 1) {
            out.push_str(body);
            i += 1;
            while !lines[i].trim_start().starts_with("```") {
                i += 1;
            }
            continue;
        }
        i += 1;
    }
    std::fs::write(path, out).unwrap();
}

fn check_page(page: &str) {
    let failures = run_page(page);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn readme_commands() {
    check_page("README.md");
}

#[test]
fn tutorial_first_steps() {
    check_page("book/src/quickstart.md");
}

#[test]
fn tutorial_learn_your_own_system() {
    check_page("book/src/tutorial-sul.md");
}

#[test]
fn tutorial_check_a_protocol() {
    check_page("book/src/tutorial-protocol.md");
}

#[test]
fn tutorial_robot_logs() {
    check_page("book/src/tutorial-robot-logs.md");
}

#[test]
fn troubleshooting() {
    check_page("book/src/troubleshooting.md");
}

/// Every page of the book, and the README.
fn all_pages() -> Vec<PathBuf> {
    let mut pages: Vec<PathBuf> = std::fs::read_dir(root().join("book/src"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    pages.sort();
    pages.push(root().join("README.md"));
    pages
}

#[test]
fn every_tutorial_page_is_in_the_list_and_the_summary() {
    let summary = std::fs::read_to_string(root().join("book/src/SUMMARY.md")).unwrap();
    for page in PAGES.iter().filter(|p| p.starts_with("book/")) {
        let name = Path::new(page).file_name().unwrap().to_str().unwrap();
        assert!(summary.contains(&format!("({name})")), "SUMMARY.md does not list {name}");
    }
    // A tutorial is a page under the "Tutorials" part: each must be in PAGES, so it is run.
    let tutorials = summary.split("# Tutorials").nth(1).expect("SUMMARY.md has a Tutorials part");
    let tutorials = tutorials.split("\n# ").next().unwrap();
    for name in tutorials.split('(').skip(1).filter_map(|s| s.split(')').next()) {
        assert!(PAGES.contains(&format!("book/src/{name}").as_str()), "tutorial {name} is not run by this test");
    }
}

/// The examples the book includes (`{{#include ../../examples/NAME.rs…}}`), by name.
fn included_examples() -> Vec<String> {
    let mut names = Vec::new();
    for page in all_pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for part in text.split("{{#include ../../examples/").skip(1) {
            if let Some(name) = part.split(['}', ':']).next().and_then(|f| f.strip_suffix(".rs")) {
                names.push(name.to_string());
            }
        }
    }
    names.sort();
    names.dedup();
    names
}

/// Every Rust example the book shows runs (each asserts its own result), from an empty folder.
#[test]
fn the_included_examples_run() {
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_enap"));
    let names = included_examples();
    assert!(names.contains(&"my_sul".to_string()), "{names:?}");
    for name in names {
        let exe = bin.parent().unwrap().join("examples").join(&name);
        assert!(exe.is_file(), "example `{name}` is not built (`cargo test` builds it; or `cargo build --examples`)");
        let dir = support::TempDir::new("book-example");
        let out = Command::new(&exe).current_dir(dir.path()).output().unwrap();
        assert!(out.status.success(), "example `{name}` failed:\n{}", String::from_utf8_lossy(&out.stderr));
    }
}

#[test]
fn rust_blocks_are_included_from_examples() {
    for page in all_pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for (line, info, body) in fences(&text) {
            if !info.starts_with("rust") {
                continue;
            }
            let name = page.display();
            let body = body.trim();
            let inc = body
                .strip_prefix("{{#include ")
                .and_then(|s| s.strip_suffix("}}"))
                .unwrap_or_else(|| panic!("{name}:{line}: a rust block must be one {{{{#include ../../examples/…}}}}"));
            let file = inc.split(':').next().unwrap();
            let target = page.parent().unwrap().join(file);
            assert!(target.is_file(), "{name}:{line}: {file} does not exist");
            let target = target.canonicalize().unwrap();
            assert!(
                target.starts_with(root().join("examples").canonicalize().unwrap()),
                "{name}:{line}: {file} is not in examples/"
            );
        }
    }
}

/// Words that look like files of the repository (`examples/…`, `specs/…`, `tests/data/…`,
/// `benches/reference/…`, `book/src/img/…`).
fn repo_paths(text: &str) -> Vec<String> {
    const ROOTS: &[&str] = &["examples/", "specs/", "tests/data/", "benches/reference/", "img/"];
    let mut out = Vec::new();
    for word in text.split(|c: char| c.is_whitespace() || "`()[]<>\"',;=".contains(c)) {
        // `file:3:31` (a place in a message), `file:10:20}}` (an include's line range).
        let w = word.trim_start_matches("../").trim_start_matches("./");
        let w = w.split(':').next().unwrap().trim_end_matches(['.', '}']);
        if ROOTS.iter().any(|r| w.starts_with(r)) && w.contains('.') && !w.contains('*') && !w.contains('…') {
            out.push(w.to_string());
        }
    }
    out
}

#[test]
fn files_the_pages_name_exist() {
    let mut missing = Vec::new();
    for page in all_pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for p in repo_paths(&text) {
            let base = if p.starts_with("img/") { root().join("book/src") } else { root() };
            if !base.join(&p).exists() {
                missing.push(format!("{}: {p}", page.display()));
            }
        }
    }
    assert!(missing.is_empty(), "files named by the pages but not in the repository:\n{}", missing.join("\n"));
}

#[test]
fn the_exit_status_table_is_the_same_everywhere() {
    let table = enap::cli::EXIT_STATUS;
    let out = support::run_enap(&["--help"]);
    let help = String::from_utf8(out.stdout).unwrap();
    assert!(help.contains(table), "`enap --help` does not end with the exit-status table:\n{help}");
    for page in ["README.md", "book/src/cli.md", "book/src/troubleshooting.md"] {
        let text = std::fs::read_to_string(root().join(page)).unwrap();
        assert!(
            text.contains(&format!("```text\n{table}\n```")),
            "{page} does not show the exit-status table:\n{table}"
        );
    }
}

#[test]
fn the_harness_reads_commands_exit_codes_and_outputs() {
    let page =
        "x\n```sh\nenap a \\\n  --b c   # exits 1: on purpose\necho '# not a comment'\n```\n\n```text\nout\n```\n";
    let b = blocks(page);
    assert_eq!(b.len(), 1);
    assert_eq!(b[0].commands.len(), 2);
    assert_eq!(b[0].commands[0].line, 3);
    assert_eq!(b[0].commands[0].text.split_whitespace().collect::<Vec<_>>(), ["enap", "a", "--b", "c"]);
    assert_eq!(b[0].commands[0].expected, 1);
    assert_eq!(b[0].commands[1].text, "echo '# not a comment'");
    assert_eq!(b[0].commands[1].expected, 0);
    assert_eq!(b[0].output, Some((8, "out\n".to_string())));
    assert_eq!(repo_paths("see `examples/models/x.dot`, ../specs/a.spec."), ["examples/models/x.dot", "specs/a.spec"]);
}
