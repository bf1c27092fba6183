//! The per-technique math of mirage-nodes on the CPU, against independent truths: written to
//! kill the mutants `cargo xtask mutants -p mirage-nodes` finds (README: "Mutation testing").
//!
//! * `Accumulate`'s subframe contexts, read from its CPU node: jitter from the pattern's points
//!   (Halton's radical inverses computed here), lens samples on Shirley–Chiu's concentric disk
//!   (in f64 here), shutter times at the centres of n equal slices, image offsets over the
//!   square, Gaussian weights exp(−|o|²/2σ²), weights that sum to 1, the outer context kept.
//! * The accumulation buffer over whole frames: a probe node writes its subframe's jitter as
//!   its colour, so the buffer's output is the weighted mean of the jitters, computed here in
//!   f64 (8-bit buffers: rounded after every operation, as glAccum into an 8-bit buffer);
//!   progressive runs (a running mean that stops, or becomes a moving average) across frames.
//! * Fog, Shade and Shift pixels on hand-built inputs: OpenGL's fog blend, Lambert shading by
//!   hand, bilinear shifts of a linear ramp.
//!
//! f32 against f64: the contexts are one or two f32 operations on f32 points (measured ≤ 8.8e-8,
//! bound 2.5e-7); means over frames accumulate in f32 (measured ≤ 3.7e-8, bound 1.5e-7).

use mirage_core::{ContextDims, PixelFormat, Rgba, RgbaImage, SubframeContext};
use mirage_cpu::{CpuBackend, CpuNode, CpuPass};
use mirage_graph::{Limits, NodeError, NodeSpec, OutputFormat, ParamSpec, Plan, PortType, Step, compile_text};
use mirage_nodes::{NodeKind, Registry};
use std::path::Path;
use std::sync::Arc;

// ---- a test-only node: its colour is its subframe context ----

/// `Probe(what: 0)`: [jitter.x + ½, jitter.y + ½, time, weight]; `what: 1`: [lens.x, lens.y,
/// offset.x, offset.y].
fn probe_kind() -> NodeKind {
    let spec = NodeSpec::new("Probe", "Writes its subframe context as its colour (test only).")
        .output("out", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba32Float), "the context")
        .param(ParamSpec::int("what", 0, 0, 1, "which parts"))
        .reads(ContextDims::ALL);
    NodeKind {
        spec,
        cpu: Arc::new(probe_cpu),
        gpu: Arc::new(|step: &Step, _: &Plan, _: &mirage_gpu::GpuContext| Err(NodeError::internal(&step.node, "CPU only"))),
    }
}

struct ProbeCpu(i64);

fn probe_cpu(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(ProbeCpu(step.params.int("what").map_err(|e| NodeError::param(&step.node, e))?)))
}

impl CpuNode for ProbeCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let s = pass.subframe;
        let v = if self.0 == 0 {
            [s.jitter.x + 0.5, s.jitter.y + 0.5, s.time, s.weight]
        } else {
            [s.lens.x, s.lens.y, s.offset.x, s.offset.y]
        };
        pass.outputs[0].fill(v);
        Ok(())
    }
}

fn registry() -> Registry {
    let mut r = Registry::with_builtins();
    r.register(probe_kind()).unwrap();
    r
}

fn plan(reg: &Registry, nodes: &str, output: &str) -> Plan {
    // 4 × 3: a buffer sized or indexed by w + h, w / h or the like shows.
    let text = format!("Graph(size: (4, 3), nodes: {{ {nodes} }}, outputs: {{ \"out\": \"{output}\" }})");
    compile_text("test.ron", &text, Path::new("."), &reg.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The subframe contexts of the `Accumulate` named "acc" inside `outer`.
fn contexts(accumulate: &str, outer: &SubframeContext) -> Vec<SubframeContext> {
    let reg = registry();
    let plan = plan(&reg, &format!("\"p\": Probe, \"acc\": Accumulate(input: \"p\", {accumulate})"), "acc");
    let step = plan.steps.iter().find(|s| s.node == "acc").expect("the Accumulate step");
    let mut node = (reg.cpu.get("Accumulate").expect("registered"))(step, &plan).expect("CPU node");
    node.subframes(outer).expect("subframes")
}

/// The base-b radical inverse of i, in f64.
fn radical_inverse(mut i: u64, b: u64) -> f64 {
    let (mut inv, mut f) = (0.0, 1.0 / b as f64);
    while i > 0 {
        inv += f * (i % b) as f64;
        i /= b;
        f /= b as f64;
    }
    inv
}

/// Halton's (2, 3) point number `i` (from 0; the sequence skips 0).
fn halton(i: usize) -> [f64; 2] {
    [radical_inverse(i as u64 + 1, 2), radical_inverse(i as u64 + 1, 3)]
}

/// Shirley & Chiu's concentric map of the unit square onto the unit disk, in f64.
fn disk(p: [f64; 2]) -> [f64; 2] {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    let (a, b) = (2.0 * p[0] - 1.0, 2.0 * p[1] - 1.0);
    if a == 0.0 && b == 0.0 {
        return [0.0, 0.0];
    }
    let (r, phi) = if a.abs() > b.abs() { (a, FRAC_PI_4 * (b / a)) } else { (b, FRAC_PI_2 - FRAC_PI_4 * (a / b)) };
    [r * phi.cos(), r * phi.sin()]
}

/// 2.5e-7: 2.9× the 8.8e-8 measured for one or two f32 operations on an f32 point.
const CONTEXT: f64 = 2.5e-7;

#[track_caller]
fn near(got: f32, want: f64, what: &str) {
    assert!((got as f64 - want).abs() <= CONTEXT, "{what}: got {got}, want {want}");
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// The index of the pattern point a subframe's second dimension reads: the one whose
/// transformed point equals `value`, among the pattern's `n` points.
fn index_of(n: usize, value: [f32; 2], map: impl Fn([f64; 2]) -> [f64; 2]) -> usize {
    let hits: Vec<usize> = (0..n).filter(|&j| (0..2).all(|c| (value[c] as f64 - map(halton(j))[c]).abs() <= CONTEXT)).collect();
    assert_eq!(hits.len(), 1, "{value:?} is exactly one of the pattern's points: {hits:?}");
    hits[0]
}

/// Checks that `order` is i ↦ i·s mod n for a stride s coprime with n near n/φ (the golden
/// ratio: consecutive subframes spread over the sequence), and returns s.
fn multiplicative_stride(order: &[usize]) -> usize {
    let n = order.len();
    let s = order[1 % n];
    assert_eq!(gcd(s, n), 1, "stride {s} shares a factor with {n}");
    for (i, &j) in order.iter().enumerate() {
        assert_eq!(j, (i * s) % n, "subframe {i} of {n} reads point {j}, not {i}·{s} mod {n}");
    }
    let golden = n as f64 / 1.618_033_988_749_895;
    assert!((s as f64) <= golden.round() && (s as f64) > golden - 3.0, "stride {s} for {n} should be just below n/φ = {golden:.2}");
    s
}

// ---- Accumulate's contexts ----

#[test]
fn jitter_is_the_pattern_point_scaled_by_the_filter_width() {
    for (width, n) in [(1.0, 16), (2.5, 7)] {
        let subs = contexts(&format!("subframes: {n}, pattern: Halton, filter_width: {width}"), &SubframeContext::default());
        assert_eq!(subs.len(), n);
        for (i, c) in subs.iter().enumerate() {
            let p = halton(i);
            near(c.jitter.x, (p[0] - 0.5) * width, &format!("jitter x {i}"));
            near(c.jitter.y, (p[1] - 0.5) * width, &format!("jitter y {i}"));
            near(c.weight, 1.0 / n as f64, "equal weights");
            assert_eq!((c.lens, c.time, c.offset), (glam::Vec2::ZERO, 0.0, glam::Vec2::ZERO), "nothing else driven");
        }
    }
    // A 3 × 3 grid: cell centres, −1/3, 0, 1/3 pixels at width 1.
    let grid = contexts("subframes: 9, pattern: Grid", &SubframeContext::default());
    for (i, c) in grid.iter().enumerate() {
        near(c.jitter.x, ((i % 3) as f64 + 0.5) / 3.0 - 0.5, "grid x");
        near(c.jitter.y, ((i / 3) as f64 + 0.5) / 3.0 - 0.5, "grid y");
    }
}

#[test]
fn lens_samples_are_the_points_on_the_concentric_disk_in_another_order() {
    for n in [8, 13, 16] {
        let subs = contexts(&format!("subframes: {n}, pattern: Halton, jitter: true, lens: true"), &SubframeContext::default());
        let order: Vec<usize> = subs.iter().map(|c| index_of(n, [c.lens.x, c.lens.y], disk)).collect();
        let s = multiplicative_stride(&order);
        assert!(s > 1, "lens and jitter must not read the same point");
        for (i, c) in subs.iter().enumerate() {
            let p = halton(i);
            near(c.jitter.x, p[0] - 0.5, "jitter keeps the pattern order");
            let d = disk(halton(order[i]));
            near(c.lens.x, d[0], "lens x");
            near(c.lens.y, d[1], "lens y");
        }
    }
}

#[test]
fn shutter_times_are_slice_centres_in_stride_order() {
    let n = 8;
    let subs = contexts("subframes: 8, pattern: Halton, jitter: false, time: true, shutter: (0.25, 1.25)", &SubframeContext::default());
    let slots: Vec<usize> = subs.iter().map(|c| ((c.time as f64 - 0.25) * n as f64 - 0.5).round() as usize).collect();
    multiplicative_stride(&slots);
    for (c, &slot) in subs.iter().zip(&slots) {
        near(c.time, 0.25 + (slot as f64 + 0.5) / n as f64, "time");
        assert_eq!(c.jitter, glam::Vec2::ZERO);
    }
    // A closed shutter: every subframe at its one instant.
    for c in contexts("subframes: 4, pattern: Halton, time: true, shutter: (0.5, 0.5)", &SubframeContext::default()) {
        assert_eq!(c.time, 0.5);
    }
}

#[test]
fn offsets_cover_the_square_and_gaussian_taps_are_weighted() {
    let n = 16;
    let boxed = contexts("subframes: 16, pattern: Halton, jitter: false, offset: Box(radius: 2.0)", &SubframeContext::default());
    let order: Vec<usize> = boxed
        .iter()
        .map(|c| index_of(n, [c.offset.x, c.offset.y], |p| [(2.0 * p[0] - 1.0) * 2.0, (2.0 * p[1] - 1.0) * 2.0]))
        .collect();
    // The third dimension reads point i·s² mod n.
    let lens = contexts("subframes: 16, pattern: Halton, jitter: false, lens: true", &SubframeContext::default());
    let s = multiplicative_stride(&lens.iter().map(|c| index_of(n, [c.lens.x, c.lens.y], disk)).collect::<Vec<_>>());
    for (i, &j) in order.iter().enumerate() {
        assert_eq!(j, (i * s * s) % n, "offset of subframe {i}");
        near(boxed[i].weight, 1.0 / n as f64, "box weights are equal");
    }
    // Gaussian: the same offsets, weights exp(−|o|²/2σ²) normalised to sum 1.
    let sigma = 0.75f64;
    let gauss = contexts("subframes: 16, pattern: Halton, jitter: false, offset: Gaussian(sigma: 0.75, radius: 2.0)", &SubframeContext::default());
    let kernel: Vec<f64> = gauss
        .iter()
        .map(|c| (-((c.offset.x as f64).powi(2) + (c.offset.y as f64).powi(2)) / (2.0 * sigma * sigma)).exp())
        .collect();
    let total: f64 = kernel.iter().sum();
    for (i, c) in gauss.iter().enumerate() {
        assert_eq!(c.offset, boxed[i].offset);
        assert!(
            (c.weight as f64 - kernel[i] / total).abs() <= 1e-6 * (kernel[i] / total).max(1e-3),
            "weight {i}: {} vs {}",
            c.weight,
            kernel[i] / total
        );
    }
}

#[test]
fn explicit_offsets_and_their_weights() {
    let subs = contexts("pattern: Offsets(points: [(0.25, -0.125, 1.0), (-0.5, 0.375, 3.0)]), filter_width: 2.0", &SubframeContext::default());
    assert_eq!(subs.len(), 2);
    near(subs[0].jitter.x, 0.5, "x 0");
    near(subs[0].jitter.y, -0.25, "y 0");
    near(subs[1].jitter.x, -1.0, "x 1");
    near(subs[1].jitter.y, 0.75, "y 1");
    assert_eq!([subs[0].weight, subs[1].weight], [0.25, 0.75]);
}

#[test]
fn undriven_parts_of_the_outer_context_are_kept() {
    let outer = SubframeContext {
        jitter: glam::Vec2::new(0.1, 0.2),
        lens: glam::Vec2::new(0.3, 0.4),
        time: 0.7,
        offset: glam::Vec2::new(1.5, -2.0),
        weight: 0.5,
    };
    for c in contexts("subframes: 4, pattern: Halton, jitter: false, time: true", &outer) {
        assert_eq!((c.jitter, c.lens, c.offset), (outer.jitter, outer.lens, outer.offset));
        assert_eq!(c.weight, 0.25, "weights are the accumulation's own");
    }
    for (i, c) in contexts("subframes: 4, pattern: Halton", &outer).iter().enumerate() {
        assert_eq!((c.time, c.lens, c.offset), (outer.time, outer.lens, outer.offset));
        near(c.jitter.x, halton(i)[0] - 0.5, "jitter replaces the outer one");
    }
}

// ---- the accumulation buffer over frames ----

/// Runs `frames` frames of Probe → Accumulate(settings) and returns each frame's output pixel.
fn frames(settings: &str, frames: usize) -> Vec<Rgba> {
    let reg = registry();
    let plan = Arc::new(plan(&reg, &format!("\"p\": Probe, \"acc\": Accumulate(input: \"p\", {settings})"), "acc"));
    let cpu = CpuBackend::new(reg.cpu.clone(), Some(1)).expect("CPU backend");
    let mut run = cpu.prepare(plan).expect("prepare");
    (0..frames)
        .map(|_| {
            let out = run.run(&SubframeContext::default(), |_, _| {}).expect("run");
            let img: &RgbaImage = &out.iter().find(|(n, _)| n == "out").expect("output").1;
            assert!(img.pixels().iter().all(|p| *p == img.pixels()[0]), "every pixel accumulated alike");
            img.pixels()[0]
        })
        .collect()
}

/// The probe's colour for Halton point i: (x, y) of the point, time 0, weight w.
fn probe(i: usize, w: f64) -> [f64; 4] {
    let p = halton(i);
    [p[0], p[1], 0.0, w]
}

/// 1.5e-7: 4× the 3.7e-8 measured for means accumulated in f32.
const MEAN: f64 = 1.5e-7;

#[track_caller]
fn near4(got: Rgba, want: [f64; 4], bound: f64, what: &str) {
    for c in 0..4 {
        assert!((got[c] as f64 - want[c]).abs() <= bound, "{what} channel {c}: got {got:?}, want {want:?}");
    }
}

#[test]
fn each_frame_is_the_mean_of_its_subframes_in_every_f32_or_better_buffer() {
    let n = 12;
    // The mean of Σ w·c with w = 1/n: the channels are the mean point and w itself.
    let mut want = [0.0; 4];
    for i in 0..n {
        let p = probe(i, 1.0 / n as f64);
        for c in 0..4 {
            want[c] += p[c] / n as f64;
        }
    }
    for buffer in ["Rgba32Float", "Kahan", "Float64"] {
        let out = frames(&format!("subframes: {n}, pattern: Halton, buffer: {buffer}"), 2);
        near4(out[0], want, MEAN, buffer);
        // Not progressive: every frame starts again (LOAD), so frame 2 equals frame 1.
        assert_eq!(out[1], out[0], "{buffer}");
    }
    // f16: within half an f16 ulp (2⁻¹¹ relative) per operation, n operations (the bound
    // rounding allows, not a measurement: the f16 buffer's own tests are in accumulate.rs).
    let half = frames(&format!("subframes: {n}, pattern: Halton, buffer: Rgba16Float"), 1)[0];
    near4(half, want, n as f64 * 2f64.powi(-11), "Rgba16Float");
}

/// glAccum into an 8-bit buffer: LOAD then ACCUM, each result rounded to the nearest 1/255.
#[test]
fn an_8_bit_buffer_rounds_after_every_operation() {
    let n = 6;
    let q = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round_ties_even() / 255.0;
    let w = 1.0 / n as f64;
    let mut acc = [0.0; 4];
    for i in 0..n {
        let p = probe(i, w);
        for c in 0..4 {
            acc[c] = q(if i == 0 { w * p[c] } else { acc[c] + w * p[c] });
        }
    }
    let out = frames(&format!("subframes: {n}, pattern: Halton, buffer: Rgba8Unorm"), 1)[0];
    // The f32 arithmetic may land a rounding the other way: at most one step of 1/255.
    near4(out, acc, 1.0 / 255.0 + 1e-6, "Rgba8Unorm");
    let exact: Vec<f64> = (0..4).map(|c| (0..n).map(|i| w * probe(i, w)[c]).sum()).collect();
    assert!((0..4).any(|c| (out[c] as f64 - exact[c]).abs() > 1e-4), "the 8-bit buffer rounds: {out:?} vs {exact:?}");
}

#[test]
fn progressive_running_mean_continues_the_sequence_then_stops() {
    // 4 subframes a frame, stop at 10: frames of 4, 4, 2, then nothing; in every buffer that
    // holds f32 or better.
    for buffer in ["Rgba32Float", "Kahan", "Float64"] {
        let out = frames(&format!("subframes: 4, pattern: Halton, buffer: {buffer}, progressive: Stop(max: 10)"), 5);
        let mean = |k: usize| {
            let mut m = [0.0; 4];
            for i in 0..k {
                let p = probe(i, 0.25);
                for c in 0..2 {
                    m[c] += p[c] / k as f64;
                }
            }
            m
        };
        for (frame, k) in [(0, 4), (1, 8), (2, 10), (3, 10), (4, 10)] {
            let (got, want) = (out[frame], mean(k));
            for c in 0..2 {
                assert!((got[c] as f64 - want[c]).abs() <= MEAN, "{buffer} frame {frame}: mean of {k} points, got {got:?}, want {want:?}");
            }
        }
    }
}

#[test]
fn progressive_ema_forgets_with_weight_one_over_max() {
    // A running mean of the first 8 points, then acc = (1 − 1/8)·acc + (1/8)·c.
    for buffer in ["Rgba32Float", "Kahan", "Float64"] {
        let out = frames(&format!("subframes: 4, pattern: Halton, buffer: {buffer}, progressive: Ema(max: 8)"), 4);
        let mut acc = [0.0f64; 2];
        let mut want = Vec::new();
        for i in 0..16 {
            let w = if i < 8 { 1.0 / (i + 1) as f64 } else { 1.0 / 8.0 };
            let p = halton(i);
            for c in 0..2 {
                acc[c] = (1.0 - w) * acc[c] + w * p[c];
            }
            if i % 4 == 3 {
                want.push(acc);
            }
        }
        for (frame, w) in want.iter().enumerate() {
            for c in 0..2 {
                assert!((out[frame][c] as f64 - w[c]).abs() <= MEAN, "{buffer} frame {frame}: got {:?}, want {w:?}", out[frame]);
            }
        }
    }
}

// ---- Fog, Shade, Shift on hand-built inputs ----

/// A node with a fixed G-buffer: depth (eye z 0.5, eye z, distance, coverage), position,
/// normal, albedo as params; the Raster's output names and types.
fn gbuffer_kind() -> NodeKind {
    let spec = NodeSpec::new("FixedGbuf", "A one-texel G-buffer from its parameters (test only).")
        .output("depth", PortType::Depth, OutputFormat::Fixed(PixelFormat::Rgba32Float), "")
        .output("position", PortType::GBuffer("position"), OutputFormat::Fixed(PixelFormat::Rgba32Float), "")
        .output("normal", PortType::GBuffer("normal"), OutputFormat::Fixed(PixelFormat::Rgba32Float), "")
        .output("albedo", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba32Float), "")
        .output("material", PortType::GBuffer("material"), OutputFormat::Fixed(PixelFormat::Rgba32Float), "")
        .param(ParamSpec::color("depth", [0.0; 4], ""))
        .param(ParamSpec::color("position", [0.0; 4], ""))
        .param(ParamSpec::color("normal", [0.0; 4], ""))
        .param(ParamSpec::color("albedo", [0.0; 4], ""))
        .param(ParamSpec::color("material", [0.0; 4], ""));
    NodeKind {
        spec,
        cpu: Arc::new(gbuf_cpu),
        gpu: Arc::new(|step: &Step, _: &Plan, _: &mirage_gpu::GpuContext| Err(NodeError::internal(&step.node, "CPU only"))),
    }
}

struct GbufCpu([Rgba; 5]);

fn gbuf_cpu(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let get = |n: &str| step.params.color(n).map_err(|e| NodeError::param(&step.node, e));
    Ok(Box::new(GbufCpu([get("depth")?, get("position")?, get("normal")?, get("albedo")?, get("material")?])))
}

impl CpuNode for GbufCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        for (o, v) in pass.outputs.iter_mut().zip(self.0) {
            o.fill(v);
        }
        Ok(())
    }
}

fn run_graph(text: &str) -> Rgba {
    let mut reg = registry();
    reg.register(gbuffer_kind()).unwrap();
    let plan = compile_text("test.ron", text, Path::new("."), &reg.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let cpu = CpuBackend::new(reg.cpu.clone(), Some(1)).expect("CPU backend");
    let out = cpu.prepare(Arc::new(plan)).and_then(|mut e| e.run(&SubframeContext::default(), |_, _| {})).expect("run");
    out.iter().find(|(n, _)| n == "out").expect("output").1.pixels()[0]
}

fn fog(color: &str, depth: &str, mode: &str, extra: &str) -> Rgba {
    run_graph(&format!(
        "Graph(size: (1, 1), nodes: {{ \"c\": Pattern(pattern: Constant(color: {color})), \"g\": FixedGbuf(depth: {depth}), \"fog\": Fog(color: \"c\", depth: \"g.depth\", mode: {mode}, fog_color: (0.0, 1.0, 0.5, 1.0){extra}) }}, outputs: {{ \"out\": \"fog\" }})"
    ))
}

#[test]
fn fog_pixels_by_hand() {
    // Straight colour (1, 0.5, 0.25) at alpha 0.5: premultiplied (0.5, 0.25, 0.125, 0.5).
    // Linear fog from 2 to 10, eye z 4: f = 6/8 = 0.75; f·C + (1 − f)·α·Cf.
    let c = "(1.0, 0.5, 0.25, 0.5)";
    let k = 0.25 * 0.5;
    let want = [0.5 * 0.75, 0.25 * 0.75 + k, 0.125 * 0.75 + 0.5 * k, 0.5];
    assert_eq!(fog(c, "(0.0, 4.0, 8.0, 1.0)", "Linear(start: 2.0, end: 10.0)", ""), want);
    // Radial distance reads the third channel: d = 8, f = 0.25.
    let k = 0.75 * 0.5;
    assert_eq!(
        fog(c, "(0.0, 4.0, 8.0, 1.0)", "Linear(start: 2.0, end: 10.0)", ", distance: Radial"),
        [0.5 * 0.25, 0.25 * 0.25 + k, 0.125 * 0.25 + 0.5 * k, 0.5]
    );
    // Exp and Exp2 at d = 4, density 0.25: exp(−1) either way.
    let f = (-1.0f64).exp();
    for mode in ["Exp(density: 0.25)", "Exp2(density: 0.25)"] {
        let got = fog(c, "(0.0, 4.0, 8.0, 1.0)", mode, "");
        let want = [0.5 * f, 0.25 * f + (1.0 - f) * 0.5, 0.125 * f + (1.0 - f) * 0.25, 0.5];
        for i in 0..4 {
            assert!((got[i] as f64 - want[i]).abs() < 1.2e-7, "{mode} channel {i}: {got:?} vs {want:?}");
        }
    }
    // Exp2 at d = 8: exp(−4), not exp(−2).
    let got = fog(c, "(0.0, 8.0, 8.0, 1.0)", "Exp2(density: 0.25)", "")[0] as f64;
    assert!((got - 0.5 * (-4.0f64).exp()).abs() < 1e-8, "{got}");
    // No coverage: the opaque fog colour, or the colour kept.
    assert_eq!(fog(c, "(0.0, 4.0, 8.0, 0.0)", "Linear(start: 2.0, end: 10.0)", ""), [0.0, 1.0, 0.5, 1.0]);
    assert_eq!(fog(c, "(0.0, 4.0, 8.0, 0.0)", "Linear(start: 2.0, end: 10.0)", ", background: Keep"), [0.5, 0.25, 0.125, 0.5]);
    // Coverage just above 0 is fogged.
    assert_eq!(fog(c, "(0.0, 4.0, 8.0, 0.001)", "Linear(start: 2.0, end: 10.0)", "")[0], 0.5 * 0.75);
}

fn shade(gbuf: &str, model: &str, lights: &str, background: &str) -> Rgba {
    run_graph(&format!(
        "Graph(size: (1, 1), scene: Scene(cameras: {{ \"main\": (position: (0, 0, 5), look_at: (0, 0, 0)) }}, lights: [ {lights} ], objects: {{}}), nodes: {{ \"g\": FixedGbuf({gbuf}), \"s\": Shade(gbuffer: \"g\", model: {model}, background: {background}) }}, outputs: {{ \"out\": \"s\" }})"
    ))
}

#[test]
fn shade_pixels_by_hand() {
    let gbuf = "depth: (0.0, 1.0, 1.0, 1.0), position: (0.0, 0.0, 0.0, 1.0), normal: (0.0, 0.0, 1.0, 0.0), albedo: (0.5, 0.25, 1.0, 1.0)";
    let none = "(0.0, 0.0, 0.0, 0.0)";
    // Unlit: the albedo.
    assert_eq!(shade(gbuf, "Unlit", "", none), [0.5, 0.25, 1.0, 1.0]);
    // A directional light from 60° off the normal, radiance (2, 2, 2) (colour 1, intensity 2):
    // E = 2·cos 60° = 1; ambient 0.25 adds to it.
    let lights = "Directional(direction: (-0.8660254037844386, 0.0, -0.5), color: (1, 1, 1), intensity: 2.0), Ambient(color: (1, 1, 1), intensity: 0.25)";
    let got = shade(gbuf, "Lambert", lights, none);
    let e = 2.0 * 0.5 + 0.25;
    for (i, a) in [0.5, 0.25, 1.0].iter().enumerate() {
        assert!((got[i] as f64 - a * e).abs() < 2e-7, "channel {i}: {got:?}");
    }
    assert_eq!(got[3], 1.0);
    // From behind: only the ambient term.
    let behind = "Directional(direction: (0.0, 0.0, 1.0), color: (1, 1, 1), intensity: 2.0), Ambient(color: (1, 1, 1), intensity: 0.25)";
    assert_eq!(shade(gbuf, "Lambert", behind, none), [0.125, 0.0625, 0.25, 1.0]);
    // A point light 2 above the texel, intensity 8, colour (1, 0.5, 0.25): E = 8/2² · (1, 0.5, 0.25).
    let bulb = "Point(position: (0.0, 0.0, 2.0), color: (1.0, 0.5, 0.25), intensity: 8.0)";
    assert_eq!(shade(gbuf, "Lambert", bulb, none), [0.5 * 2.0, 0.25 * 1.0, 1.0 * 0.5, 1.0]);
    // Half coverage: the resolved position carries the coverage, so the point is (0, 0, 1), 2
    // from a light at z = 3 (E = 8/4 = 2), and the lit colour adds half the background.
    let edge_lit = "depth: (0.0, 1.0, 1.0, 0.5), position: (0.0, 0.0, 0.5, 0.5), normal: (0.0, 0.0, 0.5, 0.0), albedo: (0.25, 0.125, 0.5, 0.5)";
    let bulb3 = "Point(position: (0.0, 0.0, 3.0), color: (1.0, 1.0, 1.0), intensity: 8.0)";
    assert_eq!(shade(edge_lit, "Lambert", bulb3, "(1.0, 0.5, 0.0, 0.5)"), [0.5 + 0.25, 0.25 + 0.125, 1.0, 0.5 + 0.25]);
    // Half coverage (a multisampled edge, resolved: albedo and position carry the coverage):
    // lit·1 + background·(1 − ½), background premultiplied.
    let edge = "depth: (0.0, 1.0, 1.0, 0.5), position: (0.0, 0.0, 0.0, 0.5), normal: (0.0, 0.0, 2.0, 0.0), albedo: (0.25, 0.125, 0.5, 0.5)";
    // Background (1, 0.5, 0, 0.5) premultiplied is (0.5, 0.25, 0, 0.5).
    assert_eq!(shade(edge, "Unlit", "", "(1.0, 0.5, 0.0, 0.5)"), [0.25 + 0.5 * 0.5, 0.125 + 0.25 * 0.5, 0.5, 0.5 + 0.5 * 0.5]);
    // No coverage: the background, premultiplied.
    let empty = "depth: (0.0, 1.0, 1.0, 0.0), albedo: (0.25, 0.125, 0.5, 0.5)";
    assert_eq!(shade(empty, "Lambert", lights, "(1.0, 0.5, 0.0, 0.5)"), [0.5, 0.25, 0.0, 0.5]);
    // The specular models: the eye is the camera at (0, 0, 5), straight above the texel
    // (v = +z); the light 60° off the normal (l = (sin 60°, 0, cos 60°)). Phong: r = 2(n·l)n − l
    // = (−sin 60°, 0, cos 60°), r·v = ½; Blinn-Phong: h = normalize(l + v), n·h = cos 30°.
    // Specular (1, 0.5, 0.25), shininess 1 (the test node's colour parameter holds at most 1),
    // E = 2: Phong adds 2·½·k, Blinn-Phong 2·cos 30°·k, to the Lambert value albedo·1.25.
    let shiny = format!("{gbuf}, material: (1.0, 0.5, 0.25, 1.0)");
    for (model, s) in [("Phong", 0.5), ("BlinnPhong", 0.75f64.sqrt())] {
        let got = shade(&shiny, model, lights, none);
        for (i, (a, k)) in [(0.5, 1.0), (0.25, 0.5), (1.0, 0.25)].iter().enumerate() {
            // Measured within 1.2e-7 (one rounding of the cosines and the power).
            assert!((got[i] as f64 - (a * e + 2.0 * s * k)).abs() < 5e-7, "{model} channel {i}: {got:?}");
        }
        assert_eq!(got[3], 1.0);
        // A light from behind makes no highlight: only the ambient term is left.
        assert_eq!(shade(&shiny, model, behind, none), [0.125, 0.0625, 0.25, 1.0]);
    }
    // Lambert ignores the material.
    assert_eq!(shade(&shiny, "Lambert", lights, none), shade(gbuf, "Lambert", lights, none));
}

// ---- what the nodes' checks accept and reject, at each boundary ----

fn checked(nodes: &str) -> Result<Plan, String> {
    let mut reg = registry();
    reg.register(gbuffer_kind()).unwrap();
    let text = format!(
        "Graph(size: (2, 1), scene: Scene(cameras: {{ \"main\": (position: (0, 0, 5), look_at: (0, 0, 0)) }}, objects: {{}}), nodes: {{ \"p\": Probe, {nodes} }}, outputs: {{ \"out\": \"x\" }})"
    );
    compile_text("test.ron", &text, Path::new("."), &reg.specs, &Limits::default())
}

#[track_caller]
fn accepts(accumulate: &str) {
    if let Err(e) = checked(&format!("\"x\": Accumulate(input: \"p\", {accumulate})")) {
        panic!("`{accumulate}` should be accepted: {e}");
    }
}

#[track_caller]
fn rejects(accumulate: &str, needles: &[&str]) {
    let e = checked(&format!("\"x\": Accumulate(input: \"p\", {accumulate})")).expect_err(accumulate);
    for n in needles {
        assert!(e.contains(n), "`{accumulate}`: {e}");
    }
}

#[test]
fn accumulate_checks_square_patterns_offsets_progressive_and_shutter() {
    // Square patterns: 1, 16 are squares; 15 lies between 9 and 16, 8 between 4 and 9.
    accepts("subframes: 16, pattern: Grid");
    accepts("subframes: 1, pattern: Grid");
    accepts("subframes: 15, pattern: Halton");
    rejects("subframes: 15, pattern: Grid", &["Grid needs a square number of subframes, not 15", "9", "16"]);
    rejects("subframes: 8, pattern: Stratified(seed: 2)", &["Stratified needs a square number of subframes, not 8", "4", "9"]);
    // Offsets: on the square's edge is inside; x or y past it is not.
    accepts("pattern: Offsets(points: [(0.5, -0.5, 1.0), (-0.5, 0.5, 1.0)])");
    rejects("pattern: Offsets(points: [(0.5001, 0.0, 1.0)])", &["outside"]);
    rejects("pattern: Offsets(points: [(0.0, -0.5001, 1.0)])", &["outside"]);
    // Weights: a zero among positive ones is fine; all zero, or any negative, is not.
    accepts("pattern: Offsets(points: [(0.0, 0.0, 0.0), (0.1, 0.1, 1.0)])");
    rejects("pattern: Offsets(points: [(0.0, 0.0, 0.0)])", &["weights"]);
    rejects("pattern: Offsets(points: [(0.0, 0.0, -1.0), (0.1, 0.1, 2.0)])", &["weights"]);
    // Progressive runs weigh subframes equally.
    accepts("subframes: 16, pattern: Halton, offset: Box(radius: 1.0), progressive: Stop(max: 64)");
    rejects("subframes: 16, pattern: Halton, offset: Gaussian(sigma: 1.0, radius: 2.0), progressive: Stop(max: 64)", &["equal"]);
    accepts("pattern: Offsets(points: [(0.0, 0.0, 2.0), (0.1, 0.1, 2.0)]), progressive: Stop(max: 8)");
    rejects("pattern: Offsets(points: [(0.0, 0.0, 2.0), (0.1, 0.1, 3.0)]), progressive: Stop(max: 8)", &["equal"]);
    // Not progressive, unequal weights are the point of Offsets.
    accepts("pattern: Offsets(points: [(0.0, 0.0, 2.0), (0.1, 0.1, 3.0)])");
    // Patterns that repeat every frame need a maximum that is a multiple of their points;
    // sequences continue, so any maximum is unbiased.
    accepts("subframes: 16, pattern: Grid, progressive: Stop(max: 48)");
    rejects("subframes: 16, pattern: Grid, progressive: Stop(max: 40)", &["multiple", "32", "48"]);
    rejects("subframes: 16, pattern: Grid, progressive: Ema(max: 24)", &["multiple"]);
    accepts("subframes: 16, pattern: Halton, progressive: Stop(max: 40)");
    rejects(
        "pattern: Offsets(points: [(0.0, 0.0, 1.0), (0.1, 0.1, 1.0), (0.2, 0.2, 1.0)]), progressive: Stop(max: 4)",
        &["multiple"],
    );
    // The shutter may be an instant, not negative.
    accepts("time: true, shutter: (0.5, 0.5)");
    rejects("time: true, shutter: (0.6, 0.5)", &["closes (0.5) before it opens (0.6)"]);
}

#[test]
fn fog_and_shade_checks() {
    let fog = |mode: &str| checked(&format!("\"g\": FixedGbuf, \"x\": Fog(color: \"p\", depth: \"g.depth\", mode: {mode})"));
    let e = fog("Linear(start: 1.0, end: 1.0)").unwrap_err();
    assert!(e.contains("start ≠ end"), "{e}");
    assert!(fog("Linear(start: 1.0, end: 1.001)").is_ok());
    assert!(fog("Linear(start: 2.0, end: 1.0)").is_ok(), "reversed is fine");
    assert!(fog("Linear(start: -3e38, end: 3e38)").unwrap_err().contains("overflows"));
    let shade = |model: &str, n: usize| {
        let lights = vec!["Ambient(color: (1, 1, 1), intensity: 0.1)"; n].join(", ");
        let mut reg = registry();
        reg.register(gbuffer_kind()).unwrap();
        let text = format!(
            "Graph(size: (2, 1), scene: Scene(cameras: {{ \"main\": (position: (0, 0, 5), look_at: (0, 0, 0)) }}, lights: [{lights}], objects: {{}}), nodes: {{ \"g\": FixedGbuf, \"x\": Shade(gbuffer: \"g\", model: {model}) }}, outputs: {{ \"out\": \"x\" }})"
        );
        compile_text("test.ron", &text, Path::new("."), &reg.specs, &Limits::default())
    };
    if let Err(e) = shade("Lambert", 16) {
        panic!("16 lights fit the uniform block: {e}");
    }
    assert!(shade("Lambert", 17).unwrap_err().contains("at most 16"));
    assert!(shade("Unlit", 17).is_ok(), "unlit shading needs no lights");
}

#[test]
fn repeating_patterns_take_the_same_points_every_progressive_frame() {
    // A 2 × 2 grid, stop at 8: the second frame takes the four cell centres again (a larger
    // grid's points would move the mean), so every frame's mean is the centres' (½, ½).
    for (settings, want) in [
        ("subframes: 4, pattern: Grid, progressive: Stop(max: 8)", [0.5, 0.5]),
        ("pattern: Offsets(points: [(-0.25, 0.125, 1.0), (0.25, 0.375, 1.0)]), progressive: Stop(max: 6)", [0.5, 0.75]),
    ] {
        let out = frames(settings, 4);
        for (f, px) in out.iter().enumerate() {
            for c in 0..2 {
                assert!((px[c] as f64 - want[c]).abs() <= MEAN, "{settings}, frame {f}: {px:?}");
            }
        }
    }
}

#[test]
fn offsets_on_the_square_s_edge_stay_inside_the_unit_square() {
    // The patterns' points lie in [0, 1)²: an offset of +½ maps just inside, −½ onto 0.
    let subs = contexts("pattern: Offsets(points: [(0.5, -0.5, 1.0)]), lens: true", &SubframeContext::default());
    let x = subs[0].jitter.x;
    assert!(x < 0.5 && x >= 0.5 - f32::EPSILON, "{x}");
    assert_eq!(subs[0].jitter.y, -0.5);
    let y = contexts("pattern: Offsets(points: [(-0.5, 0.5, 1.0)])", &SubframeContext::default())[0].jitter;
    assert!(y.y < 0.5 && y.y >= 0.5 - f32::EPSILON && y.x == -0.5, "{y}");
    // On the disk: the corner (1 − ε, 0) of the square maps to the rim at −π/4.
    let d = disk([1.0 - f32::EPSILON as f64, 0.0]);
    near(subs[0].lens.x, d[0], "lens x");
    near(subs[0].lens.y, d[1], "lens y");
}

fn underflowing_gaussian() -> Vec<SubframeContext> {
    // σ = 0.001 px over offsets of several pixels: every Gaussian weight is exp(−10⁶ or more) = 0
    // in f32.
    let subs = contexts("subframes: 4, pattern: Halton, jitter: false, offset: Gaussian(sigma: 0.001, radius: 8.0)", &SubframeContext::default());
    assert!(subs.iter().all(|c| c.offset.length() > 0.5), "no offset at the kernel's centre");
    subs
}

#[test]
fn weights_that_all_underflow_are_never_divided_by_their_zero_sum() {
    for c in underflowing_gaussian() {
        assert!(c.weight.is_finite() && c.weight >= 0.0, "{}", c.weight);
    }
}

/// The documented fallback ("weights sum to 1"): the plain mean. (The code once scaled the zero
/// weights by 1/n, so they stayed 0 and the accumulation returned black.)
#[test]
fn weights_that_all_underflow_fall_back_to_the_mean() {
    for c in underflowing_gaussian() {
        assert_eq!(c.weight, 0.25);
    }
}

#[test]
fn a_point_light_at_the_point_itself_adds_nothing() {
    // Its direction is undefined (distance 0): no light, where an ambient light always adds.
    let gbuf = "depth: (0.0, 1.0, 1.0, 1.0), position: (0.0, 0.0, 2.0, 1.0), normal: (0.0, 0.0, 1.0, 0.0), albedo: (0.5, 0.25, 1.0, 1.0)";
    assert_eq!(
        shade(gbuf, "Lambert", "Point(position: (0.0, 0.0, 2.0), color: (1, 1, 1), intensity: 8.0)", "(0.0, 0.0, 0.0, 0.0)"),
        [0.0, 0.0, 0.0, 1.0]
    );
    assert_eq!(shade(gbuf, "Lambert", "Ambient(color: (1, 1, 1), intensity: 2.0)", "(0.0, 0.0, 0.0, 0.0)"), [1.0, 0.5, 2.0, 1.0]);
}

/// The whole image of output "out".
fn image_of(text: &str) -> RgbaImage {
    let reg = registry();
    let plan = compile_text("test.ron", text, Path::new("."), &reg.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let cpu = CpuBackend::new(reg.cpu.clone(), Some(1)).expect("CPU backend");
    let out = cpu.prepare(Arc::new(plan)).and_then(|mut e| e.run(&SubframeContext::default(), |_, _| {})).expect("run");
    out.into_iter().find(|(n, _)| n == "out").expect("output").1
}

#[test]
fn shift_moves_a_ramp_by_the_subframe_offset() {
    // One subframe whose offset is (2·qx·r, 2·qy·r) for the single point (qx, qy) and radius r:
    // (0.5, 0) px or (0, −0.5) px. A ramp of 8 columns (or 4 rows) from 0 to 1 holds i/7 (i/3) at
    // pixel i; moved by +½ px, pixel i samples i − ½, clamped at the edge: (i − ½)/7, and 0 at 0.
    let graph = |direction: &str, size: (u32, u32), q: (f32, f32)| {
        format!(
            "Graph(size: ({}, {}), nodes: {{ \"ramp\": Pattern(pattern: Gradient(from: (0, 0, 0, 1), to: (1, 1, 1, 1), direction: {direction})), \"s\": Shift(input: \"ramp\"), \"out\": Accumulate(input: \"s\", jitter: false, pattern: Offsets(points: [({}, {}, 1.0)]), offset: Box(radius: 1.0)) }}, outputs: {{ \"out\": \"out\" }})",
            size.0, size.1, q.0, q.1
        )
    };
    let h = image_of(&graph("Horizontal", (8, 2), (0.25, 0.0)));
    for y in 0..2 {
        for x in 0..8u32 {
            let want = (x as f64 - 0.5).max(0.0) / 7.0;
            let got = h.get(x, y).unwrap();
            assert!((got[0] as f64 - want).abs() < 1e-7 && got[3] == 1.0, "({x}, {y}): {got:?} vs {want}");
        }
    }
    // Up by ½ px: row i samples i + ½, clamped at the bottom edge.
    let v = image_of(&graph("Vertical", (2, 4), (0.0, -0.25)));
    for y in 0..4u32 {
        let want = (y as f64 + 0.5).min(3.0) / 3.0;
        let got = v.get(1, y).unwrap();
        assert!((got[1] as f64 - want).abs() < 1e-7, "row {y}: {got:?} vs {want}");
    }
}

// ---- whole images: every row and column, so indexing mistakes show ----

fn aces(x: f64) -> f64 {
    (x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

fn srgb_encode(c: f64) -> f64 {
    if c <= 0.0031308 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

#[test]
fn compositing_and_tone_mapping_nodes_by_hand() {
    let two = |extra: &str, out: &str| {
        image_of(&format!(
            "Graph(size: (3, 2), nodes: {{ \"a\": Pattern(pattern: Constant(color: (1.0, 0.5, 0.25, 0.5))), \"b\": Pattern(pattern: Constant(color: (0.0, 1.0, 0.5, 1.0))), {extra} }}, outputs: {{ \"out\": \"{out}\" }})"
        ))
    };
    // Premultiplied a = (0.5, 0.25, 0.125, 0.5), b = (0, 1, 0.5, 1).
    let over = two("\"o\": Over(src: \"a\", dst: \"b\")", "o");
    let mix = two("\"m\": Mix(a: \"a\", b: \"b\", t: 0.25)", "m");
    for p in over.pixels() {
        assert_eq!(*p, [0.5, 0.25 + 0.5, 0.125 + 0.25, 1.0]);
    }
    for p in mix.pixels() {
        assert_eq!(*p, [0.375, 0.4375, 0.21875, 0.625]);
    }
    // Tonemap: unpremultiply (straight (1, 0.5, 0.25)), × 2^−1, ACES, sRGB; alpha as it is.
    let t = two("\"t\": Tonemap(input: \"a\", exposure: -1.0, curve: Aces)", "t");
    for p in t.pixels() {
        for (c, x) in [1.0, 0.5, 0.25].iter().enumerate() {
            let want = srgb_encode(aces(x * 0.5));
            assert!((p[c] as f64 - want).abs() <= 5e-7 * want, "channel {c}: {p:?} vs {want}");
        }
        assert_eq!(p[3], 0.5);
    }
}

#[test]
fn fog_and_accumulation_keep_every_pixel_in_its_place() {
    // A vertical ramp (row y holds y/3) fogged by f = 0.75 towards (0, 1, 0.5): each row its own.
    let mut reg = registry();
    reg.register(gbuffer_kind()).unwrap();
    let text = "Graph(size: (3, 4), nodes: { \"c\": Pattern(pattern: Gradient(from: (0, 0, 0, 1), to: (1, 1, 1, 1), direction: Vertical)), \"g\": FixedGbuf(depth: (0.0, 4.0, 8.0, 1.0)), \"fog\": Fog(color: \"c\", depth: \"g.depth\", mode: Linear(start: 2.0, end: 10.0), fog_color: (0.0, 1.0, 0.5, 1.0)) }, outputs: { \"out\": \"fog\" })";
    let plan = compile_text("test.ron", text, Path::new("."), &reg.specs, &Limits::default()).unwrap();
    let out = CpuBackend::new(reg.cpu.clone(), Some(1)).unwrap().prepare(Arc::new(plan)).and_then(|mut e| e.run(&SubframeContext::default(), |_, _| {})).unwrap();
    let fog = &out.iter().find(|(n, _)| n == "out").unwrap().1;
    for y in 0..4 {
        for x in 0..3 {
            let v = y as f64 / 3.0;
            let want = [0.75 * v, 0.75 * v + 0.25, 0.75 * v + 0.125, 1.0];
            let got = fog.get(x, y).unwrap();
            for c in 0..4 {
                assert!((got[c] as f64 - want[c]).abs() < 1.2e-7, "({x}, {y}): {got:?} vs {want:?}");
            }
        }
    }
    // A horizontal and vertical ramp through a Shift by 0 px (offset radius 0) and 3 subframes:
    // the mean of three copies is the ramp itself, pixel for pixel.
    for buffer in ["Rgba32Float", "Kahan", "Float64"] {
        let img = image_of(&format!(
            "Graph(size: (5, 3), nodes: {{ \"h\": Pattern(pattern: Gradient(from: (0, 0, 0, 1), to: (1, 1, 1, 1))), \"v\": Pattern(pattern: Gradient(from: (0, 0, 0, 1), to: (1, 1, 1, 1), direction: Vertical)), \"m\": Mix(a: \"h\", b: \"v\", t: 0.5), \"s\": Shift(input: \"m\"), \"out\": Accumulate(input: \"s\", subframes: 3, jitter: false, offset: Box(radius: 0.0), buffer: {buffer}) }}, outputs: {{ \"out\": \"out\" }})"
        ));
        for y in 0..3 {
            for x in 0..5 {
                let want = 0.5 * (x as f64 / 4.0) + 0.5 * (y as f64 / 2.0);
                let got = img.get(x, y).unwrap();
                assert!((got[0] as f64 - want).abs() < 2e-7 && (got[3] - 1.0).abs() < 2e-7, "{buffer} ({x}, {y}): {got:?} vs {want}");
            }
        }
    }
}

#[test]
fn vertex_fog_of_a_face_square_to_the_view() {
    // A cube of edge 2 at the origin seen from (0, 0, 5): its front face lies at eye z = −4, so
    // every vertex of it, and every pixel between, has f = (10 − 4)/(10 − 2) = 0.75 (linear fog
    // from 2 to 10); radial distance grows off the axis; pixels nothing covers hold 1.
    let run = |distance: &str| {
        image_of(&format!(
            "Graph(size: (8, 8), scene: Scene(cameras: {{ \"main\": (position: (0, 0, 5), look_at: (0, 0, 0), fov_y: 60, near: 0.1, far: 100) }}, materials: {{ \"w\": (base_color: (1, 1, 1)) }}, objects: {{ \"box\": (mesh: Cube(size: 2), material: \"w\") }}), nodes: {{ \"vf\": VertexFog(mode: Linear(start: 2.0, end: 10.0), distance: {distance}) }}, outputs: {{ \"out\": \"vf\" }})"
        ))
    };
    let eye = run("EyeZ");
    for (x, y) in [(3, 3), (4, 4), (3, 4), (4, 3)] {
        assert!((eye.get(x, y).unwrap()[0] - 0.75).abs() < 1e-6, "({x}, {y}): {:?}", eye.get(x, y));
    }
    assert_eq!(eye.get(0, 0).unwrap()[0], 1.0);
    // Radially the face's corners are farther than 4: less than 0.75 left of f, never more.
    let radial = run("Radial");
    for (x, y) in [(3, 3), (4, 4)] {
        let f = radial.get(x, y).unwrap()[0];
        assert!(f < 0.75 && f > 0.7, "({x}, {y}): {f}");
    }
}

#[test]
fn fog_by_a_per_vertex_factor_takes_each_pixel_s_own() {
    // White fogged towards black by VertexFog's factor leaves the factor itself where the raster
    // covers, and the (black) fog colour where it does not.
    let text = "Graph(size: (8, 8), scene: Scene(cameras: { \"main\": (position: (0, 0, 5), look_at: (0, 0, 0), fov_y: 60, near: 0.1, far: 100) }, materials: { \"w\": (base_color: (1, 1, 1)) }, objects: { \"box\": (mesh: Cube(size: 2), material: \"w\") }), nodes: { \"g\": Raster, \"white\": Pattern(pattern: Constant(color: (1, 1, 1, 1))), \"vf\": VertexFog(mode: Linear(start: 2.0, end: 10.0), distance: Radial), \"out\": Fog(color: \"white\", depth: \"g.depth\", factor: \"vf\", fog_color: (0, 0, 0)) }, outputs: { \"out\": \"out\", \"vf\": \"vf\", \"depth\": \"g.depth\" })";
    let reg = registry();
    let plan = compile_text("test.ron", text, Path::new("."), &reg.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}"));
    let out = CpuBackend::new(reg.cpu.clone(), Some(1)).unwrap().prepare(Arc::new(plan)).and_then(|mut e| e.run(&SubframeContext::default(), |_, _| {})).unwrap();
    let get = |n: &str| &out.iter().find(|(k, _)| k == n).unwrap().1;
    let (fogged, vf, depth) = (get("out"), get("vf"), get("depth"));
    let mut covered = 0;
    for y in 0..8 {
        for x in 0..8 {
            let (f, d, o) = (vf.get(x, y).unwrap()[0], depth.get(x, y).unwrap(), fogged.get(x, y).unwrap());
            if d[3] > 0.0 {
                covered += 1;
                assert!((o[0] - f).abs() < 1e-7 && f < 1.0, "({x}, {y}): {o:?} vs factor {f}");
            } else {
                assert_eq!(o, [0.0, 0.0, 0.0, 1.0], "({x}, {y})");
            }
        }
    }
    assert!(covered >= 4 && covered < 64, "{covered}");
}
