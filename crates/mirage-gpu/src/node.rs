//! What a node kind implements to run on the GPU backend.

use crate::GpuContext;
use mirage_core::SubframeContext;
use mirage_graph::{NodeError, Plan, Step};
use std::collections::HashMap;
use std::sync::Arc;

/// Everything a GPU node sees while it records its commands.
pub struct GpuPass<'a> {
    pub step: &'a Step,
    pub gpu: &'a GpuContext,
    /// The command encoder of the current submission: record into it, never submit. The
    /// executor submits it at the end of the frame and around each subframe (see
    /// [`GpuNode::subframes`]).
    pub encoder: &'a mut wgpu::CommandEncoder,
    /// One per declared input; `None` for an unconnected optional input.
    pub inputs: Vec<Option<&'a wgpu::TextureView>>,
    /// One per declared output, in its declared format, the plan's size; `None` for a culled
    /// output (nothing reads it): record nothing for it.
    pub outputs: Vec<Option<&'a wgpu::TextureView>>,
    pub subframe: &'a SubframeContext,
}

impl<'a> GpuPass<'a> {
    /// A required input (the graph layer guarantees it is connected).
    pub fn input(&self, i: usize) -> Result<&'a wgpu::TextureView, NodeError> {
        self.inputs
            .get(i)
            .copied()
            .flatten()
            .ok_or_else(|| NodeError::internal(&self.step.node, format!("input {i} is not connected")))
    }
    /// A live output (a node's only output always is: a node nothing reads is culled).
    pub fn output(&self, i: usize) -> Result<&'a wgpu::TextureView, NodeError> {
        self.outputs.get(i).copied().flatten().ok_or_else(|| NodeError::internal(&self.step.node, format!("output {i} is culled")))
    }
}

/// A node instance: created once per execution (pipelines come from the cache), then asked
/// to record its work once per frame or subframe.
///
/// A node records at most once into each submission, so it may keep one uniform buffer and
/// write it with `queue.write_buffer` from `encode` (the write lands before that submission).
///
/// A node that drives subframes (its spec says what it drives) also gives their contexts, as
/// on the CPU (mirage-cpu's `CpuNode` has the same three methods): the executor submits what
/// the frame has recorded so far, then for each subframe records the region's steps with that
/// subframe's context and then this node's `accumulate`, and submits them — one submission per
/// subframe, so every node's uniforms hold that subframe's values. Finally it records `encode`
/// with the outer context, which writes the result, into the rest of the frame.
pub trait GpuNode: Send {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError>;

    /// The contexts of this driver's subframes, inside the context it runs in.
    fn subframes(&mut self, _outer: &SubframeContext) -> Result<Vec<SubframeContext>, NodeError> {
        Ok(Vec::new())
    }

    /// Records the taking-in of subframe `index` (its region has just been recorded with that
    /// subframe's context, into the same submission). `pass.outputs` are the node's outputs,
    /// which it should not write before `encode`.
    fn accumulate(&mut self, _pass: &mut GpuPass<'_>, _index: usize) -> Result<(), NodeError> {
        Ok(())
    }
}

pub type GpuFactory = Arc<dyn Fn(&Step, &Plan, &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> + Send + Sync>;

/// The GPU implementations by node kind.
#[derive(Clone, Default)]
pub struct GpuNodes {
    factories: HashMap<&'static str, GpuFactory>,
}

impl GpuNodes {
    pub fn insert(&mut self, kind: &'static str, factory: GpuFactory) {
        self.factories.insert(kind, factory);
    }
    pub fn get(&self, kind: &str) -> Option<&GpuFactory> {
        self.factories.get(kind)
    }
}
