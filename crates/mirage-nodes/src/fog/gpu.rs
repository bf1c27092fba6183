use super::FogSettings;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, shader_source};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: &str = include_str!("../../../../shaders/fog.wgsl");

/// Mirrors `FogParams` in fog.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    color: [f32; 4],
    p0: f32,
    p1: f32,
    mode: u32,
    flags: u32,
}

struct FogGpu {
    pass: FullscreenPass,
    uniforms: Uniforms,
    with_factor: bool,
}

pub fn create_fog(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let s = FogSettings::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let [p0, p1] = s.mode.params();
    let flags = u32::from(s.radial) | (u32::from(s.fog_background) << 1);
    let uniforms = Uniforms { color: [s.color[0], s.color[1], s.color[2], 1.0], p0, p1, mode: s.mode.index(), flags };
    let with_factor = step.inputs[2].is_some();
    let (entry, inputs) = if with_factor { ("fs_fog_factor", 3) } else { ("fs_fog", 2) };
    let size = std::mem::size_of::<Uniforms>() as u64;
    let pass = FullscreenPass::new(gpu, &step.node, &shader_source(SHADER), entry, inputs, size, plan.output_format(step, 0))?;
    Ok(Box::new(FogGpu { pass, uniforms, with_factor }))
}

impl GpuNode for FogGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let (color, depth, target) = (pass.input(0)?, pass.input(1)?, pass.outputs[0]);
        let uniforms = bytemuck::bytes_of(&self.uniforms);
        if self.with_factor {
            let factor = pass.input(2)?;
            self.pass.draw(pass, uniforms, &[color, depth, factor], target)
        } else {
            self.pass.draw(pass, uniforms, &[color, depth], target)
        }
    }
}

pub fn create_vertex_fog(step: &Step, _plan: &Plan, _gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    Err(NodeError::internal(&step.node, "GPU implementation pending"))
}
