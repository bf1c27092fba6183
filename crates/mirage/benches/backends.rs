//! Backend speed, each backend measured the same way in one run:
//! * host overhead per pass: a chain of tiny (8×8) Mix passes, time per pass;
//! * full-screen throughput: the marginal cost of one 1920×1080 Rgba32Float Mix pass (the
//!   difference between chains of 9 and 1 passes, divided by 8), against a memcpy of the
//!   same bytes. A Mix pass moves 48 bytes a pixel (two 16-byte reads, one write).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use mirage::backend::{Backend, Execution};
use mirage::{Registry, load_text};
use mirage_core::SubframeContext;
use std::hint::black_box;
use std::time::Duration;

fn chain(size: (u32, u32), passes: usize) -> String {
    let mut t = format!("Graph(size: ({}, {}), nodes: {{ \"a\": Pattern(pattern: Checker), \"b\": Pattern, \"m0\": Mix(a: \"a\", b: \"b\"),", size.0, size.1);
    for i in 1..passes {
        t.push_str(&format!("\"m{i}\": Mix(a: \"m{}\", b: \"b\"),", i - 1));
    }
    t.push_str(&format!("}}, outputs: {{ \"o\": \"m{}\" }})", passes - 1));
    t
}

fn prepared(backend: &Backend, registry: &Registry, size: (u32, u32), passes: usize) -> Execution {
    let loaded = load_text("bench.ron", chain(size, passes), &registry).expect("valid");
    // Unfused: these groups measure what one pass on its own costs (fusion_1080p times fusion).
    backend.prepare(std::sync::Arc::new(loaded.plan.unfused())).expect("prepares")
}

fn backends(registry: &Registry) -> Vec<Backend> {
    vec![Backend::cpu(registry, None).expect("cpu"), Backend::gpu(registry).expect("a GPU adapter (lavapipe where there is no GPU)")]
}

fn host_overhead(c: &mut Criterion) {
    let registry = Registry::with_builtins();
    let mut group = c.benchmark_group("overhead_per_pass_8x8");
    const PASSES: usize = 64;
    group.throughput(Throughput::Elements(PASSES as u64));
    for backend in backends(&registry) {
        let mut exec = prepared(&backend, &registry, (8, 8), PASSES);
        group.bench_function(backend.name(), |b| b.iter(|| black_box(exec.run(&SubframeContext::default(), |_, _| {}).expect("runs"))));
    }
    group.finish();
}

fn throughput(c: &mut Criterion) {
    let registry = Registry::with_builtins();
    let size = (1920u32, 1080u32);
    let pixels = size.0 as u64 * size.1 as u64;
    let mut group = c.benchmark_group("fullscreen_1080p");
    group.sample_size(10).measurement_time(Duration::from_secs(4));
    group.throughput(Throughput::Elements(pixels));
    for backend in backends(&registry) {
        for passes in [1, 9] {
            let mut exec = prepared(&backend, &registry, size, passes);
            group.bench_with_input(BenchmarkId::new(format!("{}_mix_chain", backend.name()), passes), &passes, |b, _| {
                b.iter(|| black_box(exec.run(&SubframeContext::default(), |_, _| {}).expect("runs")))
            });
        }
    }
    // The machine's memory bandwidth, for scale: one memcpy of a 1080p Rgba32Float image.
    let src = vec![0.5f32; pixels as usize * 4];
    let mut dst = vec![0.0f32; pixels as usize * 4];
    group.bench_function("memcpy_rgba32f", |b| b.iter(|| dst.copy_from_slice(black_box(&src))));
    group.finish();
}

criterion_group!(benches, host_overhead, throughput);
criterion_main!(benches);
