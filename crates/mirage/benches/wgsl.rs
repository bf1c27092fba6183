//! WGSL-only nodes on the CPU: the example Sepia run from naga's IR (mirage-wgsl) against the same
//! formula as a native Rust kernel, and on the GPU, side by side in one run, 512×512, steady state.

use criterion::{Criterion, criterion_group, criterion_main};
use mirage::backend::Backend;
use mirage::core::{Rgba, SubframeContext};
use mirage::{CpuNode, NodeError, NodeKind, NodeSpec, OutputFormat, PixelKernel, PixelNode, PortPattern, PortType, Registry};
use mirage_graph::Limits;
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

/// sepia.wgsl's formula in Rust (amount 1).
fn sepia(c: Rgba) -> Rgba {
    let t = |r: f32, g: f32, b: f32| (r * c[0] + g * c[1] + b * c[2]).min(c[3]);
    [t(0.393, 0.769, 0.189), t(0.349, 0.686, 0.168), t(0.272, 0.534, 0.131), c[3]]
}

struct NativeSepia;

impl PixelKernel for NativeSepia {
    fn row(&self, _: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        for (o, c) in outputs[0].iter_mut().zip(inputs[0]) {
            *o = sepia(*c);
        }
    }
}

fn native_kind() -> NodeKind {
    let spec = NodeSpec::new("NativeSepia", "sepia.wgsl's formula as a Rust kernel (benchmark only)")
        .input("input", PortPattern::COLOR, "")
        .output("out", PortType::COLOR, OutputFormat::Fixed(mirage::core::PixelFormat::Rgba32Float), "")
        .per_pixel();
    NodeKind {
        spec,
        cpu: Arc::new(|_, _| Ok(Box::new(PixelNode(NativeSepia)) as Box<dyn CpuNode>)),
        gpu: Arc::new(|step, _, _| Err(NodeError::internal(&step.node, "CPU only"))),
    }
}

fn bench(c: &mut Criterion) {
    let wgsl = Path::new(env!("CARGO_MANIFEST_DIR")).join("../mirage-plugin-example/wgsl");
    let mut registry = mirage::plugins::with_plugins(&Registry::with_builtins(), &[wgsl]).expect("the example WGSL nodes load");
    registry.register(native_kind()).expect("a new kind");
    let cpu = Backend::cpu(&registry, None).expect("cpu");
    let gpu = Backend::gpu(&registry).expect("a GPU adapter (lavapipe where there is no GPU)");
    // `node` after a checker; the checker alone (`None`) is the cost both share.
    let graph = |node: Option<&str>| {
        let (step, out) = node.map_or((String::new(), "tiles"), |n| (format!(r#", "s": {n}(input: "tiles")"#), "s"));
        let text = format!(
            r#"Graph(size: (512, 512), nodes: {{ "tiles": Pattern(pattern: Checker(cell: 8, a: (0.2, 0.5, 0.8, 1), b: (1, 1, 1, 0.5))){step} }}, outputs: {{ "out": "{out}" }})"#
        );
        Arc::new(mirage_graph::compile_text("bench.ron", &text, Path::new("."), &registry.specs, &Limits::default()).expect("valid").unfused())
    };
    let mut group = c.benchmark_group("wgsl_512");
    group.sample_size(10).measurement_time(Duration::from_secs(3));
    for (name, backend, plan) in [
        ("cpu_checker_only", &cpu, graph(None)),
        ("cpu_native_sepia", &cpu, graph(Some("NativeSepia"))),
        ("cpu_wgsl_sepia", &cpu, graph(Some("Sepia"))),
        ("gpu_wgsl_sepia", &gpu, graph(Some("Sepia"))),
    ] {
        let mut exec = backend.prepare(plan).expect("prepares");
        let mut outputs = Vec::new();
        group.bench_function(name, |b| b.iter(|| black_box(exec.run_into(&SubframeContext::default(), |_, _| {}, &mut outputs).expect("runs"))));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
