//! What N subframes cost against what they must: the subframe loop re-runs only the varying
//! part, so N subframes should cost at most 1.1 × (N × varying + invariant). Measured on the
//! CPU backend with an expensive invariant part (a chain of 8 full-screen Mix passes) and a
//! cheap varying one (one Shift and its ACCUM).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mirage::backend::Backend;
use mirage::{Registry, load_text};
use mirage_core::SubframeContext;
use std::hint::black_box;
use std::time::Duration;

fn graph(tail: &str) -> String {
    let mut nodes = String::from("\"a\": Pattern(pattern: Checker), \"b\": Pattern, \"m0\": Mix(a: \"a\", b: \"b\"),");
    for i in 1..8 {
        nodes.push_str(&format!("\"m{i}\": Mix(a: \"m{}\", b: \"b\"),", i - 1));
    }
    format!("Graph(size: (512, 512), nodes: {{ {nodes} {tail} }}, outputs: {{ \"o\": \"out\" }})")
}

fn bench(c: &mut Criterion) {
    let registry = Registry::with_builtins();
    let mut group = c.benchmark_group("accumulate_512");
    group.sample_size(10).measurement_time(Duration::from_secs(4));
    // T0: nothing driven (the accumulation passes its input on); T1 and T16: one and 16
    // subframes of Shift + ACCUM. Varying part = T1 − T0; the bound is T0 + N · (T1 − T0).
    let accumulate = |n: usize| format!("\"s\": Shift(input: \"m7\"), \"out\": Accumulate(input: \"s\", subframes: {n}, jitter: false, offset: Box(radius: 1))");
    let cases = [
        ("t0", "\"out\": Accumulate(input: \"m7\", subframes: 16, jitter: false)".to_string()),
        ("t1", accumulate(1)),
        ("t16", accumulate(16)),
    ];
    let backend = Backend::cpu(&registry, None).expect("cpu");
    for (name, tail) in &cases {
        let loaded = load_text("accum-bench.ron", graph(tail), &registry).expect("valid");
        let mut exec = backend.prepare(loaded.plan).expect("prepares");
        group.bench_function(BenchmarkId::new("cpu", name), |b| b.iter(|| black_box(exec.run(&SubframeContext::default(), |_, _| {}).expect("runs"))));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
