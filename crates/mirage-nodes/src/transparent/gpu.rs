//! `TransparentPass` on the GPU. In submission (or sorted) order: the background copied into the
//! target (rounded to its format), then the objects drawn onto it in order with the blend state
//! as fixed-function blending (one draw per object, so the hardware blends in submission order),
//! each fragment shaded by Shade's pixel library and depth-tested against the background's depth
//! in the shader.
//!
//! An 8-bit target is not blended into directly: lavapipe blends fixed-point targets in 8-bit
//! arithmetic, rounding each product before the sum, which is off the rounded exact result by
//! one level in ~4% of channels (tests/transparent.rs). The objects are blended in f32 into a
//! scratch target instead, rounded to the 8-bit levels after each object, and the last state
//! copied out: the CPU's sequence exactly, except where an object's own triangles overlap at a
//! pixel (rounded once for them together, not after each).
//!
//! Depth peeling draws each layer into f32 targets of its own (a depth attachment keeping the
//! nearest fragment behind the layer before), then blends the layers back to front in
//! full-screen passes with blend.wgsl's equation; weighted blended OIT sums into two f32 targets
//! by fixed-function blending (One + One; Zero + OneMinusSrc) and resolves.

use super::{Method, TransparentSettings};
use crate::composite::{BLEND_SHADER, blend_overrides};
use crate::raster::FrameSetup;
use crate::raster::gpu::{DEPTH_FORMAT, SceneDraws, attachment, scene_bind_group_entries, scene_depth_state, scene_primitive, scene_variants, scene_vertex_buffers, texture_overrides};
use crate::shade::{SHADER as SHADE, Uniforms, uniforms};
use mirage_core::blend::{Factor, Op};
use mirage_core::{PixelFormat, RgbaImage};
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, RenderPipelineDesc, pixel_library, shader_source, texture_load_entry, wgpu};
use mirage_graph::{NodeError, Plan, Step};
use std::num::NonZeroU64;

const TRANSPARENT: &str = include_str!("../../../../shaders/transparent.wgsl");
/// The copy of the background into the target (ImageFile's).
const COPY: &str = include_str!("../../../../shaders/image_file.wgsl");
const ROUND: &str = include_str!("../../../../shaders/transparent_round.wgsl");
const RESOLVE: &str = include_str!("../../../../shaders/transparent_resolve.wgsl");

/// What the method keeps between its passes.
enum Passes {
    /// Submission order into the target itself.
    Direct,
    /// An 8-bit target's f32 scratch states (ping-pong) and the rounding pass between objects.
    Rounded { states: [wgpu::TextureView; 2], round: FullscreenPass },
    /// Per layer its colour and depth targets, the "before the first layer" depth (−1), the depth
    /// attachment, the composites' ping-pong states in the target's format and their pass.
    Peeled { layers: Vec<[wgpu::TextureView; 2]>, first: wgpu::TextureView, depth: wgpu::TextureView, states: [wgpu::TextureView; 2], composite: FullscreenPass },
    /// The sums and the revealage, and the resolve pass.
    Weighted { targets: [wgpu::TextureView; 2], resolve: FullscreenPass },
}

struct TransparentGpu {
    settings: TransparentSettings,
    copy: FullscreenPass,
    variants: Vec<(u32, bool)>,
    pipelines: Vec<wgpu::RenderPipeline>,
    scene: SceneDraws,
    params: wgpu::Buffer,
    /// Group 1 for the run's depth input and previous layer (remade when a view changes).
    groups: Vec<(Option<wgpu::TextureView>, wgpu::TextureView, wgpu::BindGroup)>,
    layout: wgpu::BindGroupLayout,
    placeholder: wgpu::TextureView,
    uniforms: Uniforms,
    passes: Option<Passes>,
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

/// Blend's pixel library, then transparent_resolve.wgsl (the layers' composite and OIT's resolve).
pub(crate) fn resolve_shader() -> String {
    shader_source(&[pixel_library(BLEND_SHADER, "blend"), RESOLVE].join("\n"))
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let node = step.node.as_str();
    let settings = TransparentSettings::new(step, plan)?;
    if settings.method == Method::Exact {
        return Err(NodeError::user(node, "`order: Exact` (per-pixel fragment lists) runs on the CPU backend only: on the GPU use `DepthPeeling(layers: …)` with as many layers as the scene is deep"));
    }
    let (format, size) = (settings.format, plan.size);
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
        texture_load_entry(2),
    ];
    let f32 = PixelFormat::Rgba32Float;
    let rounded = settings.blend.unorm;
    // Each method's fragment entry, targets, blends and depth attachment.
    let sum = wgpu::BlendComponent { src_factor: wgpu::BlendFactor::One, dst_factor: wgpu::BlendFactor::One, operation: wgpu::BlendOperation::Add };
    let reveal = wgpu::BlendComponent { src_factor: wgpu::BlendFactor::Zero, dst_factor: wgpu::BlendFactor::OneMinusSrc, operation: wgpu::BlendOperation::Add };
    let (entry, targets, blends, depth_stencil) = match settings.method {
        Method::Submission | Method::BackToFront | Method::Exact => {
            ("fs_transparent", vec![Some(if rounded { f32 } else { format })], vec![Some(wgpu::BlendState { color: component(state.color), alpha: component(state.alpha) })], None)
        }
        Method::Peeling { .. } => ("fs_peel", vec![Some(f32), Some(f32)], Vec::new(), Some(scene_depth_state())),
        Method::Weighted => ("fs_weighted", vec![Some(f32), Some(f32)], vec![Some(wgpu::BlendState { color: sum, alpha: sum }), Some(wgpu::BlendState { color: reveal, alpha: reveal })], None),
    };
    let has_depth = step.inputs[1].is_some();
    let variants = scene_variants(&settings.job, true);
    let mut pipelines = Vec::new();
    let mut layouts = None;
    for &(mode, cull_back) in &variants {
        let mut overrides = texture_overrides(mode);
        overrides.0.extend([
            ("shade_model".to_string(), settings.shade.model as u8 as f64),
            ("transparent_has_depth".to_string(), f64::from(u8::from(has_depth))),
            ("transparent_clamp".to_string(), f64::from(u8::from(rounded && entry == "fs_transparent"))),
        ]);
        let desc = RenderPipelineDesc {
            vertex_entry: "vs_raster".into(),
            fragment_entry: entry.into(),
            vertex_buffers: scene_vertex_buffers(),
            bind_groups: vec![scene_bind_group_entries(), group1.clone()],
            targets: targets.clone(),
            blends: blends.clone(),
            primitive: scene_primitive(cull_back, settings.job.mirrored()),
            depth_stencil: depth_stencil.clone(),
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
    let resolve = |entry: &str| FullscreenPass::specialized(gpu, node, &resolve_shader(), entry, 3, 16, format, &Overrides::new(blend_overrides(&settings.blend)));
    let passes = match settings.method {
        Method::Submission | Method::BackToFront if rounded => {
            let overrides = Overrides::new([("transparent_round_format", f64::from(mirage_gpu::format_code(format)))]);
            let round = FullscreenPass::specialized(gpu, node, &shader_source(ROUND), "fs_round", 1, 0, f32, &overrides)?;
            Passes::Rounded { states: [gpu.render_texture(node, size, f32), gpu.render_texture(node, size, f32)], round }
        }
        Method::Submission | Method::BackToFront | Method::Exact => Passes::Direct,
        Method::Peeling { layers } => Passes::Peeled {
            layers: (0..layers).map(|_| [gpu.render_texture(node, size, f32), gpu.render_texture(node, size, f32)]).collect(),
            first: gpu.render_texture(node, size, f32),
            depth: attachment(gpu, &format!("{node} depth"), size, DEPTH_FORMAT, 1),
            states: [gpu.render_texture(node, size, format), gpu.render_texture(node, size, format)],
            composite: resolve("fs_peel_composite")?,
        },
        Method::Weighted => Passes::Weighted { targets: [gpu.render_texture(node, size, f32), gpu.render_texture(node, size, f32)], resolve: resolve("fs_oit_resolve")? },
    };
    let uniforms = uniforms(&settings.shade);
    Ok(Box::new(TransparentGpu { settings, copy, variants, pipelines, scene, params, groups: Vec::new(), layout: layouts[1].clone(), placeholder, uniforms, passes: Some(passes) }))
}

/// A colour attachment that keeps what `view` holds, or clears it to `clear`.
fn target(view: &wgpu::TextureView, clear: Option<wgpu::Color>) -> Option<wgpu::RenderPassColorAttachment<'_>> {
    let load = clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear);
    Some(wgpu::RenderPassColorAttachment { view, depth_slice: None, resolve_target: None, ops: wgpu::Operations { load, store: wgpu::StoreOp::Store } })
}

impl TransparentGpu {
    /// Group 1 for the background's depth and the previous layer.
    fn group(&mut self, device: &wgpu::Device, depth: Option<&wgpu::TextureView>, previous: &wgpu::TextureView) -> wgpu::BindGroup {
        if let Some((_, _, group)) = self.groups.iter().find(|(d, p, _)| d.as_ref() == depth && p == previous) {
            return group.clone();
        }
        let entries = [
            wgpu::BindGroupEntry { binding: 0, resource: self.params.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(depth.unwrap_or(&self.placeholder)) },
            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(previous) },
        ];
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("transparent"), layout: &self.layout, entries: &entries });
        self.groups.push((depth.cloned(), previous.clone(), group.clone()));
        group
    }

    /// One render pass drawing `order`'s objects into `targets` (and `depth`, cleared) with the
    /// method's pipelines.
    fn draw_objects(&self, encoder: &mut wgpu::CommandEncoder, label: &str, targets: &[Option<wgpu::RenderPassColorAttachment<'_>>], depth: Option<&wgpu::TextureView>, frame: &FrameSetup, group: &wgpu::BindGroup, order: impl IntoIterator<Item = usize>) {
        let k = self.settings.blend.state.constant.map(|c| f64::from(if self.settings.blend.unorm { c.clamp(0.0, 1.0) } else { c }));
        let depth_stencil_attachment = depth.map(|view| wgpu::RenderPassDepthStencilAttachment { view, depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }), stencil_ops: None });
        let mut rpass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: targets,
            depth_stencil_attachment,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        rpass.set_blend_constant(wgpu::Color { r: k[0], g: k[1], b: k[2], a: k[3] });
        rpass.set_bind_group(1, group, &[]);
        self.scene.draw_in_order(&mut rpass, frame, &self.variants, &self.pipelines, order);
    }

    fn encode_with(&mut self, pass: &mut GpuPass<'_>, passes: &mut Passes) -> Result<(), NodeError> {
        let (output, background, depth) = (pass.output(0)?, pass.input(0)?, pass.inputs[1]);
        let frame = FrameSetup::new(&self.settings.job, pass.subframe);
        self.scene.write(&pass.gpu.queue, &frame);
        if self.settings.shade.lights_move() {
            self.uniforms = uniforms(&self.settings.shade.at(pass.subframe.time));
        }
        pass.gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&self.uniforms));
        let order = self.settings.order(&frame);
        let node = pass.step.node.clone();
        let constant = bytemuck::bytes_of(&self.settings.blend.state.constant).to_vec();
        match passes {
            Passes::Direct => {
                self.copy.draw(pass, &[], &[background], output)?;
                let group = self.group(&pass.gpu.device, depth, &self.placeholder.clone());
                self.draw_objects(pass.encoder, &node, &[target(output, None)], None, &frame, &group, order);
                Ok(())
            }
            Passes::Rounded { states, round } => {
                let group = self.group(&pass.gpu.device, depth, &self.placeholder.clone());
                round.draw(pass, &[], &[background], &states[0])?;
                let mut current = 0;
                for object in order {
                    self.draw_objects(pass.encoder, &node, &[target(&states[current], None)], None, &frame, &group, [object]);
                    round.draw(pass, &[], &[&states[current]], &states[1 - current])?;
                    current = 1 - current;
                }
                self.copy.draw(pass, &[], &[&states[current]], output)
            }
            Passes::Peeled { layers, first, depth: attachment, states, composite } => {
                let none = Some(wgpu::Color { r: -1.0, g: -1.0, b: -1.0, a: -1.0 });
                drop(pass.encoder.begin_render_pass(&wgpu::RenderPassDescriptor { label: Some(&node), color_attachments: &[target(first, none)], ..Default::default() }));
                for k in 0..layers.len() {
                    let previous = if k == 0 { first.clone() } else { layers[k - 1][1].clone() };
                    let group = self.group(&pass.gpu.device, depth, &previous);
                    let clear = [Some(wgpu::Color::TRANSPARENT), Some(wgpu::Color { r: 1.0, g: 0.0, b: 0.0, a: 0.0 })];
                    self.draw_objects(pass.encoder, &node, &[target(&layers[k][0], clear[0]), target(&layers[k][1], clear[1])], Some(attachment), &frame, &group, order.iter().copied());
                }
                // Back to front: each layer blended over what lies behind it.
                self.copy.draw(pass, &[], &[background], &states[0])?;
                let mut current = 0;
                for [colour, layer_depth] in layers.iter().rev() {
                    composite.draw(pass, &constant, &[colour, layer_depth, &states[current]], &states[1 - current])?;
                    current = 1 - current;
                }
                self.copy.draw(pass, &[], &[&states[current]], output)
            }
            Passes::Weighted { targets, resolve } => {
                let group = self.group(&pass.gpu.device, depth, &self.placeholder.clone());
                let clear = [Some(wgpu::Color::TRANSPARENT), Some(wgpu::Color::WHITE)];
                self.draw_objects(pass.encoder, &node, &[target(&targets[0], clear[0]), target(&targets[1], clear[1])], None, &frame, &group, order);
                resolve.draw(pass, &constant, &[&targets[0], &targets[1], background], output)
            }
        }
    }
}

impl GpuNode for TransparentGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let mut passes = self.passes.take().ok_or_else(|| NodeError::internal(&pass.step.node, "no passes"))?;
        let result = self.encode_with(pass, &mut passes);
        self.passes = Some(passes);
        result
    }
}
