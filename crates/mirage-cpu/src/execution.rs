//! Executing a plan: physical slots as the aliasing plan says, steps in order.

use crate::node::{CpuNode, CpuNodes, CpuPass};
use crate::pass_layout::PassLayout;
use mirage_core::{RgbaImage, StoredImage, SubframeContext, reused_output, widened};
use mirage_graph::{NodeError, Plan, StepTime};
use std::sync::Arc;
use std::time::Instant;

/// The CPU backend: a thread pool and the node implementations it can run.
pub struct CpuBackend {
    pool: Arc<rayon::ThreadPool>,
    nodes: CpuNodes,
}

impl CpuBackend {
    /// `threads: None` uses every core.
    pub fn new(nodes: CpuNodes, threads: Option<usize>) -> Result<Self, NodeError> {
        let mut b = rayon::ThreadPoolBuilder::new().thread_name(|i| format!("mirage-cpu-{i}"));
        if let Some(n) = threads {
            b = b.num_threads(n.max(1));
        }
        let pool = b.build().map_err(|e| NodeError::environment("-", format!("cannot start CPU threads: {e}")))?;
        Ok(Self { pool: Arc::new(pool), nodes })
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Creates the node instances and allocates one image per slot of the plan, in the slot's
    /// format.
    pub fn prepare(&self, plan: Arc<Plan>) -> Result<CpuExecution, NodeError> {
        let mut nodes = Vec::with_capacity(plan.steps.len());
        for step in &plan.steps {
            let factory = self
                .nodes
                .get(step.kind)
                .ok_or_else(|| NodeError::user(&step.node, format!("node kind `{}` has no CPU implementation", step.kind)))?;
            nodes.push(self.pool.install(|| factory(step, &plan))?);
        }
        let layouts: Vec<PassLayout> = plan.fused.iter().map(|p| PassLayout::new(&plan, p, &nodes)).collect::<Result<_, _>>()?;
        // Band buffers for every thread at once, as many as one task holds at most (a pass's
        // head outputs and depth, chain buffers and widened inputs; a step's input and output
        // rows), each a band of the widest image or an accumulation chunk.
        let live = |s: usize| plan.steps[s].outputs.iter().flatten().count();
        let per_task = layouts
            .iter()
            .map(|l| l.head.map_or(0, |h| live(h) + 1) + l.buffer_formats.len() + l.decoded.len())
            .chain((0..plan.steps.len()).map(|s| plan.steps[s].inputs.iter().flatten().count() + live(s) + 1))
            .max()
            .unwrap_or(0);
        let band = (crate::BAND_ROWS as usize * plan.size.0 as usize).max(4096);
        crate::fused::reserve_band_buffers(self.threads() * per_task, band);
        // Fused intermediates live in band buffers: their slots take no memory here.
        let slots = plan.slots.iter().map(|s| if s.fused { StoredImage::empty(s.format) } else { StoredImage::new(s.format, s.size.0, s.size.1) }).collect();
        Ok(CpuExecution { subframe_index: vec![0; plan.steps.len()], timing: None, layouts, plan, pool: self.pool.clone(), nodes, slots })
    }
}

/// A prepared plan: run it as often as needed without reallocating.
pub struct CpuExecution {
    pub(crate) plan: Arc<Plan>,
    pub(crate) pool: Arc<rayon::ThreadPool>,
    pub(crate) nodes: Vec<Box<dyn CpuNode>>,
    pub(crate) slots: Vec<StoredImage>,
    /// Per fused pass of the plan, where its values live while a band runs.
    pub(crate) layouts: Vec<PassLayout>,
    /// Per driver, the subframe its loop is running (what a fused pass accumulates as).
    pub(crate) subframe_index: Vec<usize>,
    /// While [`run_timed`](Self::run_timed) runs: the wall time of each step or fused pass.
    timing: Option<Vec<StepTime>>,
}

impl CpuExecution {
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The bytes the plan's slots hold here: each in its format, fused intermediates in none.
    /// (Nodes' own state, such as an accumulation buffer, is not a slot.)
    pub fn held_bytes(&self) -> u64 {
        self.slots.iter().map(StoredImage::byte_len).sum()
    }

    /// Runs one step (with `subframe` as its context).
    pub fn run_step(&mut self, index: usize, subframe: &SubframeContext) -> Result<(), NodeError> {
        self.timed(&[index], |e| e.with_pass(index, subframe, |node, pass| node.run(pass)))
    }

    /// Like [`run`](Self::run), and the wall time of each step or fused pass (summed over the
    /// subframes of a loop; a driver's own entry is its per-subframe accumulation and its result).
    pub fn run_timed(&mut self, subframe: &SubframeContext) -> Result<(Vec<(String, RgbaImage)>, Vec<StepTime>), NodeError> {
        self.timing = Some(Vec::new());
        let outputs = self.run(subframe, |_, _| {});
        let times = self.timing.take().unwrap_or_default();
        Ok((outputs?, times))
    }

    /// Runs `f`, adding its wall time to the entry of `steps` while a timed run is on.
    fn timed<T>(&mut self, steps: &[usize], f: impl FnOnce(&mut Self) -> Result<T, NodeError>) -> Result<T, NodeError> {
        let start = self.timing.is_some().then(Instant::now);
        let result = f(self);
        if let (Some(start), Some(times)) = (start, self.timing.as_mut()) {
            mirage_graph::profile::record(times, steps, start.elapsed().as_secs_f64());
        }
        result
    }

    /// Sets up the pass of step `index` and calls `f` with its node.
    fn with_pass(
        &mut self,
        index: usize,
        subframe: &SubframeContext,
        f: impl FnOnce(&mut dyn CpuNode, &mut CpuPass<'_>) -> Result<(), NodeError> + Send,
    ) -> Result<(), NodeError> {
        let plan = &*self.plan;
        let step = &plan.steps[index];
        // Inputs and outputs never share a slot (the compiler guarantees it), so the outputs
        // can be moved out while the inputs are borrowed. A culled output is an empty image.
        let take = |slots: &mut Vec<StoredImage>, port: usize, r: Option<usize>| match r {
            Some(r) => {
                let slot = &mut slots[plan.resources[r].slot];
                let format = slot.format();
                std::mem::replace(slot, StoredImage::empty(format))
            }
            None => StoredImage::empty(step.formats[port]),
        };
        let mut outputs: Vec<StoredImage> = step.outputs.iter().enumerate().map(|(port, &r)| take(&mut self.slots, port, r)).collect();
        let result = {
            let inputs = step.inputs.iter().map(|r| r.map(|r| &self.slots[plan.resources[r].slot])).collect();
            let mut pass = CpuPass { step, inputs, outputs: &mut outputs, subframe };
            let node = &mut *self.nodes[index];
            self.pool.install(|| f(node, &mut pass))
        };
        // Every output is in its format already: storing it rounded it.
        for (out, r) in outputs.into_iter().zip(&step.outputs) {
            if let Some(r) = *r {
                self.slots[plan.resources[r].slot] = out;
            }
        }
        result
    }

    /// Runs the plan once — every top-level step, each driver's region once per subframe —
    /// and returns the graph outputs by name. `progress(step, what)` is called before each
    /// top-level step and each subframe.
    pub fn run(&mut self, subframe: &SubframeContext, progress: impl FnMut(usize, &str)) -> Result<Vec<(String, RgbaImage)>, NodeError> {
        let mut outputs = Vec::new();
        self.run_into(subframe, progress, &mut outputs)?;
        Ok(widened(outputs))
    }

    /// Like [`run`](Self::run), into `outputs` as a previous run left them, each output in its
    /// resource's format: images of the right size are overwritten, so a repeated run allocates
    /// no image memory (the steady state).
    pub fn run_into(&mut self, subframe: &SubframeContext, mut progress: impl FnMut(usize, &str), outputs: &mut Vec<(String, StoredImage)>) -> Result<(), NodeError> {
        let plan = self.plan.clone();
        self.run_steps(&plan, &plan.top_steps, subframe, &mut progress, true)?;
        outputs.truncate(plan.outputs.len());
        for (i, o) in plan.outputs.iter().enumerate() {
            let image = &self.slots[plan.resources[o.resource].slot];
            reused_output(outputs, i, &o.name, image.format(), image.size()).copy_from(image);
        }
        Ok(())
    }

    fn run_steps(&mut self, plan: &Plan, steps: &[usize], ctx: &SubframeContext, progress: &mut dyn FnMut(usize, &str), top: bool) -> Result<(), NodeError> {
        // The steps of a fused pass run as one, at its first step.
        let mut in_pass = 0;
        for &s in steps {
            if in_pass > 0 {
                in_pass -= 1;
                continue;
            }
            if top {
                progress(s, &plan.steps[s].node);
            }
            if let Some(index) = plan.fused_pass_at(s) {
                let pass = &plan.fused[index];
                in_pass = pass.steps.len() - 1;
                self.timed(&pass.steps, |e| e.run_fused(index, ctx))?;
                continue;
            }
            match plan.region_of(s) {
                Some(region) => {
                    let subframes = self.nodes[s].subframes(ctx)?;
                    // A fused pass that accumulates into the driver adds each subframe itself.
                    let fused_in = plan.fused.iter().any(|p| p.accumulates == Some(s));
                    for (i, sub) in subframes.iter().enumerate() {
                        if top {
                            progress(s, &format!("{}: subframe {}/{}", plan.steps[s].node, i + 1, subframes.len()));
                        }
                        self.subframe_index[s] = i;
                        self.run_steps(plan, &region.direct_steps, sub, progress, false)?;
                        if !fused_in {
                            self.timed(&[s], |e| e.with_pass(s, sub, |node, pass| node.accumulate(pass, i)))?;
                        }
                    }
                    self.run_step(s, ctx)?;
                }
                None => self.run_step(s, ctx)?,
            }
        }
        Ok(())
    }
}
