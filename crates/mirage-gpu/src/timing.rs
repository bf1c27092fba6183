//! Per-step GPU times for [`GpuExecution::run_timed`](crate::GpuExecution::run_timed).
//!
//! Where the device has timestamp queries inside command encoders, a timestamp is written
//! before and after each step's commands; the queries of a whole frame (every subframe's
//! submission) stay in query sets of [`QUERIES_PER_SET`] each, allocated as a frame needs them and
//! kept for the next timed run, and are resolved and read back once, after the frame. Where the
//! device has none, the executor submits and waits around each step and times it on the host
//! ([`TimingMethod::PerSubmission`]): that includes the recording and the submission, and it
//! serialises the frame, so those numbers are upper bounds. An untimed `run` writes no query.

use crate::GpuContext;
use mirage_graph::{NodeError, StepTime};
use std::sync::mpsc;

/// Timestamps per query set (wgpu's maximum), two per step run: 2,048 step runs per set.
const QUERIES_PER_SET: u32 = wgpu::QUERY_SET_MAX_QUERIES;

/// How a timed run measures its steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TimingMethod {
    /// GPU time between timestamps written around each step's commands.
    TimestampQueries,
    /// Host wall time of recording, submitting and waiting for each step on its own.
    PerSubmission,
}

impl TimingMethod {
    /// Timestamp queries where the device has them.
    pub(crate) fn of(gpu: &GpuContext) -> Self {
        if gpu.has_timestamp_queries() { Self::TimestampQueries } else { Self::PerSubmission }
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::TimestampQueries => "timestamp queries",
            Self::PerSubmission => "per submission",
        }
    }
}

/// One query set, the buffer it resolves into and the mappable copy of that buffer.
struct QuerySet {
    set: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    staging: wgpu::Buffer,
}

/// The step times of one timed run as they are taken.
pub(crate) struct StepTimer {
    method: TimingMethod,
    /// Kept from run to run; a frame uses the first `ceil(2 × pending / QUERIES_PER_SET)`.
    sets: Vec<QuerySet>,
    /// The step of each timed step run whose timestamps are not read yet: run `k` wrote
    /// timestamps `2k` and `2k + 1`, counted across the sets.
    pending: Vec<Vec<usize>>,
    /// Host-timed entries ([`TimingMethod::PerSubmission`]).
    times: Vec<StepTime>,
}

impl StepTimer {
    pub(crate) fn new(method: TimingMethod) -> Self {
        Self { method, sets: Vec::new(), pending: Vec::new(), times: Vec::new() }
    }

    pub(crate) fn method(&self) -> TimingMethod {
        self.method
    }

    /// Forces a method (tests of the fallback on a device that has timestamps).
    #[cfg(test)]
    pub(crate) fn set_method(&mut self, method: TimingMethod) {
        self.method = method;
    }

    /// Forgets what an earlier run left (a failed one leaves its pending steps).
    pub(crate) fn start(&mut self) {
        self.pending.clear();
        self.times.clear();
    }

    /// Writes the timestamp before the next step's commands.
    pub(crate) fn begin(&mut self, gpu: &GpuContext, encoder: &mut wgpu::CommandEncoder) -> Result<(), NodeError> {
        let query = 2 * self.pending.len();
        let set = query / QUERIES_PER_SET as usize;
        if set == self.sets.len() {
            self.sets.push(gpu.capture("-", || Ok(new_query_set(&gpu.device, set)))?);
        }
        encoder.write_timestamp(&self.sets[set].set, (query % QUERIES_PER_SET as usize) as u32);
        Ok(())
    }

    /// Writes the timestamp after the commands of `steps` (one step, or a fused pass), which
    /// [`begin`](Self::begin) opened.
    pub(crate) fn end(&mut self, encoder: &mut wgpu::CommandEncoder, steps: &[usize]) {
        let query = 2 * self.pending.len() + 1;
        let set = &self.sets[query / QUERIES_PER_SET as usize];
        encoder.write_timestamp(&set.set, (query % QUERIES_PER_SET as usize) as u32);
        self.pending.push(steps.to_vec());
    }

    /// Adds a host-timed run of `steps`.
    pub(crate) fn host(&mut self, steps: &[usize], seconds: f64) {
        mirage_graph::profile::record(&mut self.times, steps, seconds);
    }

    /// The times of the run, in the order the steps first ran: the timestamps are resolved in a
    /// submission after the frame's, read back and converted with the queue's tick period.
    pub(crate) fn finish(&mut self, gpu: &GpuContext) -> Result<Vec<StepTime>, NodeError> {
        if !self.pending.is_empty() {
            let ticks = self.read_timestamps(gpu)?;
            let period = f64::from(gpu.queue.get_timestamp_period());
            for (k, steps) in self.pending.iter().enumerate() {
                // Timestamps out of order (a driver may reorder commands) count as no time.
                let ticks = ticks[2 * k + 1].saturating_sub(ticks[2 * k]);
                mirage_graph::profile::record(&mut self.times, steps, ticks as f64 * period * 1e-9);
            }
            self.pending.clear();
        }
        Ok(std::mem::take(&mut self.times))
    }

    /// Resolves the timestamps of the pending step runs and reads them, in order.
    fn read_timestamps(&self, gpu: &GpuContext) -> Result<Vec<u64>, NodeError> {
        let total = 2 * self.pending.len();
        let per_set = QUERIES_PER_SET as usize;
        let used = &self.sets[..total.div_ceil(per_set)];
        let count = |i: usize| (total - i * per_set).min(per_set) as u32;
        gpu.capture("-", || {
            let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("mirage timestamps") });
            for (i, s) in used.iter().enumerate() {
                let bytes = u64::from(count(i)) * u64::from(wgpu::QUERY_SIZE);
                encoder.resolve_query_set(&s.set, 0..count(i), &s.resolved, 0);
                encoder.copy_buffer_to_buffer(&s.resolved, 0, &s.staging, 0, bytes);
            }
            gpu.queue.submit([encoder.finish()]);
            let (done, results) = mpsc::channel();
            for (i, s) in used.iter().enumerate() {
                let done = done.clone();
                let bytes = u64::from(count(i)) * u64::from(wgpu::QUERY_SIZE);
                // The receiver outlives the poll that runs this; a send error cannot happen.
                s.staging.map_async(wgpu::MapMode::Read, ..bytes, move |r| drop(done.send((i, r))));
            }
            let unmap = || used.iter().for_each(|s| s.staging.unmap());
            if let Err(e) = gpu.device.poll(wgpu::PollType::wait_indefinitely()) {
                unmap();
                return Err(NodeError::environment("-", format!("waiting for the GPU failed: {e}")));
            }
            let mapped: Vec<_> = results.try_iter().collect();
            if let Some((_, Err(e))) = mapped.iter().find(|m| m.1.is_err()) {
                unmap();
                return Err(NodeError::environment("-", format!("cannot map the timestamp queries: {e}")));
            }
            if mapped.len() != used.len() {
                unmap();
                return Err(NodeError::internal("-", format!("{} of {} timestamp buffers were mapped", mapped.len(), used.len())));
            }
            let mut ticks = Vec::with_capacity(total);
            for (i, s) in used.iter().enumerate() {
                let bytes = u64::from(count(i)) * u64::from(wgpu::QUERY_SIZE);
                match s.staging.get_mapped_range(..bytes) {
                    Ok(data) => ticks.extend(data.chunks_exact(8).map(|b| u64::from_le_bytes(b.try_into().unwrap_or_default()))),
                    Err(e) => {
                        unmap();
                        return Err(NodeError::environment("-", format!("cannot read the timestamp queries: {e}")));
                    }
                }
            }
            unmap();
            Ok(ticks)
        })
    }
}

fn new_query_set(device: &wgpu::Device, index: usize) -> QuerySet {
    let bytes = u64::from(QUERIES_PER_SET) * u64::from(wgpu::QUERY_SIZE);
    let buffer = |label: &str, usage| device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: bytes, usage, mapped_at_creation: false });
    QuerySet {
        set: device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some(&format!("mirage step timestamps {index}")),
            ty: wgpu::QueryType::Timestamp,
            count: QUERIES_PER_SET,
        }),
        resolved: buffer("mirage resolved timestamps", wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC),
        staging: buffer("mirage timestamp readback", wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST),
    }
}

/// Both methods on test node kinds (clears and copies, no shaders), with a subframe loop long
/// enough to need a second query set. On lavapipe; a missing adapter fails, never skips.
#[cfg(test)]
mod tests {
    use super::TimingMethod;
    use crate::{GpuBackend, GpuContext, GpuNode, GpuNodes, GpuPass};
    use mirage_core::{ContextDims, PixelFormat, RgbaImage, SubframeContext};
    use mirage_graph::{Limits, NodeError, NodeSpec, OutputFormat, ParamSpec, Plan, PortPattern, PortType, Registry, Step, StepTime};
    use std::path::Path;
    use std::sync::Arc;
    use std::time::Instant;

    /// Clears its output to a colour of the jitter.
    struct Fill;
    /// Copies its input into its output.
    struct Copy;
    /// Drives the jitter; keeps a copy of its last subframe's input and returns it.
    struct Last {
        subframes: usize,
        kept: wgpu::Texture,
    }

    fn texture(view: &wgpu::TextureView) -> wgpu::TexelCopyTextureInfo<'_> {
        view.texture().as_image_copy()
    }

    fn copy(pass: &mut GpuPass<'_>, from: &wgpu::Texture, to: &wgpu::Texture) {
        pass.encoder.copy_texture_to_texture(from.as_image_copy(), to.as_image_copy(), from.size());
    }

    impl GpuNode for Fill {
        fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
            let j = pass.subframe.jitter;
            let view = pass.output(0)?;
            let clear = wgpu::Color { r: f64::from(0.5 + j.x), g: f64::from(0.5 + j.y), b: 0.25, a: 1.0 };
            let attachment = wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
            };
            drop(pass.encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("fill"),
                color_attachments: &[Some(attachment)],
                ..Default::default()
            }));
            Ok(())
        }
    }

    impl GpuNode for Copy {
        fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
            let (from, to) = (pass.input(0)?, pass.output(0)?);
            pass.encoder.copy_texture_to_texture(texture(from), texture(to), from.texture().size());
            Ok(())
        }
    }

    impl GpuNode for Last {
        fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
            let to = pass.output(0)?.texture().clone();
            copy(pass, &self.kept.clone(), &to);
            Ok(())
        }
        fn subframes(&mut self, outer: &SubframeContext) -> Result<Vec<SubframeContext>, NodeError> {
            let n = self.subframes as f32;
            let subframe = |i: usize| {
                let mut sub = SubframeContext { weight: 1.0 / n, ..*outer };
                sub.jitter.x = i as f32 / n - 0.5;
                sub
            };
            Ok((0..self.subframes).map(subframe).collect())
        }
        fn accumulate(&mut self, pass: &mut GpuPass<'_>, _index: usize) -> Result<(), NodeError> {
            let from = pass.input(0)?.texture().clone();
            copy(pass, &from, &self.kept.clone());
            Ok(())
        }
    }

    fn specs() -> Registry {
        let out = || OutputFormat::Fixed(PixelFormat::Rgba32Float);
        let mut r = Registry::default();
        let kinds = [
            NodeSpec::new("Fill", "").output("out", PortType::COLOR, out(), "").reads(ContextDims::JITTER),
            NodeSpec::new("Copy", "").input("input", PortPattern::COLOR, "").output("out", PortType::COLOR, out(), ""),
            NodeSpec::new("Last", "")
                .input("input", PortPattern::COLOR, "")
                .output("out", PortType::COLOR, out(), "")
                .param(ParamSpec::int("subframes", 4, 1, 100_000, ""))
                .drives(ContextDims::JITTER),
        ];
        for k in kinds {
            r.register(k).expect("distinct kinds");
        }
        r
    }

    fn backend() -> GpuBackend {
        let mut nodes = GpuNodes::default();
        nodes.insert("Fill", Arc::new(|_: &Step, _: &Plan, _: &GpuContext| Ok(Box::new(Fill) as Box<dyn GpuNode>)));
        nodes.insert("Copy", Arc::new(|_: &Step, _: &Plan, _: &GpuContext| Ok(Box::new(Copy) as Box<dyn GpuNode>)));
        nodes.insert(
            "Last",
            Arc::new(|step: &Step, plan: &Plan, gpu: &GpuContext| {
                let subframes = step.params.int("subframes").map_err(|e| NodeError::param(&step.node, e))? as usize;
                let kept = gpu.device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("last subframe"),
                    size: wgpu::Extent3d { width: plan.size.0, height: plan.size.1, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba32Float,
                    usage: wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                Ok(Box::new(Last { subframes, kept }) as Box<dyn GpuNode>)
            }),
        );
        GpuBackend::new(nodes).unwrap_or_else(|e| panic!("the GPU backend is required for these tests: {e}"))
    }

    fn plan(nodes: &str) -> Arc<Plan> {
        let text = format!(r#"Graph(size: (64, 64), nodes: {{ {nodes} }}, outputs: {{ "o": "out" }})"#);
        Arc::new(mirage_graph::compile_text("t.ron", &text, Path::new("."), &specs(), &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
    }

    /// Runs `plan` untimed and timed with `method`; checks the outputs and the times against
    /// `runs` (node, expected runs), and returns the times.
    fn check(gpu: &GpuBackend, plan: &Arc<Plan>, method: TimingMethod, runs: &[(&str, usize)]) -> Vec<StepTime> {
        let mut e = gpu.prepare(plan.clone()).unwrap_or_else(|e| panic!("{e}"));
        e.set_timing_method(method);
        assert_eq!(e.timing_method(), method.name());
        let untimed: Vec<(String, RgbaImage)> = e.run(&Default::default(), |_, _| {}).unwrap_or_else(|e| panic!("{e}"));
        let start = Instant::now();
        let (outputs, times) = e.run_timed(&Default::default()).unwrap_or_else(|e| panic!("{e}"));
        let wall = start.elapsed().as_secs_f64();
        assert_eq!(outputs, untimed, "{method:?}");
        // Again, reusing the query sets; and an untimed run after it is unchanged.
        let (again, times_again) = e.run_timed(&Default::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(again, untimed);
        assert_eq!(times_again.len(), times.len());
        assert_eq!(e.run(&Default::default(), |_, _| {}).unwrap_or_else(|e| panic!("{e}")), untimed);

        let step = |node: &str| plan.steps.iter().position(|s| s.node == node).unwrap_or_else(|| panic!("no step {node}"));
        let expected: Vec<(Vec<usize>, usize)> = runs.iter().map(|&(n, r)| (vec![step(n)], r)).collect();
        let got: Vec<(Vec<usize>, usize)> = times.iter().map(|t| (t.steps.clone(), t.runs)).collect();
        assert_eq!(got, expected, "{method:?}: {times:?}");
        assert!(times.iter().all(|t| t.seconds.is_finite() && t.seconds >= 0.0), "{times:?}");
        let sum: f64 = times.iter().map(|t| t.seconds).sum();
        assert!(sum <= wall, "{method:?}: steps {sum} s, whole run {wall} s");
        for t in &times {
            println!("{:>15} {:<6} {:>5} runs {:>10.1} µs", method.name(), plan.steps[t.steps[0]].node, t.runs, t.seconds * 1e6);
        }
        println!("{:>15} sum {:.1} µs of {:.1} µs", method.name(), sum * 1e6, wall * 1e6);
        times
    }

    #[test]
    fn both_methods_time_every_step_run() {
        let gpu = backend();
        let native = TimingMethod::of(gpu.context());
        println!("{}: {}", gpu.adapter_name(), native.name());
        let mut methods = vec![TimingMethod::PerSubmission];
        if native == TimingMethod::TimestampQueries {
            methods.push(native);
        }
        let chain = plan(r#""f": Fill, "c": Copy(input: "f"), "out": Copy(input: "c")"#);
        // 4 subframes; then 1,100 × (f, c, acc) = 3,300 step runs: two query sets.
        let looped = |n: usize| plan(&format!(r#""f": Fill, "c": Copy(input: "f"), "acc": Last(input: "c", subframes: {n}), "out": Copy(input: "acc")"#));
        for method in methods {
            check(&gpu, &chain, method, &[("f", 1), ("c", 1), ("out", 1)]);
            for n in [4, 1100] {
                check(&gpu, &looped(n), method, &[("f", n), ("c", n), ("acc", n + 1), ("out", 1)]);
            }
        }
    }
}
