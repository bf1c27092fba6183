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
    /// The frame's one command encoder: record into it, never submit.
    pub encoder: &'a mut wgpu::CommandEncoder,
    /// One per declared input; `None` for an unconnected optional input.
    pub inputs: Vec<Option<&'a wgpu::TextureView>>,
    /// One per declared output, in its declared format, the plan's size.
    pub outputs: Vec<&'a wgpu::TextureView>,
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
}

/// A node instance: created once per execution (pipelines come from the cache), then asked
/// to record its work once per frame or subframe.
pub trait GpuNode: Send {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError>;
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
