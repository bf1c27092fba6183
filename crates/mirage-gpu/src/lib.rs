//! The wgpu backend (headless). See node.rs for the interface nodes implement.
mod node;
pub use node::{GpuFactory, GpuNode, GpuNodes, GpuPass};

/// The device, queue and caches a GPU node is created against.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}
