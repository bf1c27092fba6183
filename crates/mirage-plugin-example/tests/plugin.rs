//! The plugin's node kind runs in a graph on both backends, registered from outside mirage.

use mirage::Registry;
use mirage::backend::Backends;
use mirage::testing::run_test_file;
use std::path::Path;

#[test]
fn the_plugin_node_runs_in_a_graph_on_both_backends() {
    let mut registry = Registry::with_builtins();
    registry.register(mirage_plugin_example::invert()).unwrap();
    let mut backends = Backends::new(registry);
    let outcome = run_test_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/graphs/invert.ron"), &mut backends, false);
    assert!(outcome.passed(), "{:?}", outcome.failures);
}

#[test]
fn without_the_plugin_the_kind_is_unknown() {
    let mut backends = Backends::new(Registry::with_builtins());
    let outcome = run_test_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/graphs/invert.ron"), &mut backends, false);
    assert!(outcome.failures.iter().any(|f| f.contains("unknown node kind `Invert`")), "{:?}", outcome.failures);
}

#[test]
fn registering_twice_is_refused() {
    let mut registry = Registry::with_builtins();
    registry.register(mirage_plugin_example::invert()).unwrap();
    assert!(registry.register(mirage_plugin_example::invert()).is_err());
}
