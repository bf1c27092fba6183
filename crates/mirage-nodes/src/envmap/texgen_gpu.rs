//! `SphereTexgen` on the GPU: the Raster's objects, culling and depth test (a depth buffer of its
//! own) drawn into one Rgba32Float target cleared to 0, s and t computed per vertex
//! (sphere_texgen.wgsl) and interpolated by the hardware.

use crate::raster::RasterJob;
use crate::raster::gpu::{DEPTH_FORMAT, SceneDraws, attachment, draw_per_vertex, scene_bind_group_entries, scene_depth_state, scene_primitive, scene_vertex_buffers};
use mirage_core::PixelFormat;
use mirage_gpu::{CachedPipeline, GpuContext, GpuNode, GpuPass, RenderPipelineDesc, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};

/// raster.wgsl (bindings, vertex layout, helpers), envmap.wgsl (the sphere map's formula), then
/// sphere_texgen.wgsl.
const SHADER: [&str; 3] = [include_str!("../../../../shaders/raster.wgsl"), include_str!("../../../../shaders/envmap.wgsl"), include_str!("../../../../shaders/sphere_texgen.wgsl")];

struct SphereTexgenGpu {
    job: RasterJob,
    label: String,
    /// By culling: `[none, back]`.
    pipelines: [wgpu::RenderPipeline; 2],
    scene: SceneDraws,
    depth: wgpu::TextureView,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let node = step.node.as_str();
    let job = RasterJob::new(step, plan, 1)?;
    let source = shader_source(&SHADER.join("\n"));
    let build = |cull_back: bool| -> Result<CachedPipeline, NodeError> {
        let desc = RenderPipelineDesc {
            vertex_entry: "vs_sphere_texgen".into(),
            fragment_entry: "fs_sphere_texgen".into(),
            vertex_buffers: scene_vertex_buffers(),
            bind_groups: vec![scene_bind_group_entries()],
            targets: vec![Some(PixelFormat::Rgba32Float)],
            // Per-vertex nodes refuse reflected cameras: never mirrored.
            primitive: scene_primitive(cull_back, false),
            depth_stencil: Some(scene_depth_state()),
            overrides: Default::default(),
        };
        gpu.pipelines().render(&gpu.device, "mirage sphere texgen", &source, &desc).map_err(|e| NodeError::internal(node, format!("cannot build the sphere texgen pipeline: {e}")))
    };
    let (none, back) = (build(false)?, build(true)?);
    // No material textures: the coordinates do not read them.
    let scene = SceneDraws::new(gpu, node, &job, &back.bind_group_layouts[0], false)?;
    let depth = attachment(gpu, &format!("{node} depth"), job.size, DEPTH_FORMAT, 1);
    Ok(Box::new(SphereTexgenGpu { job, label: node.to_owned(), pipelines: [none.pipeline, back.pipeline], scene, depth }))
}

impl GpuNode for SphereTexgenGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        draw_per_vertex(pass, &self.label, &self.job, &mut self.scene, &self.pipelines, None, &self.depth, wgpu::Color::TRANSPARENT)
    }
}
