use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, PixelParams, PixelShader, pixel_library, shader_source};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: &str = include_str!("../../../../shaders/composite.wgsl");

/// Mirrors `MixParams` in composite.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct MixUniforms {
    t: f32,
    _pad: [f32; 3],
}

/// Both operators: a two-input full-screen pass, with or without uniforms.
struct CompositeGpu {
    pass: FullscreenPass,
    uniforms: Vec<u8>,
    /// For fused passes: its pixel function and parameters.
    shader: Shader,
}

pub fn create_mix(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let t = step.params.float("t").map_err(|e| NodeError::param(&step.node, e))?;
    let uniforms = bytemuck::bytes_of(&MixUniforms { t, _pad: [0.0; 3] }).to_vec();
    create(step, plan, gpu, Shader { entry: "fs_mix", library: "mix", function: "mix_pixel", params: Some(("mix_params", "MixParams")) }, uniforms)
}

pub fn create_over(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    create(step, plan, gpu, Shader { entry: "fs_over", library: "over", function: "over_pixel", params: None }, Vec::new())
}

/// An operator's entry point, pixel library section and function, and its parameters' uniform
/// and type (composite.wgsl).
struct Shader {
    entry: &'static str,
    library: &'static str,
    function: &'static str,
    params: Option<(&'static str, &'static str)>,
}

fn create(step: &Step, plan: &Plan, gpu: &GpuContext, shader: Shader, uniforms: Vec<u8>) -> Result<Box<dyn GpuNode>, NodeError> {
    let format = plan.output_format(step, 0);
    let pass = FullscreenPass::new(gpu, &step.node, &shader_source(SHADER), shader.entry, 2, uniforms.len() as u64, format)?;
    Ok(Box::new(CompositeGpu { pass, uniforms, shader }))
}

impl GpuNode for CompositeGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let (a, b, target) = (pass.input(0)?, pass.input(1)?, pass.output(0)?);
        self.pass.draw(pass, &self.uniforms, &[a, b], target)
    }

    fn pixel_shader(&self) -> Option<PixelShader> {
        let params = self.shader.params.map(|(name, ty)| PixelParams { name, ty, bytes: self.uniforms.clone() });
        Some(PixelShader { library: pixel_library(SHADER, self.shader.library), function: self.shader.function, params , overrides: Vec::new() })
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![
        Mirror { source: shader_source(SHADER), wgsl: "MixParams", rust: rust_layout!(MixUniforms { t, _pad }) },
    ]
}
