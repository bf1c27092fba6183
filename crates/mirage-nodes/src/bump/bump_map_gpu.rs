//! `BumpMap` on the GPU: one full-screen pass of bump_map.wgsl over the G-buffer.

use super::bump_map::BumpSettings;
use super::height_gpu::{HeightGpu, HeightUniform};
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, shader_source};
use mirage_graph::{NodeError, Plan, Step};

pub(crate) const SHADER: [&str; 3] = [include_str!("../../../../shaders/height.wgsl"), include_str!("../../../../shaders/bump.wgsl"), include_str!("../../../../shaders/bump_map.wgsl")];

/// Mirrors `BumpParams` in bump_map.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    height: HeightUniform,
    materials: [u32; 2],
    scale: f32,
    _pad: f32,
}

struct BumpMapGpu {
    pass: FullscreenPass,
    height: HeightGpu,
    uniforms: Uniforms,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let s = BumpSettings::new(step, plan)?;
    let height = HeightGpu::new(gpu, &step.node, &s.source);
    let uniforms = Uniforms { height: height.uniform, scale: s.scale, materials: s.materials.words(), _pad: 0.0 };
    let pass = FullscreenPass::new(gpu, &step.node, &shader_source(&SHADER.join("\n")), "fs_bump_map", 6, size_of::<Uniforms>() as u64, plan.output_format(step, 0))?;
    Ok(Box::new(BumpMapGpu { pass, height, uniforms }))
}

impl GpuNode for BumpMapGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let inputs = [pass.input(0)?, pass.input(1)?, pass.input(2)?, pass.input(3)?, pass.input(4)?, &self.height.map];
        let target = pass.output(0)?;
        self.pass.draw(pass, bytemuck::bytes_of(&self.uniforms), &inputs, target)
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    let source = shader_source(&SHADER.join("\n"));
    vec![
        Mirror { source: source.clone(), wgsl: "BumpParams", rust: rust_layout!(Uniforms { height, scale, materials, _pad }) },
        super::height_gpu::uniform_mirror(source),
    ]
}
