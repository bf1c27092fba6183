//! `Raster` on the GPU: one render pass into the eight G-buffer targets and a depth buffer of
//! this node's own, with `shaders/raster.wgsl`.
//!
//! At creation every drawn object's mesh (once per shared mesh) and every material texture
//! (once per shared image) is uploaded, and one bind group per object is built. Per frame the
//! host computes [`FrameSetup`] for the subframe, as the CPU does, and writes the frame's
//! matrices and one uniform slot per object into buffers this instance owns.
//!
//! Multiple targets: the eight Rgba32Float targets take 128 bytes per sample, four times
//! WebGPU's default `max_color_attachment_bytes_per_sample`. mirage-gpu opens the device with
//! the adapter's own limit (wgpu's Vulkan backend reports 8 × 16 = 128, lavapipe included), so
//! the G-buffer is written in a single pass; a device that allows less is refused with a clear
//! error rather than drawn differently.
//!
//! What the hardware decides (and the CPU rasteriser reproduces): clipping, 8-bit sub-pixel
//! snapping, the top-left rule, CCW front faces, depth LESS against 1.0. Depth and attributes
//! are interpolated by the hardware; lavapipe sets up their planes from the unsnapped vertex
//! positions (snapping is for coverage only), and the clipper works in f32. Flat handedness
//! comes from the provoking vertex, which in wgpu (Vulkan) is a triangle's first vertex, as on
//! the CPU, also for triangles the near plane clips (Vulkan keeps the original provoking vertex):
//! `tests/raster_parity.rs` checks it on triangles whose vertices disagree.
//!
//! Material textures are read with `textureLoad` and filtered in the shader with
//! `RgbaImage::bilinear_repeat`'s arithmetic, not with a sampler: a sampler's 8-bit sub-texel
//! weights would differ from the CPU by up to 1/512 of a texel step, and Rgba32Float would need
//! FLOAT32_FILTERABLE.

use super::{FrameSetup, RasterJob, background, culls_back};
use mirage_core::{PixelFormat, RgbaImage};
use mirage_core::SubframeContext;
use mirage_gpu::{CachedPipeline, ForwardDraw, ForwardHead, GpuContext, GpuNode, GpuPass, HeadVariant, Overrides, PixelRect, RenderPipelineDesc, VertexBufferDesc, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};
use mirage_scene::{Material, Mesh};
use std::collections::HashMap;
use std::num::NonZeroU64;
use std::sync::Arc;

pub(crate) const SHADER: &str = include_str!("../../../../shaders/raster.wgsl");
const OUTPUTS: usize = 8;
pub(crate) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Mirrors `RasterFrame` in raster.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameUniform {
    clip_from_world: [f32; 16],
    eye_from_world: [f32; 16],
    clip_plane: [f32; 4],
}

/// Mirrors `RasterObject` in raster.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ObjectUniform {
    world: [f32; 16],
    normal: [[f32; 4]; 3],
    base_color: [f32; 4],
    material: [f32; 4],
    k: f32,
    material_index: f32,
    object_index: f32,
    _pad: f32,
}

/// One vertex as `vs_raster` reads it: position, normal, uv, tangent (`tangent_vector`), ∂P/∂v.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    uv: [f32; 2],
    tangent: [f32; 4],
    dpdv: [f32; 3],
}

pub(crate) const NO_TEXTURE: u32 = 0;
const TEXTURE: u32 = 1;
const EMPTY_TEXTURE: u32 = 2;

struct MeshBuffers {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// The texture mode of a material as `raster_texture_mode` takes it (always NO_TEXTURE for a
/// draw without `textures`).
fn texture_mode(material: &Material, textures: bool) -> u32 {
    match &material.texture {
        _ if !textures => NO_TEXTURE,
        None => NO_TEXTURE,
        Some(image) if image.width() == 0 || image.height() == 0 => EMPTY_TEXTURE,
        Some(_) => TEXTURE,
    }
}

/// The pipeline variants a draw of `job`'s objects needs, as (texture mode, back faces culled):
/// one per pair its objects use, in a fixed order (at least one, so that a draw of nothing
/// still has a pipeline and its layouts).
pub(crate) fn scene_variants(job: &RasterJob, textures: bool) -> Vec<(u32, bool)> {
    let mut keys: Vec<(u32, bool)> = job
        .objects
        .iter()
        .filter_map(|&oi| {
            let material = job.scene.materials.get(job.scene.objects[oi].material)?;
            Some((texture_mode(material, textures), culls_back(&job.scene, oi)))
        })
        .collect();
    keys.sort_unstable();
    keys.dedup();
    if keys.is_empty() {
        keys.push((NO_TEXTURE, true));
    }
    keys
}

/// One object to draw.
struct Draw {
    /// Index into `FrameSetup::objects` (and into the uniform slots).
    frame_object: usize,
    /// Its material's texture mode: which pipeline variant draws it.
    texture_mode: u32,
    mesh: Arc<MeshBuffers>,
    bind_group: wgpu::BindGroup,
    /// Everything of the object's uniform slot but its matrices, fixed per execution.
    uniform: ObjectUniform,
}

/// What every node that draws the scene's objects on the GPU owns (Raster, VertexFog): the
/// uploaded meshes and textures, the frame and per-object uniform buffers, and one bind group
/// (group 0, [`scene_bind_group_entries`]) per drawn object.
pub(crate) struct SceneDraws {
    frame_buffer: wgpu::Buffer,
    object_buffer: wgpu::Buffer,
    /// Bytes between object slots (the device's uniform offset alignment).
    slot_size: usize,
    draws: Vec<Draw>,
    /// The object slots of one frame, reused.
    staging: Vec<u8>,
}

struct RasterGpu {
    job: RasterJob,
    label: String,
    /// The pipeline variants its objects need ([`scene_variants`]) and their pipelines.
    variants: Vec<(u32, bool)>,
    pipelines: Vec<wgpu::RenderPipeline>,
    scene: SceneDraws,
    depth: wgpu::TextureView,
    /// With `samples: 4`: the multisampled colour targets of the live outputs, resolved into them.
    multisampled: Vec<Option<wgpu::TextureView>>,
    /// Each drawn object's [`hull_points`](super::hull_points) (in `job.objects`' order), for
    /// [`GpuNode::forward_bounds`].
    hulls: Vec<Vec<glam::Vec3>>,
}

/// Group 0 of every scene-drawing pipeline: the frame, the object's slot, its texture.
pub(crate) fn scene_bind_group_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    let uniform = |size: usize| wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: false,
        min_binding_size: NonZeroU64::new(size as u64),
    };
    let stages = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
    vec![
        wgpu::BindGroupLayoutEntry { binding: 0, visibility: stages, ty: uniform(size_of::<FrameUniform>()), count: None },
        wgpu::BindGroupLayoutEntry { binding: 1, visibility: stages, ty: uniform(size_of::<ObjectUniform>()), count: None },
        // Bilinear filtering is done in the shader with textureLoad, as the CPU does it.
        mirage_gpu::texture_load_entry(2),
    ]
}

/// The vertex buffer `RasterVertex` reads.
pub(crate) fn scene_vertex_buffers() -> Vec<VertexBufferDesc> {
    let attribute = |format, offset, shader_location| wgpu::VertexAttribute { format, offset, shader_location };
    vec![VertexBufferDesc {
        array_stride: size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: vec![
            attribute(wgpu::VertexFormat::Float32x3, 0, 0),
            attribute(wgpu::VertexFormat::Float32x3, 12, 1),
            attribute(wgpu::VertexFormat::Float32x2, 24, 2),
            attribute(wgpu::VertexFormat::Float32x4, 32, 3),
            attribute(wgpu::VertexFormat::Float32x3, 48, 4),
        ],
    }]
}

/// Triangle lists, back faces culled or not; front faces CCW, or CW through a mirror.
pub(crate) fn scene_primitive(cull_back: bool, mirrored: bool) -> wgpu::PrimitiveState {
    wgpu::PrimitiveState {
        topology: wgpu::PrimitiveTopology::TriangleList,
        front_face: if mirrored { wgpu::FrontFace::Cw } else { wgpu::FrontFace::Ccw },
        cull_mode: cull_back.then_some(wgpu::Face::Back),
        ..Default::default()
    }
}

/// Depth LESS, written, against a buffer cleared to 1.
pub(crate) fn scene_depth_state() -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(true),
        depth_compare: Some(wgpu::CompareFunction::Less),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

/// The `override` values of a pipeline that draws objects of `texture_mode`.
pub(crate) fn texture_overrides(texture_mode: u32) -> Overrides {
    Overrides::new([("raster_texture_mode", texture_mode as f64)])
}

/// One pipeline per set of live outputs and their formats (a culled output has no target) and
/// per variant.
fn pipeline_desc((texture_mode, cull_back): (u32, bool), mirrored: bool, targets: &[Option<PixelFormat>; OUTPUTS]) -> RenderPipelineDesc {
    RenderPipelineDesc {
        vertex_entry: "vs_raster".into(),
        fragment_entry: "fs_raster".into(),
        vertex_buffers: scene_vertex_buffers(),
        bind_groups: vec![scene_bind_group_entries()],
        targets: targets.to_vec(),
        blends: Vec::new(),
        primitive: scene_primitive(cull_back, mirrored),
        depth_stencil: Some(scene_depth_state()),
        overrides: texture_overrides(texture_mode),
    }
}

/// A render attachment of this node's own (never a plan resource) with `samples` samples.
pub(crate) fn attachment(gpu: &GpuContext, label: &str, size: (u32, u32), format: wgpu::TextureFormat, samples: u32) -> wgpu::TextureView {
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: size.0.max(1), height: size.1.max(1), depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    texture.create_view(&wgpu::TextureViewDescriptor::default())
}

/// Whether the device may render Rgba32Float with 4 samples and resolve it: an environment
/// error naming what is missing where not (never a single-sampled picture in its place).
fn check_multisampling(node: &str, gpu: &GpuContext) -> Result<(), NodeError> {
    let feature = wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES;
    if !gpu.device.features().contains(feature) {
        return Err(NodeError::environment(
            node,
            format!(
                "`samples: 4` needs 4× multisampled Rgba32Float targets, which WebGPU does not guarantee; the device on {} was opened without TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES, so the adapter's own format support cannot be used: use the CPU backend",
                gpu.adapter_name()
            ),
        ));
    }
    // Try one 1×1 target of each kind: what the adapter does not support fails validation.
    let made = gpu.capture(node, || {
        let _ = attachment(gpu, "mirage msaa probe", (1, 1), wgpu::TextureFormat::Rgba32Float, 4);
        let _ = attachment(gpu, "mirage msaa depth probe", (1, 1), DEPTH_FORMAT, 4);
        Ok(())
    });
    made.map_err(|e| {
        NodeError::environment(node, format!("{} cannot render 4× multisampled Rgba32Float with Depth32Float ({e}): use the CPU backend", gpu.adapter_name()))
    })
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let node = step.node.as_str();
    let job = RasterJob::raster(step, plan)?;
    if job.samples != 1 && job.samples != 4 {
        return Err(NodeError::internal(node, format!("`samples: {}` (validation allows 1 or 4)", job.samples)));
    }
    if step.outputs.len() != OUTPUTS {
        return Err(NodeError::internal(node, format!("{} outputs; Raster has {OUTPUTS}", step.outputs.len())));
    }
    let targets: [Option<PixelFormat>; OUTPUTS] = std::array::from_fn(|i| step.is_live(i).then(|| plan.output_format(step, i)));
    if job.samples != 1 && targets.iter().flatten().any(|&f| f != PixelFormat::Rgba32Float) {
        return Err(NodeError::internal(node, "`samples: 4` with targets other than Rgba32Float (validation refuses it)"));
    }
    let live: [bool; OUTPUTS] = std::array::from_fn(|i| targets[i].is_some());
    let limits = gpu.device.limits();
    // As WebGPU counts it: each target's byte cost, aligned to its component size.
    let needed = targets.iter().flatten().fold(0u32, |sum, &f| {
        let f = mirage_gpu::texture_format(f);
        sum.next_multiple_of(f.target_component_alignment().unwrap_or(1)) + f.target_pixel_byte_cost().unwrap_or(16)
    });
    if limits.max_color_attachments < OUTPUTS as u32 || limits.max_color_attachment_bytes_per_sample < needed {
        return Err(NodeError::environment(
            node,
            format!(
                "{} allows {} colour attachments of {} bytes per sample in all; the G-buffer needs {OUTPUTS} of {needed}: use the CPU backend",
                gpu.adapter_name(),
                limits.max_color_attachments,
                limits.max_color_attachment_bytes_per_sample
            ),
        ));
    }
    if job.samples == 4 {
        check_multisampling(node, gpu)?;
    }

    let source = shader_source(SHADER);
    let variants = scene_variants(&job, true);
    let pipelines = variants
        .iter()
        .map(|&v| {
            gpu.pipelines()
                .render_multisampled(&gpu.device, "mirage raster", &source, &pipeline_desc(v, job.mirrored(), &targets), job.samples)
                .map_err(|e| NodeError::internal(node, format!("cannot build the raster pipeline: {e}")))
        })
        .collect::<Result<Vec<CachedPipeline>, _>>()?;
    // Every variant has the same group 0 layout; `scene_variants` gives at least one.
    let layout = &pipelines.first().ok_or_else(|| NodeError::internal(node, "no pipeline variant"))?.bind_group_layouts[0];
    let scene = SceneDraws::new(gpu, node, &job, layout, true)?;
    let depth = attachment(gpu, &format!("{node} depth"), job.size, DEPTH_FORMAT, job.samples);
    let multisampled = if job.samples > 1 {
        (0..OUTPUTS)
            .map(|i| live[i].then(|| attachment(gpu, &format!("{node} samples {i}"), job.size, wgpu::TextureFormat::Rgba32Float, job.samples)))
            .collect()
    } else {
        Vec::new()
    };
    let pipelines = pipelines.into_iter().map(|p| p.pipeline).collect();
    let hulls = job.objects.iter().map(|&i| super::hull_points(&job.scene.objects[i].mesh)).collect();
    Ok(Box::new(RasterGpu { job, label: node.to_owned(), variants, pipelines, scene, depth, multisampled, hulls }))
}

impl SceneDraws {
    /// Uploads the job's meshes (once per shared mesh) and, with `textures`, the material
    /// textures (once per shared image; without, every object binds a 1×1 white texture), and
    /// builds one bind group per drawn object against `layout` ([`scene_bind_group_entries`]).
    pub(crate) fn new(gpu: &GpuContext, node: &str, job: &RasterJob, layout: &wgpu::BindGroupLayout, textures: bool) -> Result<Self, NodeError> {
        let limits = gpu.device.limits();
        let slot_size = (size_of::<ObjectUniform>() as u32).next_multiple_of(limits.min_uniform_buffer_offset_alignment) as usize;
        let frame_buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(&format!("{node} frame")),
            size: size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let object_buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(&format!("{node} objects")),
            size: (slot_size * job.objects.len().max(1)) as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });

        let scene = job.scene.clone();
        let white = gpu.upload_image(&format!("{node} white"), &RgbaImage::from_pixels(1, 1, vec![[1.0; 4]]).expect("1×1 image"));
        let mut meshes: HashMap<*const Mesh, Arc<MeshBuffers>> = HashMap::new();
        let mut uploaded: HashMap<*const RgbaImage, wgpu::TextureView> = HashMap::new();
        let mut draws = Vec::with_capacity(job.objects.len());
        for (frame_object, &oi) in job.objects.iter().enumerate() {
            let object = &scene.objects[oi];
            // The CPU skips an object whose material does not exist; so does the GPU.
            let Some(material) = scene.materials.get(object.material) else { continue };
            let mesh = &object.mesh;
            if mesh.indices.len() < 3 {
                continue;
            }
            let buffers = match meshes.get(&Arc::as_ptr(mesh)) {
                Some(b) => b.clone(),
                None => {
                    let b = Arc::new(upload_mesh(gpu, &format!("{node} {}", object.name), mesh));
                    meshes.insert(Arc::as_ptr(mesh), b.clone());
                    b
                }
            };
            let texture_mode = texture_mode(material, textures);
            let view = match &material.texture {
                Some(image) if texture_mode == TEXTURE => {
                    let max = gpu.max_dimension();
                    if image.width() > max || image.height() > max {
                        return Err(NodeError::user(
                            node,
                            format!("the texture of material `{}` is {}×{}; this GPU holds at most {max} per side", material.name, image.width(), image.height()),
                        ));
                    }
                    uploaded.entry(Arc::as_ptr(image)).or_insert_with(|| gpu.upload_image(&format!("{node} {}", material.name), image)).clone()
                }
                _ => white.clone(),
            };
            let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&format!("{node} {}", object.name)),
                layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: frame_buffer.as_entire_binding() },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &object_buffer,
                            offset: (frame_object * slot_size) as u64,
                            size: NonZeroU64::new(size_of::<ObjectUniform>() as u64),
                        }),
                    },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&view) },
                ],
            });
            let (c, s) = (material.base_color, material.specular);
            let uniform = ObjectUniform {
                world: [0.0; 16],
                normal: [[0.0; 4]; 3],
                base_color: c.to_array(),
                material: [s.x, s.y, s.z, material.shininess],
                // As `texel` computes it.
                k: material.base_color.w * material.opacity,
                material_index: object.material as f32,
                object_index: oi as f32,
                _pad: 0.0,
            };
            draws.push(Draw { frame_object, texture_mode, mesh: buffers, bind_group, uniform });
        }
        let staging = vec![0; slot_size * job.objects.len()];
        Ok(Self { frame_buffer, object_buffer, slot_size, draws, staging })
    }

    /// Writes this subframe's matrices and object slots.
    pub(crate) fn write(&mut self, queue: &wgpu::Queue, frame: &FrameSetup) {
        let frame_uniform = FrameUniform {
            clip_from_world: frame.clip_from_world.to_cols_array(),
            eye_from_world: frame.eye_from_world.to_cols_array(),
            clip_plane: frame.clip_plane().to_array(),
        };
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame_uniform));
        for draw in &self.draws {
            let o = &frame.objects[draw.frame_object];
            let n = o.normal;
            let uniform = ObjectUniform {
                world: o.world.to_cols_array(),
                normal: [n.x_axis.extend(0.0).to_array(), n.y_axis.extend(0.0).to_array(), n.z_axis.extend(0.0).to_array()],
                ..draw.uniform
            };
            let at = draw.frame_object * self.slot_size;
            self.staging[at..at + size_of::<ObjectUniform>()].copy_from_slice(bytemuck::bytes_of(&uniform));
        }
        if !self.staging.is_empty() {
            queue.write_buffer(&self.object_buffer, 0, &self.staging);
        }
    }

    /// Draws every object with the pipeline of its variant (`pipelines[i]` draws the objects of
    /// `variants[i]`, as [`scene_variants`] lists them), binding group 0.
    pub(crate) fn draw(&self, rpass: &mut wgpu::RenderPass<'_>, frame: &FrameSetup, variants: &[(u32, bool)], pipelines: &[wgpu::RenderPipeline]) {
        // In submission order, as the CPU's bins keep them: ties in depth go to the first.
        for draw in &self.draws {
            Self::draw_one(rpass, draw, frame, variants, pipelines);
        }
    }

    /// [`SceneDraws::draw`] of the frame's objects in `order` (indices into `frame.objects`).
    pub(crate) fn draw_in_order(&self, rpass: &mut wgpu::RenderPass<'_>, frame: &FrameSetup, variants: &[(u32, bool)], pipelines: &[wgpu::RenderPipeline], order: impl IntoIterator<Item = usize>) {
        for draw in order.into_iter().filter_map(|o| self.draws.iter().find(|d| d.frame_object == o)) {
            Self::draw_one(rpass, draw, frame, variants, pipelines);
        }
    }

    fn draw_one(rpass: &mut wgpu::RenderPass<'_>, draw: &Draw, frame: &FrameSetup, variants: &[(u32, bool)], pipelines: &[wgpu::RenderPipeline]) {
        let variant = (draw.texture_mode, frame.objects[draw.frame_object].cull_back);
        // `scene_variants` lists every object's variant: none is skipped.
        let Some(pipeline) = variants.iter().position(|&v| v == variant).and_then(|i| pipelines.get(i)) else { return };
        rpass.set_pipeline(pipeline);
        rpass.set_bind_group(0, &draw.bind_group, &[]);
        rpass.set_vertex_buffer(0, draw.mesh.vertices.slice(..));
        rpass.set_index_buffer(draw.mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
        rpass.draw_indexed(0..draw.mesh.index_count, 0, 0..1);
    }
}

fn upload_mesh(gpu: &GpuContext, label: &str, mesh: &Mesh) -> MeshBuffers {
    let vertices: Vec<Vertex> = (0..mesh.positions.len())
        .map(|i| Vertex {
            position: mesh.positions[i].to_array(),
            normal: mesh.normals.get(i).copied().unwrap_or_default().to_array(),
            uv: mesh.uvs.get(i).copied().unwrap_or_default().to_array(),
            tangent: super::tangent_vector(mesh, i).to_array(),
            dpdv: mesh.dpdv.get(i).copied().unwrap_or_default().to_array(),
        })
        .collect();
    // Whole triangles only, as `Mesh::triangles` reads them.
    let indices = &mesh.indices[..mesh.indices.len() / 3 * 3];
    MeshBuffers {
        vertices: gpu.upload_buffer(&format!("{label} vertices"), wgpu::BufferUsages::VERTEX, bytemuck::cast_slice(&vertices)),
        indices: gpu.upload_buffer(&format!("{label} indices"), wgpu::BufferUsages::INDEX, bytemuck::cast_slice(indices)),
        index_count: indices.len() as u32,
    }
}

impl GpuNode for RasterGpu {
    /// Forward shading: the fused chain runs on `raster_gbuffer`'s values (single-sampled only:
    /// shading each sample and averaging is not the deferred chain's result).
    fn forward_head(&self) -> Option<ForwardHead> {
        if self.job.samples != 1 {
            return None;
        }
        let far = FrameSetup::new(&self.job, &SubframeContext::default()).far;
        // Exact values, as bit patterns: a decimal literal goes through f64 on its way to f32.
        let empty = background(far).iter().map(|p| format!("vec4<f32>({})", p.map(|c| format!("bitcast<f32>({}u)", c.to_bits())).join(", "))).collect();
        Some(ForwardHead {
            module: SHADER,
            vertex_entry: "vs_raster",
            varyings: "RasterVaryings",
            position: "clip",
            values: "raster_gbuffer",
            fields: vec!["depth", "position", "normal", "tangent", "bitangent", "uv", "albedo", "material"],
            empty,
            vertex_buffers: scene_vertex_buffers(),
            group0: scene_bind_group_entries(),
            variants: self.variants.iter().map(|&(mode, cull_back)| HeadVariant { primitive: scene_primitive(cull_back, self.job.mirrored()), overrides: texture_overrides(mode) }).collect(),
            depth_stencil: scene_depth_state(),
        })
    }

    fn forward_bounds(&self, subframe: &SubframeContext) -> Option<PixelRect> {
        let [x0, y0, x1, y1] = FrameSetup::new(&self.job, subframe).pixel_bounds(&self.hulls, self.job.size)?;
        Some(PixelRect { x0, y0, x1, y1 })
    }

    fn draw_forward(&mut self, pass: &mut GpuPass<'_>, draw: &ForwardDraw<'_>) -> Result<(), NodeError> {
        let frame = FrameSetup::new(&self.job, pass.subframe);
        self.scene.write(&pass.gpu.queue, &frame);
        // Every pixel is written: by the objects, or by the background (its clear value, or
        // drawn where no object is, so that nothing needs clearing).
        let attachments = match draw.background {
            Some(_) => mirage_gpu::overwritten_attachments(&draw.targets),
            None => mirage_gpu::attachments_cleared_to(&draw.targets, draw.clear),
        };
        let mut rpass = scene_pass(pass.encoder, &self.label, &attachments, &self.depth);
        for (i, group) in draw.groups.iter().enumerate() {
            rpass.set_bind_group(1 + i as u32, *group, &[]);
        }
        self.scene.draw(&mut rpass, &frame, &self.variants, draw.pipelines);
        if let Some(background) = draw.background
            && !draw.background_within.is_some_and(|r| r.is_empty())
        {
            rpass.set_pipeline(background);
            for (i, group) in draw.background_groups.iter().enumerate() {
                rpass.set_bind_group(i as u32, *group, &[]);
            }
            if let Some(within) = &draw.background_within {
                within.scissor(&mut rpass);
            }
            rpass.draw(0..3, 0..1);
        }
        Ok(())
    }

    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let frame = FrameSetup::new(&self.job, pass.subframe);
        self.scene.write(&pass.gpu.queue, &frame);

        let clear = background(frame.far);
        let multisampled = &self.multisampled;
        let attachments: Vec<Option<wgpu::RenderPassColorAttachment<'_>>> = pass
            .outputs
            .iter()
            .zip(clear)
            .enumerate()
            .map(|(i, (view, c))| {
                // A culled output has no attachment (and its pipeline no target).
                let view = (*view)?;
                let color = wgpu::Color { r: c[0] as f64, g: c[1] as f64, b: c[2] as f64, a: c[3] as f64 };
                // Multisampled: draw into this node's sample targets, resolved (averaged) into
                // the outputs at the end of the pass; the samples themselves are not kept.
                let (view, resolve_target, store) = match multisampled.get(i).and_then(Option::as_ref) {
                    Some(samples) => (samples, Some(view), wgpu::StoreOp::Discard),
                    None => (view, None, wgpu::StoreOp::Store),
                };
                Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(color), store },
                })
            })
            .collect();
        let mut rpass = scene_pass(pass.encoder, &self.label, &attachments, &self.depth);
        self.scene.draw(&mut rpass, &frame, &self.variants, &self.pipelines);
        Ok(())
    }
}

/// A node that computes its one output per vertex on the GPU (VertexFog, SphereTexgen,
/// Gouraud): the job's objects without textures, by culling (`[none, back]` pipelines of its
/// shader, its parameters at group 1 if any), drawn into the output cleared to `clear`,
/// depth-tested against a buffer of its own.
pub(crate) struct PerVertexDraw {
    job: RasterJob,
    label: String,
    pipelines: [wgpu::RenderPipeline; 2],
    scene: SceneDraws,
    params: Option<wgpu::BindGroup>,
    depth: wgpu::TextureView,
    clear: wgpu::Color,
}

/// The shader of a [`PerVertexDraw`]: its module (after raster.wgsl), entry points, target
/// format, the bytes of its uniform block at group 1 (read by the vertex stage) and overrides.
pub(crate) struct PerVertexShader<'a> {
    pub source: String,
    pub vertex: &'a str,
    pub fragment: &'a str,
    pub format: PixelFormat,
    pub params: Option<&'a [u8]>,
    pub overrides: Overrides,
}

impl PerVertexDraw {
    pub fn new(gpu: &GpuContext, step: &Step, plan: &Plan, shader: PerVertexShader<'_>, clear: wgpu::Color) -> Result<Self, NodeError> {
        let node = step.node.as_str();
        // Single-sampled: a per-vertex node has no `samples`.
        let job = RasterJob::new(step, plan, 1)?;
        let params_entry = shader.params.map(|bytes| wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: NonZeroU64::new(bytes.len() as u64) },
            count: None,
        });
        let build = |cull_back: bool| -> Result<CachedPipeline, NodeError> {
            let desc = RenderPipelineDesc {
                vertex_entry: shader.vertex.into(),
                fragment_entry: shader.fragment.into(),
                vertex_buffers: scene_vertex_buffers(),
                bind_groups: std::iter::once(scene_bind_group_entries()).chain(params_entry.map(|e| vec![e])).collect(),
                targets: vec![Some(shader.format)],
                blends: Vec::new(),
                // Per-vertex nodes refuse reflected cameras: never mirrored.
                primitive: scene_primitive(cull_back, false),
                depth_stencil: Some(scene_depth_state()),
                overrides: shader.overrides.clone(),
            };
            gpu.pipelines().render(&gpu.device, &format!("mirage {}", shader.vertex), &shader.source, &desc).map_err(|e| NodeError::internal(node, format!("cannot build the `{}` pipeline: {e}", shader.vertex)))
        };
        let (none, back) = (build(false)?, build(true)?);
        // No material textures: what is computed per vertex does not read them.
        let scene = SceneDraws::new(gpu, node, &job, &back.bind_group_layouts[0], false)?;
        let params = shader.params.map(|bytes| {
            let buffer = gpu.upload_buffer(&format!("{node} params"), wgpu::BufferUsages::UNIFORM, bytes);
            gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&format!("{node} params")),
                layout: &back.bind_group_layouts[1],
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
            })
        });
        let depth = attachment(gpu, &format!("{node} depth"), job.size, DEPTH_FORMAT, 1);
        Ok(PerVertexDraw { job, label: node.to_owned(), pipelines: [none.pipeline, back.pipeline], scene, params, depth, clear })
    }
}

impl GpuNode for PerVertexDraw {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let frame = FrameSetup::new(&self.job, pass.subframe);
        self.scene.write(&pass.gpu.queue, &frame);
        let attachment = wgpu::RenderPassColorAttachment {
            view: pass.output(0)?,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(self.clear), store: wgpu::StoreOp::Store },
        };
        let mut rpass = scene_pass(pass.encoder, &self.label, &[Some(attachment)], &self.depth);
        if let Some(params) = &self.params {
            rpass.set_bind_group(1, params, &[]);
        }
        // Without textures every object is NO_TEXTURE: by culling, `[none, back]`.
        self.scene.draw(&mut rpass, &frame, &[(NO_TEXTURE, false), (NO_TEXTURE, true)], &self.pipelines);
        Ok(())
    }
}

/// A render pass that draws the scene into `attachments`, depth-tested against `depth` cleared
/// to 1 (the far plane) and discarded after.
pub(crate) fn scene_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    attachments: &[Option<wgpu::RenderPassColorAttachment<'_>>],
    depth: &wgpu::TextureView,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: attachments,
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![
        Mirror { source: shader_source(SHADER), wgsl: "RasterFrame", rust: rust_layout!(FrameUniform { clip_from_world, eye_from_world, clip_plane }) },
        Mirror { source: shader_source(SHADER), wgsl: "RasterObject", rust: rust_layout!(ObjectUniform { world, normal, base_color, material, k, material_index, object_index, _pad }) },
    ]
}
