//! Fusion: the peer scenes (graphs/peer/) at 1920×1080, fused and unfused on both backends, side
//! by side in one run, in the steady state (`run_into`).

use criterion::{Criterion, criterion_group, criterion_main};
use mirage::backend::Backend;
use mirage::{Registry, load_graph};
use mirage_core::SubframeContext;
use mirage_graph::Limits;
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let registry = Registry::with_builtins();
    let cpu = Backend::cpu(&registry, None).expect("cpu");
    let gpu = Backend::gpu(&registry).expect("a GPU adapter (lavapipe where there is no GPU)");
    let mut group = c.benchmark_group("fusion_1080p");
    group.sample_size(10).measurement_time(Duration::from_secs(4));
    for scene in ["fog_floor", "accum_sphere"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../graphs/peer/{scene}.ron"));
        let plan = load_graph(&path, &registry, &[], &Limits::default()).expect("valid").plan;
        let unfused = Arc::new(plan.unfused());
        for (name, backend, plan) in [("cpu_fused", &cpu, &plan), ("cpu_unfused", &cpu, &unfused), ("gpu_fused", &gpu, &plan), ("gpu_unfused", &gpu, &unfused)] {
            // The steady state: each run overwrites the last one's outputs.
            let mut exec = backend.prepare(plan.clone()).expect("prepares");
            let mut outputs = Vec::new();
            group.bench_function(format!("{scene}/{name}"), |b| {
                b.iter(|| black_box(exec.run_into(&SubframeContext::default(), |_, _| {}, &mut outputs).expect("runs")))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
