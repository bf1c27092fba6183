//! Fused passes on the GPU: a chain of per-pixel steps becomes one fragment shader composed from
//! the steps' pixel functions ([`PixelShader`]), with one texture write per value that leaves
//! the pass and none for what stays inside. Behind a raster ([`ForwardHead`]) the chain runs in
//! the raster's fragment stage (forward shading): each fragment that passes the depth test is
//! shaded and overwrites what a farther one wrote, so the pixel ends with the chain's value of
//! its nearest fragment, as the deferred chain computes it; a full-screen triangle at the far
//! plane then gives the chain's value of an empty G-buffer to the pixels nothing covers.
//!
//! What the GPU runs fused, of the compiler's passes ([`gpu_passes`]): every step has its
//! function (a plugin without one leaves its pass unfused), a head shades forward (no
//! multisampling), and the targets fit the device. Every value is rounded to its format in the
//! shader, as the CPU rounds it and as the unfused passes store it. A pass that feeds an
//! accumulating driver takes each subframe in itself where the driver can do that in a shader
//! ([`PassAccumulation`]): the pass writes the buffer's next state, read from the current one at
//! the pixel, instead of the subframe. Otherwise it is fused up to the driver, whose
//! accumulation reads the pass's result as a texture, as it does unfused.

use crate::bounded::{BoundedAccumulation, TexelPass};
use crate::node::{ForwardDraw, ForwardHead, GpuNode, GpuPass, PassAccumulation, PixelParams, PixelShader};
use crate::{GpuContext, Overrides, RenderPipelineDesc, texture_load_entry};
use crate::readback::Readback;
use mirage_core::{PixelFormat, StoredImage};
use mirage_graph::{FusedPass, NodeError, Plan, ResourceId};
use std::collections::HashSet;
use std::fmt::Write;
use std::num::NonZeroU64;

/// The compiler's fused passes as the GPU runs them (see the module docs); the others are left
/// out, so their steps run one by one. A pass whose bindings exceed the device's limits per
/// shader stage is split into runs that fit ([`split_to_fit`]), each boundary value stored.
pub(crate) fn gpu_passes(gpu: &GpuContext, plan: &Plan, nodes: &[Box<dyn GpuNode>]) -> Vec<FusedPass> {
    let limits = gpu.device.limits();
    plan.fused
        .iter()
        .filter(|pass| {
            let head = pass.rows_head.then(|| pass.steps[0]);
            let chain = &pass.steps[usize::from(pass.rows_head)..];
            !head.is_some_and(|h| nodes[h].forward_head().is_none())
                && !chain.is_empty()
                && chain.iter().all(|&s| nodes[s].pixel_shader().is_some() && plan.steps[s].outputs.len() == 1)
        })
        .flat_map(|pass| {
            // The driver takes the subframe in inside the pass (its buffer one more target), or
            // its accumulation reads the pass's result as a texture.
            let mut pass = pass.clone();
            if let Some(d) = pass.accumulates
                && nodes[d].pass_accumulation().is_none()
            {
                pass.internal.retain(|&r| Some(r) != plan.steps[d].inputs[0]);
                pass.accumulates = None;
            }
            split_to_fit(plan, nodes, &pass, &limits)
        })
        .filter(|pass| {
            let mut formats: Vec<PixelFormat> = exported(plan, pass).into_iter().map(|r| plan.resources[r].format).collect();
            formats.extend(pass.accumulates.and_then(|d| nodes[d].pass_accumulation()).map(|a| a.format));
            let bytes = formats.iter().fold(0u32, |sum, &format| {
                let f = crate::texture_format(format);
                sum.next_multiple_of(f.target_component_alignment().unwrap_or(1)) + f.target_pixel_byte_cost().unwrap_or(16)
            });
            formats.len() as u32 <= limits.max_color_attachments && bytes <= limits.max_color_attachment_bytes_per_sample
        })
        .collect()
}

/// `pass` as runs whose fragment stage stays within the device's uniform-buffer and
/// sampled-texture limits: each step joins the run before it while the run's bindings (the
/// head's, one uniform per step with parameters, one texture per image read from outside the
/// run, the accumulation's uniform and state) fit, else starts a run of its own. A run of one
/// step that takes no subframe in is no fusion and is left out (the step runs alone).
fn split_to_fit(plan: &Plan, nodes: &[Box<dyn GpuNode>], pass: &FusedPass, limits: &wgpu::Limits) -> Vec<FusedPass> {
    let fragment = |e: &&wgpu::BindGroupLayoutEntry| e.visibility.contains(wgpu::ShaderStages::FRAGMENT);
    let head_group0 = pass.rows_head.then(|| nodes[pass.steps[0]].forward_head()).flatten().map(|h| h.group0).unwrap_or_default();
    let head_uniforms = head_group0.iter().filter(fragment).filter(|e| matches!(e.ty, wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, .. })).count();
    let head_textures = head_group0.iter().filter(fragment).filter(|e| matches!(e.ty, wgpu::BindingType::Texture { .. })).count();
    // The accumulation joins the run that computes its driver's input.
    let taken_in = pass.accumulates.and_then(|d| plan.steps[d].inputs[0]);
    let fits = |run: &[usize], has_head: bool| {
        let chain = &run[usize::from(has_head)..];
        let produced: HashSet<ResourceId> = run.iter().flat_map(|&s| plan.steps[s].outputs.iter().flatten().copied()).collect();
        let images: HashSet<ResourceId> = chain.iter().flat_map(|&s| plan.steps[s].inputs.iter().flatten().copied()).filter(|r| !produced.contains(r)).collect();
        let accumulation = usize::from(taken_in.is_some_and(|r| produced.contains(&r)));
        let uniforms = chain.iter().filter(|&&s| nodes[s].pixel_shader().is_some_and(|p| p.params.is_some())).count() + accumulation;
        let textures = images.len() + accumulation;
        let (head_u, head_t) = if has_head { (head_uniforms, head_textures) } else { (0, 0) };
        (uniforms + head_u) as u32 <= limits.max_uniform_buffers_per_shader_stage && (textures + head_t) as u32 <= limits.max_sampled_textures_per_shader_stage
    };
    let mut runs: Vec<(Vec<usize>, bool)> = vec![(vec![pass.steps[0]], pass.rows_head)];
    for &s in &pass.steps[1..] {
        let (run, has_head) = runs.last_mut().expect("one run at least");
        run.push(s);
        if !fits(run, *has_head) {
            run.pop();
            runs.push((vec![s], false));
        }
    }
    if runs.len() == 1 && fits(&runs[0].0, runs[0].1) {
        return vec![pass.clone()];
    }
    // What each run keeps inside: the pass's internal values all of whose readers are in it.
    let readers = |r: ResourceId| plan.steps.iter().enumerate().filter(move |(_, step)| step.inputs.contains(&Some(r))).map(|(c, _)| c);
    runs.into_iter()
        .filter_map(|(steps, rows_head)| {
            let produced: HashSet<ResourceId> = steps.iter().flat_map(|&s| plan.steps[s].outputs.iter().flatten().copied()).collect();
            let accumulates = pass.accumulates.filter(|_| taken_in.is_some_and(|r| produced.contains(&r)));
            let internal = pass.internal.iter().copied().filter(|&r| produced.contains(&r) && readers(r).all(|c| steps.contains(&c) || accumulates == Some(c))).collect();
            (steps.len() >= 2 || accumulates.is_some()).then_some(FusedPass { steps, rows_head, internal, accumulates })
        })
        .collect()
}

/// What leaves `pass` as textures, in the order of its fragment outputs: every live output of
/// its steps that is not internal.
fn exported(plan: &Plan, pass: &FusedPass) -> Vec<ResourceId> {
    let internal: HashSet<ResourceId> = pass.internal.iter().copied().collect();
    pass.steps.iter().flat_map(|&s| plan.steps[s].outputs.iter().flatten().copied()).filter(|r| !internal.contains(r)).collect()
}

/// A fused pass ready to record: its pipelines and bind groups, made once per execution.
pub(crate) struct GpuFused {
    /// Its steps (the first is where it runs; a head is the first).
    pub steps: Vec<usize>,
    /// Its targets' resources, in the order of the fragment outputs (then the accumulation's
    /// state, if it takes a subframe in).
    pub targets: Vec<ResourceId>,
    kind: Kind,
    accumulation: Option<Accumulation>,
}

enum Kind {
    Forward { pipelines: Vec<wgpu::RenderPipeline>, chain: wgpu::BindGroup, background: Background },
    Fullscreen { pipeline: wgpu::RenderPipeline, chain: wgpu::BindGroup },
}

/// How a forward pass fills the pixels no object covers: with the chain of an empty G-buffer,
/// drawn at each of them; or, where that chain never reads the pixel it is given (naga's
/// analysis), by clearing the targets to its value. Its inputs (the head's empty texels, the
/// steps' parameters) are fixed per execution, so that value is computed once, when the pass is
/// made: drawn into one texel per target and read back.
enum Background {
    PerPixel { pipeline: wgpu::RenderPipeline, chain: wgpu::BindGroup },
    /// The targets' clear values, in their order.
    Uniform(Vec<wgpu::Color>),
}

/// A triangle over the whole target at the far plane: the background is drawn where the depth
/// test finds nothing nearer.
const FAR_TRIANGLE: &str = "@vertex\nfn vs_fused_far(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {\n    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));\n    return vec4<f32>(uv * 2.0 - 1.0, 1.0, 1.0);\n}\n";

/// A pass that takes its driver's subframes in: the buffer's states, and per state written the
/// bind groups (uniform and the other state) of the pass's pipelines.
struct Accumulation {
    driver: usize,
    states: [wgpu::TextureView; 2],
    /// For the objects' pipelines (group 2) or the full-screen one (group 1).
    groups: [wgpu::BindGroup; 2],
    /// For a forward pass's background (group 1).
    background_groups: Option<[wgpu::BindGroup; 2]>,
    /// Where the pass draws only what its objects can reach (bounded.rs).
    bounded: Option<(BoundedAccumulation, TexelPass)>,
}

/// The WGSL of a chain and what its bind group holds.
struct Chain {
    /// Pixel libraries, bindings, `FusedOut` and `fused_chain(px, h0, …)`.
    wgsl: String,
    entries: Vec<wgpu::BindGroupLayoutEntry>,
    /// One uniform block per step with parameters, then one texture per image read.
    uniforms: Vec<Vec<u8>>,
    images: Vec<ResourceId>,
    /// The steps' `override` values, under their renamed names.
    overrides: Overrides,
    /// The accumulation's group: its uniform and the state it reads (empty without one).
    accumulation_entries: Vec<wgpu::BindGroupLayoutEntry>,
}

/// Where an accumulating chain reads the buffer's current state at its pixel.
#[derive(Clone, Copy, PartialEq)]
enum StateRead {
    /// The state texture.
    Texture,
    /// The state texture inside a rectangle, one texel's state outside it
    /// ([`crate::bounded::BoundedAccumulation`]): bindings 2 and 3 of the accumulation's group.
    Bounded,
    /// Nowhere (a zero state): for asking whether the rest of the chain reads the pixel.
    Nowhere,
}

/// The chain of `pass` (its steps after a head) as WGSL whose bindings are in `group`, and the
/// accumulation that takes its driver's input in, with its bindings in `group + 1`.
fn compose(plan: &Plan, pass: &FusedPass, shaders: &[PixelShader], accumulation: Option<(&PassAccumulation, StateRead)>, head_ports: usize, group: u32, targets: &[ResourceId]) -> Chain {
    let (accumulation, state_read) = accumulation.unzip();
    let chain = &pass.steps[usize::from(pass.rows_head)..];
    // Each step's library under names of its own (`NAME_k`), so that two steps of one kind have
    // two uniforms and never share a declaration.
    let mut wgsl = String::new();
    let mut functions = Vec::new();
    for (k, s) in shaders.iter().enumerate() {
        let (library, renamed) = instance(s, k);
        wgsl.push_str(&library);
        wgsl.push('\n');
        functions.push(renamed);
    }
    // The accumulation is one more step, `k` after the chain's, with a uniform of its own.
    let accumulation = accumulation.map(|a| PixelShader {
        library: a.library,
        function: a.function,
        params: Some(PixelParams { name: a.params.0, ty: a.params.1, bytes: Vec::new() }),
        overrides: a.overrides.clone(),
    });
    let mut accumulation_entries = Vec::new();
    let accumulation_function = accumulation.as_ref().map(|a| {
        let k = shaders.len();
        let (library, renamed) = instance(a, k);
        wgsl.push_str(&library);
        let (name, ty) = a.params.as_ref().map_or(("", ""), |p| (p.name, p.ty));
        let _ = writeln!(wgsl, "@group({}) @binding(0) var<uniform> {name}_{k}: {ty}_{k};", group + 1);
        let _ = writeln!(wgsl, "@group({}) @binding(1) var fused_accumulation_state: texture_2d<f32>;", group + 1);
        accumulation_entries.push(wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
            count: None,
        });
        accumulation_entries.push(texture_load_entry(1));
        if state_read == Some(StateRead::Bounded) {
            wgsl.push_str(&crate::bounded::state_at_wgsl(group + 1));
            accumulation_entries.extend(crate::bounded::state_at_entries());
        }
        renamed
    });
    let mut overrides = Overrides::new(shaders.iter().enumerate().flat_map(|(k, s)| s.overrides.iter().map(move |&(name, value)| (format!("{name}_{k}"), value))));
    if let Some(a) = &accumulation {
        let k = shaders.len();
        overrides.0.extend(a.overrides.iter().map(|&(name, value)| (format!("{name}_{k}"), value)));
    }
    let (mut entries, mut uniforms, mut images) = (Vec::new(), Vec::new(), Vec::<ResourceId>::new());
    let mut binding = 0u32;
    for (k, s) in shaders.iter().enumerate() {
        if let Some(p) = &s.params {
            let _ = writeln!(wgsl, "@group({group}) @binding({binding}) var<uniform> {}_{k}: {}_{k};", p.name, p.ty);
            entries.push(wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: NonZeroU64::new(p.bytes.len() as u64) },
                count: None,
            });
            uniforms.push(p.bytes.clone());
            binding += 1;
        }
    }
    // Where each value comes from: a head port, an earlier step, or an image read at the pixel.
    let head = pass.rows_head.then(|| &plan.steps[pass.steps[0]]);
    let mut value_of = |r: Option<ResourceId>, wgsl: &mut String| -> String {
        let Some(r) = r else { return "vec4<f32>(0.0)".into() };
        if let Some(port) = head.and_then(|h| h.outputs.iter().position(|o| *o == Some(r))) {
            return format!("h{port}");
        }
        if let Some(k) = chain.iter().position(|&s| plan.steps[s].outputs[0] == Some(r)) {
            return format!("v{k}");
        }
        let i = images.iter().position(|&x| x == r).unwrap_or_else(|| {
            let _ = writeln!(wgsl, "@group({group}) @binding({}) var fused_image{}: texture_2d<f32>;", binding + images.len() as u32, images.len());
            images.push(r);
            images.len() - 1
        });
        // An 8-bit texel as the CPU holds it (a device may widen it an ulp away from code / 255).
        format!("decode({}u, textureLoad(fused_image{i}, px, 0))", crate::format_code(plan.resources[r].format))
    };
    // Every value as its format stores it, as the CPU rounds each intermediate: what a later step
    // reads, and what is stored (which then converts nothing).
    let mut body = String::new();
    if let Some(h) = head {
        for (p, f) in h.formats.iter().enumerate() {
            let _ = writeln!(body, "    let h{p} = {};", stored(*f, &format!("g{p}")));
        }
    }
    for (k, &s) in chain.iter().enumerate() {
        let args: Vec<String> = plan.steps[s].inputs.iter().map(|&r| value_of(r, &mut wgsl)).collect();
        let call = format!("{}(px{})", functions[k], args.iter().map(|a| format!(", {a}")).collect::<String>());
        let _ = writeln!(body, "    let v{k} = {};", stored(plan.steps[s].formats[0], &call));
    }
    // What leaves the pass: a head port or a step's value, never an image; then the buffer's next
    // state from the driver's input.
    let mut outs: Vec<String> = targets.iter().map(|&r| value_of(Some(r), &mut String::new())).collect();
    if let (Some(function), Some(d)) = (&accumulation_function, pass.accumulates) {
        let input = value_of(plan.steps[d].inputs[0], &mut String::new());
        let state = match state_read {
            Some(StateRead::Bounded) => "fused_state_at(px)",
            Some(StateRead::Nowhere) => "vec4<f32>(0.0)",
            _ => "textureLoad(fused_accumulation_state, px, 0)",
        };
        outs.push(format!("{function}({input}, {state})"));
    }
    for i in 0..images.len() {
        entries.push(texture_load_entry(binding + i as u32));
    }
    wgsl.push_str("struct FusedOut {\n");
    for i in 0..outs.len() {
        let _ = writeln!(wgsl, "    @location({i}) o{i}: vec4<f32>,");
    }
    wgsl.push_str("}\n");
    let heads: String = (0..head_ports).map(|p| format!(", g{p}: vec4<f32>")).collect();
    let _ = writeln!(wgsl, "fn fused_chain(px: vec2<i32>{heads}) -> FusedOut {{");
    wgsl.push_str(&body);
    wgsl.push_str("    var out: FusedOut;\n");
    for (i, v) in outs.iter().enumerate() {
        let _ = writeln!(wgsl, "    out.o{i} = {v};");
    }
    wgsl.push_str("    return out;\n}\n");
    Chain { wgsl, entries, uniforms, images, overrides, accumulation_entries }
}

/// `value` as a resource of `format` holds it: rounded as the CPU stores it, the channels the
/// format lacks as a sampler reads them (green and blue 0, alpha 1).
fn stored(format: PixelFormat, value: &str) -> String {
    let rounded = match crate::format_code(format) {
        0 => value.to_owned(),
        code => format!("round_to({code}u, {value})"),
    };
    match format.channels() {
        4 => rounded,
        2 => format!("vec4<f32>(({rounded}).xy, 0.0, 1.0)"),
        _ => format!("vec4<f32>(({rounded}).x, 0.0, 0.0, 1.0)"),
    }
}

/// Step `k`'s library with every name it declares, and its uniform, renamed `NAME_k`; and the
/// renamed pixel function. Field accesses (`.name`) are left alone.
fn instance(shader: &PixelShader, k: usize) -> (String, String) {
    let mut declared: HashSet<&str> = HashSet::new();
    let mut words = shader.library.split(|c: char| !(c.is_alphanumeric() || c == '_')).filter(|w| !w.is_empty()).peekable();
    while let Some(w) = words.next() {
        if matches!(w, "fn" | "struct" | "const" | "override" | "alias")
            && let Some(&name) = words.peek()
        {
            declared.insert(name);
        }
    }
    if let Some(p) = &shader.params {
        declared.insert(p.name);
    }
    let mut out = String::with_capacity(shader.library.len() + 64);
    let mut rest = shader.library;
    while let Some(start) = rest.find(|c: char| c.is_alphabetic() || c == '_') {
        out.push_str(&rest[..start]);
        let word_len = rest[start..].find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len() - start);
        let word = &rest[start..start + word_len];
        // A comment is copied as it is.
        let in_comment = out.rsplit('\n').next().is_some_and(|line| line.contains("//"));
        let field = out.ends_with('.');
        out.push_str(word);
        if declared.contains(word) && !field && !in_comment {
            let _ = write!(out, "_{k}");
        }
        rest = &rest[start + word_len..];
    }
    out.push_str(rest);
    (out, format!("{}_{k}", shader.function))
}

impl GpuFused {
    /// Pipelines and bind groups of `pass` (one of [`gpu_passes`]), its images read from `view`.
    pub fn new<'v>(gpu: &GpuContext, plan: &Plan, pass: &FusedPass, nodes: &[Box<dyn GpuNode>], view: impl Fn(ResourceId) -> &'v wgpu::TextureView) -> Result<Self, NodeError> {
        let first = &plan.steps[pass.steps[0]].node;
        let chain_steps = &pass.steps[usize::from(pass.rows_head)..];
        let shaders: Vec<PixelShader> = chain_steps
            .iter()
            .map(|&s| nodes[s].pixel_shader().ok_or_else(|| NodeError::internal(&plan.steps[s].node, "no pixel function (gpu_passes checks)")))
            .collect::<Result<_, _>>()?;
        let targets = exported(plan, pass);
        let mut formats: Vec<Option<PixelFormat>> = targets.iter().map(|&r| Some(plan.resources[r].format)).collect();
        let driver = pass.accumulates;
        let accumulation = driver
            .map(|d| nodes[d].pass_accumulation().ok_or_else(|| NodeError::internal(&plan.steps[d].node, "no accumulation in a fused pass (gpu_passes checks)")))
            .transpose()?;
        formats.extend(accumulation.as_ref().map(|a| Some(a.format)));
        // Per state written, the group of `layout` with the uniform and the other state (and
        // where the pass is bounded, its region and texel; `texel`: for its texel pipeline).
        let accumulation_groups = |layout: &wgpu::BindGroupLayout, bounded: Option<&BoundedAccumulation>, texel: bool| -> Option<[wgpu::BindGroup; 2]> {
            let a = accumulation.as_ref()?;
            Some([0, 1].map(|written| {
                let state = match bounded {
                    Some(b) if texel => b.texel_state(written),
                    _ => &a.states[1 - written],
                };
                let mut entries = vec![
                    wgpu::BindGroupEntry { binding: 0, resource: a.uniforms.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(state) },
                ];
                entries.extend(bounded.into_iter().flat_map(|b| b.entries(written, texel)));
                gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(&format!("{first} fused accumulation")), layout, entries: &entries })
            }))
        };
        let with_accumulation = |mut groups: Vec<Vec<wgpu::BindGroupLayoutEntry>>, chain: &Chain| {
            if accumulation.is_some() {
                groups.push(chain.accumulation_entries.clone());
            }
            groups
        };
        let head: Option<ForwardHead> = pass.rows_head.then(|| nodes[pass.steps[0]].forward_head()).flatten();
        let head_ports = pass.rows_head.then(|| plan.steps[pass.steps[0]].outputs.len()).unwrap_or(0);
        let bind = |chain: &Chain, layout: &wgpu::BindGroupLayout| -> wgpu::BindGroup {
            let buffers: Vec<wgpu::Buffer> = chain.uniforms.iter().map(|u| gpu.upload_buffer(&format!("{first} fused parameters"), wgpu::BufferUsages::UNIFORM, u)).collect();
            let mut entries: Vec<wgpu::BindGroupEntry<'_>> =
                buffers.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
            for (i, &r) in chain.images.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry { binding: (buffers.len() + i) as u32, resource: wgpu::BindingResource::TextureView(view(r)) });
            }
            gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(&format!("{first} fused chain")), layout, entries: &entries })
        };
        let build = |source: &str, desc: &RenderPipelineDesc| {
            gpu.pipelines()
                .render(&gpu.device, &format!("{first} fused pass"), source, desc)
                .map_err(|e| NodeError::internal(first, format!("cannot build the fused pass's pipeline: {e}")))
        };
        let kind = match head {
            Some(head) => {
                // The background: the chain of an empty G-buffer where the depth is still 1.
                let empty: String = head.empty.iter().map(|e| format!(", {e}")).collect();
                let background_source = |far: &Chain| {
                    format!(
                        "{}\n{}\n{FAR_TRIANGLE}@fragment\nfn fs_fused_background(@builtin(position) position: vec4<f32>) -> FusedOut {{\n    return fused_chain(pixel_of(position){empty});\n}}\n",
                        crate::COMMON_WGSL, far.wgsl
                    )
                };
                // Bounded (bounded.rs): it writes only the buffer, and its background is the same
                // at every pixel but for the state it reads there.
                let bounded = match &accumulation {
                    Some(a) if targets.is_empty() => {
                        let far = compose(plan, pass, &shaders, Some((a, StateRead::Nowhere)), head_ports, 0, &targets);
                        (!crate::argument_use::reads_argument(&background_source(&far), "fused_chain", 0))
                            .then(|| BoundedAccumulation::new(gpu, first, plan.size, a.format))
                            .transpose()?
                    }
                    _ => None,
                };
                let state_read = if bounded.is_some() { StateRead::Bounded } else { StateRead::Texture };
                let accumulation_read = accumulation.as_ref().map(|a| (a, state_read));
                let chain = compose(plan, pass, &shaders, accumulation_read, head_ports, 1, &targets);
                let fields: String = head.fields.iter().map(|f| format!(", g.{f}")).collect();
                let source = format!(
                    "{}\n{}\n{}\n@fragment\nfn fs_fused_forward(in: {}, @builtin(front_facing) front_facing: bool) -> FusedOut {{\n    let g = {}(in, front_facing);\n    return fused_chain(pixel_of(in.{}){fields});\n}}\n",
                    crate::COMMON_WGSL, head.module, chain.wgsl, head.varyings, head.values, head.position
                );
                let pipelines = head
                    .variants
                    .iter()
                    .map(|v| {
                        let mut overrides = v.overrides.clone();
                        overrides.0.extend(chain.overrides.0.iter().cloned());
                        build(
                            &source,
                            &RenderPipelineDesc {
                                vertex_entry: head.vertex_entry.into(),
                                fragment_entry: "fs_fused_forward".into(),
                                vertex_buffers: head.vertex_buffers.clone(),
                                bind_groups: with_accumulation(vec![head.group0.clone(), chain.entries.clone()], &chain),
                                targets: formats.clone(),
                                blends: Vec::new(),
                                primitive: v.primitive,
                                depth_stencil: Some(head.depth_stencil.clone()),
                                overrides,
                            },
                        )
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                // Every variant has the same layouts (the head's group 0, the chain's group 1).
                let layouts = &pipelines.first().ok_or_else(|| NodeError::internal(first, "a forward head with no pipelines"))?.bind_group_layouts;
                let chain_group = bind(&chain, &layouts[1]);
                let groups = layouts.get(2).and_then(|l| accumulation_groups(l, bounded.as_ref(), false));

                let far = compose(plan, pass, &shaders, accumulation_read, head_ports, 0, &targets);
                let source = background_source(&far);
                let depth = wgpu::DepthStencilState {
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::Equal),
                    ..head.depth_stencil.clone()
                };
                let background_desc = |depth_stencil: Option<wgpu::DepthStencilState>| RenderPipelineDesc {
                    vertex_entry: "vs_fused_far".into(),
                    fragment_entry: "fs_fused_background".into(),
                    vertex_buffers: Vec::new(),
                    bind_groups: with_accumulation(vec![far.entries.clone()], &far),
                    targets: formats.clone(),
                    blends: Vec::new(),
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil,
                    overrides: far.overrides.clone(),
                };
                // An accumulating chain reads the buffer's state at the pixel, so it is never uniform.
                let (background, background_groups, bounded) = if crate::argument_use::reads_argument(&source, "fused_chain", 0) {
                    let background = build(&source, &background_desc(Some(depth)))?;
                    let chain = bind(&far, &background.bind_group_layouts[0]);
                    let groups = background.bind_group_layouts.get(1).and_then(|l| accumulation_groups(l, bounded.as_ref(), false));
                    // A bounded pass's texel: the same chain into one texel, with no depth test.
                    let bounded = match bounded {
                        Some(b) => {
                            let texel = build(&source, &background_desc(None))?;
                            let chain = bind(&far, &texel.bind_group_layouts[0]);
                            let groups = texel.bind_group_layouts.get(1).and_then(|l| accumulation_groups(l, Some(&b), true));
                            let groups = groups.ok_or_else(|| NodeError::internal(first, "a bounded pass's texel pipeline has no accumulation group"))?;
                            Some((b, TexelPass { pipeline: texel.pipeline, chain, groups }))
                        }
                        None => None,
                    };
                    (Background::PerPixel { pipeline: background.pipeline, chain }, groups, bounded)
                } else {
                    let texel = build(&source, &background_desc(None))?;
                    let chain = bind(&far, &texel.bind_group_layouts[0]);
                    let target_formats: Vec<PixelFormat> = formats.iter().flatten().copied().collect();
                    (Background::Uniform(uniform_background(gpu, first, &texel.pipeline, &chain, &target_formats)?), None, None)
                };
                let kind = Kind::Forward { pipelines: pipelines.into_iter().map(|p| p.pipeline).collect(), chain: chain_group, background };
                (kind, groups, background_groups, bounded)
            }
            None => {
                let chain = compose(plan, pass, &shaders, accumulation.as_ref().map(|a| (a, StateRead::Texture)), 0, 0, &targets);
                let source = format!(
                    "{}\n{}\n@fragment\nfn fs_fused(@builtin(position) position: vec4<f32>) -> FusedOut {{\n    return fused_chain(pixel_of(position));\n}}\n",
                    crate::COMMON_WGSL, chain.wgsl
                );
                let pipeline = build(
                    &source,
                    &RenderPipelineDesc {
                        vertex_entry: "vs_fullscreen".into(),
                        fragment_entry: "fs_fused".into(),
                        vertex_buffers: Vec::new(),
                        bind_groups: with_accumulation(vec![chain.entries.clone()], &chain),
                        targets: formats.clone(),
                        blends: Vec::new(),
                        primitive: wgpu::PrimitiveState::default(),
                        depth_stencil: None,
                        overrides: chain.overrides.clone(),
                    },
                )?;
                let chain_group = bind(&chain, &pipeline.bind_group_layouts[0]);
                let groups = pipeline.bind_group_layouts.get(1).and_then(|l| accumulation_groups(l, None, false));
                (Kind::Fullscreen { pipeline: pipeline.pipeline, chain: chain_group }, groups, None, None)
            }
        };
        let (kind, groups, background_groups, bounded) = kind;
        let accumulation = match (driver, accumulation, groups) {
            (Some(driver), Some(a), Some(groups)) => Some(Accumulation { driver, states: a.states, groups, background_groups, bounded }),
            (None, ..) => None,
            _ => return Err(NodeError::internal(first, "the fused pass's accumulation has no bind group layout")),
        };
        Ok(Self { steps: pass.steps.clone(), targets, kind, accumulation })
    }

    /// After the driver's last subframe, which wrote state `written`: where the pass is bounded,
    /// the state outside its region.
    pub fn finish_taking_in(&self, encoder: &mut wgpu::CommandEncoder, written: usize) {
        if let Some(a) = &self.accumulation
            && let Some((b, _)) = &a.bounded
        {
            b.fill_outside(encoder, written, &a.states[written]);
        }
    }

    /// The driver this pass takes subframes in for, if it does.
    pub fn accumulates(&self) -> Option<usize> {
        self.accumulation.as_ref().map(|a| a.driver)
    }

    /// Records the pass into `pass.encoder`; `pass` is its first step's (the head's, if any),
    /// its outputs the views of [`Self::targets`]. A pass that [`accumulates`](Self::accumulates)
    /// writes state `written` of the driver's buffer (from [`GpuNode::take_in_pass`]).
    pub fn record(&self, node: &mut dyn GpuNode, pass: &mut GpuPass<'_>, written: Option<usize>) -> Result<(), NodeError> {
        let mut targets: Vec<&wgpu::TextureView> = pass.outputs.iter().flatten().copied().collect();
        let state = match (&self.accumulation, written) {
            (None, _) => None,
            (Some(a), Some(w)) if w < 2 => {
                targets.push(&a.states[w]);
                Some((a, w))
            }
            (Some(_), _) => return Err(NodeError::internal(&pass.step.node, "a fused pass that accumulates ran with no subframe taken in")),
        };
        match &self.kind {
            Kind::Forward { pipelines, chain, background } => {
                let mut groups = vec![chain];
                let (background, mut background_groups, clear) = match background {
                    Background::PerPixel { pipeline, chain } => (Some(pipeline), vec![chain], &[][..]),
                    Background::Uniform(clear) => (None, Vec::new(), &clear[..]),
                };
                if let Some((a, w)) = state {
                    groups.push(&a.groups[w]);
                    background_groups.extend(a.background_groups.as_ref().map(|g| &g[w]));
                }
                let bounded = state.and_then(|(a, w)| a.bounded.as_ref().map(|b| (b, w)));
                let background_within = bounded.map(|((b, _), _)| b.begin_subframe(&pass.gpu.queue, node.forward_bounds(pass.subframe)));
                node.draw_forward(pass, &ForwardDraw { pipelines, groups, background, background_groups, background_within, clear, targets })?;
                if let (Some(((b, texel), w)), Some(drawn)) = (bounded, background_within) {
                    b.end_subframe(pass.encoder, texel, w, drawn);
                }
                Ok(())
            }
            Kind::Fullscreen { pipeline, chain } => {
                let mut groups = vec![chain];
                groups.extend(state.map(|(a, w)| &a.groups[w]));
                crate::draw_fullscreen(pass.encoder, "mirage fused pass", pipeline, &groups, &targets);
                Ok(())
            }
        }
    }
}

/// The value of a uniform background at any pixel, for each target (`formats`): `pipeline` with
/// `chain` drawn into one texel per target, read back as each format stores it (an 8-bit code is
/// its exact value as a clear colour, f16 and f32 values widen exactly), so that clearing to it
/// gives the bits drawing it would.
fn uniform_background(gpu: &GpuContext, first: &str, pipeline: &wgpu::RenderPipeline, chain: &wgpu::BindGroup, formats: &[PixelFormat]) -> Result<Vec<wgpu::Color>, NodeError> {
    let label = format!("{first} background texel");
    let textures: Vec<wgpu::Texture> = formats
        .iter()
        .map(|&f| {
            gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(&label),
                size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: crate::texture_format(f),
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        })
        .collect();
    let views: Vec<wgpu::TextureView> = textures.iter().map(|t| t.create_view(&Default::default())).collect();
    let readbacks: Vec<Readback> = formats.iter().enumerate().map(|(i, &f)| Readback::new(&gpu.device, &label, i, f, (1, 1))).collect();
    gpu.capture(first, || {
        let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(&label) });
        crate::draw_fullscreen(&mut encoder, &label, pipeline, &[chain], &views.iter().collect::<Vec<_>>());
        for (r, t) in readbacks.iter().zip(&textures) {
            r.encode_copy(&mut encoder, t);
        }
        crate::readback::submit_and_map(gpu, first, encoder, &readbacks)?;
        readbacks
            .iter()
            .map(|r| {
                let mut texel = StoredImage::new(r.format(), 1, 1);
                r.read_into(&mut texel).map_err(|e| NodeError::environment(first, e))?;
                let mut value = [[0.0f32; 4]];
                texel.read(0, &mut value);
                let [red, g, b, a] = value[0].map(f64::from);
                Ok(wgpu::Color { r: red, g, b, a })
            })
            .collect()
    })
}
