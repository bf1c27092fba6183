//! Fusion changes no result: every example graph and graph test (that expects no error) runs on
//! the CPU backend from its fused plan and from the same plan unfused (every step on its own,
//! every intermediate an image), and the outputs agree bit for bit. gpu_fusion.rs does the same
//! on the GPU backend.

use mirage::Registry;
use mirage::load::load_graph;
use mirage::testing::example_plans;
use mirage_cpu::CpuBackend;
use mirage_graph::{Limits, Plan};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(cpu: &CpuBackend, plan: Plan) -> Vec<(String, mirage_core::RgbaImage)> {
    cpu.prepare(Arc::new(plan)).and_then(|mut e| e.run(&Default::default(), |_, _| {})).expect("CPU run")
}

#[test]
fn fused_and_unfused_plans_of_every_graph_give_identical_bits() {
    let registry = Registry::with_builtins();
    let cpu = CpuBackend::new(registry.cpu.clone(), None).expect("CPU backend");
    let (mut ran, mut fused) = (0, 0);
    // Not the 1080p peer scenes (slow in a debug build).
    for (file, plan) in example_plans(&root(), &registry, false) {
        ran += 1;
        if plan.fused.is_empty() {
            continue;
        }
        fused += 1;
        let unfused = plan.unfused();
        for ((name, a), (_, b)) in run(&cpu, (*plan).clone()).into_iter().zip(run(&cpu, unfused)) {
            let differ = a.pixels().iter().zip(b.pixels()).position(|(p, q)| p.map(f32::to_bits) != q.map(f32::to_bits));
            assert!(differ.is_none(), "{}: output `{name}` differs at pixel {differ:?}", file.display());
        }
    }
    assert!(ran >= 15, "only {ran} graphs loaded");
    assert!(fused >= 10, "only {fused} of {ran} graphs have a fused pass");
}

#[test]
fn the_fog_scene_keeps_its_g_buffer_in_band_buffers() {
    let registry = Registry::with_builtins();
    let loaded = load_graph(&root().join("graphs/peer/fog_floor.ron"), &registry, &[], &Limits::default()).expect("loads");
    let plan = &loaded.plan;
    let [pass] = &plan.fused[..] else { panic!("one fused pass expected: {plan}") };
    let names: Vec<&str> = pass.steps.iter().map(|&s| plan.steps[s].node.as_str()).collect();
    assert_eq!(names, ["gbuf", "lit", "fogged"]);
    assert!(pass.rows_head);
    let internal: Vec<&str> = pass.internal.iter().map(|&r| plan.resources[r].name.as_str()).collect();
    // Unlit shading reads no positions or normals, so the raster computes neither.
    assert_eq!(internal, ["gbuf.depth", "gbuf.albedo", "lit.out"]);
    // Only the fogged image is allocated, in the 8-bit format the graph asks for: a tenth of
    // the 253 MiB the eight-target f32 G-buffer took. Unfused, Shade holds three f32 images at
    // once (depth, albedo and its output), and Fog's 8-bit output needs a slot of its own.
    let pixels = 1920 * 1080;
    assert_eq!(plan.memory.aliased_bytes, 4 * pixels);
    assert_eq!(plan.memory.lower_bound_bytes, 4 * pixels);
    assert!(plan.memory.lower_bound_bytes * 10 <= 253 << 20);
    assert_eq!(plan.unfused().memory.aliased_bytes, (3 * 16 + 4) * pixels);
}

#[test]
fn the_accumulation_scene_adds_each_band_into_the_buffer() {
    let registry = Registry::with_builtins();
    let loaded = load_graph(&root().join("graphs/peer/accum_sphere.ron"), &registry, &[], &Limits::default()).expect("loads");
    let plan = &loaded.plan;
    let [pass] = &plan.fused[..] else { panic!("one fused pass expected: {plan}") };
    let names: Vec<&str> = pass.steps.iter().map(|&s| plan.steps[s].node.as_str()).collect();
    assert_eq!(names, ["gbuf", "lit"]);
    assert_eq!(pass.accumulates.map(|d| plan.steps[d].node.as_str()), Some("aa"));
    // The shaded subframe goes straight into the buffer: it is never an image.
    let internal: Vec<&str> = pass.internal.iter().map(|&r| plan.resources[r].name.as_str()).collect();
    assert_eq!(internal, ["gbuf.depth", "gbuf.albedo", "lit.out"]);
    // The 8-bit result is all the plan allocates (the node keeps its buffer itself).
    assert_eq!(plan.memory.aliased_bytes, 4 * 1920 * 1080);
}

#[test]
fn the_dot_export_draws_each_fused_pass_around_its_steps() {
    let registry = Registry::with_builtins();
    let loaded = load_graph(&root().join("graphs/fog_exp2.ron"), &registry, &[], &Limits::default()).expect("loads");
    let dot = mirage_graph::dot::to_dot(&loaded.graph, &loaded.plan);
    let cluster = dot.split("subgraph cluster_fused_0 {").nth(1).and_then(|c| c.split('}').next()).unwrap_or_else(|| panic!("no fused cluster:\n{dot}"));
    for step in ["\"gbuf\";", "\"lit\";", "\"fogged\";", "\"display\";"] {
        assert!(cluster.contains(step), "{step} outside the cluster:\n{dot}");
    }
    assert!(!mirage_graph::dot::to_dot(&loaded.graph, &loaded.plan.unfused()).contains("cluster_fused"));
}
