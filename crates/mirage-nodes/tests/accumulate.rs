//! Subframe accumulation on the GPU against the CPU reference, on whatever adapter wgpu finds
//! (lavapipe where there is no GPU). A missing adapter fails these tests; it never skips them.
//!
//! * Anti-aliasing, motion blur and depth of field: CPU vs GPU RMSE over the accumulated linear
//!   image within 3× what was measured on lavapipe (the raster's own CPU/GPU differences at a
//!   few edge pixels, averaged over the subframes, are all of it).
//! * The Gaussian blur by shifted copies, and every GPU buffer precision (Rgba8Unorm,
//!   Rgba16Float, Rgba32Float, Kahan) against the same precision on the CPU over a pattern
//!   shifted by the subframes' offsets, taken in by the driver's own pass and, after one more
//!   per-pixel step, by the fused pass that computes the subframe (progressive runs too):
//!   identical (see [`EXACT`]).
//! * Kahan's compensation survives the shader compiler.
//! * Steps that depend on nothing driven run once per frame whatever the number of subframes;
//!   driven ones once per subframe, nested loops multiplying (counted by a test-only node kind
//!   registered as a plugin registers one).
//! * 1,024 subframes of 32×32 run without the pipeline cache or the process's memory growing
//!   from one frame to the next, and match the CPU.
//! * Nested accumulation (motion blur over anti-aliasing) matches the CPU.
//!
//! The numbers are printed with `--nocapture`.

use mirage_core::metrics::{ErrorMetrics, compare};
use mirage_core::{PixelFormat, RgbaImage};
use mirage_cpu::{CpuNode, CpuPass};
use mirage_gpu::{FullscreenPass, GpuBackend, GpuContext, GpuNode, GpuPass, shader_source};
use mirage_graph::{Limits, NodeError, NodeErrorKind, NodeSpec, OutputFormat, ParamSpec, Plan, PortPattern, PortType, Step, compile_text};
use mirage_nodes::{NodeKind, Registry};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// CPU against GPU RMSE of the example graphs: measured on lavapipe 1.3e-4 (anti-aliasing),
/// 1.8e-5 (motion blur), 3.2e-5 (depth of field) and 5.9e-8 (nested, 96×64), ×3.
const ANTIALIAS: f64 = 4e-4;
const MOTION_BLUR: f64 = 6e-5;
const DEPTH_OF_FIELD: f64 = 1e-4;
const NESTED: f64 = 2e-7;
/// Accumulations of patterns (no raster): the same f32 operations in the same order on both
/// backends, measured bit-identical on lavapipe for every buffer, subframe count and
/// progressive mode. A driver that contracts multiply-adds into FMAs would differ by ulps.
const EXACT: f64 = 0.0;

// ---- a test-only node kind: passes its input through, counting its runs per backend ----

/// Runs of `Count(tag: t)`: `[cpu, gpu][t]`.
static COUNTS: [[AtomicUsize; 8]; 2] = [const { [const { AtomicUsize::new(0) }; 8] }; 2];

fn count_kind() -> NodeKind {
    let spec = NodeSpec::new("Count", "Passes its input through and counts its runs (test only).")
        .input("input", PortPattern::COLOR, "the image")
        .output("out", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba32Float), "the same image")
        .param(ParamSpec::int("tag", 0, 0, 7, "which counter"));
    NodeKind { spec, cpu: Arc::new(count_cpu), gpu: Arc::new(count_gpu) }
}

fn tag(step: &Step) -> Result<usize, NodeError> {
    Ok(step.params.int("tag").map_err(|e| NodeError::param(&step.node, e))? as usize)
}

struct CountCpu(usize);

fn count_cpu(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(CountCpu(tag(step)?)))
}

impl CpuNode for CountCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        COUNTS[0][self.0].fetch_add(1, Ordering::SeqCst);
        let input = pass.input(0)?;
        pass.outputs[0].copy_from(input);
        Ok(())
    }
}

struct CountGpu(usize, FullscreenPass);

const COUNT_WGSL: &str = "@group(0) @binding(1) var count_input: texture_2d<f32>;
@fragment
fn fs_count(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(count_input, pixel_of(position), 0);
}";

fn count_gpu(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let pass = FullscreenPass::new(gpu, &step.node, &shader_source(COUNT_WGSL), "fs_count", 1, 0, plan.output_format(step, 0))?;
    Ok(Box::new(CountGpu(tag(step)?, pass)))
}

impl GpuNode for CountGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        COUNTS[1][self.0].fetch_add(1, Ordering::SeqCst);
        let (input, target) = (pass.input(0)?, pass.output(0)?);
        self.1.draw(pass, &[], &[input], target)
    }
}

/// Runs of `Count(tag)` on the CPU and on the GPU since the last call.
fn take_counts(tag: usize) -> [usize; 2] {
    [0, 1].map(|b| COUNTS[b][tag].swap(0, Ordering::SeqCst))
}

// ---- harness ----

fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(|| {
        let mut reg = Registry::with_builtins();
        reg.register(count_kind()).expect("Count is not a built-in");
        reg
    })
}

/// One device for the whole file: opening one on lavapipe is slow, and tests share it in turn.
fn gpu() -> MutexGuard<'static, GpuBackend> {
    static GPU: OnceLock<Result<Mutex<GpuBackend>, String>> = OnceLock::new();
    match GPU.get_or_init(|| GpuBackend::new(registry().gpu.clone()).map(Mutex::new).map_err(|e| e.to_string())) {
        Ok(m) => m.lock().unwrap_or_else(|p| p.into_inner()),
        Err(e) => panic!("the GPU backend is required for these tests: {e}"),
    }
}

/// The tests of this file run one at a time: the memory test reads the process's resident size,
/// which another test's images would move (on 2 cores little is lost).
fn serial() -> MutexGuard<'static, ()> {
    static SERIAL: Mutex<()> = Mutex::new(());
    SERIAL.lock().unwrap_or_else(|p| p.into_inner())
}

fn graphs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../graphs")
}

fn plan(text: &str) -> Arc<Plan> {
    let reg = registry();
    Arc::new(compile_text("t.ron", &text, &graphs_dir(), &reg.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
}

fn example(name: &str) -> String {
    std::fs::read_to_string(graphs_dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn run_cpu(plan: &Arc<Plan>) -> Vec<(String, RgbaImage)> {
    let cpu = mirage_cpu::CpuBackend::new(registry().cpu.clone(), None).expect("CPU backend");
    cpu.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).expect("CPU run")
}

fn run_gpu(plan: &Arc<Plan>) -> Vec<(String, RgbaImage)> {
    gpu().prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("GPU run: {e}"))
}

fn output<'a>(images: &'a [(String, RgbaImage)], name: &str) -> &'a RgbaImage {
    &images.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no output `{name}`")).1
}

fn metrics(label: &str, cpu: &RgbaImage, gpu: &RgbaImage) -> ErrorMetrics {
    let m = compare(cpu, gpu).unwrap_or_else(|| panic!("{label}: sizes differ: {:?} vs {:?}", cpu.size(), gpu.size()));
    println!("{label:<44} rmse {:.3e}  max abs {:.3e}  psnr {:.1} dB", m.rmse, m.max_abs, m.psnr);
    assert_eq!(m.non_finite, 0, "{label}: non-finite pixels");
    m
}

/// Runs `text` on both backends and compares output `name`.
fn parity(label: &str, text: &str, name: &str) -> ErrorMetrics {
    let plan = plan(text);
    assert!(!plan.regions.is_empty(), "{label}: the plan has no subframe region");
    let (cpu, gpu) = (run_cpu(&plan), run_gpu(&plan));
    metrics(label, output(&cpu, name), output(&gpu, name))
}

fn assert_rmse(label: &str, m: ErrorMetrics, bound: f64) {
    assert!(m.rmse <= bound, "{label}: RMSE {:.3e} exceeds {bound:.1e}", m.rmse);
}

// ---- the example graphs ----

#[test]
fn antialiasing_matches_the_cpu() {
    let _serial = serial();
    let m = parity("anti-aliasing (accum_antialias.ron)", &example("accum_antialias.ron"), "linear");
    assert_rmse("anti-aliasing", m, ANTIALIAS);
}

#[test]
fn motion_blur_matches_the_cpu() {
    let _serial = serial();
    let m = parity("motion blur (accum_motion_blur.ron)", &example("accum_motion_blur.ron"), "linear");
    assert_rmse("motion blur", m, MOTION_BLUR);
}

#[test]
fn depth_of_field_matches_the_cpu() {
    let _serial = serial();
    let m = parity("depth of field (accum_depth_of_field.ron)", &example("accum_depth_of_field.ron"), "linear");
    assert_rmse("depth of field", m, DEPTH_OF_FIELD);
}

#[test]
fn gaussian_blur_matches_the_cpu() {
    let _serial = serial();
    let m = parity("Gaussian blur (accum_blur.ron)", &example("accum_blur.ron"), "linear");
    assert_rmse("Gaussian blur", m, EXACT);
}

// ---- buffer precisions ----

/// A gradient under a checker, shifted by `subframes` offsets of a Gaussian and accumulated in
/// `buffer` (Shift runs per subframe, the pattern once).
fn shifted(size: u32, subframes: u32, buffer: &str, format: &str) -> String {
    format!(
        r#"Graph(size: ({size}, {size}), nodes: {{
            "g": Pattern(pattern: Gradient(from: (0, 0.2, 1, 0.25), to: (1, 0.9, 0, 1))),
            "c": Pattern(pattern: Checker(cell: 5, a: (1, 0.5, 0.25, 0.8), b: (0.1, 0.2, 0.3, 0.4))),
            "m": Mix(a: "g", b: "c", t: 0.35),
            "s": Shift(input: "m"),
            "acc": Accumulate(input: "s", subframes: {subframes}, pattern: R2, jitter: false, offset: Gaussian(sigma: 1.5, radius: 3), buffer: {buffer}, format: {format}),
        }}, outputs: {{ "out": "acc" }})"#
    )
}

/// `shifted` with one per-pixel step after the Shift (a Mix with the checker): a fused pass
/// that takes each subframe in itself, on the CPU band by band, on the GPU by writing the
/// buffer's next state (all but Kahan's pair, which the driver takes in from a texture).
fn shifted_then_mixed(size: u32, subframes: u32, buffer: &str, format: &str) -> String {
    shifted(size, subframes, buffer, format).replace(r#""acc": Accumulate(input: "s","#, r#""t": Mix(a: "s", b: "c", t: 0.25), "acc": Accumulate(input: "t","#)
}

/// Whether the GPU's plan of `plan` has a fused pass that takes the subframes in.
fn gpu_takes_in_inside_a_pass(plan: &Arc<Plan>) -> bool {
    gpu().prepare(plan.clone()).unwrap_or_else(|e| panic!("GPU prepare: {e}")).plan().fused.iter().any(|p| p.accumulates.is_some())
}

#[test]
fn every_buffer_precision_matches_the_cpu() {
    let _serial = serial();
    for buffer in ["Rgba8Unorm", "Rgba16Float", "Rgba32Float", "Kahan"] {
        for subframes in [16, 256] {
            let label = format!("{buffer} buffer, {subframes} subframes");
            let m = parity(&label, &shifted(64, subframes, buffer, "Rgba32Float"), "out");
            assert_rmse(&label, m, EXACT);
            let label = format!("{buffer} buffer, {subframes} subframes taken in by a fused pass");
            let text = shifted_then_mixed(64, subframes, buffer, "Rgba32Float");
            assert_eq!(gpu_takes_in_inside_a_pass(&plan(&text)), buffer != "Kahan", "{label}");
            assert_rmse(&label, parity(&label, &text, "out"), EXACT);
        }
    }
    // The output's own precision after RETURN.
    for format in ["Rgba16Float", "Rgba8Unorm"] {
        let label = format!("Rgba32Float buffer into {format} output");
        let m = parity(&label, &shifted(64, 16, "Rgba32Float", format), "out");
        assert_rmse(&label, m, EXACT);
    }
}

/// The shader's rounding of the buffer against mirage-core's (`half` for f16, `unorm8`): ties to
/// even, subnormal f16s, the largest finite f16, clamping to [0, 1]. One subframe of weight 1 is
/// a LOAD of the colour itself, rounded to the buffer, then returned in f32.
#[test]
fn buffer_rounding_matches_mirage_core_at_the_edges() {
    let _serial = serial();
    // Colour channels (the pattern premultiplies by its alpha, here 1).
    let cases = [
        ("Rgba16Float", [1.000_488_3, 1.001_464_8, 3.0e-6]),
        ("Rgba16Float", [65519.0, 65504.0, 6.1e-5]),
        ("Rgba16Float", [6.0e-5, -0.3, 2.5e-8]),
        ("Rgba16Float", [2.980_232_2e-8, 4.5e-8, -1.234_567]),
        ("Rgba16Float", [1024.5, 2049.0, 0.333_333_34]),
        ("Rgba8Unorm", [0.3, 0.7, -1.0]),
        ("Rgba8Unorm", [7.0, 0.5, 0.501_960_8]),
        ("Rgba8Unorm", [0.001_960_784_4, 0.998_039_2, 0.1]),
    ];
    for (buffer, [r, g, b]) in cases {
        let text = format!(
            r#"Graph(size: (8, 8), nodes: {{
                "c": Pattern(pattern: Constant(color: ({r:e}, {g:e}, {b:e}, 1))),
                "acc": Accumulate(input: "c", subframes: 1, buffer: {buffer}),
            }}, outputs: {{ "out": "acc" }})"#
        );
        let plan = plan(&text);
        let (cpu, gpu) = (run_cpu(&plan).remove(0).1, run_gpu(&plan).remove(0).1);
        println!("{buffer} of {:?}: cpu {:?} gpu {:?}", [r, g, b], cpu.pixels()[0], gpu.pixels()[0]);
        let m = metrics(&format!("{buffer} rounding of {:?}", [r, g, b]), &cpu, &gpu);
        // f16 rounding is exact arithmetic on any device; an 8-bit code's value is code / 255,
        // which WGSL lets a device divide to within an ulp or two.
        let bound = if buffer == "Rgba8Unorm" { 1.2e-7 } else { 0.0 };
        assert!(m.max_abs <= bound, "{buffer}: the GPU rounds {:?} to {:?}, the CPU to {:?}", [r, g, b], gpu.pixels()[0], cpu.pixels()[0]);
    }
}

/// Kahan on the GPU agrees with Kahan on the CPU more closely than plain f32 does: the shader
/// compiler has not folded the compensation `(t − acc) − y` to zero.
#[test]
fn kahan_compensation_survives_the_shader_compiler() {
    let _serial = serial();
    let run = |buffer: &str| {
        let plan = plan(&shifted(32, 4096, buffer, "Rgba32Float"));
        (run_cpu(&plan).remove(0).1, run_gpu(&plan).remove(0).1)
    };
    let (cpu_kahan, gpu_kahan) = run("Kahan");
    let (cpu_f32, gpu_f32) = run("Rgba32Float");
    let kahan = metrics("4096 subframes: GPU Kahan vs CPU Kahan", &cpu_kahan, &gpu_kahan);
    let plain = metrics("4096 subframes: CPU f32 vs CPU Kahan", &cpu_kahan, &cpu_f32);
    metrics("4096 subframes: GPU f32 vs CPU f32", &cpu_f32, &gpu_f32);
    assert!(plain.max_abs > 0.0, "plain f32 summation lost nothing: the test shows nothing");
    assert!(kahan.max_abs * 4.0 < plain.max_abs, "GPU Kahan ({:.3e}) is not closer to CPU Kahan than plain f32 ({:.3e})", kahan.max_abs, plain.max_abs);
}

#[test]
fn float64_is_refused_on_the_gpu_with_a_clear_error() {
    let _serial = serial();
    let plan = plan(&shifted(16, 4, "Float64", "Rgba32Float"));
    let err = match gpu().prepare(plan) {
        Ok(_) => panic!("a Float64 buffer was accepted on the GPU"),
        Err(e) => e,
    };
    println!("Float64 on the GPU: {err}");
    assert_eq!(err.kind, NodeErrorKind::User);
    assert_eq!(err.node, "acc");
    assert!(err.to_string().contains("Kahan"), "{err}");
}

#[test]
fn nothing_driven_passes_the_input_through() {
    let _serial = serial();
    let text = r#"Graph(size: (48, 40), nodes: {
        "c": Pattern(pattern: Checker(cell: 3, a: (1, 0.5, 0.25, 0.8), b: (0.1, 0.2, 0.3, 0.4))),
        "acc": Accumulate(input: "c", jitter: false),
    }, outputs: { "out": "acc", "in": "c" })"#;
    let plan = plan(text);
    assert!(plan.regions.is_empty());
    let gpu = run_gpu(&plan);
    let m = metrics("no subframes: GPU output vs its input", output(&gpu, "in"), output(&gpu, "out"));
    assert_eq!(m.max_abs, 0.0);
    let cpu = run_cpu(&plan);
    assert_rmse("no subframes", metrics("no subframes: CPU vs GPU", output(&cpu, "out"), output(&gpu, "out")), EXACT);
}

// ---- what runs how often ----

#[test]
fn steps_that_depend_on_nothing_driven_run_once_per_frame() {
    let _serial = serial();
    // Count 0 reads the pattern (depends on nothing driven); Count 1 reads Shift (the offset).
    for n in [1, 4, 64] {
        let text = format!(
            r#"Graph(size: (32, 32), nodes: {{
                "p": Pattern(pattern: Checker(cell: 4)),
                "fixed": Count(input: "p", tag: 0),
                "s": Shift(input: "fixed"),
                "moving": Count(input: "s", tag: 1),
                "acc": Accumulate(input: "moving", subframes: {n}, jitter: false, offset: Box(radius: 2)),
            }}, outputs: {{ "out": "acc" }})"#
        );
        let plan = plan(&text);
        let region = &plan.regions[0];
        let name = |i: &usize| plan.steps[*i].node.as_str();
        assert_eq!(region.direct_steps.iter().map(name).collect::<Vec<_>>(), ["s", "moving"]);
        assert!(region.invariant_steps.iter().map(name).any(|s| s == "fixed"));
        take_counts(0);
        take_counts(1);
        let cpu = run_cpu(&plan);
        let [fixed_cpu, _] = take_counts(0);
        let [moving_cpu, _] = take_counts(1);
        let gpu_images = run_gpu(&plan);
        let [_, fixed_gpu] = take_counts(0);
        let [_, moving_gpu] = take_counts(1);
        println!("{n:>3} subframes: invariant step ran cpu {fixed_cpu} gpu {fixed_gpu}; driven step ran cpu {moving_cpu} gpu {moving_gpu}");
        assert_eq!((fixed_cpu, fixed_gpu), (1, 1), "the invariant step re-ran");
        assert_eq!((moving_cpu, moving_gpu), (n, n), "the driven step ran once per subframe");
        assert_rmse("counted graph", metrics(&format!("counted graph, {n} subframes"), &cpu[0].1, &gpu_images[0].1), EXACT);
    }
}

/// Resident memory of this process in bytes (lavapipe's device memory is host memory).
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: u64 = statm.split_whitespace().nth(1).and_then(|p| p.parse().ok()).expect("statm's resident pages");
    pages * 4096
}

#[test]
fn a_thousand_subframes_without_memory_growth() {
    let _serial = serial();
    const FRAMES: usize = 3;
    for buffer in ["Rgba8Unorm", "Kahan"] {
        let plan = plan(&shifted(32, 1024, buffer, "Rgba32Float"));
        let cpu = run_cpu(&plan).remove(0).1;
        let gpu = gpu();
        let mut exec = gpu.prepare(plan.clone()).unwrap_or_else(|e| panic!("GPU prepare: {e}"));
        let mut subframes = 0;
        let first = exec
            .run(&Default::default(), |_, what| subframes += usize::from(what.contains("subframe")))
            .unwrap_or_else(|e| panic!("GPU run: {e}"))
            .remove(0)
            .1;
        assert_eq!(subframes, 1024, "progress is called once per subframe");
        let (cache, resident) = (gpu.context().pipelines().stats(), resident_bytes());
        let start = std::time::Instant::now();
        for _ in 0..FRAMES {
            let again = exec.run(&Default::default(), |_, _| {}).unwrap_or_else(|e| panic!("GPU run: {e}")).remove(0).1;
            assert_eq!(again.pixels(), first.pixels(), "{buffer}: frames differ");
        }
        let per_frame = start.elapsed() / FRAMES as u32;
        let growth = resident_bytes() as i64 - resident as i64;
        println!("1024 subframes, {buffer}: {per_frame:.2?} a frame; resident memory grew {:.2} MiB over {FRAMES} frames", growth as f64 / 1048576.0);
        assert_eq!(gpu.context().pipelines().stats(), cache, "pipelines or layouts were created per frame");
        // A texture of 32×32 f32 kept per subframe would be 16 KiB × 3072 = 48 MiB.
        assert!(growth < 8 << 20, "{buffer}: resident memory grew by {growth} bytes over {FRAMES} frames");
        assert_rmse(&format!("1024 subframes, {buffer}"), metrics(&format!("1024 subframes, {buffer} buffer"), &cpu, &first), EXACT);
    }
}

// ---- progressive accumulation across frames ----

/// Progressive runs continue across the frames of one execution: a running mean that stops at
/// its maximum (the last frame has no subframes left and returns the buffer as it stands) or
/// turns into a moving average (mult 1 − 1/max before every ACCUM, rounded as the buffer rounds).
#[test]
fn progressive_accumulation_matches_the_cpu_frame_by_frame() {
    let _serial = serial();
    for progressive in ["Stop(max: 40)", "Ema(max: 24)"] {
        for (buffer, graph) in ["Rgba8Unorm", "Rgba16Float", "Rgba32Float", "Kahan"].into_iter().flat_map(|b| [(b, shifted as fn(u32, u32, &str, &str) -> String), (b, shifted_then_mixed)]) {
            // A running mean weighs subframes equally, so progressive runs take box offsets.
            let text = graph(32, 16, buffer, "Rgba32Float")
                .replace("offset: Gaussian(sigma: 1.5, radius: 3)", "offset: Box(radius: 3)")
                .replace("buffer:", &format!("progressive: {progressive}, buffer:"));
            let plan = plan(&text);
            let in_pass = gpu_takes_in_inside_a_pass(&plan);
            let cpu = mirage_cpu::CpuBackend::new(registry().cpu.clone(), None).expect("CPU backend");
            let mut cpu = cpu.prepare(plan.clone()).expect("CPU prepare");
            let gpu = gpu();
            let mut gpu = gpu.prepare(plan.clone()).unwrap_or_else(|e| panic!("GPU prepare: {e}"));
            let mut previous: Option<RgbaImage> = None;
            for frame in 1..=4 {
                let mut subframes = [0, 0];
                let c = cpu.run(&Default::default(), |_, w| subframes[0] += usize::from(w.contains("subframe"))).expect("CPU run").remove(0).1;
                let g = gpu.run(&Default::default(), |_, w| subframes[1] += usize::from(w.contains("subframe"))).unwrap_or_else(|e| panic!("GPU run: {e}")).remove(0).1;
                assert_eq!(subframes[0], subframes[1], "both backends run as many subframes");
                let label = format!("{progressive} {buffer} frame {frame} ({} subframes{})", subframes[1], if in_pass { ", taken in by a fused pass" } else { "" });
                assert_rmse(&label, metrics(&label, &c, &g), EXACT);
                if progressive.starts_with("Stop") && frame == 4 {
                    assert_eq!(subframes[1], 0, "the mean has stopped");
                    assert_eq!(previous.as_ref().map(|p| p.pixels() == g.pixels()), Some(true), "a stopped mean holds still");
                }
                previous = Some(g);
            }
        }
    }
}

// ---- nested accumulation ----

#[test]
fn nested_accumulation_matches_the_cpu() {
    let _serial = serial();
    let text = r#"Graph(size: (96, 64), scene: "scenes/gallery.ron", nodes: {
        "gbuf": Raster,
        "lit":  Shade(gbuffer: "gbuf", background: (0.55, 0.65, 0.8, 1)),
        "seen": Count(input: "lit", tag: 2),
        "aa":   Accumulate(input: "seen", subframes: 4, pattern: Halton),
        "mb":   Accumulate(input: "aa", subframes: 6, pattern: R2, jitter: false, time: true, shutter: (0, 1), buffer: Kahan),
    }, outputs: { "linear": "mb" })"#;
    let plan = plan(text);
    let index = |n: &str| plan.steps.iter().position(|s| s.node == n).unwrap();
    let outer = plan.region_of(index("mb")).expect("mb drives a region");
    assert_eq!(outer.direct_steps, [index("aa")], "the outer loop runs the inner driver, which runs its own");
    take_counts(2);
    let cpu = run_cpu(&plan);
    let [seen_cpu, _] = take_counts(2);
    let gpu = run_gpu(&plan);
    let [_, seen_gpu] = take_counts(2);
    println!("nested 6 × 4 subframes: the innermost step ran cpu {seen_cpu} gpu {seen_gpu}");
    assert_eq!((seen_cpu, seen_gpu), (24, 24));
    let m = metrics("nested: motion blur (6) over anti-aliasing (4)", output(&cpu, "linear"), output(&gpu, "linear"));
    assert_rmse("nested", m, NESTED);
}

