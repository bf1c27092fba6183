//! `mirage bench GRAPH --steps`: the time of each step (or fused pass) over repeated runs, and
//! the image bytes it moves against a memcpy measured in the same run.

use mirage_graph::profile::bytes_moved;
use mirage_graph::{Plan, StepTime};
use std::fmt::Write;
use std::hint::black_box;
use std::time::Instant;

/// The median seconds of one single-threaded copy of a `size` Rgba32Float image (`runs` copies).
pub fn memcpy_seconds(size: (u32, u32), runs: usize) -> f64 {
    let n = size.0 as usize * size.1 as usize;
    let src = vec![[0.5f32; 4]; n];
    let mut dst = vec![[0.0f32; 4]; n];
    let mut times: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let t = Instant::now();
            dst.copy_from_slice(black_box(&src));
            black_box(&dst);
            t.elapsed().as_secs_f64()
        })
        .collect();
    median(&mut times)
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied().unwrap_or(0.0)
}

/// One line per unit (step or fused pass) in the order of the first run: runs per frame, the
/// median over `runs` of its time per frame, the bytes it reads and writes per frame and their
/// rate against `memcpy` (seconds to read and write one image of `image_bytes`).
pub fn report(plan: &Plan, runs: &[Vec<StepTime>], memcpy: f64, image_bytes: u64) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "  {:<40} {:>6} {:>10} {:>10} {:>8} {:>10}", "step", "runs", "median ms", "MiB moved", "GB/s", "of memcpy");
    let memcpy_rate = 2.0 * image_bytes as f64 / memcpy.max(1e-12);
    let Some(first) = runs.first() else { return out };
    for unit in first {
        let mut seconds: Vec<f64> = runs.iter().filter_map(|r| r.iter().find(|t| t.steps == unit.steps)).map(|t| t.seconds).collect();
        let seconds = median(&mut seconds);
        let names: Vec<&str> = unit.steps.iter().map(|&s| plan.steps[s].node.as_str()).collect();
        let name = if names.len() > 1 { format!("{} (fused)", names.join(" → ")) } else { names.join("") };
        let bytes = bytes_moved(plan, &unit.steps) * unit.runs as u64;
        let rate = bytes as f64 / seconds.max(1e-12);
        let _ = writeln!(
            out,
            "  {name:<40} {:>6} {:>10.3} {:>10.1} {:>8.2} {:>9.0} %",
            unit.runs,
            seconds * 1e3,
            bytes as f64 / (1u64 << 20) as f64,
            rate / 1e9,
            100.0 * rate / memcpy_rate
        );
    }
    let _ = writeln!(out, "  memcpy of one {:.1} MiB image (one thread): {:.3} ms, {:.1} GB/s read + write", image_bytes as f64 / (1u64 << 20) as f64, memcpy * 1e3, memcpy_rate / 1e9);
    out
}
