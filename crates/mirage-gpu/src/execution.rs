//! Executing a plan: every step into one command encoder, one submit, then the outputs read back.

use crate::node::{GpuNode, GpuNodes, GpuPass};
use crate::pool::TexturePool;
use crate::readback::{MapResult, Readback};
use crate::GpuContext;
use mirage_core::{RgbaImage, SubframeContext};
use mirage_graph::{NodeError, NodeErrorKind, Plan};
use std::sync::{Arc, mpsc};

/// A prepared plan: run it as often as needed; nothing is compiled or allocated per run.
pub struct GpuExecution {
    gpu: Arc<GpuContext>,
    plan: Arc<Plan>,
    nodes: Vec<Box<dyn GpuNode>>,
    pool: TexturePool,
    readbacks: Vec<Readback>,
}

impl GpuExecution {
    pub(crate) fn new(gpu: Arc<GpuContext>, factories: &GpuNodes, plan: Arc<Plan>) -> Result<Self, NodeError> {
        let (w, h) = plan.size;
        let max = gpu.max_dimension();
        if w == 0 || h == 0 || w > max || h > max {
            return Err(NodeError::user("-", format!("image size {w}×{h} is outside what this GPU can hold (1 to {max} per side)")));
        }
        if let Some(slot) = plan.slots.iter().find(|s| !gpu.is_renderable(s.format)) {
            return Err(NodeError::environment(
                "-",
                format!("{} cannot render to {} textures; use the CPU backend", gpu.adapter_name(), slot.format.name()),
            ));
        }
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
        let mut nodes = Vec::with_capacity(plan.steps.len());
        for step in &plan.steps {
            let factory = factories
                .get(step.kind)
                .ok_or_else(|| NodeError::user(&step.node, format!("node kind `{}` has no GPU implementation", step.kind)))?;
            nodes.push(gpu.capture(&step.node, || factory(step, &plan, &gpu))?);
        }
        Ok(Self { gpu, plan, nodes, pool, readbacks })
    }

    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// Records every step (with `subframe` as its context) into one encoder, submits it once and
    /// reads back the graph outputs by name.
    pub fn run(&mut self, subframe: &SubframeContext, mut progress: impl FnMut(usize, &str)) -> Result<Vec<(String, RgbaImage)>, NodeError> {
        match self.frame(subframe, &mut progress) {
            // wgpu reports a bad pass when the encoder finishes, with no node to blame: find it.
            Err(e) if e.node == "-" && e.kind == NodeErrorKind::Internal => Err(self.diagnose(subframe).unwrap_or(e)),
            result => result,
        }
    }

    fn frame(&mut self, subframe: &SubframeContext, progress: &mut impl FnMut(usize, &str)) -> Result<Vec<(String, RgbaImage)>, NodeError> {
        let mut encoder = self.gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("mirage frame") });
        for i in 0..self.plan.steps.len() {
            progress(i, &self.plan.steps[i].node);
            self.encode_step(i, &mut encoder, subframe)?;
        }
        let (gpu, readbacks) = (&*self.gpu, &self.readbacks);
        gpu.capture("-", || {
            for r in readbacks {
                r.encode_copy(&mut encoder, &self.pool.slot(r.slot).texture);
            }
            gpu.queue.submit([encoder.finish()]);
            let (done, results) = mpsc::channel::<MapResult>();
            for (i, r) in readbacks.iter().enumerate() {
                r.map(i, &done);
            }
            gpu.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| NodeError::environment("-", format!("waiting for the GPU failed: {e}")))?;
            let expected: usize = readbacks.iter().map(Readback::band_count).sum();
            let mapped: Vec<MapResult> = results.try_iter().collect();
            if let Some((i, _, Err(e))) = mapped.iter().find(|m| m.2.is_err()) {
                readbacks.iter().for_each(Readback::unmap);
                return Err(NodeError::environment("-", format!("cannot map output `{}`: {e}", readbacks[*i].name)));
            }
            if mapped.len() != expected {
                readbacks.iter().for_each(Readback::unmap);
                return Err(NodeError::internal("-", format!("{} of {expected} readback buffers were mapped", mapped.len())));
            }
            readbacks.iter().map(|r| r.read().map(|image| (r.name.clone(), image)).map_err(|e| NodeError::environment("-", e))).collect()
        })
    }

    fn encode_step(&mut self, index: usize, encoder: &mut wgpu::CommandEncoder, subframe: &SubframeContext) -> Result<(), NodeError> {
        let (gpu, plan, pool) = (&*self.gpu, &*self.plan, &self.pool);
        let step = &plan.steps[index];
        let view = |r: usize| &pool.slot(plan.resources[r].slot).view;
        let mut pass = GpuPass {
            step,
            gpu,
            encoder,
            inputs: step.inputs.iter().map(|r| r.map(view)).collect(),
            outputs: step.outputs.iter().map(|&r| view(r)).collect(),
            subframe,
        };
        let node = &mut self.nodes[index];
        gpu.capture(&step.node, || node.encode(&mut pass))
    }

    /// Records each step into an encoder of its own, finished and never submitted, to find the
    /// step whose commands fail validation. Only runs after a frame has failed.
    fn diagnose(&mut self, subframe: &SubframeContext) -> Option<NodeError> {
        let gpu = self.gpu.clone();
        (0..self.plan.steps.len()).find_map(|i| {
            let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("mirage diagnosis") });
            let node = self.plan.steps[i].node.clone();
            gpu.capture(&node, || {
                self.encode_step(i, &mut encoder, subframe)?;
                drop(encoder.finish());
                Ok(())
            })
            .err()
        })
    }
}
