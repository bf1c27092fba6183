//! `Blend` on the GPU: blend.wgsl's equation in a full-screen pass (the factors, operations and
//! clamp specialisation constants), or fused as its pixel function.

use super::blend::{BlendSettings, factor_code, op_code};
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, PixelParams, PixelShader, pixel_library, shader_source};
use mirage_graph::{NodeError, Plan, Step};

pub(crate) const SHADER: &str = include_str!("../../../../shaders/blend.wgsl");

/// Mirrors `BlendParams` in blend.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    constant: [f32; 4],
}

/// blend.wgsl's specialisation constants for `s` (Blend's, and TransparentPass's layer blends).
pub(crate) fn overrides(s: &BlendSettings) -> Vec<(&'static str, f64)> {
    let (c, a) = (s.state.color, s.state.alpha);
    vec![
        ("blend_color_src", factor_code(c.src)),
        ("blend_color_dst", factor_code(c.dst)),
        ("blend_color_op", op_code(c.op)),
        ("blend_alpha_src", factor_code(a.src)),
        ("blend_alpha_dst", factor_code(a.dst)),
        ("blend_alpha_op", op_code(a.op)),
        ("blend_unorm", f64::from(u8::from(s.unorm))),
    ]
}

struct BlendGpu {
    pass: FullscreenPass,
    uniforms: Uniforms,
    overrides: Vec<(&'static str, f64)>,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let s = BlendSettings::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let overrides = overrides(&s);
    let uniforms = Uniforms { constant: s.state.constant };
    let pass = FullscreenPass::specialized(gpu, &step.node, &shader_source(SHADER), "fs_blend", 2, size_of::<Uniforms>() as u64, plan.output_format(step, 0), &Overrides::new(overrides.clone()))?;
    Ok(Box::new(BlendGpu { pass, uniforms, overrides }))
}

impl GpuNode for BlendGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let (s, d, target) = (pass.input(0)?, pass.input(1)?, pass.output(0)?);
        self.pass.draw(pass, bytemuck::bytes_of(&self.uniforms), &[s, d], target)
    }

    fn pixel_shader(&self) -> Option<PixelShader> {
        let params = Some(PixelParams { name: "blend_params", ty: "BlendParams", bytes: bytemuck::bytes_of(&self.uniforms).to_vec() });
        Some(PixelShader { library: pixel_library(SHADER, "blend"), function: "blend_pixel", params, overrides: self.overrides.clone() })
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![
        Mirror { source: shader_source(SHADER), wgsl: "BlendParams", rust: rust_layout!(Uniforms { constant }) },
        // TransparentPass's layer composite binds the same block.
        Mirror { source: crate::transparent::resolve_shader(), wgsl: "BlendParams", rust: rust_layout!(Uniforms { constant }) },
    ]
}
