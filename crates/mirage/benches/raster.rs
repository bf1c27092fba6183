//! Rasterisation speed: the same scene into the same G-buffer on the CPU backend (1 and 2
//! threads) and on the GPU backend (lavapipe where there is no GPU), side by side.
//! Throughput is reported per triangle submitted; pixels per second follow from the size.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use mirage::backend::Backend;
use mirage::{Registry, load_text};
use mirage_core::SubframeContext;
use std::hint::black_box;
use std::time::Duration;

/// Spheres of 128×64 segments (16,384 triangles each) over a floor, 512×512 pixels.
const GRAPH: &str = r#"Graph(
    size: (512, 512),
    scene: Scene(
        cameras: { "main": (position: (0, 2, 7), look_at: (0, 0.8, 0), fov_y: 45) },
        materials: { "m": (base_color: (0.8, 0.3, 0.2)), "floor": (base_color: (0.6, 0.6, 0.6)) },
        objects: {
            "a": (mesh: Sphere(radius: 1, segments: 128, rings: 64), material: "m", translate: (-1.5, 1, 0)),
            "b": (mesh: Sphere(radius: 1, segments: 128, rings: 64), material: "m", translate: (1.5, 1, 0)),
            "c": (mesh: Sphere(radius: 1, segments: 128, rings: 64), material: "m", translate: (0, 1, -2)),
            "floor": (mesh: Plane(size: (10, 10)), material: "floor"),
        },
    ),
    nodes: { "gbuf": Raster },
    outputs: { OUTPUTS },
)"#;

/// What the graph reads of the G-buffer: the raster computes and stores only that.
const LIVE_SETS: [(&str, &str); 3] = [
    ("depth", r#""depth": "gbuf.depth""#),
    ("depth_albedo", r#""depth": "gbuf.depth", "albedo": "gbuf.albedo""#),
    (
        "all_8",
        r#""depth": "gbuf.depth", "position": "gbuf.position", "normal": "gbuf.normal", "tangent": "gbuf.tangent", "bitangent": "gbuf.bitangent", "uv": "gbuf.uv", "albedo": "gbuf.albedo", "material": "gbuf.material""#,
    ),
];

fn plan(outputs: &str, registry: &Registry) -> mirage::Loaded {
    load_text("raster-bench.ron", GRAPH.replace("OUTPUTS", outputs), &registry).expect("valid")
}

fn bench(c: &mut Criterion) {
    let registry = Registry::with_builtins();
    let loaded = plan(LIVE_SETS[0].1, &registry);
    let scene = loaded.plan.scene.clone().expect("a scene");
    let triangles: usize = scene.objects.iter().map(|o| o.mesh.triangle_count()).sum();
    let backends = [
        ("cpu_1_thread", Backend::cpu(&registry, Some(1)).expect("cpu")),
        ("cpu_2_threads", Backend::cpu(&registry, Some(2)).expect("cpu")),
        ("gpu", Backend::gpu(&registry).expect("a GPU adapter (lavapipe where there is no GPU)")),
    ];
    // Depth only: the raster's own cost (setup, scan, depth test) with one output.
    let mut group = c.benchmark_group("raster_512");
    group.sample_size(10).measurement_time(Duration::from_secs(5));
    group.throughput(Throughput::Elements(triangles as u64));
    for (name, backend) in &backends {
        let mut exec = backend.prepare(loaded.plan.clone()).expect("prepares");
        group.bench_function(*name, |b| b.iter(|| black_box(exec.run(&SubframeContext::default(), |_, _| {}).expect("runs"))));
    }
    group.finish();
    // Live outputs: the same raster as the graph reads one, two or all eight G-buffer outputs.
    let mut group = c.benchmark_group("raster_512_live");
    group.sample_size(10).measurement_time(Duration::from_secs(5));
    for (set, outputs) in LIVE_SETS {
        let loaded = plan(outputs, &registry);
        for (name, backend) in backends.iter().skip(1) {
            let mut exec = backend.prepare(loaded.plan.clone()).expect("prepares");
            group.bench_function(format!("{name}/{set}"), |b| b.iter(|| black_box(exec.run(&SubframeContext::default(), |_, _| {}).expect("runs"))));
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
