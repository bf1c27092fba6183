//! `Gouraud` on the GPU: the objects drawn as Raster draws them (a depth buffer of its own), the
//! colour computed per vertex by shade.wgsl's pixel library in gouraud.wgsl's vertex stage and
//! interpolated by the hardware.

use super::ShadeSettings;
use crate::raster::RasterJob;
use crate::raster::gpu::{DEPTH_FORMAT, SceneDraws, attachment, draw_per_vertex, scene_bind_group_entries, scene_depth_state, scene_primitive, scene_vertex_buffers};
use mirage_gpu::{CachedPipeline, GpuContext, GpuNode, GpuPass, Overrides, RenderPipelineDesc, pixel_library, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};
use std::num::NonZeroU64;

const RASTER: &str = include_str!("../../../../shaders/raster.wgsl");
const GOURAUD: &str = include_str!("../../../../shaders/gouraud.wgsl");

/// raster.wgsl (bindings, vertex layout, helpers), Shade's pixel library, then gouraud.wgsl.
pub(crate) fn shader() -> String {
    shader_source(&[RASTER, pixel_library(super::gpu::SHADER, "shade"), GOURAUD].join("\n"))
}

struct GouraudGpu {
    job: RasterJob,
    label: String,
    /// By culling: `[none, back]`.
    pipelines: [wgpu::RenderPipeline; 2],
    scene: SceneDraws,
    params: wgpu::BindGroup,
    depth: wgpu::TextureView,
    background: wgpu::Color,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let node = step.node.as_str();
    let settings = ShadeSettings::new(&step.params, plan.scene.as_deref()).map_err(|e| NodeError::param(node, e))?;
    let job = RasterJob::new(step, plan, 1)?;
    let source = shader();
    let uniforms = super::gpu::uniforms(&settings);
    let params_entry = wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::VERTEX,
        ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: NonZeroU64::new(size_of_val(&uniforms) as u64) },
        count: None,
    };
    let format = plan.output_format(step, 0);
    let build = |cull_back: bool| -> Result<CachedPipeline, NodeError> {
        let desc = RenderPipelineDesc {
            vertex_entry: "vs_gouraud".into(),
            fragment_entry: "fs_gouraud".into(),
            vertex_buffers: scene_vertex_buffers(),
            bind_groups: vec![scene_bind_group_entries(), vec![params_entry]],
            targets: vec![Some(format)],
            // Per-vertex nodes refuse reflected cameras: never mirrored.
            primitive: scene_primitive(cull_back, false),
            depth_stencil: Some(scene_depth_state()),
            overrides: Overrides::new([("shade_model", settings.model as u8 as f64)]),
        };
        gpu.pipelines().render(&gpu.device, "mirage gouraud", &source, &desc).map_err(|e| NodeError::internal(node, format!("cannot build the Gouraud pipeline: {e}")))
    };
    let (none, back) = (build(false)?, build(true)?);
    // No material textures: Gouraud does not apply them.
    let scene = SceneDraws::new(gpu, node, &job, &back.bind_group_layouts[0], false)?;
    let buffer = gpu.upload_buffer(&format!("{node} params"), wgpu::BufferUsages::UNIFORM, bytemuck::bytes_of(&uniforms));
    let params = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(&format!("{node} params")),
        layout: &back.bind_group_layouts[1],
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
    });
    let depth = attachment(gpu, &format!("{node} depth"), job.size, DEPTH_FORMAT, 1);
    let b = settings.background.map(f64::from);
    let background = wgpu::Color { r: b[0], g: b[1], b: b[2], a: b[3] };
    Ok(Box::new(GouraudGpu { job, label: node.to_owned(), pipelines: [none.pipeline, back.pipeline], scene, params, depth, background }))
}

impl GpuNode for GouraudGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        draw_per_vertex(pass, &self.label, &self.job, &mut self.scene, &self.pipelines, Some(&self.params), &self.depth, self.background)
    }
}
