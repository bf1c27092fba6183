//! In-process fuzzing for hostile input. Stable Rust has no coverage-guided fuzzer built in
//! (cargo-fuzz needs nightly), so this is a structure-aware mutator over a seed corpus: every
//! graph and graph test in the tree, and small image and OBJ files it writes itself. Each
//! execution parses, validates and compiles one mutant (or decodes one mutated file) and
//! reports a panic, an execution over the time limit, or a peak allocation over the budget.
//!
//! `cargo xtask fuzz --runs N` runs the `mirage-fuzz` binary; a short bounded pass runs as a
//! test on every change.

pub mod alloc;
pub mod corpus;
pub mod mutate;
pub mod target;

pub use target::{Finding, Fuzzer, Outcome};
