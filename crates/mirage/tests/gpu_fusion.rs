//! Fused passes on the GPU: every example graph and graph test runs on the GPU backend from its
//! fused plan and from the same plan unfused, and the outputs agree. The fused shader calls the
//! same pixel functions on the same f32 values the unfused passes store as Rgba32Float, so the
//! difference is only what a shader compiler may do differently in a larger shader (contracting
//! a multiply and an add): bounded here by 2e-6 absolute, measured 0 on lavapipe.

use mirage::Registry;
use mirage::backend::Backend;
use mirage::load::load_graph;
use mirage::testing::example_plans;
use mirage_graph::{Limits, Plan};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The outputs of `plan` on `gpu`, and the fused passes the GPU ran of it.
fn run(gpu: &Backend, plan: Plan) -> (Vec<(String, mirage_core::RgbaImage)>, usize) {
    let mut exec = gpu.prepare(Arc::new(plan)).expect("prepares");
    let fused = exec.plan().fused.len();
    (exec.run(&Default::default(), |_, _| {}).expect("runs"), fused)
}

#[test]
fn fused_and_unfused_plans_agree_on_the_gpu() {
    let registry = Registry::with_builtins();
    let gpu = Backend::gpu(&registry).expect("a GPU adapter (lavapipe where there is no GPU)");
    let (mut ran, mut fused_graphs) = (0, 0);
    for (file, plan) in example_plans(&root(), &registry, false) {
        ran += 1;
        if plan.fused.is_empty() {
            continue;
        }
        let (fused, passes) = run(&gpu, (*plan).clone());
        let (unfused, none) = run(&gpu, plan.unfused());
        assert_eq!(none, 0);
        fused_graphs += usize::from(passes > 0);
        for ((name, a), (_, b)) in fused.iter().zip(&unfused) {
            let worst = a.pixels().iter().zip(b.pixels()).flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| if x == y { 0.0 } else { (x - y).abs() })).fold(0.0f32, f32::max);
            assert!(worst <= 2e-6, "{}: output `{name}` differs by {worst} fused and unfused", file.display());
        }
    }
    assert!(ran >= 15, "only {ran} graphs loaded");
    assert!(fused_graphs >= 8, "only {fused_graphs} graphs ran a fused pass on the GPU");
}

/// The plan the GPU backend runs of `graph` (under the repository root), which must hold exactly
/// one fused pass: the plan, the pass, and the names of its steps.
fn gpu_plan(graph: &str) -> (Plan, mirage_graph::FusedPass, Vec<String>) {
    let registry = Registry::with_builtins();
    let gpu = Backend::gpu(&registry).expect("a GPU adapter (lavapipe where there is no GPU)");
    let loaded = load_graph(&root().join(graph), &registry, &[], &Limits::default()).expect("loads");
    let plan = gpu.prepare(loaded.plan.clone()).expect("prepares").plan().clone();
    let [pass] = &plan.fused[..] else { panic!("{graph}: one fused pass expected: {plan}") };
    let pass = pass.clone();
    let names = pass.steps.iter().map(|&s| plan.steps[s].node.clone()).collect();
    (plan, pass, names)
}

#[test]
fn the_fog_scene_is_one_forward_pass_on_the_gpu() {
    let (plan, _, names) = gpu_plan("graphs/peer/fog_floor.ron");
    assert_eq!(names, ["gbuf", "lit", "fogged"]);
    // The G-buffer and the shaded colour stay in the shader: only the 8-bit result is a texture.
    assert_eq!(plan.memory.aliased_bytes, 4 * 1920 * 1080);
}

#[test]
fn a_pass_that_feeds_an_accumulation_takes_each_subframe_in_on_the_gpu() {
    let (plan, pass, _) = gpu_plan("graphs/peer/accum_sphere.ron");
    assert_eq!(pass.accumulates.map(|d| plan.steps[d].node.as_str()), Some("aa"), "the pass writes the buffer's next state");
    let internal: Vec<&str> = pass.internal.iter().map(|&r| plan.resources[r].name.as_str()).collect();
    assert_eq!(internal, ["gbuf.depth", "gbuf.albedo", "lit.out"], "the shaded subframe stays in the shader");
}

#[test]
fn steps_of_one_kind_fuse_under_names_of_their_own() {
    // Three Tonemaps (three `tonemap_params` uniforms, three copies of the library) after one
    // Pattern, each tone map an output of the pass.
    let (_, _, names) = gpu_plan("graphs/exposure_bracket.ron");
    assert_eq!(names, ["ramp", "linear", "reinhard", "aces"]);
}

/// A lit ball, then `n` Mix steps (each its own uniform, each reading the checker), accumulated
/// over four jittered subframes: one compiler pass far past the 12 uniform buffers a WebGPU
/// fragment stage is guaranteed.
fn long_chain(n: usize) -> String {
    let mut nodes = String::from("\"gbuf\": Raster, \"lit\": Shade(gbuffer: \"gbuf\", model: Lambert, background: (0.2, 0.3, 0.4, 1)), \"check\": Pattern(pattern: Checker(cell: 3)), \"m0\": Mix(a: \"lit\", b: \"check\", t: 0.01),\n");
    for i in 1..n {
        nodes.push_str(&format!("\"m{i}\": Mix(a: \"m{}\", b: \"check\", t: {}),\n", i - 1, 0.01 * (i % 7) as f32));
    }
    format!(
        r#"Graph(size: (48, 32),
    scene: Scene(
        cameras: {{ "main": (position: (0, 0, 3), look_at: (0, 0, 0), fov_y: 45) }},
        materials: {{ "ball": (base_color: (0.8, 0.3, 0.1)) }},
        objects: {{ "ball": (mesh: Sphere(radius: 0.8, segments: 24, rings: 12), material: "ball") }},
        lights: [ Directional(direction: (-0.4, -1, -0.5), intensity: 1.2) ],
    ),
    nodes: {{ {nodes} "acc": Accumulate(input: "m{}", subframes: 4, pattern: Grid) }},
    outputs: {{ "acc": "acc" }})"#,
        n - 1
    )
}

#[test]
fn a_pass_past_the_devices_binding_limits_is_split_into_passes_that_fit_and_agrees_with_unfused() {
    let registry = Registry::with_builtins();
    let gpu = Backend::gpu(&registry).expect("a GPU adapter (lavapipe where there is no GPU)");
    let cpu = Backend::cpu(&registry, None).expect("cpu");
    let plan = mirage::load_text("chain.ron".to_owned(), long_chain(40), &registry).expect("loads").plan;
    let [compiled] = &plan.fused[..] else { panic!("the compiler fuses the whole chain: {plan}") };
    assert_eq!(compiled.steps.len(), 42, "raster, shade and the 40 Mix steps: {plan}");
    let mut exec = gpu.prepare(plan.clone()).expect("prepares: split to the limits");
    let ran = exec.plan().clone();
    assert!(ran.fused.len() >= 4, "40 uniforms need four passes of at most 12: {ran}");
    let fused_steps: usize = ran.fused.iter().map(|p| p.steps.len()).sum();
    assert_eq!(fused_steps, 42, "every step still in a fused pass");
    assert_eq!(ran.fused.iter().filter(|p| p.accumulates.is_some()).count(), 1, "the last pass takes the subframes in");
    let fused = exec.run(&Default::default(), |_, _| {}).expect("runs");
    let (unfused, none) = run(&gpu, plan.unfused());
    assert_eq!(none, 0);
    let on_cpu = cpu.prepare(plan.clone()).expect("prepares").run(&Default::default(), |_, _| {}).expect("runs");
    let worst = |a: &mirage_core::RgbaImage, b: &mirage_core::RgbaImage| a.pixels().iter().zip(b.pixels()).flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| (x - y).abs())).fold(0.0f32, f32::max);
    assert!(worst(&fused[0].1, &unfused[0].1) <= 2e-6, "fused and unfused differ by {}", worst(&fused[0].1, &unfused[0].1));
    assert!(worst(&fused[0].1, &on_cpu[0].1) <= 1e-5, "GPU and CPU differ by {}", worst(&fused[0].1, &on_cpu[0].1));
}
