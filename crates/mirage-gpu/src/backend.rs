//! The GPU backend: a device and the node implementations it can run.

use crate::execution::GpuExecution;
use crate::{GpuContext, GpuNodes};
use mirage_graph::{NodeError, Plan};
use std::sync::Arc;

pub struct GpuBackend {
    gpu: Arc<GpuContext>,
    nodes: GpuNodes,
}

impl GpuBackend {
    /// Opens a headless device (Vulkan preferred, lavapipe where there is no GPU). No adapter is
    /// an environment error, never a panic.
    pub fn new(nodes: GpuNodes) -> Result<Self, NodeError> {
        Ok(Self { gpu: Arc::new(GpuContext::new()?), nodes })
    }

    /// e.g. "llvmpipe (LLVM 15.0.6, 256 bits) via Vulkan".
    pub fn adapter_name(&self) -> String {
        self.gpu.adapter_name()
    }

    /// The largest image width or height this device can hold.
    pub fn max_dimension(&self) -> u32 {
        self.gpu.max_dimension()
    }

    pub fn context(&self) -> &GpuContext {
        &self.gpu
    }

    /// Creates the node instances (their pipelines come from the device's cache), the fused
    /// passes the GPU can run (fused.rs; the others' steps run one by one), one texture per slot
    /// and the readback buffers of the outputs.
    pub fn prepare(&self, plan: Arc<Plan>) -> Result<GpuExecution, NodeError> {
        GpuExecution::new(self.gpu.clone(), &self.nodes, plan)
    }
}
