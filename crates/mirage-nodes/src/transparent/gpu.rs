//! `TransparentPass` on the GPU: the background copied into the target (rounded to its format),
//! then the objects drawn onto it in order with the blend state as fixed-function blending
//! (one draw per object, so the hardware blends in submission order), each fragment shaded by
//! Shade's pixel library and depth-tested against the background's depth in the shader.
//!
//! An 8-bit target is not blended into directly: lavapipe blends fixed-point targets in 8-bit
//! arithmetic, rounding each product before the sum, which is off the rounded exact result by
//! one level in ~4% of channels (tests/transparent.rs). The objects are blended in f32 into a
//! scratch target instead, rounded to the 8-bit levels after each object, and the last state
//! copied out: the CPU's sequence exactly, except where an object's own triangles overlap at a
//! pixel (rounded once for them together, not after each).

use super::TransparentSettings;
use crate::raster::FrameSetup;
use crate::raster::gpu::{SceneDraws, scene_bind_group_entries, scene_primitive, scene_variants, scene_vertex_buffers, texture_overrides};
use crate::shade::{SHADER as SHADE, Uniforms, uniforms};
use mirage_core::RgbaImage;
use mirage_core::blend::{Factor, Op};
use mirage_core::PixelFormat;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, RenderPipelineDesc, pixel_library, shader_source, texture_load_entry, wgpu};
use mirage_graph::{NodeError, Plan, Step};
use std::num::NonZeroU64;

const TRANSPARENT: &str = include_str!("../../../../shaders/transparent.wgsl");
/// The copy of the background into the target (ImageFile's).
const COPY: &str = include_str!("../../../../shaders/image_file.wgsl");
const ROUND: &str = include_str!("../../../../shaders/transparent_round.wgsl");

/// An 8-bit target's f32 scratch states (ping-pong) and the rounding pass between objects.
struct Scratch {
    states: [wgpu::TextureView; 2],
    round: FullscreenPass,
}

struct TransparentGpu {
    settings: TransparentSettings,
    copy: FullscreenPass,
    variants: Vec<(u32, bool)>,
    pipelines: Vec<wgpu::RenderPipeline>,
    scene: SceneDraws,
    params: wgpu::Buffer,
    /// Group 1: the lighting parameters and the background's depth (a 1 × 1 stand-in without).
    group: Option<(Option<wgpu::TextureView>, wgpu::BindGroup)>,
    layout: wgpu::BindGroupLayout,
    placeholder: wgpu::TextureView,
    uniforms: Uniforms,
    scratch: Option<Scratch>,
}

/// mirage-core's factor as wgpu's.
fn factor(f: Factor) -> wgpu::BlendFactor {
    use wgpu::BlendFactor as B;
    match f {
        Factor::Zero => B::Zero,
        Factor::One => B::One,
        Factor::SrcColor => B::Src,
        Factor::OneMinusSrcColor => B::OneMinusSrc,
        Factor::DstColor => B::Dst,
        Factor::OneMinusDstColor => B::OneMinusDst,
        Factor::SrcAlpha => B::SrcAlpha,
        Factor::OneMinusSrcAlpha => B::OneMinusSrcAlpha,
        Factor::DstAlpha => B::DstAlpha,
        Factor::OneMinusDstAlpha => B::OneMinusDstAlpha,
        Factor::ConstantColor => B::Constant,
        Factor::OneMinusConstantColor => B::OneMinusConstant,
        Factor::SrcAlphaSaturate => B::SrcAlphaSaturated,
    }
}

/// mirage-core's equation as wgpu's component (Min and Max take factors One, as WebGPU requires;
/// they apply none).
fn component(e: mirage_core::blend::Equation) -> wgpu::BlendComponent {
    let operation = match e.op {
        Op::Add => wgpu::BlendOperation::Add,
        Op::Subtract => wgpu::BlendOperation::Subtract,
        Op::ReverseSubtract => wgpu::BlendOperation::ReverseSubtract,
        Op::Min => wgpu::BlendOperation::Min,
        Op::Max => wgpu::BlendOperation::Max,
    };
    match e.op {
        Op::Min | Op::Max => wgpu::BlendComponent { src_factor: wgpu::BlendFactor::One, dst_factor: wgpu::BlendFactor::One, operation },
        _ => wgpu::BlendComponent { src_factor: factor(e.src), dst_factor: factor(e.dst), operation },
    }
}

/// raster.wgsl (bindings, vertex stage, G-buffer values), Shade's pixel library, then
/// transparent.wgsl.
pub(crate) fn shader() -> String {
    shader_source(&[crate::raster::gpu::SHADER, pixel_library(SHADE, "shade"), TRANSPARENT].join("\n"))
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let node = step.node.as_str();
    let settings = TransparentSettings::new(step, plan)?;
    let format = settings.format;
    let state = settings.blend.state;
    let source = shader();
    let uniform_size = size_of::<Uniforms>() as u64;
    let group1 = vec![
        wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: NonZeroU64::new(uniform_size) },
            count: None,
        },
        texture_load_entry(1),
    ];
    let has_depth = step.inputs[1].is_some();
    let variants = scene_variants(&settings.job, true);
    let mut pipelines = Vec::new();
    let mut layouts = None;
    for &(mode, cull_back) in &variants {
        let mut overrides = texture_overrides(mode);
        overrides.0.extend([
            ("shade_model".to_string(), settings.shade.model as u8 as f64),
            ("transparent_has_depth".to_string(), f64::from(u8::from(has_depth))),
            ("transparent_clamp".to_string(), f64::from(u8::from(settings.blend.unorm))),
        ]);
        let desc = RenderPipelineDesc {
            vertex_entry: "vs_raster".into(),
            fragment_entry: "fs_transparent".into(),
            vertex_buffers: scene_vertex_buffers(),
            bind_groups: vec![scene_bind_group_entries(), group1.clone()],
            targets: vec![Some(if settings.blend.unorm { PixelFormat::Rgba32Float } else { format })],
            blend: Some(wgpu::BlendState { color: component(state.color), alpha: component(state.alpha) }),
            primitive: scene_primitive(cull_back, settings.job.mirrored()),
            depth_stencil: None,
            overrides,
        };
        let built = gpu.pipelines().render(&gpu.device, "mirage transparent", &source, &desc).map_err(|e| NodeError::internal(node, format!("cannot build the transparent pipeline: {e}")))?;
        layouts.get_or_insert(built.bind_group_layouts.clone());
        pipelines.push(built.pipeline);
    }
    let layouts = layouts.ok_or_else(|| NodeError::internal(node, "no pipeline variant"))?;
    let scene = SceneDraws::new(gpu, node, &settings.job, &layouts[0], true)?;
    let params = gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some(&format!("{node} lights")), size: uniform_size, usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
    let copy = FullscreenPass::new(gpu, node, &shader_source(COPY), "fs_copy", 1, 0, format)?;
    let placeholder = gpu.upload_image(&format!("{node} no depth"), &RgbaImage::filled(1, 1, [1.0; 4]));
    let uniforms = uniforms(&settings.shade);
    let scratch = match settings.blend.unorm {
        true => {
            let state = |k: usize| {
                let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(&format!("{node} state {k}")),
                    size: wgpu::Extent3d { width: plan.size.0.max(1), height: plan.size.1.max(1), depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba32Float,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                });
                texture.create_view(&wgpu::TextureViewDescriptor::default())
            };
            let overrides = Overrides::new([("transparent_round_format", f64::from(mirage_gpu::format_code(format)))]);
            let round = FullscreenPass::specialized(gpu, node, &shader_source(ROUND), "fs_round", 1, 0, PixelFormat::Rgba32Float, &overrides)?;
            Some(Scratch { states: [state(0), state(1)], round })
        }
        false => None,
    };
    Ok(Box::new(TransparentGpu { settings, copy, variants, pipelines, scene, params, group: None, layout: layouts[1].clone(), placeholder, uniforms, scratch }))
}

impl TransparentGpu {
    /// Group 1 for this run's depth input (made again only when the view changes).
    fn group(&mut self, device: &wgpu::Device, depth: Option<&wgpu::TextureView>) -> wgpu::BindGroup {
        if let Some((view, group)) = &self.group
            && view.as_ref() == depth
        {
            return group.clone();
        }
        let view = depth.unwrap_or(&self.placeholder);
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("transparent"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: self.params.as_entire_binding() }, wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(view) }],
        });
        self.group = Some((depth.cloned(), group.clone()));
        group
    }
}

impl GpuNode for TransparentGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let target = pass.output(0)?;
        let background = pass.input(0)?;
        let frame = FrameSetup::new(&self.settings.job, pass.subframe);
        self.scene.write(&pass.gpu.queue, &frame);
        if self.settings.shade.lights_move() {
            self.uniforms = uniforms(&self.settings.shade.at(pass.subframe.time));
        }
        pass.gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&self.uniforms));
        let group = self.group(&pass.gpu.device, pass.inputs[1]);
        let order = self.settings.order(&frame);
        let Some(mut scratch) = self.scratch.take() else {
            self.copy.draw(pass, &[], &[background], target)?;
            self.draw_objects(pass.encoder, &pass.step.node, target, &frame, &group, order);
            return Ok(());
        };
        // An 8-bit target: f32 blending into the scratch states, rounded after each object.
        let result = (|| {
            let states = scratch.states.clone();
            scratch.round.draw(pass, &[], &[background], &states[0])?;
            let mut current = 0;
            for object in order {
                self.draw_objects(pass.encoder, &pass.step.node, &states[current], &frame, &group, [object]);
                scratch.round.draw(pass, &[], &[&states[current]], &states[1 - current])?;
                current = 1 - current;
            }
            self.copy.draw(pass, &[], &[&states[current]], target)
        })();
        self.scratch = Some(scratch);
        result
    }
}

impl TransparentGpu {
    /// One render pass drawing `order`'s objects onto `target` with the blend state.
    fn draw_objects(&self, encoder: &mut wgpu::CommandEncoder, label: &str, target: &wgpu::TextureView, frame: &FrameSetup, group: &wgpu::BindGroup, order: impl IntoIterator<Item = usize>) {
        let k = self.settings.blend.state.constant.map(|c| f64::from(if self.settings.blend.unorm { c.clamp(0.0, 1.0) } else { c }));
        let attachment = wgpu::RenderPassColorAttachment { view: target, depth_slice: None, resolve_target: None, ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store } };
        let mut rpass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: &[Some(attachment)],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        rpass.set_blend_constant(wgpu::Color { r: k[0], g: k[1], b: k[2], a: k[3] });
        rpass.set_bind_group(1, group, &[]);
        self.scene.draw_in_order(&mut rpass, frame, &self.variants, &self.pipelines, order);
    }
}
