//! `EnvBackground` on the GPU: one full-screen pass of env_background.wgsl.

use super::reflect::EnvCamera;
use super::reflect_gpu::CameraUniform;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, shader_source};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: [&str; 2] = [include_str!("../../../../shaders/envmap.wgsl"), include_str!("../../../../shaders/env_background.wgsl")];

struct EnvBackgroundGpu {
    pass: FullscreenPass,
    camera: CameraUniform,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let camera = EnvCamera::new(step, plan, 0)?;
    let format = plan.output_format(step, 0);
    let overrides = Overrides::new([("env_background_layout", f64::from(camera.layout.code()))]);
    let source = shader_source(&SHADER.join("\n"));
    let pass = FullscreenPass::specialized(gpu, &step.node, &source, "fs_env_background", 1, std::mem::size_of::<CameraUniform>() as u64, format, &overrides)?;
    Ok(Box::new(EnvBackgroundGpu { pass, camera: CameraUniform::new(&camera) }))
}

impl GpuNode for EnvBackgroundGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let env = pass.input(0)?;
        let target = pass.output(0)?;
        self.pass.draw(pass, bytemuck::bytes_of(&self.camera), &[env], target)
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    vec![super::reflect_gpu::camera_mirror(shader_source(&SHADER.join("\n")))]
}
