//! Executing a plan: the steps in order, into as few command encoders as the subframes allow,
//! then the outputs read back.
//!
//! A plan without subframe regions is one encoder and one submit. A driver's subframes are one
//! submit each: every node instance owns its uniform buffers and writes them with
//! `queue.write_buffer` while it records, and such writes land before the next submit, so a
//! node recorded twice into one submission would run twice with its last values. Per subframe
//! the region's direct steps and the driver's `accumulate` make one submission (a fused pass
//! that takes the subframe in replaces `accumulate`: the driver's `take_in_pass` only writes
//! its uniforms before the pass is recorded); what the frame
//! recorded before the driver is submitted first, and the driver's result (`encode`) and the rest
//! of the frame go on in a new encoder. Steps outside every region run once per frame whatever
//! the number of subframes.
//!
//! The plan it runs keeps the compiler's fused passes the GPU can run (fused.rs): each is one
//! render pass, recorded at its first step by that step's node.
//!
//! [`run_timed`](GpuExecution::run_timed) runs the same commands with each step's time taken
//! around them (timing.rs: timestamp queries, or a submission per step).

use crate::fused::{GpuFused, gpu_passes};
use crate::node::{GpuNode, GpuNodes, GpuPass};
use crate::pool::TexturePool;
use crate::readback::Readback;
use crate::timing::{StepTimer, TimingMethod};
use crate::GpuContext;
use mirage_core::{RgbaImage, StoredImage, SubframeContext, reused_output, widened};
use mirage_graph::{NodeError, NodeErrorKind, Plan, StepTime};
use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Instant;

/// Subframe submissions left running before the executor waits for the oldest.
const MAX_IN_FLIGHT: usize = 4;

/// A prepared plan: run it as often as needed; nothing is compiled or allocated per run.
pub struct GpuExecution {
    gpu: Arc<GpuContext>,
    plan: Arc<Plan>,
    nodes: Vec<Box<dyn GpuNode>>,
    /// The plan's fused passes, each recorded at its first step.
    fused: Arc<Vec<GpuFused>>,
    pool: TexturePool,
    readbacks: Vec<Readback>,
    timer: StepTimer,
    /// While [`run_timed`](Self::run_timed) runs: each step is recorded with its timing.
    timed: bool,
    /// Per driver whose subframes a fused pass takes in: the state of its buffer the current
    /// subframe writes.
    taking_in: Vec<Option<usize>>,
}

impl GpuExecution {
    pub(crate) fn new(gpu: Arc<GpuContext>, factories: &GpuNodes, plan: Arc<Plan>) -> Result<Self, NodeError> {
        let (w, h) = plan.size;
        let max = gpu.max_dimension();
        if w == 0 || h == 0 || w > max || h > max {
            return Err(NodeError::user("-", format!("image size {w}×{h} is outside what this GPU can hold (1 to {max} per side)")));
        }
        if let Some(slot) = plan.slots.iter().find(|s| s.size.0 > max || s.size.1 > max) {
            return Err(NodeError::user("-", format!("an image of {}×{} is larger than this GPU holds ({max} per side)", slot.size.0, slot.size.1)));
        }
        if let Some(slot) = plan.slots.iter().find(|s| !gpu.is_renderable(s.format)) {
            return Err(NodeError::environment(
                "-",
                format!("{} cannot render to {} textures; use the CPU backend", gpu.adapter_name(), slot.format.name()),
            ));
        }
        // Node instances first: which passes the GPU fuses depends on what they can do.
        let mut nodes = Vec::with_capacity(plan.steps.len());
        for step in &plan.steps {
            let factory = factories
                .get(step.kind)
                .ok_or_else(|| NodeError::user(&step.node, format!("node kind `{}` has no GPU implementation", step.kind)))?;
            nodes.push(gpu.capture(&step.node, || factory(step, &plan, &gpu))?);
        }
        let plan = if plan.fused.is_empty() { plan } else { Arc::new(plan.with_fused(gpu_passes(&gpu, &plan, &nodes))) };
        let (pool, readbacks) = gpu.capture("-", || {
            let pool = TexturePool::new(&gpu.device, &plan);
            let readbacks = plan
                .outputs
                .iter()
                .map(|o| {
                    let r = &plan.resources[o.resource];
                    Readback::new(&gpu.device, &o.name, r.slot, r.format, r.size)
                })
                .collect::<Vec<_>>();
            Ok((pool, readbacks))
        })?;
        let view = |r: usize| &pool.slot(plan.resources[r].slot).view;
        let fused = plan.fused.iter().map(|pass| gpu.capture(&plan.steps[pass.steps[0]].node, || GpuFused::new(&gpu, &plan, pass, &nodes, view))).collect::<Result<_, _>>()?;
        let timer = StepTimer::new(TimingMethod::of(&gpu));
        let taking_in = vec![None; plan.steps.len()];
        Ok(Self { gpu, plan, nodes, fused: Arc::new(fused), pool, readbacks, timer, timed: false, taking_in })
    }

    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// How [`run_timed`](Self::run_timed) measures steps: "timestamp queries" (GPU time
    /// between timestamps written around each step's commands) where the device has them, else
    /// "per submission" (each step submitted on its own and waited for, host wall time).
    pub fn timing_method(&self) -> &'static str {
        self.timer.method().name()
    }

    /// Forces the fallback (or back) on a device with timestamps, to test it.
    #[cfg(test)]
    pub(crate) fn set_timing_method(&mut self, method: TimingMethod) {
        self.timer.set_method(method);
    }

    /// Like [`run`](Self::run), and the time of each step or fused pass, summed over the
    /// subframes of a loop; a driver's own entry holds its per-subframe `accumulate` and its
    /// result. Entries come in the order the steps first ran. How steps are timed:
    /// [`timing_method`](Self::timing_method).
    pub fn run_timed(&mut self, subframe: &SubframeContext) -> Result<(Vec<(String, RgbaImage)>, Vec<StepTime>), NodeError> {
        self.timer.start();
        self.timed = true;
        let mut outputs = Vec::new();
        let result = self.run_into(subframe, |_, _| {}, &mut outputs);
        self.timed = false;
        result?;
        let times = self.timer.finish(&self.gpu)?;
        Ok((widened(outputs), times))
    }

    /// Runs the plan once — every top-level step, each driver's region once per subframe — and
    /// reads back the graph outputs by name. `progress(step, what)` is called as the CPU
    /// backend calls it: before each top-level step and each subframe of a top-level driver.
    pub fn run(&mut self, subframe: &SubframeContext, progress: impl FnMut(usize, &str)) -> Result<Vec<(String, RgbaImage)>, NodeError> {
        let mut outputs = Vec::new();
        self.run_into(subframe, progress, &mut outputs)?;
        Ok(widened(outputs))
    }

    /// Like [`run`](Self::run), into `outputs` as a previous run left them, each in its
    /// resource's format: images of the right size are overwritten, so a repeated run allocates
    /// no image memory (the steady state).
    pub fn run_into(&mut self, subframe: &SubframeContext, mut progress: impl FnMut(usize, &str), outputs: &mut Vec<(String, StoredImage)>) -> Result<(), NodeError> {
        match self.frame(subframe, &mut progress, outputs) {
            // wgpu reports a bad pass when the encoder finishes, with no node to blame: find it.
            Err(e) if e.node == "-" && e.kind == NodeErrorKind::Internal => Err(self.diagnose(subframe).unwrap_or(e)),
            result => result,
        }
    }

    fn frame(&mut self, subframe: &SubframeContext, progress: &mut dyn FnMut(usize, &str), outputs: &mut Vec<(String, StoredImage)>) -> Result<(), NodeError> {
        let plan = self.plan.clone();
        let mut rec = Recording { encoder: self.encoder("mirage frame"), in_flight: VecDeque::new() };
        self.run_steps(&plan, &plan.top_steps, subframe, progress, true, &mut rec)?;
        let mut encoder = rec.encoder;
        let (gpu, readbacks) = (&*self.gpu, &self.readbacks);
        gpu.capture("-", || {
            for r in readbacks {
                r.encode_copy(&mut encoder, &self.pool.slot(r.slot).texture);
            }
            crate::readback::submit_and_map(gpu, "-", encoder, readbacks)?;
            // Every buffer is read (and so unmapped) even after one fails: a mapped buffer would
            // fail the next run's map.
            outputs.truncate(readbacks.len());
            let mut result = Ok(());
            for (i, r) in readbacks.iter().enumerate() {
                let read = r.read_into(reused_output(outputs, i, &r.name, r.format(), r.size()));
                result = result.and(read.map_err(|e| NodeError::environment("-", e)));
            }
            result
        })
    }

    /// Records `steps` (with `ctx` as their context) into `rec`, as the CPU backend's `run_steps`
    /// runs them. A driver first submits what is recorded so far; then each subframe — its
    /// direct steps (a nested driver among them runs its own loop here) and the driver's
    /// `accumulate` — is one submission of its own, since every node owns its uniform buffer
    /// and may only be recorded once per submission; finally the driver's `encode` (its result)
    /// is recorded into the encoder that goes on with the frame.
    fn run_steps(
        &mut self,
        plan: &Plan,
        steps: &[usize],
        ctx: &SubframeContext,
        progress: &mut dyn FnMut(usize, &str),
        top: bool,
        rec: &mut Recording,
    ) -> Result<(), NodeError> {
        // The steps of a fused pass are recorded as one, at its first step.
        let mut in_pass = 0;
        for &s in steps {
            if in_pass > 0 {
                in_pass -= 1;
                continue;
            }
            let node = &plan.steps[s].node;
            if top {
                progress(s, node);
            }
            if let Some(index) = plan.fused_pass_at(s) {
                let fused = self.fused.clone();
                let pass = &fused[index];
                in_pass = pass.steps.len() - 1;
                let written = pass.accumulates().and_then(|d| self.taking_in[d]);
                self.record_step(&pass.steps, Some(&pass.targets), rec, ctx, |n, p| pass.record(n, p, written))?;
                continue;
            }
            if let Some(region) = plan.region_of(s) {
                let subframes = self.nodes[s].subframes(ctx)?;
                if !subframes.is_empty() {
                    self.submit(rec)?;
                }
                // A fused pass that takes the driver's subframes in adds each one itself.
                let in_pass = self.fused.iter().any(|f| f.accumulates() == Some(s));
                for (i, sub) in subframes.iter().enumerate() {
                    if top {
                        progress(s, &format!("{node}: subframe {}/{}", i + 1, subframes.len()));
                    }
                    if in_pass {
                        let gpu = self.gpu.clone();
                        self.taking_in[s] = Some(gpu.capture(node, || self.nodes[s].take_in_pass(&gpu.queue, i))?);
                    }
                    self.run_steps(plan, &region.direct_steps, sub, progress, false, rec)?;
                    if !in_pass {
                        self.record_step(&[s], None, rec, sub, |n, pass| n.accumulate(pass, i))?;
                    }
                    self.submit(rec)?;
                }
                if let Some(written) = self.taking_in[s].filter(|_| in_pass && !subframes.is_empty()) {
                    for f in self.fused.iter().filter(|f| f.accumulates() == Some(s)) {
                        f.finish_taking_in(&mut rec.encoder, written);
                    }
                }
            }
            self.record_step(&[s], None, rec, ctx, |n, pass| n.encode(pass))?;
        }
        Ok(())
    }

    /// Records step `index` into the frame as [`record`](Self::record) does, and while a timed
    /// run is on, times it: timestamps around its commands, or (per submission) what was
    /// recorded before it submitted and waited for first, then the step alone, timed on the host
    /// from its recording to the end of its work.
    /// `steps` is one step, or a fused pass recorded by its first step's node with `targets` as
    /// the pass's outputs.
    fn record_step(
        &mut self,
        steps: &[usize],
        targets: Option<&[usize]>,
        rec: &mut Recording,
        subframe: &SubframeContext,
        f: impl FnOnce(&mut dyn GpuNode, &mut GpuPass<'_>) -> Result<(), NodeError>,
    ) -> Result<(), NodeError> {
        let index = steps[0];
        if !self.timed {
            return self.record(index, targets, &mut rec.encoder, subframe, f);
        }
        match self.timer.method() {
            TimingMethod::TimestampQueries => {
                self.timer.begin(&self.gpu, &mut rec.encoder)?;
                self.record(index, targets, &mut rec.encoder, subframe, f)?;
                self.timer.end(&mut rec.encoder, steps);
            }
            TimingMethod::PerSubmission => {
                self.drain(rec, "-")?;
                let start = Instant::now();
                self.record(index, targets, &mut rec.encoder, subframe, f)?;
                let node = self.plan.steps[index].node.clone();
                self.drain(rec, &node)?;
                self.timer.host(steps, start.elapsed().as_secs_f64());
            }
        }
        Ok(())
    }

    /// Submits what `rec` holds, starts a new encoder and waits for everything submitted to
    /// finish (a validation error in the submission is `node`'s).
    fn drain(&self, rec: &mut Recording, node: &str) -> Result<(), NodeError> {
        let encoder = std::mem::replace(&mut rec.encoder, self.encoder("mirage timed step"));
        let gpu = &*self.gpu;
        let index = gpu.capture(node, || Ok(gpu.queue.submit([encoder.finish()])))?;
        rec.in_flight.clear();
        gpu.device
            .poll(wgpu::PollType::Wait { submission_index: Some(index), timeout: None })
            .map(drop)
            .map_err(|e| NodeError::environment(node, format!("waiting for the GPU failed: {e}")))
    }

    fn encoder(&self, label: &str) -> wgpu::CommandEncoder {
        self.gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) })
    }

    /// Submits what `rec` holds and starts a new encoder. At most [`MAX_IN_FLIGHT`] of these
    /// submissions are left running: a frame of thousands of subframes waits for the oldest
    /// rather than queueing them all (and every write_buffer staging copy with them).
    fn submit(&self, rec: &mut Recording) -> Result<(), NodeError> {
        let encoder = std::mem::replace(&mut rec.encoder, self.encoder("mirage subframe"));
        let gpu = &*self.gpu;
        let index = gpu.capture("-", || Ok(gpu.queue.submit([encoder.finish()])))?;
        rec.in_flight.push_back(index);
        if rec.in_flight.len() > MAX_IN_FLIGHT
            && let Some(oldest) = rec.in_flight.pop_front()
        {
            gpu.device
                .poll(wgpu::PollType::Wait { submission_index: Some(oldest), timeout: None })
                .map_err(|e| NodeError::environment("-", format!("waiting for the GPU failed: {e}")))?;
        }
        Ok(())
    }

    /// Sets up the pass of step `index` (with `subframe` as its context; a fused pass's
    /// `targets` in place of its outputs) and calls `f` with its node, in the step's error scope.
    fn record(
        &mut self,
        index: usize,
        targets: Option<&[usize]>,
        encoder: &mut wgpu::CommandEncoder,
        subframe: &SubframeContext,
        f: impl FnOnce(&mut dyn GpuNode, &mut GpuPass<'_>) -> Result<(), NodeError>,
    ) -> Result<(), NodeError> {
        let (gpu, plan, pool) = (&*self.gpu, &*self.plan, &self.pool);
        let step = &plan.steps[index];
        let view = |r: usize| &pool.slot(plan.resources[r].slot).view;
        let outputs = match targets {
            Some(targets) => targets.iter().map(|&r| Some(view(r))).collect(),
            None => step.outputs.iter().map(|r| r.map(view)).collect(),
        };
        let mut pass = GpuPass { step, gpu, encoder, inputs: step.inputs.iter().map(|r| r.map(view)).collect(), outputs, subframe };
        let node = &mut *self.nodes[index];
        gpu.capture(&step.node, || f(node, &mut pass))
    }

    /// Records each step into an encoder of its own, finished and never submitted, to find the
    /// step whose commands fail validation (a driver's first `accumulate` too). Only runs after
    /// a frame has failed.
    fn diagnose(&mut self, subframe: &SubframeContext) -> Option<NodeError> {
        let (gpu, plan) = (self.gpu.clone(), self.plan.clone());
        (0..plan.steps.len()).find_map(|i| {
            gpu.capture(&plan.steps[i].node, || {
                // (A driver whose subframes a fused pass takes in records nothing of its own.)
                if plan.region_of(i).is_some()
                    && !self.fused.iter().any(|f| f.accumulates() == Some(i))
                    && let Some(first) = self.nodes[i].subframes(subframe)?.first().copied()
                {
                    let mut encoder = self.encoder("mirage diagnosis");
                    self.record(i, None, &mut encoder, &first, |n, pass| n.accumulate(pass, 0))?;
                    drop(encoder.finish());
                }
                let mut encoder = self.encoder("mirage diagnosis");
                // A fused pass is recorded as a whole, at its first step; its other steps have
                // no textures of their own to record into.
                let fused = self.fused.clone();
                match plan.fused.iter().position(|p| p.steps.contains(&i)) {
                    Some(index) if plan.fused[index].steps[0] == i => {
                        let pass = &fused[index];
                        self.record(i, Some(&pass.targets), &mut encoder, subframe, |n, p| pass.record(n, p, Some(0)))?
                    }
                    Some(_) => {}
                    None => self.record(i, None, &mut encoder, subframe, |n, pass| n.encode(pass))?,
                }
                drop(encoder.finish());
                Ok(())
            })
            .err()
        })
    }
}

/// The encoder being recorded and the subframe submissions still running.
struct Recording {
    encoder: wgpu::CommandEncoder,
    in_flight: VecDeque<wgpu::SubmissionIndex>,
}
