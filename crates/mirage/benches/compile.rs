//! Graph compile time at 100, 1,000 and 10,000 nodes: the compiler alone, and the whole
//! load (parse + validate + compile). Target: 10,000 nodes compile in under 20 ms.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mirage::Registry;
use mirage_graph::{Limits, SourceMap, compile, parse_document, resolve};
use std::hint::black_box;
use std::path::Path;

/// A chain of `n` nodes, each mixing its predecessor with one half-way back (a DAG with
/// long-lived resources, so aliasing has work to do), plus a culled side branch.
fn graph_text(n: usize) -> String {
    let mut t = String::from("Graph(size: (64, 64), nodes: { \"n0\": Pattern,");
    for i in 1..n {
        t.push_str(&format!("\"n{i}\": Mix(a: \"n{}\", b: \"n{}\", t: 0.5),", i - 1, i / 2));
    }
    t.push_str(&format!("\"unused\": Mix(a: \"n0\", b: \"n1\") }}, outputs: {{ \"o\": \"n{}\" }})", n - 1));
    t
}

fn bench(c: &mut Criterion) {
    let registry = Registry::with_builtins();
    let mut group = c.benchmark_group("compile");
    for n in [100, 1_000, 10_000] {
        let text = graph_text(n);
        let mut sources = SourceMap::default();
        let id = sources.add("bench.ron", text, None);
        let doc = parse_document(id, Path::new("."), &registry.specs, &Default::default(), &sources).expect("parses");
        let graph = resolve(&doc, &registry.specs, &Limits::default(), &mut sources).expect("valid");
        group.bench_with_input(BenchmarkId::new("compile", n), &graph, |b, g| b.iter(|| black_box(compile(g).expect("compiles"))));
        group.bench_with_input(BenchmarkId::new("parse_validate_compile", n), &id, |b, &id| {
            b.iter(|| {
                let doc = parse_document(id, Path::new("."), &registry.specs, &Default::default(), &sources).expect("parses");
                let graph = resolve(&doc, &registry.specs, &Limits::default(), &mut sources).expect("valid");
                black_box(compile(&graph).expect("compiles"))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
