//! The graph-test runner itself: an `Error(...)` expectation holds only when every backend
//! rejects the graph with the expected message.

use mirage::backend::Backends;
use mirage::core::PixelFormat;
use mirage::cpu::CpuNode;
use mirage::graph::NodeError;
use mirage::testing::run_test_file;
use mirage::{CpuPass, GpuContext, GpuNode, NodeKind, NodeSpec, OutputFormat, Plan, PortPattern, PortType, Registry, Step};
use std::sync::Arc;

struct PassThrough;

impl CpuNode for PassThrough {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let input = pass.input(0)?;
        pass.outputs[0].copy_from(input);
        Ok(())
    }
}

fn spec(kind: &'static str) -> NodeSpec {
    NodeSpec::new(kind, "test only")
        .input("input", PortPattern::COLOR, "the image")
        .output("out", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba32Float), "the same image")
}

fn refuse_on_gpu(s: &Step, _: &Plan, _: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    Err(NodeError::user(&s.node, "refused: not on this backend"))
}

/// `CpuOnly` runs on the CPU and is refused on the GPU; `Neither` is refused on both.
fn registry() -> Registry {
    let mut reg = Registry::with_builtins();
    let cpu_only = NodeKind { spec: spec("CpuOnly"), cpu: Arc::new(|_: &Step, _: &Plan| Ok(Box::new(PassThrough) as Box<dyn CpuNode>)), gpu: Arc::new(refuse_on_gpu) };
    let neither = NodeKind {
        spec: spec("Neither"),
        cpu: Arc::new(|s: &Step, _: &Plan| Err(NodeError::user(&s.node, "refused: not on this backend"))),
        gpu: Arc::new(refuse_on_gpu),
    };
    reg.register(cpu_only).expect("a new kind");
    reg.register(neither).expect("a new kind");
    reg
}

fn outcome(kind: &str, contains: &str) -> mirage::testing::TestOutcome {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("t.ron");
    let text = format!(
        r#"GraphTest(
    graph: Graph(size: (8, 8), nodes: {{ "p": Pattern, "n": {kind}(input: "p") }}, outputs: {{ "out": "n" }}),
    expect: [ Error(contains: "{contains}") ],
)"#
    );
    std::fs::write(&path, text).expect("write the test file");
    let mut backends = Backends::new(registry());
    run_test_file(&path, &mut backends, false)
}

#[test]
fn an_error_from_one_backend_fails_the_expectation() {
    let o = outcome("CpuOnly", "refused: not on this backend");
    println!("{:?}", o.failures);
    assert!(!o.passed(), "the CPU ran the graph, yet the expected error passed");
    assert!(o.failures.iter().any(|f| f.contains("ran on cpu")), "{:?}", o.failures);
}

#[test]
fn an_error_from_every_backend_passes() {
    let o = outcome("Neither", "refused: not on this backend");
    assert!(o.passed(), "{:?}", o.failures);
}

#[test]
fn every_backend_must_give_the_expected_message() {
    let o = outcome("Neither", "some other message");
    assert_eq!(o.failures.len(), 2, "one failure per backend: {:?}", o.failures);
    assert!(o.failures[0].starts_with("cpu: ") && o.failures[1].starts_with("gpu: "), "{:?}", o.failures);
}
