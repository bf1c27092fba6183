//! `Shift` on the GPU: one full-screen pass (`shaders/shift.wgsl`) with the subframe's offset in
//! this instance's uniform block, written each time it records (once per subframe submission).

use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, shader_source};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: &str = include_str!("../../../../shaders/shift.wgsl");

/// Mirrors `ShiftParams` in shift.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    offset: [f32; 2],
    _pad: [f32; 2],
}

struct ShiftGpu {
    pass: FullscreenPass,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let size = std::mem::size_of::<Uniforms>() as u64;
    let pass = FullscreenPass::new(gpu, &step.node, &shader_source(SHADER), "fs_shift", 1, size, plan.output_format(step, 0))?;
    Ok(Box::new(ShiftGpu { pass }))
}

impl GpuNode for ShiftGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let (input, target) = (pass.input(0)?, pass.output(0)?);
        let o = pass.subframe.offset;
        let uniforms = Uniforms { offset: [o.x, o.y], _pad: [0.0; 2] };
        self.pass.draw(pass, bytemuck::bytes_of(&uniforms), &[input], target)
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![
        Mirror { source: shader_source(SHADER), wgsl: "ShiftParams", rust: rust_layout!(Uniforms { offset, _pad }) },
    ]
}
