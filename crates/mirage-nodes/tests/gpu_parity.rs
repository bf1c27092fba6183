//! CPU vs GPU parity of every built-in node, on whatever adapter wgpu finds (lavapipe where
//! there is no GPU). A missing adapter fails these tests; it never skips them.
//!
//! Bounds (measured on lavapipe, see the numbers each test prints with `--nocapture`):
//! * Rgba32Float: RMSE ≤ 4e-7 (the WGSL mirrors mirage-core; only pow/division ULPs differ):
//!   measured 1.3e-7 at worst (Tonemap Linear at +1.5 stops, values up to 5), ×3.
//! * Rgba16Float: at most one f16 step (2^-10 of the value: max abs 4.9e-4 on [0, 1], 2e-3 on
//!   [2, 4)), measured exactly one. The CPU rounds to nearest (`half`); lavapipe's f32 → f16
//!   render-target conversion truncates toward zero, so about half the texels sit one step lower.
//! * Rgba8Unorm: max abs ≤ 1/255, measured 0: lavapipe rounds to nearest with ties to even, as
//!   mirage-core's `unorm8` does. The bound is the one code Vulkan allows (it only bounds this
//!   rounding, so other drivers may differ by a code where the f32 values straddle a boundary);
//!   the rounding itself is held to hand-chosen ties by tests/graphs/declared_precision.ron and
//!   mirage-core's format tests.

use mirage_core::color::{Alpha, Transfer};
use mirage_core::io::{FileFormat, write_image};
use mirage_core::metrics::{ErrorMetrics, compare};
use mirage_core::RgbaImage;
use mirage_gpu::GpuBackend;
use mirage_graph::{Limits, Plan, compile_text};
use mirage_nodes::Registry;
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

const F32_RMSE: f64 = 4e-7;
/// AgX on its own: its log2 (Vulkan allows 3 ulp, or 2^-21 absolute in [0.5, 2]) and pow
/// (exp2 of y · log2 x) differ from the CPU's libm, and the curve scales log2 by 1/16.5, then
/// its contrast polynomial (slope up to 3) and the 2.2 power (slope up to 2.2) multiply that:
/// up to about 2^-21 · 3 / 16.5 · 2.2 · 2.3 (the output matrix) ≈ 4e-7 per ulp of log2, so a
/// few ulps give ~1e-6. Measured RMSE 7.4e-7 on lavapipe (exposure 0).
const AGX_F32_RMSE: f64 = 2e-6;
/// In f16 steps at the CPU's value (see [`f16_steps`]).
const F16_STEPS: f64 = 1.0;
const U8_MAX_ABS: f64 = 1.0 / 255.0 + 1e-6;

fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(Registry::with_builtins)
}

/// One device for the whole file: opening one on lavapipe is slow, and tests share it in turn.
fn gpu() -> MutexGuard<'static, GpuBackend> {
    static GPU: OnceLock<Result<Mutex<GpuBackend>, String>> = OnceLock::new();
    match GPU.get_or_init(|| GpuBackend::new(registry().gpu.clone()).map(Mutex::new).map_err(|e| e.to_string())) {
        Ok(m) => m.lock().unwrap_or_else(|p| p.into_inner()),
        Err(e) => panic!("the GPU backend is required for these tests: {e}"),
    }
}

fn plan(text: &str, dir: &Path) -> Arc<Plan> {
    let reg = registry();
    Arc::new(compile_text("t.ron", &text, dir, &reg.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
}

fn run_cpu(plan: &Arc<Plan>) -> Vec<(String, RgbaImage)> {
    let cpu = mirage_cpu::CpuBackend::new(registry().cpu.clone(), None).expect("CPU backend");
    cpu.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).expect("CPU run")
}

fn run_gpu(plan: &Arc<Plan>) -> Vec<(String, RgbaImage)> {
    gpu().prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("GPU run: {e}"))
}

/// The largest difference in units of the f16 step at the CPU's (f16-rounded) value.
fn f16_steps(cpu: &RgbaImage, gpu: &RgbaImage) -> f64 {
    let step = |c: f64| if c.abs() < 2f64.powi(-14) { 2f64.powi(-24) } else { 2f64.powf(c.abs().log2().floor() - 10.0) };
    cpu.pixels()
        .iter()
        .zip(gpu.pixels())
        .flat_map(|(p, q)| (0..4).map(move |i| (p[i] as f64, q[i] as f64)))
        .map(|(c, g)| (c - g).abs() / step(c))
        .fold(0.0, f64::max)
}

struct Parity {
    /// The worst over the outputs.
    metrics: ErrorMetrics,
    f16_steps: f64,
}

/// Runs `text` (in `dir`) on both backends and compares every output.
fn parity_in(label: &str, text: &str, dir: &Path) -> Parity {
    let plan = plan(text, dir);
    let (cpu, gpu) = (run_cpu(&plan), run_gpu(&plan));
    assert_eq!(cpu.len(), gpu.len());
    let mut worst = Parity { metrics: ErrorMetrics { rmse: 0.0, max_abs: 0.0, psnr: f64::INFINITY, non_finite: 0 }, f16_steps: 0.0 };
    for ((name, c), (gname, g)) in cpu.iter().zip(&gpu) {
        assert_eq!(name, gname);
        let m = compare(c, g).unwrap_or_else(|| panic!("{label}: output `{name}` sizes differ: {:?} vs {:?}", c.size(), g.size()));
        let steps = f16_steps(c, g);
        println!("{label:<40} {name:<8} rmse {:.3e}  max abs {:.3e}  f16 steps {steps:.2}", m.rmse, m.max_abs);
        assert_eq!(m.non_finite, 0, "{label}: non-finite pixels");
        worst.metrics.rmse = worst.metrics.rmse.max(m.rmse);
        worst.metrics.max_abs = worst.metrics.max_abs.max(m.max_abs);
        worst.f16_steps = worst.f16_steps.max(steps);
    }
    worst
}

fn parity(label: &str, text: &str) -> Parity {
    parity_in(label, text, Path::new("."))
}

/// The graph `nodes` at 64×64 with output "out" from node "n".
fn graph(nodes: &str) -> String {
    format!("Graph(size: (64, 64), nodes: {{ {nodes} }}, outputs: {{ \"out\": \"n\" }})")
}

const PATTERNS: [(&str, &str); 6] = [
    ("constant", "Constant(color: (0.9, 0.4, 0.1, 0.6))"),
    // 0.3 · 255 = 76.5 and 0.7 · 255 = 178.5: 8-bit ties.
    ("constant on 8-bit ties", "Constant(color: (0.3, 0.7, 0.5, 1))"),
    ("gradient horizontal", "Gradient(from: (0, 0.2, 1, 0.25), to: (1, 0.9, 0, 1))"),
    ("gradient vertical", "Gradient(direction: Vertical, from: (0.1, 0, 0.3, 1), to: (0.7, 1, 0.5, 0.5))"),
    ("checker", "Checker(cell: 5, a: (1, 0.5, 0.25, 0.8), b: (0.1, 0.2, 0.3, 0.4))"),
    ("checker cell 1", "Checker(cell: 1)"),
];

/// The other nodes over two patterns "a" and "b" (premultiplied, partly transparent).
fn composites(format: &str) -> Vec<(String, String)> {
    let inputs = r#""a": Pattern(pattern: Gradient(from: (0, 0.2, 1, 0.25), to: (1, 0.9, 0, 1))),
        "b": Pattern(pattern: Checker(cell: 3, a: (1, 0.5, 0.25, 0.8), b: (0.2, 0.6, 0.9, 0.3))),"#;
    let mut cases = vec![
        ("mix t=0.3".to_owned(), format!(r#"{inputs} "n": Mix(a: "a", b: "b", t: 0.3, format: {format})"#)),
        ("over".to_owned(), format!(r#"{inputs} "n": Over(src: "b", dst: "a", format: {format})"#)),
    ];
    // An HDR ramp with alpha (0 at the left edge, so unpremultiply's α = 0 branch is hit)
    // through every curve and a non-zero exposure.
    let hdr = r#""g": Pattern(pattern: Gradient(direction: Vertical, from: (0, 0, 0, 0), to: (4, 2, 0.5, 1))),"#;
    for curve in ["Linear", "Reinhard", "Aces", "PbrNeutral", "Agx"] {
        for exposure in [0.0, 1.5] {
            cases.push((
                format!("tonemap {curve} exposure {exposure}"),
                format!(r#"{hdr} "n": Tonemap(input: "g", exposure: {exposure}, curve: {curve}, format: {format})"#),
            ));
        }
    }
    cases
}

#[test]
fn rgba32float_matches_the_cpu() {
    for (label, pattern) in PATTERNS {
        let m = parity(&format!("f32 pattern {label}"), &graph(&format!(r#""n": Pattern(pattern: {pattern})"#))).metrics;
        assert!(m.rmse <= F32_RMSE, "f32 pattern {label}: rmse {}", m.rmse);
    }
    for (label, nodes) in composites("Rgba32Float") {
        let m = parity(&format!("f32 {label}"), &graph(&nodes)).metrics;
        let bound = if label.contains("Agx") { AGX_F32_RMSE } else { F32_RMSE };
        assert!(m.rmse <= bound, "f32 {label}: rmse {} (bound {bound})", m.rmse);
    }
}

#[test]
fn rgba16float_is_within_one_f16_step() {
    for (label, pattern) in PATTERNS {
        let p = parity(&format!("f16 pattern {label}"), &graph(&format!(r#""n": Pattern(pattern: {pattern}, format: Rgba16Float)"#)));
        assert!(p.f16_steps <= F16_STEPS, "f16 pattern {label}: {} steps", p.f16_steps);
    }
    for (label, nodes) in composites("Rgba16Float") {
        let p = parity(&format!("f16 {label}"), &graph(&nodes));
        assert!(p.f16_steps <= F16_STEPS, "f16 {label}: {} steps", p.f16_steps);
    }
}

#[test]
fn rgba8unorm_is_within_one_code() {
    for (label, pattern) in PATTERNS {
        let m = parity(&format!("u8 pattern {label}"), &graph(&format!(r#""n": Pattern(pattern: {pattern}, format: Rgba8Unorm)"#))).metrics;
        assert!(m.max_abs <= U8_MAX_ABS, "u8 pattern {label}: max abs {}", m.max_abs);
    }
    for (label, nodes) in composites("Rgba8Unorm") {
        let m = parity(&format!("u8 {label}"), &graph(&nodes)).metrics;
        assert!(m.max_abs <= U8_MAX_ABS, "u8 {label}: max abs {}", m.max_abs);
    }
}

#[test]
fn image_files_match_the_cpu() {
    let dir = tempfile::tempdir().expect("temp dir");
    // 16×12 resampled to 64×64 on the host: both backends get the same pixels.
    let pixels = (0..16 * 12)
        .map(|i| {
            let (x, y) = ((i % 16) as f32 / 15.0, (i / 16) as f32 / 11.0);
            [x * 3.0, y, 1.0 - x, 0.25 + 0.75 * y]
        })
        .collect();
    let image = RgbaImage::from_pixels(16, 12, pixels).expect("image size");
    write_image(&dir.path().join("plate.exr"), &image, FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).expect("write exr");
    let ldr = RgbaImage::from_pixels(16, 12, image.pixels().iter().map(|p| p.map(|c| c.min(1.0))).collect()).expect("image size");
    write_image(&dir.path().join("plate.png"), &ldr, FileFormat::Png8, Transfer::Linear, Alpha::Premultiplied).expect("write png");
    for file in ["plate.exr", "plate.png"] {
        for format in ["Rgba32Float", "Rgba16Float", "Rgba8Unorm"] {
            let text = graph(&format!(r#""n": ImageFile(path: "{file}", format: {format})"#));
            let p = parity_in(&format!("image {file} {format}"), &text, dir.path());
            let (measured, bound) = match format {
                "Rgba32Float" => (p.metrics.rmse, F32_RMSE),
                "Rgba16Float" => (p.f16_steps, F16_STEPS),
                _ => (p.metrics.max_abs, U8_MAX_ABS),
            };
            assert!(measured <= bound, "image {file} {format}: {measured} > {bound}");
        }
    }
}

/// A chain long enough that the compiler aliases slots: the GPU pool must honour it.
#[test]
fn aliased_chain_matches_and_reruns_identically() {
    let text = r#"Graph(size: (64, 64), nodes: {
        "bg": Pattern(pattern: Checker(cell: 5, a: (1, 0.5, 0.25, 0.8))),
        "fg": Pattern(pattern: Gradient(direction: Vertical, from: (0, 0, 1, 0), to: (1, 1, 0, 1))),
        "o": Over(src: "fg", dst: "bg"),
        "m": Mix(a: "o", b: "bg", t: 0.25),
        "o2": Over(src: "m", dst: "fg"),
        "m2": Mix(a: "o2", b: "o", t: 0.75),
        "t": Tonemap(input: "m2", exposure: 1.5, curve: Reinhard),
    }, outputs: { "beauty": "t", "mixed": "m2" })"#;
    // Step by step (fused, the chain is one pass and nothing aliases).
    let p = Arc::new(plan(text, Path::new(".")).unfused());
    assert!(p.slots.len() < p.resources.len(), "expected aliasing: {} slots for {} resources", p.slots.len(), p.resources.len());
    let m = parity("aliased chain", text).metrics;
    assert!(m.rmse <= F32_RMSE, "aliased chain: rmse {}", m.rmse);

    // Running again reuses the readback buffers and builds no pipeline.
    let gpu = gpu();
    let mut exec = gpu.prepare(p.clone()).expect("prepare");
    let stats = gpu.context().pipelines().stats();
    let first = exec.run(&Default::default(), |_, _| {}).expect("first run");
    let mut steps = Vec::new();
    let second = exec.run(&Default::default(), |i, node| steps.push((i, node.to_owned()))).expect("second run");
    assert_eq!(first, second);
    assert_eq!(steps.len(), p.steps.len());
    assert_eq!(gpu.context().pipelines().stats(), stats);
    // A second execution of the same graph shares every pipeline.
    drop(gpu.prepare(p).expect("prepare again"));
    assert_eq!(gpu.context().pipelines().stats(), stats);
}

/// 257 pixels per row is no multiple of the 256-byte copy alignment in any format. The ramp's
/// values i/256 · (1, 0.5, 0.25) are exact in f32 and f16, so those formats agree exactly
/// (measured 0); 8-bit may differ by the one code Vulkan allows (measured 0).
#[test]
fn rows_that_are_not_256_aligned_read_back() {
    for (format, bound) in [("Rgba32Float", 0.0), ("Rgba16Float", 0.0), ("Rgba8Unorm", U8_MAX_ABS)] {
        let text = format!(
            r#"Graph(size: (257, 3), nodes: {{ "n": Pattern(pattern: Gradient(from: (0, 0, 0, 1), to: (1, 0.5, 0.25, 1)), format: {format}) }}, outputs: {{ "out": "n" }})"#
        );
        let p = plan(&text, Path::new("."));
        let (cpu, gpu) = (run_cpu(&p), run_gpu(&p));
        assert_eq!(gpu[0].1.size(), (257, 3));
        let m = compare(&cpu[0].1, &gpu[0].1).expect("same size");
        println!("257-wide {format:<12} max abs {:.3e}", m.max_abs);
        assert!(m.max_abs <= bound, "257-wide {format}: max abs {}", m.max_abs);
        // Each row is the same ramp: a mis-strided readback would shift the rows.
        assert_eq!(gpu[0].1.row(0), gpu[0].1.row(2));
    }
}

#[test]
fn the_adapter_is_reported() {
    let gpu = gpu();
    println!("adapter: {}", gpu.adapter_name());
    assert!(!gpu.adapter_name().is_empty());
    assert!(gpu.max_dimension() >= 4096);
}
