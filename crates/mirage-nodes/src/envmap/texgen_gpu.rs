//! `SphereTexgen` on the GPU: the Raster's objects, culling and depth test (a depth buffer of its
//! own) drawn into one Rgba32Float target cleared to 0, s and t computed per vertex
//! (sphere_texgen.wgsl) and interpolated by the hardware.

use crate::raster::gpu::{PerVertexDraw, PerVertexShader};
use mirage_core::PixelFormat;
use mirage_gpu::{GpuContext, GpuNode, Overrides, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};

/// raster.wgsl (bindings, vertex layout, helpers), envmap.wgsl (the sphere map's formula), then
/// sphere_texgen.wgsl.
const SHADER: [&str; 3] = [include_str!("../../../../shaders/raster.wgsl"), include_str!("../../../../shaders/envmap.wgsl"), include_str!("../../../../shaders/sphere_texgen.wgsl")];

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let shader = PerVertexShader {
        source: shader_source(&SHADER.join("\n")),
        vertex: "vs_sphere_texgen",
        fragment: "fs_sphere_texgen",
        format: PixelFormat::Rgba32Float,
        params: None,
        overrides: Overrides::default(),
    };
    // 0 where nothing is drawn, as on the CPU.
    Ok(Box::new(PerVertexDraw::new(gpu, step, plan, shader, wgpu::Color::TRANSPARENT)?))
}
