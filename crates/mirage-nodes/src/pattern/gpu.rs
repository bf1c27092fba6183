use mirage_core::pattern::Pattern;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, PixelParams, PixelShader, pixel_library, shader_source};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: &str = include_str!("../../../../shaders/pattern.wgsl");

/// Mirrors `PatternParams` in pattern.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    a: [f32; 4],
    b: [f32; 4],
    kind: u32,
    cell: u32,
    vertical: u32,
    _pad0: u32,
    size: [u32; 2],
    _pad1: [u32; 2],
}

struct PatternGpu {
    pass: FullscreenPass,
    uniforms: Uniforms,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let pattern = super::pattern_of(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let (kind, a, b, cell, vertical) = match pattern {
        Pattern::Constant { color } => (0, color, color, 1, false),
        Pattern::Gradient { from, to, vertical } => (1, from, to, 1, vertical),
        Pattern::Checker { a, b, cell } => (2, a, b, cell, false),
    };
    let uniforms = Uniforms { a, b, kind, cell, vertical: vertical as u32, _pad0: 0, size: [plan.size.0, plan.size.1], _pad1: [0; 2] };
    let format = plan.output_format(step, 0);
    let size = std::mem::size_of::<Uniforms>() as u64;
    let pass = FullscreenPass::new(gpu, &step.node, &shader_source(SHADER), "fs_pattern", 0, size, format)?;
    Ok(Box::new(PatternGpu { pass, uniforms }))
}

impl GpuNode for PatternGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let target = pass.output(0)?;
        self.pass.draw(pass, bytemuck::bytes_of(&self.uniforms), &[], target)
    }

    fn pixel_shader(&self) -> Option<PixelShader> {
        let params = PixelParams { name: "pattern", ty: "PatternParams", bytes: bytemuck::bytes_of(&self.uniforms).to_vec() };
        Some(PixelShader { library: pixel_library(SHADER, "pattern"), function: "pattern_pixel", params: Some(params) , overrides: Vec::new() })
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![
        Mirror { source: shader_source(SHADER), wgsl: "PatternParams", rust: rust_layout!(Uniforms { a, b, kind, cell, vertical, _pad0, size, _pad1 }) },
    ]
}
