//! `Accumulate` on the GPU: the accumulation buffer is a pair of textures this instance owns, in
//! the buffer's precision (Rgba8Unorm, Rgba16Float, Rgba32Float; Kahan: an Rgba32Float sum and
//! compensation per state), and every operation is a full-screen pass of
//! `shaders/accumulate.wgsl` that reads one state and writes the other (ping-pong).
//!
//! The k-th subframe taken in (counted over the execution, as progressive runs go on across
//! frames) writes state `k % 2` from state `(k + 1) % 2` with its op `acc = mult·acc + w·C`
//! from `AccumSettings::ops`, as the CPU does: LOAD (mult 0: `acc = w·C`), ACCUM (mult 1), or a
//! running mean's MULT then ACCUM, each step rounded in the shader to the buffer's format as the
//! CPU rounds it (8-bit: clamped, nearest, ties to even; f16: nearest, ties to even), so the
//! texture store converts nothing. 8-bit texels (the buffer's, and an 8-bit input's) are read
//! back as the CPU's f32 value of k/255 from a table, not as the device widens them (lavapipe's
//! differs by an ulp for some codes, which moves a running mean's ties). Blending (`Constant`/`One` factors with the weight as blend
//! constant) would round the sum the same way on paper, but not on lavapipe: measured over 16
//! subframes against the CPU's model, its f32 → f16 store truncates, so the sum sinks by up to
//! 2.4e-3 (5 f16 steps), and its 8-bit blending (in fixed point) lands one code (1/255) off.
//! Kahan updates the sum and the compensation together, one pass writing both targets. RETURN
//! (`encode`) draws the last state into the output, rounded to the output's format. Float64 is
//! the CPU's reference only.
//!
//! The executor submits each subframe on its own, so the one uniform block (weight and mult) is
//! written once per submission. Bind groups are built once per input view; nothing is
//! created per subframe.

use super::{AccumSettings, Buffer};
use mirage_core::{PixelFormat, SubframeContext};
use mirage_gpu::{CachedPipeline, GpuContext, GpuNode, GpuPass, Overrides, PassAccumulation, RenderPipelineDesc, pixel_library, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};
use std::num::NonZeroU64;

const SHADER: &str = include_str!("../../../../shaders/accumulate.wgsl");

/// Mirrors `AccumParams` in accumulate.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    weight: f32,
    mult: f32,
    one: f32,
    _pad: u32,
}

impl Uniforms {
    fn new(weight: f32, mult: f32) -> Self {
        Self { weight, mult, one: 1.0, _pad: 0 }
    }
}

/// The overrides of a pipeline that reads its input as `input` and rounds to `format`.
fn formats(input: PixelFormat, format: PixelFormat) -> Overrides {
    Overrides::new([("accum_input_format", f64::from(mirage_gpu::format_code(input))), ("accum_format", f64::from(mirage_gpu::format_code(format)))])
}

const UNIFORM_SIZE: u64 = std::mem::size_of::<Uniforms>() as u64;

/// One state of the buffer: the sum and, for Kahan, its compensation.
struct State {
    sum: wgpu::TextureView,
    comp: Option<wgpu::TextureView>,
}

struct AccumulateGpu {
    label: String,
    settings: AccumSettings,
    /// What the buffer holds (Kahan: the sum's and the compensation's Rgba32Float).
    buffer_format: PixelFormat,
    /// This frame's (mult, weight) per subframe.
    ops: Vec<(f32, f32)>,
    /// Subframes in the buffer so far (progressive runs keep it across frames); the last one
    /// wrote state `(done − 1) % 2`.
    done: usize,
    states: [State; 2],
    accum: CachedPipeline,
    /// RETURN: from the buffer's format to the output's.
    ret: CachedPipeline,
    /// The pass-through: from the input's format to the output's.
    through: CachedPipeline,
    /// Weight and operation of the subframe being recorded.
    accum_uniforms: wgpu::Buffer,
    /// RETURN's and the pass-through's (weight 1, mult 1): written once.
    constant_uniforms: wgpu::Buffer,
    /// Per written state, the bind group reading the other one, and the input view it was built
    /// for (slots are fixed per execution, so these are built once).
    accum_groups: Option<(wgpu::TextureView, [wgpu::BindGroup; 2])>,
    /// RETURN from each state.
    return_groups: [wgpu::BindGroup; 2],
    /// The pass-through (no subframes) from the input view.
    through_group: Option<(wgpu::TextureView, wgpu::BindGroup)>,
    /// Where the `residual` output is live: its pipeline and, per state, the group reading
    /// what it holds (a Kahan state's compensation; otherwise a texture of zeros), and the group
    /// of zeros for a run without subframes.
    residual: Option<(CachedPipeline, [wgpu::BindGroup; 2], wgpu::BindGroup)>,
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
    let input_format = step.inputs[0].map_or(PixelFormat::Rgba32Float, |r| plan.resources[r].format);
    let pipeline = |entry: &str, textures: u32, targets: Vec<PixelFormat>, overrides: Overrides| {
        let desc = RenderPipelineDesc {
            vertex_entry: "vs_fullscreen".into(),
            fragment_entry: entry.into(),
            vertex_buffers: Vec::new(),
            bind_groups: vec![layout_entries(textures)],
            targets: targets.into_iter().map(Some).collect(),
            blends: Vec::new(),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            overrides,
        };
        gpu.pipelines()
            .render(&gpu.device, &label, &source, &desc)
            .map_err(|e| NodeError::internal(&label, format!("cannot build the `{entry}` pipeline: {e}")))
    };
    let accum = if kahan {
        pipeline("fs_accum_kahan", 3, vec![PixelFormat::Rgba32Float; 2], formats(input_format, PixelFormat::Rgba32Float))?
    } else {
        pipeline("fs_accum", 2, vec![buffer_format], formats(input_format, buffer_format))?
    };
    let ret = pipeline("fs_accum_return", 1, vec![output_format], formats(buffer_format, output_format))?;
    let through = pipeline("fs_accum_return", 1, vec![output_format], formats(input_format, output_format))?;

    let texture = |what: &str, format: PixelFormat| gpu.render_texture(&format!("{label} {what}"), plan.size, format);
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
    let constant_uniforms = gpu.upload_buffer(&format!("{label} return"), uniform_usage, bytemuck::bytes_of(&Uniforms::new(1.0, 1.0)));
    let return_groups = [0, 1].map(|i| bind_group(&gpu.device, &label, &ret, &constant_uniforms, &[&states[i].sum]));
    let residual = match step.outputs.get(1).copied().flatten() {
        None => None,
        Some(_) => {
            let f32x4 = PixelFormat::Rgba32Float;
            let copy = pipeline("fs_accum_return", 1, vec![f32x4], formats(f32x4, f32x4))?;
            // Textures start as zeros.
            let zeros = texture("residual zeros", f32x4);
            let zero_group = bind_group(&gpu.device, &label, &copy, &constant_uniforms, &[&zeros]);
            let groups = [0, 1].map(|i| bind_group(&gpu.device, &label, &copy, &constant_uniforms, &[states[i].comp.as_ref().unwrap_or(&zeros)]));
            Some((copy, groups, zero_group))
        }
    };
    Ok(Box::new(AccumulateGpu {
        label,
        settings,
        buffer_format,
        ops: Vec::new(),
        done: 0,
        states,
        accum,
        ret,
        through,
        accum_uniforms,
        constant_uniforms,
        accum_groups: None,
        return_groups,
        through_group: None,
        residual,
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
    entries.extend((1..=textures).map(mirage_gpu::texture_load_entry));
    entries
}

fn bind_group(device: &wgpu::Device, label: &str, pipeline: &CachedPipeline, uniforms: &wgpu::Buffer, textures: &[&wgpu::TextureView]) -> wgpu::BindGroup {
    let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }];
    entries.extend(
        textures.iter().enumerate().map(|(i, view)| wgpu::BindGroupEntry { binding: 1 + i as u32, resource: wgpu::BindingResource::TextureView(view) }),
    );
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout: &pipeline.bind_group_layouts[0], entries: &entries })
}

impl AccumulateGpu {
    /// Writes the operation of subframe `index` and returns the state it writes (it reads the
    /// other). LOAD (mult 0) needs no clear; a running mean first MULTs the buffer, then ACCUMs.
    fn take_in(&mut self, queue: &wgpu::Queue, index: usize) -> usize {
        let (mult, weight) = self.ops.get(index).copied().unwrap_or((1.0, 0.0));
        queue.write_buffer(&self.accum_uniforms, 0, bytemuck::bytes_of(&Uniforms::new(weight, mult)));
        let written = self.done % 2;
        self.done += 1;
        written
    }
}

impl GpuNode for AccumulateGpu {
    fn subframes(&mut self, outer: &SubframeContext) -> Result<Vec<SubframeContext>, NodeError> {
        let done = if self.settings.progressive.is_some() { self.done } else { 0 };
        let ops = self.settings.ops(outer, done);
        self.ops = ops.iter().map(|o| (o.mult, o.weight)).collect();
        Ok(ops.into_iter().map(|o| o.context).collect())
    }

    fn accumulate(&mut self, pass: &mut GpuPass<'_>, index: usize) -> Result<(), NodeError> {
        let input = pass.input(0)?;
        let written = self.take_in(&pass.gpu.queue, index);
        if self.accum_groups.as_ref().is_none_or(|(view, _)| view != input) {
            let groups = [0, 1].map(|target| {
                let source = &self.states[1 - target];
                let mut textures = vec![input, &source.sum];
                textures.extend(source.comp.as_ref());
                bind_group(&pass.gpu.device, &self.label, &self.accum, &self.accum_uniforms, &textures)
            });
            self.accum_groups = Some((input.clone(), groups));
        }
        let Some((_, groups)) = &self.accum_groups else {
            return Err(NodeError::internal(&self.label, "no accumulation bind groups"));
        };
        let target = &self.states[written];
        let mut targets = vec![&target.sum];
        targets.extend(target.comp.as_ref());
        mirage_gpu::draw_fullscreen(pass.encoder, &self.label, &self.accum.pipeline, &[&groups[written]], &targets);
        Ok(())
    }

    /// `accum_op` in the fused pass that computes the subframe, the buffer's states its targets
    /// (not Kahan's pair of sum and compensation).
    fn pass_accumulation(&self) -> Option<PassAccumulation> {
        // Kahan's states hold a compensation too.
        self.states[0].comp.is_none().then(|| PassAccumulation {
            library: pixel_library(SHADER, "accumulate"),
            function: "accum_op",
            params: ("accum_params", "AccumParams"),
            uniforms: self.accum_uniforms.clone(),
            overrides: vec![("accum_format", f64::from(mirage_gpu::format_code(self.buffer_format)))],
            states: [self.states[0].sum.clone(), self.states[1].sum.clone()],
            format: self.buffer_format,
        })
    }

    fn take_in_pass(&mut self, queue: &wgpu::Queue, index: usize) -> Result<usize, NodeError> {
        Ok(self.take_in(queue, index))
    }

    /// RETURN with value 1 (the weights sum to 1). With nothing to drive there are no
    /// subframes: the input passes through (rounded to the output's format). A progressive run
    /// that has stopped returns its buffer as it stands.
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        if let Some((copy, groups, zeros)) = &self.residual {
            let group = if self.done == 0 { zeros } else { &groups[(self.done - 1) % 2] };
            mirage_gpu::draw_fullscreen(pass.encoder, &self.label, &copy.pipeline, &[group], &[pass.output(1)?]);
        }
        if !pass.step.is_live(0) {
            return Ok(());
        }
        let target = pass.output(0)?;
        let (pipeline, group) = if self.done == 0 {
            let input = pass.input(0)?;
            if self.through_group.as_ref().is_none_or(|(view, _)| view != input) {
                let group = bind_group(&pass.gpu.device, &self.label, &self.through, &self.constant_uniforms, &[input]);
                self.through_group = Some((input.clone(), group));
            }
            let Some((_, group)) = &self.through_group else {
                return Err(NodeError::internal(&self.label, "no pass-through bind group"));
            };
            (&self.through.pipeline, group)
        } else {
            (&self.ret.pipeline, &self.return_groups[(self.done - 1) % 2])
        };
        mirage_gpu::draw_fullscreen(pass.encoder, &self.label, pipeline, &[group], &[target]);
        Ok(())
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![
        Mirror { source: shader_source(SHADER), wgsl: "AccumParams", rust: rust_layout!(Uniforms { weight, mult, one, _pad }) },
    ]
}
