//! Subframe regions on the CPU backend: what re-runs per subframe and what runs once, nested
//! accumulations, and the accumulation buffer's precision as the theory predicts it.

use mirage_core::{ContextDims, PixelFormat, RgbaImage, SubframeContext};
use mirage_cpu::{CpuNode, CpuPass};
use mirage_graph::{Limits, NodeError, NodeSpec, OutputFormat, Plan, PortPattern, PortType, Step, compile_text};
use mirage_nodes::{NodeKind, Registry};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// 64 weights of 1/64 times 0.5, summed: every partial sum is exact in binary.
const TOL_COPIES: f32 = 0.0;
/// The simulation rounds exactly as the buffer does: measured identical.
const TOL_SIMULATED: f32 = 0.0;
/// f32, 1,000 subframes of 0.3: measured 8.9e-8 off; ×3.4.
const TOL_F32: f32 = 3e-7;
/// Kahan and f64 give the f32 nearest 0.3 (measured exact): correctly rounded.
const TOL_KAHAN: f32 = 0.0;
const TOL_F64: f32 = 0.0;
/// A running mean against the batch mean of the same samples: measured RMSE 2.8e-8 (the two
/// round differently); ×3.5.
const TOL_PROGRESSIVE: f64 = 1e-7;

static INVARIANT_RUNS: AtomicUsize = AtomicUsize::new(0);
static VARYING_RUNS: AtomicUsize = AtomicUsize::new(0);

/// A pass-through node that counts its runs; `reads` says what context it depends on.
struct Counter(&'static AtomicUsize);

impl CpuNode for Counter {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        self.0.fetch_add(1, Ordering::SeqCst);
        let input = pass.input(0)?;
        pass.outputs[0].copy_from(input);
        Ok(())
    }
}

fn counter(kind: &'static str, reads: ContextDims, runs: &'static AtomicUsize) -> NodeKind {
    let spec = NodeSpec::new(kind, "test: counts its runs")
        .input("input", PortPattern::COLOR, "")
        .output("out", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba32Float), "")
        .reads(reads);
    let cpu: mirage_cpu::CpuFactory = Arc::new(move |_: &Step, _: &Plan| Ok(Box::new(Counter(runs)) as Box<dyn CpuNode>));
    let gpu: mirage_gpu::GpuFactory = Arc::new(|s: &Step, _: &Plan, _: &mirage_gpu::GpuContext| Err(NodeError::internal(&s.node, "CPU-only test node")));
    NodeKind { spec, cpu, gpu }
}

fn registry() -> Registry {
    let mut r = Registry::with_builtins();
    r.register(counter("Expensive", ContextDims::NONE, &INVARIANT_RUNS)).unwrap();
    r.register(counter("Jittered", ContextDims::JITTER.union(ContextDims::TIME), &VARYING_RUNS)).unwrap();
    r
}

fn plan(reg: &Registry, text: &str) -> Arc<Plan> {
    Arc::new(compile_text("t.ron", &text, Path::new("."), &reg.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
}

fn run(reg: &Registry, plan: &Arc<Plan>) -> Vec<(String, RgbaImage)> {
    let cpu = mirage_cpu::CpuBackend::new(reg.cpu.clone(), None).unwrap();
    cpu.prepare(plan.clone()).and_then(|mut e| e.run(&SubframeContext::default(), |_, _| {})).unwrap()
}

// The counters are process-wide: one test function keeps their readings unambiguous.
#[test]
fn invariant_nodes_run_once_and_varying_ones_once_per_subframe() {
    let reg = registry();
    for n in [1, 16, 100] {
        INVARIANT_RUNS.store(0, Ordering::SeqCst);
        VARYING_RUNS.store(0, Ordering::SeqCst);
        let p = plan(
            &reg,
            &format!(
                r#"Graph(size: (8, 8), nodes: {{
                    "src": Pattern, "big": Expensive(input: "src"), "j": Jittered(input: "big"),
                    "acc": Accumulate(input: "j", subframes: {n}),
                }}, outputs: {{ "o": "acc" }})"#
            ),
        );
        let region = &p.regions[0];
        let names = |v: &[usize]| v.iter().map(|&i| p.steps[i].node.as_str()).collect::<Vec<_>>();
        assert_eq!(names(&region.varying_steps), ["j"]);
        assert_eq!(names(&region.invariant_steps), ["src", "big"]);
        run(&reg, &p);
        assert_eq!(INVARIANT_RUNS.load(Ordering::SeqCst), 1, "N = {n}");
        assert_eq!(VARYING_RUNS.load(Ordering::SeqCst), n, "N = {n}");
    }

    // Nothing driven upstream: the expensive node runs once, the accumulation averages copies.
    INVARIANT_RUNS.store(0, Ordering::SeqCst);
    let p = plan(&reg, r#"Graph(size: (8, 8), nodes: { "src": Pattern, "big": Expensive(input: "src"), "acc": Accumulate(input: "big", subframes: 64) }, outputs: { "o": "acc" })"#);
    assert!(p.regions[0].varying_steps.is_empty());
    let out = run(&reg, &p);
    assert_eq!(INVARIANT_RUNS.load(Ordering::SeqCst), 1);
    let e = out[0].1.pixels().iter().flat_map(|px| px.iter().zip([0.5, 0.5, 0.5, 1.0]).map(|(a, b)| (a - b).abs())).fold(0.0, f32::max);
    println!("64 copies of the constant: max abs {e:e}");
    assert!(e <= TOL_COPIES, "64 copies of the constant: {e:e}");

    // Nested: motion blur over anti-aliasing runs the jittered node N_outer × N_inner times.
    VARYING_RUNS.store(0, Ordering::SeqCst);
    let p = plan(
        &reg,
        r#"Graph(size: (8, 8), nodes: {
            "src": Pattern, "j": Jittered(input: "src"),
            "aa": Accumulate(input: "j", subframes: 4),
            "mb": Accumulate(input: "aa", subframes: 3, jitter: false, time: true),
        }, outputs: { "o": "mb" })"#,
    );
    run(&reg, &p);
    assert_eq!(VARYING_RUNS.load(Ordering::SeqCst), 12);
}

fn constant_accumulation(buffer: &str, n: usize, value: f32) -> [f32; 4] {
    let reg = Registry::with_builtins();
    // A Shift with a zero-radius offset makes every subframe re-run and add the same colour.
    let p = plan(
        &reg,
        &format!(
            r#"Graph(size: (4, 4), nodes: {{
                "c": Pattern(pattern: Constant(color: ({value}, {value}, {value}, 1))),
                "s": Shift(input: "c"),
                "acc": Accumulate(input: "s", subframes: {n}, jitter: false, offset: Box(radius: 0), buffer: {buffer}),
            }}, outputs: {{ "o": "acc" }})"#
        ),
    );
    run(&reg, &p)[0].1.pixels()[5]
}

#[test]
fn eight_bit_accumulation_loses_what_the_theory_says_and_never_wraps() {
    // Each ACCUM of 0.5/N rounds to the nearest 1/255: below half a step it adds nothing.
    let q = |x: f32| (x * 255.0).round_ties_even() / 255.0;
    for n in [2usize, 4, 16, 100, 255, 256, 1000] {
        let mut acc = q(0.5 / n as f32);
        for _ in 1..n {
            acc = q(acc + 0.5 / n as f32);
        }
        let got = constant_accumulation("Rgba8Unorm", n, 0.5);
        println!("8-bit, N = {n}: {} against the predicted {acc}", got[0]);
        assert!((got[0] - acc).abs() <= TOL_SIMULATED, "N = {n}: {} against the predicted {acc}", got[0]);
    }
    assert_eq!(constant_accumulation("Rgba8Unorm", 1000, 0.5)[0], 0.0, "every 0.0005 rounds away");
    // White for many subframes: clamped at 1, never wrapped past it.
    let white = constant_accumulation("Rgba8Unorm", 300, 1.0);
    assert!(white.iter().all(|c| (0.0..=1.0).contains(c)), "{white:?}");
    // f16 rounds too: 1,000 adds of 0.0003 stall once the sum's step (2⁻¹² above 0.25)
    // outgrows twice the increment — exactly as a simulation of the rounding predicts.
    let h = |x: f32| half::f16::from_f32(x).to_f32();
    let mut acc = h(0.3 / 1000.0);
    for _ in 1..1000 {
        acc = h(acc + 0.3 / 1000.0);
    }
    let got = constant_accumulation("Rgba16Float", 1000, 0.3)[0];
    assert_eq!(got, acc);
    assert!((got - 0.3).abs() > 0.01, "the loss is real: {got}");
    // f32 holds the mean of 1,000; Kahan and f64 to the last bit that matters.
    for (buffer, tol) in [("Rgba32Float", TOL_F32), ("Kahan", TOL_KAHAN), ("Float64", TOL_F64)] {
        let v = constant_accumulation(buffer, 1000, 0.3);
        println!("{buffer}: mean of 1000 × 0.3 is {} ({:e} off)", v[0], (v[0] - 0.3).abs());
        assert!(v.iter().all(|c| c.is_finite()));
        assert!((v[0] - 0.3).abs() <= tol, "{buffer}: {}", v[0]);
    }
}

#[test]
fn progressive_accumulation_continues_across_frames_and_stops_or_forgets_past_its_maximum() {
    let reg = Registry::with_builtins();
    let graph = |acc: &str| {
        format!(
            r#"Graph(size: (16, 16), nodes: {{
                "c": Pattern(pattern: Checker(cell: 3, a: (1, 0.2, 0.1), b: (0.1, 0.3, 0.9))),
                "s": Shift(input: "c"),
                "acc": Accumulate(input: "s", jitter: false, offset: Box(radius: 2), pattern: Halton, {acc}),
            }}, outputs: {{ "o": "acc" }})"#
        )
    };
    let cpu = mirage_cpu::CpuBackend::new(reg.cpu.clone(), None).unwrap();
    let frames = |acc: &str, n: usize| {
        let mut exec = cpu.prepare(plan(&reg, &graph(acc))).unwrap();
        (0..n).map(|_| exec.run(&SubframeContext::default(), |_, _| {}).unwrap().remove(0).1).collect::<Vec<_>>()
    };
    let rmse = |a: &RgbaImage, b: &RgbaImage| mirage_core::metrics::compare(a, b).unwrap().rmse;
    // Two frames of 4 into a running mean are the batch mean of the first 8 samples.
    let stop = frames("subframes: 4, progressive: Stop(max: 8)", 3);
    let ema = frames("subframes: 4, progressive: Ema(max: 8)", 4);
    let batch8 = frames("subframes: 8", 1).remove(0);
    let batch4 = frames("subframes: 4", 1).remove(0);
    println!("progressive against batch: {:e}, {:e}; EMA {:e}", rmse(&stop[0], &batch4), rmse(&stop[1], &batch8), rmse(&ema[1], &batch8));
    assert!(rmse(&stop[0], &batch4) <= TOL_PROGRESSIVE);
    assert!(rmse(&stop[1], &batch8) <= TOL_PROGRESSIVE, "{}", rmse(&stop[1], &batch8));
    assert_eq!(stop[2], stop[1], "past its maximum, Stop holds still");
    // An exponential moving average keeps moving past its maximum, and stays finite and bounded.
    assert!(rmse(&ema[1], &batch8) <= TOL_PROGRESSIVE);
    assert!(ema[3] != ema[2]);
    assert!(ema[3].pixels().iter().flatten().all(|c| c.is_finite() && (0.0..=1.0 + 1e-6).contains(c)));
}
