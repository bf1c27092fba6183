//! The README stays true: every code block and command in it is checked against the program.
//!
//! - A `ron` block whose first line is `// PATH` is an excerpt of that file of the repository:
//!   its lines appear there in order (a `...` line stands for lines left out). Any other `ron`
//!   block is a whole graph (`Graph(…)`) that must load.
//! - A `sh` block's `cargo run -p mirage -- ARGS` and `mirage ARGS` lines run with this build's
//!   binary and must succeed (`--out DIR` goes to a temporary folder); `cargo xtask …` lines are
//!   the test runner itself or long jobs and are only checked to name an xtask command.
//! - A plain block is a transcript beginning `$ mirage ARGS`: the command runs, and each further
//!   line appears in what it printed (stdout, then stderr), in order; `...` stands for lines left
//!   out.
//! - A block of any other language fails the test: each kind of block has its check.
//! - A `rust` block whose first line is `// PATH.rs` is an excerpt of that file, as for `ron`;
//!   any other appears, line for line, in a Rust file of the repository, doc tests included: all
//!   of them compiled (the library example is `examples/render.rs`, also run as a doc test).
//! - Every inline `` `mirage …` `` command is one the command line accepts (its subcommand, flags
//!   and values), placeholders (`GRAPH`, `T`) and usage brackets aside.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

struct Block {
    info: String,
    /// 1-based line of the opening fence.
    line: usize,
    text: Vec<String>,
}

fn blocks(readme: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, line) in readme.lines().enumerate() {
        match (&mut open, line.strip_prefix("```")) {
            (None, Some(info)) => open = Some(Block { info: info.trim().to_string(), line: i + 1, text: Vec::new() }),
            (Some(_), Some(_)) => out.push(open.take().expect("open")),
            (Some(b), None) => b.text.push(line.to_string()),
            (None, None) => {}
        }
    }
    assert!(open.is_none(), "README: a code block is never closed");
    out
}

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).expect("README.md")
}

/// `wanted` (with `...` lines skipped) appears in `have` in order, each line trimmed at the end.
fn in_order(wanted: &[String], have: &str) -> Result<(), String> {
    let mut lines = have.lines().map(str::trim_end);
    for w in wanted.iter().map(|w| w.trim_end()).filter(|w| w.trim() != "...") {
        if !lines.any(|l| l == w) {
            return Err(format!("line not found (in order): `{w}`"));
        }
    }
    Ok(())
}

fn mirage(args: &[String], out: &Path) -> std::process::Output {
    // `--out DIR` into a temporary folder, so that the test writes nothing into the tree.
    let mut args = args.to_vec();
    if let Some(i) = args.iter().position(|a| a == "--out") {
        args[i + 1] = out.display().to_string();
    }
    Command::new(env!("CARGO_BIN_EXE_mirage")).args(&args).current_dir(root()).env("NO_COLOR", "1").output().expect("runs mirage")
}

/// A shell line's words; quotes (`'…'`) group.
fn words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '\'' => quoted = !quoted,
            ' ' if !quoted => {
                if !word.is_empty() {
                    out.push(std::mem::take(&mut word));
                }
            }
            c => word.push(c),
        }
    }
    if !word.is_empty() {
        out.push(word);
    }
    out
}

#[test]
fn ron_blocks_are_real_files_or_graphs_that_load() {
    let registry = mirage::Registry::with_builtins();
    let mut checked = 0;
    for b in blocks(&readme()).iter().filter(|b| b.info == "ron") {
        let first = b.text.first().map(String::as_str).unwrap_or_default();
        if let Some(path) = first.strip_prefix("// ") {
            let file = std::fs::read_to_string(root().join(path.trim())).unwrap_or_else(|e| panic!("README:{}: `{path}`: {e}", b.line));
            in_order(&b.text[1..], &file).unwrap_or_else(|e| panic!("README:{}: not an excerpt of {path}: {e}", b.line));
        } else {
            let text = b.text.join("\n");
            assert!(text.trim_start().starts_with("Graph("), "README:{}: a ron block is a graph or names the file it shows", b.line);
            mirage::load_text(format!("README.md:{}", b.line), text, &registry).unwrap_or_else(|e| panic!("README:{}: {e}", b.line));
        }
        checked += 1;
    }
    assert!(checked >= 3, "the README's RON examples were not found ({checked})");
}

#[test]
fn shell_commands_run() {
    let xtask = std::fs::read_to_string(root().join("crates/xtask/src/main.rs")).expect("xtask source");
    let out = tempfile::tempdir().expect("temporary folder");
    let mut ran = 0;
    for b in blocks(&readme()).iter().filter(|b| b.info == "sh") {
        for line in b.text.iter().map(|l| l.trim()).filter(|l| !l.is_empty() && !l.starts_with('#')) {
            let w = words(line);
            let args: Vec<String> = match w.iter().map(String::as_str).collect::<Vec<_>>()[..] {
                ["cargo", "run", "-p", "mirage", "--", ..] => w[5..].to_vec(),
                ["mirage", ..] => w[1..].to_vec(),
                ["cargo", "xtask", command, ..] => {
                    assert!(xtask.contains(&format!("\"{command}\"")), "README:{}: `cargo xtask {command}` is no xtask command", b.line);
                    continue;
                }
                _ => panic!("README:{}: `{line}`: the README test does not know how to check this command", b.line),
            };
            let output = mirage(&args, out.path());
            assert!(output.status.success(), "README:{}: `{line}` failed:\n{}", b.line, String::from_utf8_lossy(&output.stderr));
            ran += 1;
        }
    }
    assert!(ran >= 1, "the README's run command was not found");
}

#[test]
fn transcripts_are_what_the_commands_print() {
    let out = tempfile::tempdir().expect("temporary folder");
    let mut checked = 0;
    for b in blocks(&readme()).iter().filter(|b| b.info.is_empty()) {
        let command = b.text.first().and_then(|l| l.strip_prefix("$ mirage ")).unwrap_or_else(|| panic!("README:{}: a plain block is a transcript beginning `$ mirage …` (a block of another kind names its language)", b.line));
        let output = mirage(&words(command), out.path());
        let printed = format!("{}{}", String::from_utf8_lossy(&output.stdout), String::from_utf8_lossy(&output.stderr));
        in_order(&b.text[1..], &printed).unwrap_or_else(|e| panic!("README:{}: `mirage {command}` printed otherwise: {e}\n{printed}", b.line));
        checked += 1;
    }
    assert!(checked >= 3, "the README's transcripts were not found ({checked})");
}

#[test]
fn every_block_is_of_a_kind_this_test_checks() {
    for b in blocks(&readme()) {
        assert!(["", "ron", "sh", "rust"].contains(&b.info.as_str()), "README:{}: a `{}` block, which no check here covers", b.line, b.info);
    }
}

/// Every `.rs` file under `dir`, recursively.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        if path.is_dir() && path.file_name().is_some_and(|n| n != "target") {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// A Rust line as compiled code holds it: trimmed, and a doc test's line without its `//! ` or
/// `/// ` (doc tests are compiled too).
fn code_line(line: &str) -> String {
    let line = line.trim();
    line.strip_prefix("//! ").or_else(|| line.strip_prefix("/// ")).unwrap_or(line).trim().to_string()
}

#[test]
fn rust_blocks_are_compiled_code() {
    let mut files = Vec::new();
    rust_files(&root().join("crates"), &mut files);
    let sources: Vec<Vec<String>> = files.iter().map(|f| std::fs::read_to_string(f).unwrap_or_default().lines().map(code_line).collect()).collect();
    let mut checked = 0;
    for b in blocks(&readme()).iter().filter(|b| b.info == "rust") {
        let first = b.text.first().map(String::as_str).unwrap_or_default();
        if let Some(path) = first.strip_prefix("// ").filter(|p| p.ends_with(".rs")) {
            let file = std::fs::read_to_string(root().join(path.trim())).unwrap_or_else(|e| panic!("README:{}: `{path}`: {e}", b.line));
            in_order(&b.text[1..], &file).unwrap_or_else(|e| panic!("README:{}: not an excerpt of {path}: {e}", b.line));
        } else {
            let wanted: Vec<String> = b.text.iter().map(|l| code_line(l)).collect();
            let found = sources.iter().any(|lines| lines.windows(wanted.len()).any(|w| w == wanted.as_slice()));
            assert!(found, "README:{}: this Rust block is in no Rust file of the repository:\n{}", b.line, b.text.join("\n"));
        }
        checked += 1;
    }
    assert!(checked >= 3, "the README's Rust examples were not found ({checked})");
}

/// `GRAPH`, `FILE.svg`, `A..B`, `T`: a word that stands for what the user gives.
fn is_placeholder(word: &str) -> bool {
    let upper: Vec<bool> = word.chars().map(|c| c.is_ascii_uppercase()).collect();
    upper == [true] || upper.windows(2).any(|w| w == [true, true]) || word.contains("..")
}

#[test]
fn inline_commands_parse() {
    let readme = readme();
    let mut checked = 0;
    for span in readme.split('`').skip(1).step_by(2) {
        let Some(rest) = span.strip_prefix("mirage ") else { continue };
        // Usage lines (`[--backend cpu|gpu]`, `FILE…`) and placeholders are syntax, not commands.
        if rest.contains(['[', '|', '…', '<']) || rest.split(' ').any(is_placeholder) {
            continue;
        }
        let w = words(rest);
        let args: Vec<&str> = w.iter().map(String::as_str).collect();
        mirage::cli::parse_command_line(&args, true).unwrap_or_else(|e| panic!("README: `mirage {rest}` is not a command mirage accepts:\n{e}"));
        checked += 1;
    }
    assert!(checked >= 20, "the README's inline commands were not found ({checked})");
}

#[test]
fn every_node_kind_is_in_the_technique_table() {
    let readme = readme();
    let registry = mirage::Registry::with_builtins();
    for kind in registry.specs.kinds() {
        assert!(readme.contains(&format!("`{kind}`")), "README: the node kind `{kind}` is not mentioned (the table at the top lists every kind)");
    }
}

#[test]
fn every_crate_and_chart_is_in_the_readme() {
    let readme = readme();
    for entry in std::fs::read_dir(root().join("crates")).unwrap().flatten().filter(|e| e.path().join("Cargo.toml").exists()) {
        let name = entry.file_name().to_string_lossy().into_owned();
        assert!(readme.contains(&format!("| `{name}` |")), "README: the crate `{name}` is not in the crate table");
    }
    let charts = mirage::cli::chart_names();
    assert!(charts.len() > 10, "{charts:?}");
    for chart in charts {
        assert!(readme.contains(&format!("`mirage chart {chart}`")) || readme.contains(&format!("|{chart}|")) || readme.contains(&format!(" {chart}|")), "README: the chart `{chart}` is not listed");
    }
}

#[test]
fn the_readme_cites_nothing_a_user_cannot_open() {
    let readme = readme();
    for (i, line) in readme.lines().enumerate() {
        let lower = line.to_lowercase();
        assert!(!lower.contains("design.md"), "README:{}: cites DESIGN.md, which is not in the repository", i + 1);
        let cites_issue = lower.match_indices("issue ").any(|(at, m)| lower[at + m.len()..].starts_with(|c: char| c.is_ascii_digit()));
        assert!(!cites_issue, "README:{}: cites an issue number, which means nothing to a user: {line}", i + 1);
    }
}
