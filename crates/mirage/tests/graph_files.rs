//! Every graph test in tests/graphs/ and every example in graphs/, on both backends.

use mirage::Registry;
use mirage::backend::Backends;
use mirage::testing::{collect_test_files, run_test_file};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run_all(dir: &str) -> usize {
    let files = collect_test_files(&root().join(dir));
    assert!(!files.is_empty(), "no graph files under {dir}");
    let mut backends = Backends::new(Registry::with_builtins());
    let mut failures = Vec::new();
    for f in &files {
        let outcome = run_test_file(f, &mut backends, false);
        // The measured errors, to set bounds from (`--nocapture`).
        for m in &outcome.measured {
            println!("{}: {m}", f.strip_prefix(root()).unwrap_or(f).display());
        }
        if !outcome.passed() {
            failures.push(format!("{}:\n  {}", outcome.name, outcome.failures.join("\n  ")));
        }
    }
    assert!(failures.is_empty(), "{} of {} graph files failed:\n{}", failures.len(), files.len(), failures.join("\n"));
    files.len()
}

#[test]
fn graph_tests_pass_on_both_backends() {
    run_all("tests/graphs");
}

#[test]
fn examples_agree_on_both_backends() {
    run_all("graphs");
}

#[test]
fn at_least_25_bad_graphs_give_located_errors() {
    let bad = collect_test_files(&root().join("tests/graphs/bad"));
    let located = bad
        .iter()
        .filter(|f| std::fs::read_to_string(f).is_ok_and(|t| t.contains("Error(") && t.contains("at: (")))
        .count();
    assert!(located >= 25, "only {located} bad graphs state the line and column of their error");
}
