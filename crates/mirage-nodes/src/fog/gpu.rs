use super::{FogFunction, FogSettings};
use crate::raster::gpu::{DEPTH_FORMAT, SceneDraws, attachment, draw_per_vertex, scene_bind_group_entries, scene_depth_state, scene_primitive, scene_vertex_buffers};
use crate::raster::RasterJob;
use mirage_core::PixelFormat;
use mirage_gpu::{CachedPipeline, FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, PixelParams, PixelShader, RenderPipelineDesc, pixel_library, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};
use std::num::NonZeroU64;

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
struct VertexFogGpu {
    job: RasterJob,
    label: String,
    /// By culling: `[none, back]`.
    pipelines: [wgpu::RenderPipeline; 2],
    scene: SceneDraws,
    params: wgpu::BindGroup,
    depth: wgpu::TextureView,
}

fn vertex_fog_desc(cull_back: bool) -> RenderPipelineDesc {
    let params = wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::VERTEX,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: NonZeroU64::new(size_of::<VertexFogUniforms>() as u64),
        },
        count: None,
    };
    RenderPipelineDesc {
        vertex_entry: "vs_vertex_fog".into(),
        fragment_entry: "fs_vertex_fog".into(),
        vertex_buffers: scene_vertex_buffers(),
        bind_groups: vec![scene_bind_group_entries(), vec![params]],
        targets: vec![Some(PixelFormat::R32Float)],
        // Per-vertex nodes refuse reflected cameras: never mirrored.
        primitive: scene_primitive(cull_back, false),
        depth_stencil: Some(scene_depth_state()),
        overrides: Default::default(),
    }
}

pub fn create_vertex_fog(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let node = step.node.as_str();
    let s = FogFunction::new(&step.params).map_err(|e| NodeError::param(node, e))?;
    // Single-sampled: VertexFog has no `samples`.
    let job = RasterJob::new(step, plan, 1)?;
    if plan.output_format(step, 0) != PixelFormat::R32Float {
        return Err(NodeError::internal(node, format!("output is {}, not R32Float", plan.output_format(step, 0).name())));
    }
    let source = shader_source(&VERTEX_FOG_SHADER.join("\n"));
    let build = |cull_back: bool| -> Result<CachedPipeline, NodeError> {
        gpu.pipelines()
            .render(&gpu.device, "mirage vertex fog", &source, &vertex_fog_desc(cull_back))
            .map_err(|e| NodeError::internal(node, format!("cannot build the vertex fog pipeline: {e}")))
    };
    let (none, back) = (build(false)?, build(true)?);
    // No material textures: the factor does not read them.
    let scene = SceneDraws::new(gpu, node, &job, &back.bind_group_layouts[0], false)?;
    let [p0, p1] = s.mode.params();
    let uniforms = VertexFogUniforms { p0, p1, mode: s.mode.index(), flags: u32::from(s.radial) };
    let buffer = gpu.upload_buffer(&format!("{node} params"), wgpu::BufferUsages::UNIFORM, bytemuck::bytes_of(&uniforms));
    let params = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(&format!("{node} params")),
        layout: &back.bind_group_layouts[1],
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
    });
    let depth = attachment(gpu, &format!("{node} depth"), job.size, DEPTH_FORMAT, 1);
    Ok(Box::new(VertexFogGpu { job, label: node.to_owned(), pipelines: [none.pipeline, back.pipeline], scene, params, depth }))
}

impl GpuNode for VertexFogGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        // 1 (no fog) where nothing is drawn, as on the CPU.
        let clear = wgpu::Color { r: 1.0, g: 0.0, b: 0.0, a: 1.0 };
        draw_per_vertex(pass, &self.label, &self.job, &mut self.scene, &self.pipelines, Some(&self.params), &self.depth, clear)
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![
        Mirror { source: shader_source(SHADER), wgsl: "FogParams", rust: rust_layout!(Uniforms { color, p0, p1, _pad }) },
        Mirror { source: shader_source(&VERTEX_FOG_SHADER.join("\n")), wgsl: "VertexFogParams", rust: rust_layout!(VertexFogUniforms { p0, p1, mode, flags }) },
    ]
}
