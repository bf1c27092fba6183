//! `EnvDiffuse` on the GPU: one full-screen pass of env_diffuse.wgsl; the map's layout and
//! whether `color` is connected are specialisation constants.

use super::diffuse::DiffuseSettings;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, shader_source};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: [&str; 2] = [include_str!("../../../../shaders/envmap.wgsl"), include_str!("../../../../shaders/env_diffuse.wgsl")];

struct EnvDiffuseGpu {
    pass: FullscreenPass,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let s = DiffuseSettings::new(step, plan)?;
    let overrides = Overrides::new([("env_layout", f64::from(s.layout.code())), ("diffuse_has_color", f64::from(u8::from(s.has_color)))]);
    let pass = FullscreenPass::specialized(gpu, &step.node, &shader_source(&SHADER.join("\n")), "fs_env_diffuse", 5, 0, plan.output_format(step, 0), &overrides)?;
    Ok(Box::new(EnvDiffuseGpu { pass }))
}

impl GpuNode for EnvDiffuseGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let depth = pass.input(0)?;
        // Without `color` the depth stands in for its texture (the shader reads none).
        let inputs = [depth, pass.input(1)?, pass.input(2)?, pass.input(3)?, pass.inputs[4].unwrap_or(depth)];
        let target = pass.output(0)?;
        self.pass.draw(pass, &[], &inputs, target)
    }
}
