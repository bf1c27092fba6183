//! `NormalMap` on the GPU: one full-screen pass of normal_map.wgsl over the G-buffer and the map
//! (the `map` input, or the file uploaded once).

use super::normal_map::NormalMapSettings;
use mirage_core::normal_map::Green;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: [&str; 3] = [include_str!("../../../../shaders/height.wgsl"), include_str!("../../../../shaders/bump.wgsl"), include_str!("../../../../shaders/normal_map.wgsl")];

/// Mirrors `NormalMapParams` in normal_map.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    strength: f32,
    green_up: u32,
    materials: [u32; 2],
}

struct NormalMapGpu {
    pass: FullscreenPass,
    uniforms: Uniforms,
    file: Option<wgpu::TextureView>,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let s = NormalMapSettings::new(step, plan)?;
    let uniforms = Uniforms { strength: s.strength, green_up: u32::from(s.green == Green::Up), materials: s.materials.words() };
    let file = s.file.as_ref().map(|image| gpu.upload_image(&step.node, image));
    let pass = FullscreenPass::new(gpu, &step.node, &shader_source(&SHADER.join("\n")), "fs_normal_map", 5, size_of::<Uniforms>() as u64, plan.output_format(step, 0))?;
    Ok(Box::new(NormalMapGpu { pass, uniforms, file }))
}

impl GpuNode for NormalMapGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let map = match &self.file {
            Some(view) => view,
            None => pass.input(4)?,
        };
        let inputs = [pass.input(0)?, pass.input(1)?, pass.input(2)?, pass.input(3)?, map];
        let target = pass.output(0)?;
        self.pass.draw(pass, bytemuck::bytes_of(&self.uniforms), &inputs, target)
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![Mirror { source: shader_source(&SHADER.join("\n")), wgsl: "NormalMapParams", rust: rust_layout!(Uniforms { strength, green_up, materials }) }]
}
