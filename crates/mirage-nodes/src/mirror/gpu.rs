use super::MirrorSettings;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, PixelParams, PixelShader, pixel_library, shader_source};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: &str = include_str!("../../../../shaders/planar_mirror.wgsl");

/// Mirrors `PlanarMirrorParams` in planar_mirror.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    object: f32,
    reflectivity: f32,
    _pad: [f32; 2],
}

struct MirrorGpu {
    pass: FullscreenPass,
    uniforms: Uniforms,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let s = MirrorSettings::new(&step.params, plan.scene.as_deref()).map_err(|e| NodeError::param(&step.node, e))?;
    let uniforms = Uniforms { object: s.object, reflectivity: s.reflectivity, _pad: [0.0; 2] };
    let size = size_of::<Uniforms>() as u64;
    let pass = FullscreenPass::new(gpu, &step.node, &shader_source(SHADER), "fs_planar_mirror", 4, size, plan.output_format(step, 0))?;
    Ok(Box::new(MirrorGpu { pass, uniforms }))
}

impl GpuNode for MirrorGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let inputs = [pass.input(0)?, pass.input(1)?, pass.input(2)?, pass.input(3)?];
        let target = pass.output(0)?;
        self.pass.draw(pass, bytemuck::bytes_of(&self.uniforms), &inputs, target)
    }

    fn pixel_shader(&self) -> Option<PixelShader> {
        let params = PixelParams { name: "planar_mirror_params", ty: "PlanarMirrorParams", bytes: bytemuck::bytes_of(&self.uniforms).to_vec() };
        Some(PixelShader { library: pixel_library(SHADER, "planar_mirror"), function: "planar_mirror_pixel", params: Some(params), overrides: Vec::new() })
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![Mirror { source: shader_source(SHADER), wgsl: "PlanarMirrorParams", rust: rust_layout!(Uniforms { object, reflectivity, _pad }) }]
}
