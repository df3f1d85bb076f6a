//! Keeps the book's CLI reference (`book/src/cli.md`) in step with the code.
//!
//! The page has one section per command, a hand-written introduction, then the command's
//! `--help` text in a block opened by a marker line such as `<!-- help: enap learn active -->`.
//! These tests render every command's `--help` with clap (at the fixed width the binary caps
//! itself to) and compare each block byte for byte; they also check that the binary prints the
//! same text. `ENAP_UPDATE_CLI_DOC=1 cargo test --test cli_reference` rewrites the blocks and
//! leaves the introductions alone.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::process::Command;

use clap::CommandFactory;
use enap::cli::{Cli, HELP_WIDTH};

const UPDATE_VAR: &str = "ENAP_UPDATE_CLI_DOC";
const UPDATE_HINT: &str = "ENAP_UPDATE_CLI_DOC=1 cargo test --test cli_reference";
const MARKER_OPEN: &str = "<!-- help: ";
const MARKER_CLOSE: &str = " -->";
const FENCE_OPEN: &str = "```text";
const FENCE_CLOSE: &str = "```";

fn page_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("book/src/cli.md")
}

/// Every command ("enap", "enap learn", "enap learn active", ...) with its `--help` text, in
/// the order of the command tree. clap's own `help` subcommands are left out.
fn help_texts() -> Vec<(String, String)> {
    let mut root = Cli::command();
    root.build();
    let mut names = Vec::new();
    collect(&root, "enap".to_string(), &mut names);
    names.into_iter().map(|name| (name.clone(), render_help(&name))).collect()
}

fn collect(cmd: &clap::Command, name: String, out: &mut Vec<String>) {
    out.push(name.clone());
    for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
        collect(sub, format!("{name} {}", sub.get_name()), out);
    }
}

/// What `COMMAND --help` prints, through clap's own parser (which picks the long or the short
/// form as the binary does), at the binary's widest.
fn render_help(command: &str) -> String {
    let args = command.split(' ').chain(["--help"]);
    let err = Cli::command().term_width(HELP_WIDTH).try_get_matches_from(args).expect_err("--help stops parsing");
    assert_eq!(err.kind(), clap::error::ErrorKind::DisplayHelp, "{command} --help");
    err.render().to_string()
}

/// One generated block of the page: the command it shows and the byte range of its text.
#[derive(Debug)]
struct Block {
    command: String,
    /// Line number of the marker (1-based), for messages.
    line: usize,
    text: std::ops::Range<usize>,
}

/// Finds the generated blocks; a marker that is not followed by a ```text block is an error.
fn parse_blocks(page: &str) -> Result<Vec<Block>, String> {
    let mut blocks = Vec::new();
    let mut offset = 0;
    let mut lines = page.split_inclusive('\n').enumerate().peekable();
    while let Some((i, line)) = lines.next() {
        offset += line.len();
        let Some(rest) = line.trim_end().strip_prefix(MARKER_OPEN) else { continue };
        let Some(command) = rest.strip_suffix(MARKER_CLOSE) else {
            return Err(format!("cli.md:{}: a help marker must end with `{MARKER_CLOSE}`", i + 1));
        };
        match lines.next() {
            Some((_, fence)) if fence.trim_end() == FENCE_OPEN => offset += fence.len(),
            _ => {
                return Err(format!(
                    "cli.md:{}: `{command}`: the marker must be followed by a {FENCE_OPEN} line",
                    i + 1
                ))
            }
        }
        let start = offset;
        loop {
            match lines.next() {
                Some((_, l)) if l.trim_end() == FENCE_CLOSE => {
                    blocks.push(Block { command: command.to_string(), line: i + 1, text: start..offset });
                    offset += l.len();
                    break;
                }
                Some((_, l)) => offset += l.len(),
                None => return Err(format!("cli.md:{}: `{command}`: the {FENCE_OPEN} block is not closed", i + 1)),
            }
        }
    }
    Ok(blocks)
}

/// The page with every block's text replaced by the command's current help.
fn rewrite(page: &str, blocks: &[Block], helps: &BTreeMap<String, String>) -> String {
    let mut out = String::with_capacity(page.len());
    let mut at = 0;
    for b in blocks {
        out.push_str(&page[at..b.text.start]);
        out.push_str(helps.get(&b.command).map_or(&page[b.text.clone()], String::as_str));
        at = b.text.end;
    }
    out.push_str(&page[at..]);
    out
}

#[test]
fn every_help_block_matches_the_command() {
    let helps: BTreeMap<String, String> = help_texts().into_iter().collect();
    let path = page_path();
    let page = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let blocks = parse_blocks(&page).unwrap_or_else(|e| panic!("{e}"));

    let mut problems = Vec::new();
    let mut seen = BTreeSet::new();
    for b in &blocks {
        if !seen.insert(b.command.as_str()) {
            problems.push(format!("cli.md:{}: `{}` has a second help block", b.line, b.command));
        }
        if !helps.contains_key(&b.command) {
            problems.push(format!(
                "cli.md:{}: `{}` is not an enap command (any more): remove its section",
                b.line, b.command
            ));
        }
    }
    for command in helps.keys().filter(|c| !seen.contains(c.as_str())) {
        problems.push(format!(
            "`{command}` has no section: add a heading, an introduction and the lines\n{MARKER_OPEN}{command}{MARKER_CLOSE}\n\
             {FENCE_OPEN}\n{FENCE_CLOSE}\nthen run `{UPDATE_HINT}`"
        ));
    }
    assert!(problems.is_empty(), "book/src/cli.md is out of step with the CLI:\n{}", problems.join("\n"));

    let stale: Vec<&Block> = blocks.iter().filter(|b| page[b.text.clone()] != helps[&b.command]).collect();
    if stale.is_empty() {
        return;
    }
    if std::env::var_os(UPDATE_VAR).is_some_and(|v| v == "1") {
        std::fs::write(&path, rewrite(&page, &blocks, &helps)).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        eprintln!("rewrote the help blocks of {} in {}", stale.len(), path.display());
        return;
    }
    let report: Vec<String> = stale
        .iter()
        .map(|b| {
            format!(
                "cli.md:{}: `{} --help` differs:\n{}",
                b.line,
                b.command,
                first_difference(&page[b.text.clone()], &helps[&b.command])
            )
        })
        .collect();
    panic!(
        "{}\n\nThe book's help blocks are generated: run `{UPDATE_HINT}` to rewrite them (the introductions stay as they are).",
        report.join("\n")
    );
}

/// The first line where the book and the command disagree, with both versions.
fn first_difference(book: &str, actual: &str) -> String {
    let (b, a): (Vec<&str>, Vec<&str>) = (book.lines().collect(), actual.lines().collect());
    let n = (0..b.len().max(a.len())).find(|&i| b.get(i) != a.get(i)).unwrap_or(0);
    format!(
        "  line {}:\n    book:    {:?}\n    command: {:?}",
        n + 1,
        b.get(n).copied().unwrap_or("<end of block>"),
        a.get(n).copied().unwrap_or("<end of help>")
    )
}

/// The binary caps its help at `HELP_WIDTH` columns, so even with a wide `COLUMNS` it prints
/// exactly what the book shows.
#[test]
fn the_binary_prints_the_rendered_help() {
    for (command, expected) in help_texts() {
        let args: Vec<&str> = command.split(' ').skip(1).chain(["--help"]).collect();
        let out = Command::new(env!("CARGO_BIN_EXE_enap"))
            .args(&args)
            .env("COLUMNS", "200")
            .output()
            .expect("the enap binary runs");
        assert_eq!(out.status.code(), Some(0), "{command} --help");
        assert_eq!(String::from_utf8_lossy(&out.stdout), expected, "{command} --help");
    }
}

#[test]
fn rewriting_replaces_only_the_blocks() {
    let page = "# T\n\nIntro of a.\n\n<!-- help: enap a -->\n```text\nold\n```\n\nIntro of b.\n<!-- help: enap b -->\n```text\n```\nEnd.\n";
    let blocks = parse_blocks(page).unwrap();
    assert_eq!(
        blocks.iter().map(|b| (b.command.as_str(), b.line)).collect::<Vec<_>>(),
        [("enap a", 5), ("enap b", 11)]
    );
    let helps =
        BTreeMap::from([("enap a".to_string(), "new\ntext\n".to_string()), ("enap b".to_string(), "B\n".to_string())]);
    assert_eq!(
        rewrite(page, &blocks, &helps),
        "# T\n\nIntro of a.\n\n<!-- help: enap a -->\n```text\nnew\ntext\n```\n\nIntro of b.\n<!-- help: enap b -->\n```text\nB\n```\nEnd.\n"
    );
    assert!(parse_blocks("<!-- help: enap a -->\nno fence\n").unwrap_err().contains("followed by"));
    assert!(parse_blocks("<!-- help: enap a -->\n```text\nnever closed\n").unwrap_err().contains("not closed"));
}
