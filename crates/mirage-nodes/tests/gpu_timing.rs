//! Per-step GPU timings (`GpuExecution::run_timed`, for `mirage bench --steps`) on built-in
//! nodes: the same outputs as `run`, one entry per step that ran, as many runs as the CPU
//! backend counts for the same unfused plan, and times that fit in the run. On whatever adapter
//! wgpu finds (lavapipe where there is no GPU); a missing adapter fails these tests, never skips
//! them. The fallback (a submission per step) is tested in mirage-gpu's own `timing` tests.
//! `--nocapture` prints the method and the numbers.

use mirage_gpu::GpuBackend;
use mirage_graph::{Limits, Plan, StepTime, compile_text};
use mirage_nodes::Registry;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use std::time::Instant;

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

fn graphs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../graphs")
}

fn plan(text: &str) -> Arc<Plan> {
    let reg = registry();
    Arc::new(compile_text("t.ron", text, &graphs_dir(), &reg.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
}

/// Runs `text` on the GPU untimed and timed and checks the timings: `runs` is (node, times it
/// ran) for every step, in the order they first run.
fn check(label: &str, text: &str, runs: &[(&str, usize)]) -> Vec<StepTime> {
    let plan = plan(text);
    let gpu = gpu();
    let mut e = gpu.prepare(plan.clone()).unwrap_or_else(|e| panic!("{label}: {e}"));
    let untimed = e.run(&Default::default(), |_, _| {}).unwrap_or_else(|e| panic!("{label}: {e}"));
    let start = Instant::now();
    let (outputs, times) = e.run_timed(&Default::default()).unwrap_or_else(|e| panic!("{label}: {e}"));
    let wall = start.elapsed().as_secs_f64();
    assert!(outputs == untimed, "{label}: run_timed's outputs differ from run's");
    assert!(e.run(&Default::default(), |_, _| {}).unwrap_or_else(|e| panic!("{label}: {e}")) == untimed, "{label}: run after run_timed");

    // Each entry is one step of the plan the GPU runs, or one of its fused passes (all its
    // steps, named by the first).
    let steps = &e.plan().steps;
    let index = |n: &str| steps.iter().position(|s| s.node == n).unwrap_or_else(|| panic!("{label}: no step `{n}`"));
    let unit = |i: usize| e.plan().fused.iter().find(|p| p.steps.contains(&i)).map_or(vec![i], |p| p.steps.clone());
    let mut expected: Vec<(Vec<usize>, usize)> = runs.iter().map(|&(n, r)| (unit(index(n)), r)).collect();
    expected.dedup();
    let got: Vec<(Vec<usize>, usize)> = times.iter().map(|t| (t.steps.clone(), t.runs)).collect();
    assert_eq!(got, expected, "{label}: {times:?}");
    assert!(times.iter().all(|t| t.seconds.is_finite() && t.seconds >= 0.0), "{label}: {times:?}");
    let sum: f64 = times.iter().map(|t| t.seconds).sum();
    assert!(sum <= wall, "{label}: the steps took {sum} s of a {wall} s run");

    // The CPU backend counts the same runs of the same plan.
    let cpu = mirage_cpu::CpuBackend::new(registry().cpu.clone(), None).expect("CPU backend");
    let (_, cpu_times) = cpu.prepare(Arc::new(e.plan().clone())).and_then(|mut c| c.run_timed(&Default::default())).unwrap_or_else(|e| panic!("{label}: CPU: {e}"));
    let cpu_runs: Vec<(Vec<usize>, usize)> = cpu_times.iter().map(|t| (t.steps.clone(), t.runs)).collect();
    assert_eq!(got, cpu_runs, "{label}: GPU and CPU runs differ");

    println!("{label} ({}, {}):", gpu.adapter_name(), e.timing_method());
    for t in &times {
        println!("  {:<8} {:>3} runs {:>9.1} µs", steps[t.steps[0]].node, t.runs, t.seconds * 1e6);
    }
    println!("  steps {:.1} µs of a {:.1} µs run_timed", sum * 1e6, wall * 1e6);
    times
}

#[test]
fn a_chain_times_each_step_once() {
    check(
        "Pattern → Mix → Tonemap",
        r#"Graph(size: (64, 64), nodes: {
            "a": Pattern(pattern: Gradient(from: (0, 0.2, 1, 1), to: (1, 0.9, 0, 1))),
            "b": Pattern(pattern: Checker(cell: 4, a: (1, 0.5, 0.25, 1), b: (0.2, 0.6, 0.9, 1))),
            "m": Mix(a: "a", b: "b", t: 0.3),
            "t": Tonemap(input: "m", curve: Aces),
        }, outputs: { "out": "t" })"#,
        &[("a", 1), ("b", 1), ("m", 1), ("t", 1)],
    );
}

#[test]
fn an_accumulation_times_its_loop_per_subframe() {
    // The raster and shading run per subframe, as one forward pass that also takes each
    // subframe into the driver's buffer; the driver gives its result once; the tone map runs once.
    let times = check(
        "Accumulate(4) over Raster → Shade",
        r#"Graph(size: (64, 64), scene: "scenes/gallery.ron", nodes: {
            "gbuf": Raster,
            "lit":  Shade(gbuffer: "gbuf", background: (0.55, 0.65, 0.8, 1)),
            "aa":   Accumulate(input: "lit", subframes: 4, pattern: Halton),
            "show": Tonemap(input: "aa", curve: Aces),
        }, outputs: { "out": "show" })"#,
        &[("gbuf", 4), ("lit", 4), ("aa", 1), ("show", 1)],
    );
    // Raster → Shade is one forward pass on the GPU, timed as one.
    assert!(times.iter().any(|t| t.steps.len() == 2 && t.runs == 4), "{times:?}");
}

#[test]
fn nested_accumulations_count_every_inner_run() {
    // 3 outer subframes × 4 inner: the raster runs 12 times, its pass taking each subframe into
    // the inner driver's buffer; the inner driver gives its result once per outer subframe (3);
    // the outer one accumulates 3 times (from the inner one's result) and gives its result (4).
    check(
        "Accumulate(3, time) over Accumulate(4) over Raster → Shade",
        r#"Graph(size: (64, 64), scene: "scenes/gallery.ron", nodes: {
            "gbuf": Raster,
            "lit":  Shade(gbuffer: "gbuf", background: (0.55, 0.65, 0.8, 1)),
            "aa":   Accumulate(input: "lit", subframes: 4, pattern: Halton),
            "mb":   Accumulate(input: "aa", subframes: 3, pattern: R2, jitter: false, time: true, shutter: (0, 1)),
        }, outputs: { "out": "mb" })"#,
        &[("gbuf", 12), ("lit", 12), ("aa", 3), ("mb", 4)],
    );
}
