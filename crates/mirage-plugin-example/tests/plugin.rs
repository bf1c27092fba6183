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

#[test]
fn the_plugin_node_fuses_on_the_gpu_from_its_wgsl_function() {
    // The pattern and both Inverts (two copies of the plugin's pixel library, under names of
    // their own) are one pass on the GPU, as on the CPU; the parity test above holds its result.
    let mut registry = Registry::with_builtins();
    registry.register(mirage_plugin_example::invert()).unwrap();
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/graphs/invert.ron")).unwrap();
    let graph = &text[text.find("Graph(").unwrap()..text.find("    expect").unwrap()].trim_end().trim_end_matches(',');
    let plan = mirage::graph::compile_text("invert.ron", graph, Path::new("."), &registry.specs, &Default::default()).unwrap();
    let gpu = mirage::backend::Backend::gpu(&registry).expect("a GPU adapter (lavapipe where there is no GPU)");
    let exec = gpu.prepare(std::sync::Arc::new(plan)).expect("prepares");
    let passes: Vec<Vec<&str>> = exec.plan().fused.iter().map(|p| p.steps.iter().map(|&s| exec.plan().steps[s].node.as_str()).collect()).collect();
    assert_eq!(passes, [["tiles", "inv", "half"]]);
}

#[test]
fn the_command_line_with_the_plugin_runs_its_graph_test() {
    // The one-line main of src/bin/mirage-invert.rs: `mirage test` on the plugin's graph test
    // passes there (both backends), and `mirage nodes` lists the kind; the stock binary does not
    // know it (its own tests show that above).
    let exe = env!("CARGO_BIN_EXE_mirage-invert");
    let graph = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/graphs/invert.ron");
    let test = std::process::Command::new(exe).arg("test").arg(&graph).output().unwrap();
    assert!(test.status.success(), "{}\n{}", String::from_utf8_lossy(&test.stdout), String::from_utf8_lossy(&test.stderr));
    assert!(String::from_utf8_lossy(&test.stdout).contains("1 passed, 0 failed"), "{}", String::from_utf8_lossy(&test.stdout));
    let nodes = std::process::Command::new(exe).arg("nodes").output().unwrap();
    assert!(String::from_utf8_lossy(&nodes.stdout).contains("Invert"));
}
