//! `Accumulate` on the GPU: the accumulation buffer is a pair of textures this instance owns, in
//! the buffer's precision (Rgba8Unorm, Rgba16Float, Rgba32Float; Kahan: an Rgba32Float sum and
//! compensation per state), and every operation is a full-screen pass of
//! `shaders/accumulate.wgsl` that reads one state and writes the other (ping-pong).
//!
//! Subframe `i` writes state `i % 2` from state `(i + 1) % 2`: LOAD (`acc = w·C`) for the first,
//! ACCUM (`acc += w·C`) for the rest, each rounded in the shader to the buffer's format as the
//! CPU rounds it (8-bit: clamped, nearest, ties to even; f16: nearest, ties to even), so the
//! texture store converts nothing. Blending (`Constant`/`One` factors) would round the sum the
//! same way on paper, but lavapipe truncates f32 → f16 and blends 8-bit targets in fixed point,
//! where the sum drifts from the CPU's by a step per subframe. Kahan updates the sum and the
//! compensation together, one pass writing both targets. RETURN (`encode`) draws the last
//! state into the output, rounded to the output's format. Float64 is the CPU's reference only.
//!
//! The executor submits each subframe on its own, so the one uniform block (weight, LOAD or
//! ACCUM) is written once per submission. Bind groups are built once per input view; nothing is
//! created per subframe.

use super::{AccumSettings, Buffer};
use mirage_core::{PixelFormat, SubframeContext};
use mirage_gpu::{CachedPipeline, GpuContext, GpuNode, GpuPass, RenderPipelineDesc, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};
use std::num::NonZeroU64;

const SHADER: &str = include_str!("../../../../shaders/accumulate.wgsl");

/// Mirrors `AccumParams` in accumulate.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    weight: f32,
    load: u32,
    format: u32,
    one: f32,
}

const UNIFORM_SIZE: u64 = std::mem::size_of::<Uniforms>() as u64;

/// `round_to`'s format code in accumulate.wgsl.
fn format_code(format: PixelFormat) -> u32 {
    match format {
        PixelFormat::Rgba16Float => 1,
        PixelFormat::Rgba8Unorm => 2,
        PixelFormat::Rgba32Float | PixelFormat::R32Float => 0,
    }
}

/// One state of the buffer: the sum and, for Kahan, its compensation.
struct State {
    sum: wgpu::TextureView,
    comp: Option<wgpu::TextureView>,
}

struct AccumulateGpu {
    label: String,
    settings: AccumSettings,
    weights: Vec<f32>,
    /// The format the sum is held in (and `round_to`'s code for it).
    buffer_format: PixelFormat,
    states: [State; 2],
    accum: CachedPipeline,
    ret: CachedPipeline,
    /// Weight and operation of the subframe being recorded.
    accum_uniforms: wgpu::Buffer,
    /// The output's format code: written once.
    return_uniforms: wgpu::Buffer,
    /// Per written state, the bind group reading the other one, and the input view it was built
    /// for (slots are fixed per execution, so these are built once).
    accum_groups: Option<(wgpu::TextureView, [wgpu::BindGroup; 2])>,
    /// RETURN from each state.
    return_groups: [wgpu::BindGroup; 2],
    /// The pass-through (no subframes) from the input view.
    through_group: Option<(wgpu::TextureView, wgpu::BindGroup)>,
    output_format: PixelFormat,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let settings = AccumSettings::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let label = step.node.clone();
    let (buffer_format, kahan) = match settings.buffer {
        Buffer::Rgba8 => (PixelFormat::Rgba8Unorm, false),
        Buffer::Rgba16 => (PixelFormat::Rgba16Float, false),
        Buffer::Rgba32 => (PixelFormat::Rgba32Float, false),
        Buffer::Kahan => (PixelFormat::Rgba32Float, true),
        Buffer::Float64 => return Err(NodeError::user(&label, "Float64 accumulation is the CPU reference; use Kahan on the GPU")),
    };
    if !gpu.is_renderable(buffer_format) {
        return Err(NodeError::environment(
            &label,
            format!("{} cannot render to {} textures; use another buffer or the CPU backend", gpu.adapter_name(), buffer_format.name()),
        ));
    }
    let output_format = plan.output_format(step, 0);
    let source = shader_source(SHADER);
    let pipeline = |entry: &str, textures: u32, targets: Vec<PixelFormat>| {
        let desc = RenderPipelineDesc {
            vertex_entry: "vs_fullscreen".into(),
            fragment_entry: entry.into(),
            vertex_buffers: Vec::new(),
            bind_groups: vec![layout_entries(textures)],
            targets,
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
        };
        gpu.pipelines()
            .render(&gpu.device, &label, &source, &desc)
            .map_err(|e| NodeError::internal(&label, format!("cannot build the `{entry}` pipeline: {e}")))
    };
    let accum = if kahan {
        pipeline("fs_accum_kahan", 3, vec![PixelFormat::Rgba32Float; 2])?
    } else {
        pipeline("fs_accum", 2, vec![buffer_format])?
    };
    let ret = pipeline("fs_accum_return", 1, vec![output_format])?;

    let texture = |what: &str, format: PixelFormat| {
        let (width, height) = plan.size;
        gpu.device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some(&format!("{label} {what}")),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: mirage_gpu::texture_format(format),
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&wgpu::TextureViewDescriptor::default())
    };
    let state = |i: usize| State {
        sum: texture(&format!("accumulation buffer {i}"), buffer_format),
        comp: kahan.then(|| texture(&format!("Kahan compensation {i}"), PixelFormat::Rgba32Float)),
    };
    let states = [state(0), state(1)];
    let uniform_usage = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
    let accum_uniforms = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(&format!("{label} accumulate")),
        size: UNIFORM_SIZE,
        usage: uniform_usage,
        mapped_at_creation: false,
    });
    let ret_u = Uniforms { weight: 1.0, load: 0, format: format_code(output_format), one: 1.0 };
    let return_uniforms = gpu.upload_buffer(&format!("{label} return"), uniform_usage, bytemuck::bytes_of(&ret_u));
    let return_groups = [0, 1].map(|i| bind_group(&gpu.device, &label, &ret, &return_uniforms, &[&states[i].sum]));
    Ok(Box::new(AccumulateGpu {
        label,
        settings,
        weights: Vec::new(),
        buffer_format,
        states,
        accum,
        ret,
        accum_uniforms,
        return_uniforms,
        accum_groups: None,
        return_groups,
        through_group: None,
        output_format,
    }))
}

/// Binding 0 the uniform block, then `textures` float textures read with textureLoad.
fn layout_entries(textures: u32) -> Vec<wgpu::BindGroupLayoutEntry> {
    let mut entries = vec![wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: NonZeroU64::new(UNIFORM_SIZE) },
        count: None,
    }];
    entries.extend((1..=textures).map(|binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }));
    entries
}

fn bind_group(device: &wgpu::Device, label: &str, pipeline: &CachedPipeline, uniforms: &wgpu::Buffer, textures: &[&wgpu::TextureView]) -> wgpu::BindGroup {
    let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }];
    entries.extend(
        textures.iter().enumerate().map(|(i, view)| wgpu::BindGroupEntry { binding: 1 + i as u32, resource: wgpu::BindingResource::TextureView(view) }),
    );
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout: &pipeline.bind_group_layouts[0], entries: &entries })
}

/// One full-screen triangle into `targets` (every pixel is written: nothing to load).
fn draw(pass: &mut GpuPass<'_>, label: &str, pipeline: &wgpu::RenderPipeline, group: &wgpu::BindGroup, targets: &[&wgpu::TextureView]) {
    let attachments: Vec<Option<wgpu::RenderPassColorAttachment<'_>>> = targets
        .iter()
        .map(|view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT), store: wgpu::StoreOp::Store },
            })
        })
        .collect();
    let mut rpass = pass.encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &attachments,
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    rpass.set_pipeline(pipeline);
    rpass.set_bind_group(0, group, &[]);
    rpass.draw(0..3, 0..1);
}

impl GpuNode for AccumulateGpu {
    fn subframes(&mut self, outer: &SubframeContext) -> Result<Vec<SubframeContext>, NodeError> {
        let subs = self.settings.subframes(outer);
        self.weights = subs.iter().map(|s| s.weight).collect();
        Ok(subs)
    }

    fn accumulate(&mut self, pass: &mut GpuPass<'_>, index: usize) -> Result<(), NodeError> {
        let input = pass.input(0)?;
        let w = self.weights.get(index).copied().unwrap_or(0.0);
        // The first subframe LOADs (no clear needed), the rest ACCUM.
        let uniforms = Uniforms { weight: w, load: u32::from(index == 0), format: format_code(self.buffer_format), one: 1.0 };
        pass.gpu.queue.write_buffer(&self.accum_uniforms, 0, bytemuck::bytes_of(&uniforms));
        if self.accum_groups.as_ref().is_none_or(|(view, _)| view != input) {
            let groups = [0, 1].map(|target| {
                let source = &self.states[1 - target];
                let mut textures = vec![input, &source.sum];
                textures.extend(source.comp.as_ref());
                bind_group(&pass.gpu.device, &self.label, &self.accum, &self.accum_uniforms, &textures)
            });
            self.accum_groups = Some((input.clone(), groups));
        }
        let Some((_, groups)) = &self.accum_groups else { unreachable!("built above") };
        let target = &self.states[index % 2];
        let mut targets = vec![&target.sum];
        targets.extend(target.comp.as_ref());
        draw(pass, &self.label, &self.accum.pipeline, &groups[index % 2], &targets);
        Ok(())
    }

    /// RETURN with value 1 (the weights sum to 1). With nothing to drive there are no
    /// subframes: the input passes through (rounded to the output's format).
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let target = pass.outputs[0];
        let group = if self.weights.is_empty() {
            let input = pass.input(0)?;
            if self.through_group.as_ref().is_none_or(|(view, _)| view != input) {
                let group = bind_group(&pass.gpu.device, &self.label, &self.ret, &self.return_uniforms, &[input]);
                self.through_group = Some((input.clone(), group));
            }
            let Some((_, group)) = &self.through_group else { unreachable!("built above") };
            group
        } else {
            &self.return_groups[(self.weights.len() - 1) % 2]
        };
        let _ = self.output_format;
        draw(pass, &self.label, &self.ret.pipeline, group, &[target]);
        Ok(())
    }
}
