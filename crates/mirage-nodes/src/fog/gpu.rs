use super::{FogFunction, FogSettings};
use crate::raster::gpu::{PerVertexDraw, PerVertexShader};
use mirage_core::PixelFormat;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, PixelParams, PixelShader, pixel_library, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: &str = include_str!("../../../../shaders/fog.wgsl");

/// Mirrors `FogParams` in fog.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    color: [f32; 4],
    p0: f32,
    p1: f32,
    _pad: [f32; 2],
}

struct FogGpu {
    pass: FullscreenPass,
    uniforms: Uniforms,
    /// `fog_mode` and `fog_flags`, the library's overrides.
    overrides: [(&'static str, f64); 2],
    with_factor: bool,
}

pub fn create_fog(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let s = FogSettings::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let [p0, p1] = s.function.mode.params();
    let flags = u32::from(s.function.radial) | (u32::from(s.fog_background) << 1);
    let uniforms = Uniforms { color: [s.color[0], s.color[1], s.color[2], 1.0], p0, p1, _pad: [0.0; 2] };
    let overrides = [("fog_mode", s.function.mode.index() as f64), ("fog_flags", flags as f64)];
    let with_factor = step.inputs[2].is_some();
    let (entry, inputs) = if with_factor { ("fs_fog_factor", 3) } else { ("fs_fog", 2) };
    let size = std::mem::size_of::<Uniforms>() as u64;
    let format = plan.output_format(step, 0);
    let pass = FullscreenPass::specialized(gpu, &step.node, &shader_source(SHADER), entry, inputs, size, format, &Overrides::new(overrides))?;
    Ok(Box::new(FogGpu { pass, uniforms, overrides, with_factor }))
}

impl GpuNode for FogGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let (color, depth, target) = (pass.input(0)?, pass.input(1)?, pass.output(0)?);
        let uniforms = bytemuck::bytes_of(&self.uniforms);
        if self.with_factor {
            let factor = pass.input(2)?;
            self.pass.draw(pass, uniforms, &[color, depth, factor], target)
        } else {
            self.pass.draw(pass, uniforms, &[color, depth], target)
        }
    }

    /// Per-pixel fog only: per-vertex factors come from a texture a fused pass does not bind.
    fn pixel_shader(&self) -> Option<PixelShader> {
        (!self.with_factor).then(|| PixelShader {
            library: pixel_library(SHADER, "fog"),
            function: "fog_pixel",
            params: Some(PixelParams { name: "fog", ty: "FogParams", bytes: bytemuck::bytes_of(&self.uniforms).to_vec() }),
            overrides: self.overrides.to_vec(),
        })
    }
}

/// `VertexFog`'s module: raster.wgsl (bindings, vertex layout, helpers) then vertex_fog.wgsl.
const VERTEX_FOG_SHADER: [&str; 2] = [include_str!("../../../../shaders/raster.wgsl"), include_str!("../../../../shaders/vertex_fog.wgsl")];

/// Mirrors `VertexFogParams` in vertex_fog.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct VertexFogUniforms {
    p0: f32,
    p1: f32,
    mode: u32,
    flags: u32,
}

/// `VertexFog` on the GPU: the Raster's objects, culling and depth test (a depth buffer of its
/// own) drawn into one R32Float target cleared to 1, the fog factor computed per vertex and
/// interpolated by the hardware.
pub fn create_vertex_fog(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let node = step.node.as_str();
    let s = FogFunction::new(&step.params).map_err(|e| NodeError::param(node, e))?;
    if plan.output_format(step, 0) != PixelFormat::R32Float {
        return Err(NodeError::internal(node, format!("output is {}, not R32Float", plan.output_format(step, 0).name())));
    }
    let [p0, p1] = s.mode.params();
    let uniforms = VertexFogUniforms { p0, p1, mode: s.mode.index(), flags: u32::from(s.radial) };
    let shader = PerVertexShader {
        source: shader_source(&VERTEX_FOG_SHADER.join("\n")),
        vertex: "vs_vertex_fog",
        fragment: "fs_vertex_fog",
        format: PixelFormat::R32Float,
        params: Some(bytemuck::bytes_of(&uniforms)),
        overrides: Overrides::default(),
    };
    // 1 (no fog) where nothing is drawn, as on the CPU.
    Ok(Box::new(PerVertexDraw::new(gpu, step, plan, shader, wgpu::Color { r: 1.0, g: 0.0, b: 0.0, a: 1.0 })?))
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![
        Mirror { source: shader_source(SHADER), wgsl: "FogParams", rust: rust_layout!(Uniforms { color, p0, p1, _pad }) },
        Mirror { source: shader_source(&VERTEX_FOG_SHADER.join("\n")), wgsl: "VertexFogParams", rust: rust_layout!(VertexFogUniforms { p0, p1, mode, flags }) },
    ]
}
