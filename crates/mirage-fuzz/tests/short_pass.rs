//! A short bounded fuzz pass on every test run: mutants of every graph in the tree, of small
//! images and of OBJ files must be accepted or refused, never panic or hang.

use std::path::Path;

#[test]
fn a_short_pass_finds_nothing() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut fuzzer = mirage_fuzz::Fuzzer::new(&root, 0x5EED).expect("fuzzer");
    assert!(fuzzer.graph_seed_count() > 50, "the corpus holds the tree's graphs: {}", fuzzer.graph_seed_count());
    let findings = fuzzer.run(3000);
    let c = fuzzer.counts;
    assert!(findings.is_empty(), "{findings:#?}");
    // The pass is only worth something if mutants get both answers, and accepted graphs run
    // (most graph mutants fail to parse: a few dozen of 3,000 executions are accepted graphs).
    assert!(c.accepted > 100 && c.rejected > 100 && c.ran >= 10, "{c:?}");
    // The test command runs where there is an adapter (lavapipe without a GPU): some run there.
    assert!(c.ran_gpu >= 2, "{c:?}");
}
