//! `BakeNormalMap` on the GPU: one full-screen pass of bake_normal_map.wgsl into the map.

use super::bake::{BakeSettings, Surface};
use super::height_gpu::{HeightGpu, HeightUniform};
use mirage_core::normal_map::Green;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, shader_source};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: [&str; 3] = [include_str!("../../../../shaders/height.wgsl"), include_str!("../../../../shaders/bump.wgsl"), include_str!("../../../../shaders/bake_normal_map.wgsl")];

/// Mirrors `BakeParams` in bake_normal_map.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    height: HeightUniform,
    /// A plane's (|P_u|, |P_v|), or a sphere's (radius, 0).
    size: [f32; 2],
    scale: f32,
    green_up: u32,
    side: f32,
    /// 1 for a sphere.
    sphere: u32,
    _pad: [f32; 2],
}

struct BakeGpu {
    pass: FullscreenPass,
    height: HeightGpu,
    uniforms: Uniforms,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let s = BakeSettings::new(step, plan)?;
    let height = HeightGpu::new(gpu, &step.node, &s.source);
    let side = step.outputs[0].map_or(1, |r| plan.resources[r].size.0);
    let (size, sphere) = match s.surface {
        Surface::Plane { size } => (size, 0),
        Surface::Sphere { radius } => ([radius, 0.0], 1),
    };
    let uniforms = Uniforms { height: height.uniform, size, scale: s.scale, green_up: u32::from(s.green == Green::Up), side: side as f32, sphere, _pad: [0.0; 2] };
    let pass = FullscreenPass::new(gpu, &step.node, &shader_source(&SHADER.join("\n")), "fs_bake_normal_map", 1, size_of::<Uniforms>() as u64, plan.output_format(step, 0))?;
    Ok(Box::new(BakeGpu { pass, height, uniforms }))
}

impl GpuNode for BakeGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let target = pass.output(0)?;
        self.pass.draw(pass, bytemuck::bytes_of(&self.uniforms), &[&self.height.map], target)
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![Mirror { source: shader_source(&SHADER.join("\n")), wgsl: "BakeParams", rust: rust_layout!(Uniforms { height, size, scale, green_up, side, sphere, _pad }) }]
}
