//! `EnvIrradiance` on the GPU: each run, env_bake.wgsl bakes `env` into the latitude-longitude
//! grid (an Rgba32Float texture of the node's own), then env_irradiance.wgsl sums it for each
//! texel of the output.

use super::bake_gpu;
use super::irradiance::IrradianceSettings;
use mirage_core::PixelFormat;
use mirage_core::envmap::Layout;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: [&str; 2] = [include_str!("../../../../shaders/envmap.wgsl"), include_str!("../../../../shaders/env_irradiance.wgsl")];

/// Mirrors `EnvIrradianceParams` in env_irradiance.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    map_layout: u32,
    _pad: u32,
    width: f32,
    height: f32,
}

struct EnvIrradianceGpu {
    bake: FullscreenPass,
    bake_uniforms: bake_gpu::Uniforms,
    grid: wgpu::TextureView,
    sum: FullscreenPass,
    uniforms: Uniforms,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let node = &step.node;
    let s = IrradianceSettings::new(&step.params).map_err(|e| NodeError::param(node, e))?;
    let size = step.inputs[0].map(|r| plan.resources[r].size).ok_or_else(|| NodeError::internal(node, "`env` is not connected"))?;
    let source = Layout::of_size(size.0, size.1).ok_or_else(|| NodeError::user(node, format!("`env` is {}×{}, which is no environment map's shape", size.0, size.1)))?;
    // The grid in f32, as the CPU bakes it.
    let bake = bake_gpu::bake_pass(gpu, node, PixelFormat::Rgba32Float)?;
    let bake_uniforms = bake_gpu::Uniforms::from_map(Layout::LatLong, s.grid, s.samples, source);
    let grid = gpu.render_texture(&format!("{node} grid"), Layout::LatLong.size(s.grid), PixelFormat::Rgba32Float);
    let (width, height) = s.layout.size(s.n);
    let uniforms = Uniforms { map_layout: s.layout.code(), _pad: 0, width: width as f32, height: height as f32 };
    let sum = FullscreenPass::new(gpu, node, &shader_source(&SHADER.join("\n")), "fs_env_irradiance", 1, size_of::<Uniforms>() as u64, plan.output_format(step, 0))?;
    Ok(Box::new(EnvIrradianceGpu { bake, bake_uniforms, grid, sum, uniforms }))
}

impl GpuNode for EnvIrradianceGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let grid = self.grid.clone();
        let env = pass.input(0)?;
        self.bake.draw(pass, bytemuck::bytes_of(&self.bake_uniforms), &[env], &grid)?;
        let target = pass.output(0)?;
        self.sum.draw(pass, bytemuck::bytes_of(&self.uniforms), &[&grid], target)
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![Mirror { source: shader_source(&SHADER.join("\n")), wgsl: "EnvIrradianceParams", rust: rust_layout!(Uniforms { map_layout, _pad, width, height }) }]
}
