//! The wgpu backend (headless): device, resource pool, pipeline cache, executor.
//!
//! It knows nothing of techniques: node kinds bring [`GpuNode`] implementations through a
//! [`GpuNodes`] table and draw with the helpers here ([`FullscreenPass`], [`shader_source`]).
//! Every resource of a plan lives in the texture of its slot, so the aliasing plan is honoured
//! (the intermediates of a fused pass, one shader composed from its steps', in none: fused.rs);
//! a frame is recorded into one command encoder and submitted once, except that each subframe
//! of an accumulation is its own submission (nodes write their uniforms per encode).

mod argument_use;
mod backend;
mod bounded;
mod context;
mod execution;
mod fullscreen;
mod fused;
mod node;
mod pipeline;
mod pool;
mod readback;
mod shader;
mod timing;

pub use backend::GpuBackend;
pub use bounded::PixelRect;
pub use context::{GpuContext, texture_format};
pub use execution::GpuExecution;
pub use fullscreen::{FullscreenPass, attachments_cleared_to, draw_fullscreen, overwritten_attachments};
pub use node::{ForwardDraw, ForwardHead, GpuFactory, HeadVariant, GpuNode, GpuNodes, GpuPass, PassAccumulation, PixelParams, PixelShader, pixel_library};
pub use pipeline::{CacheStats, CachedPipeline, Overrides, PipelineCache, RenderPipelineDesc, VertexBufferDesc, texture_load_entry};
pub use shader::{COMMON_WGSL, format_code, pixel_pass_bindings, pixel_pass_entry, shader_source};
/// The wgpu this backend is built on, for node crates (one version across the graph).
pub use wgpu;
