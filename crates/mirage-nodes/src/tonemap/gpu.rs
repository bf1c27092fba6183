use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, PixelParams, PixelShader, pixel_library, shader_source};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: &str = include_str!("../../../../shaders/tonemap.wgsl");

/// Mirrors `TonemapParams` in tonemap.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    scale: f32,
    _pad: [u32; 3],
}

struct TonemapGpu {
    pass: FullscreenPass,
    uniforms: Uniforms,
    /// `tonemap_curve`, the library's override.
    overrides: [(&'static str, f64); 1],
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let (scale, curve) = super::settings(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let uniforms = Uniforms { scale, _pad: [0; 3] };
    let overrides = [("tonemap_curve", f64::from(curve.index()))];
    let format = plan.output_format(step, 0);
    let size = std::mem::size_of::<Uniforms>() as u64;
    let pass = FullscreenPass::specialized(gpu, &step.node, &shader_source(SHADER), "fs_tonemap", 1, size, format, &Overrides::new(overrides))?;
    Ok(Box::new(TonemapGpu { pass, uniforms, overrides }))
}

impl GpuNode for TonemapGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let (input, target) = (pass.input(0)?, pass.output(0)?);
        self.pass.draw(pass, bytemuck::bytes_of(&self.uniforms), &[input], target)
    }

    fn pixel_shader(&self) -> Option<PixelShader> {
        Some(PixelShader { library: pixel_library(SHADER, "tonemap"), function: "tonemap_pixel", params: Some(PixelParams { name: "tonemap_params", ty: "TonemapParams", bytes: bytemuck::bytes_of(&self.uniforms).to_vec() }), overrides: self.overrides.to_vec() })
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![
        Mirror { source: shader_source(SHADER), wgsl: "TonemapParams", rust: rust_layout!(Uniforms { scale, _pad }) },
    ]
}
