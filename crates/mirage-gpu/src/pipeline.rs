//! Shader modules, bind-group layouts and render pipelines, created once and shared by every
//! node instance and execution on the device.

use mirage_core::PixelFormat;
use std::collections::HashMap;
use std::num::NonZeroU64;
use std::sync::Mutex;

/// The binding shape of a full-screen pass: `@binding(0)` a uniform block of `uniform_size`
/// bytes (absent when 0), then `inputs` textures at bindings 1, 2, ….
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct LayoutKey {
    pub inputs: u32,
    pub uniform_size: u64,
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    module: wgpu::ShaderModule,
    entry: String,
    format: PixelFormat,
    layout: LayoutKey,
    overrides: Overrides,
}

/// Values for a pipeline's WGSL `override` declarations (specialisation constants), by
/// name. A node passes its parameters this way where its shader branches on them: a branch on
/// a constant compiles away, and a branch on a uniform costs every pixel on a software rasteriser
/// such as lavapipe (its fog-mode and texture-mode branches took a third of the fog scene's
/// forward pass).
#[derive(Clone, Debug, Default)]
pub struct Overrides(pub Vec<(String, f64)>);

impl Overrides {
    pub fn new<S: Into<String>>(values: impl IntoIterator<Item = (S, f64)>) -> Self {
        Overrides(values.into_iter().map(|(name, value)| (name.into(), value)).collect())
    }

    /// The pipeline constants: its targets' formats, then these.
    fn with_target_formats(&self, targets: &[Option<PixelFormat>]) -> Vec<(&str, f64)> {
        let mut constants = target_formats(targets);
        constants.extend(self.0.iter().map(|(name, value)| (name.as_str(), *value)));
        constants
    }
}

// Equal by bits: a cache key.
impl PartialEq for Overrides {
    fn eq(&self, other: &Self) -> bool {
        self.0.len() == other.0.len() && self.0.iter().zip(&other.0).all(|(a, b)| a.0 == b.0 && a.1.to_bits() == b.1.to_bits())
    }
}

impl Eq for Overrides {}

impl std::hash::Hash for Overrides {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        for (name, value) in &self.0 {
            name.hash(state);
            value.to_bits().hash(state);
        }
    }
}

/// How much the cache holds (for tests and reports).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CacheStats {
    pub modules: usize,
    pub layouts: usize,
    pub pipelines: usize,
}

#[derive(Default)]
pub struct PipelineCache {
    inner: Mutex<Inner>,
}

#[derive(Default)]
struct Inner {
    /// By full source text: two techniques never share a module by accident.
    modules: HashMap<String, wgpu::ShaderModule>,
    layouts: HashMap<LayoutKey, (wgpu::BindGroupLayout, wgpu::PipelineLayout)>,
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    /// Layouts and pipelines of [`RenderPipelineDesc`]s (vertex buffers, several targets, depth).
    render_layouts: HashMap<Vec<Vec<wgpu::BindGroupLayoutEntry>>, (Vec<wgpu::BindGroupLayout>, wgpu::PipelineLayout)>,
    /// By module, description and multisample count.
    render_pipelines: HashMap<(wgpu::ShaderModule, RenderPipelineDesc, u32), wgpu::RenderPipeline>,
}

/// A render pipeline of any shape (vertex buffers, several colour targets, a depth buffer), as
/// plain data: the cache key of [`PipelineCache::render`]. Shader entry points, bind-group layouts
/// and fixed-function state are all in it, so equal descriptions share one pipeline.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct RenderPipelineDesc {
    pub vertex_entry: String,
    pub fragment_entry: String,
    pub vertex_buffers: Vec<VertexBufferDesc>,
    /// The entries of each bind group, by group index.
    pub bind_groups: Vec<Vec<wgpu::BindGroupLayoutEntry>>,
    /// One colour target per fragment output location, in order (all channels); `None` where
    /// nothing is attached (a culled output: the shader's value there is discarded).
    pub targets: Vec<Option<PixelFormat>>,
    /// The fixed-function blend of each target, by index (missing or `None`: the fragment
    /// replaces the texel).
    pub blends: Vec<Option<wgpu::BlendState>>,
    pub primitive: wgpu::PrimitiveState,
    pub depth_stencil: Option<wgpu::DepthStencilState>,
    /// The fragment stage's `override` values besides the targets' `TARGET_FORMAT_i`.
    pub overrides: Overrides,
}

/// One vertex buffer's layout (an owned `wgpu::VertexBufferLayout`).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct VertexBufferDesc {
    pub array_stride: u64,
    pub step_mode: wgpu::VertexStepMode,
    pub attributes: Vec<wgpu::VertexAttribute>,
}

/// A cached render pipeline and the layouts of its bind groups (by group index).
#[derive(Clone, Debug)]
pub struct CachedPipeline {
    pub pipeline: wgpu::RenderPipeline,
    pub bind_group_layouts: Vec<wgpu::BindGroupLayout>,
}

impl PipelineCache {
    pub fn stats(&self) -> CacheStats {
        let inner = self.lock();
        CacheStats {
            modules: inner.modules.len(),
            layouts: inner.layouts.len() + inner.render_layouts.len(),
            pipelines: inner.pipelines.len() + inner.render_pipelines.len(),
        }
    }

    /// The render pipeline for (module source, `desc`), created on first use. A failure (a
    /// shader that does not compile, a state the device rejects) is not cached.
    pub fn render(&self, device: &wgpu::Device, label: &str, source: &str, desc: &RenderPipelineDesc) -> Result<CachedPipeline, String> {
        self.render_multisampled(device, label, source, desc, 1)
    }

    /// [`Self::render`] for targets of `samples` samples per pixel (1: single-sampled); the
    /// count is part of the cache key.
    pub fn render_multisampled(
        &self,
        device: &wgpu::Device,
        label: &str,
        source: &str,
        desc: &RenderPipelineDesc,
        samples: u32,
    ) -> Result<CachedPipeline, String> {
        let mut inner = self.lock();
        let module = inner.module(device, label, source)?;
        let (bind_group_layouts, pipeline_layout) = match inner.render_layouts.get(&desc.bind_groups) {
            Some(l) => l.clone(),
            None => {
                let l = validated(device, || {
                    let groups: Vec<wgpu::BindGroupLayout> = desc
                        .bind_groups
                        .iter()
                        .enumerate()
                        .map(|(i, entries)| {
                            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(&format!("{label} group {i}")), entries })
                        })
                        .collect();
                    let refs: Vec<Option<&wgpu::BindGroupLayout>> = groups.iter().map(Some).collect();
                    let layout =
                        device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some(label), bind_group_layouts: &refs, immediate_size: 0 });
                    (groups, layout)
                })?;
                inner.render_layouts.insert(desc.bind_groups.clone(), l.clone());
                l
            }
        };
        let key = (module, desc.clone(), samples);
        if let Some(p) = inner.render_pipelines.get(&key) {
            return Ok(CachedPipeline { pipeline: p.clone(), bind_group_layouts });
        }
        let buffers: Vec<Option<wgpu::VertexBufferLayout<'_>>> = desc
            .vertex_buffers
            .iter()
            .map(|b| Some(wgpu::VertexBufferLayout { array_stride: b.array_stride, step_mode: b.step_mode, attributes: &b.attributes }))
            .collect();
        let targets: Vec<Option<wgpu::ColorTargetState>> = desc
            .targets
            .iter()
            .enumerate()
            .map(|(i, f)| f.map(|f| wgpu::ColorTargetState { format: crate::texture_format(f), blend: desc.blends.get(i).copied().flatten(), write_mask: wgpu::ColorWrites::ALL }))
            .collect();
        // The same constants for both stages: a per-vertex node computes in its vertex stage
        // what another computes per fragment (Gouraud's lighting).
        let constants = desc.overrides.with_target_formats(&desc.targets);
        let pipeline = validated(device, || {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &key.0,
                    entry_point: Some(&desc.vertex_entry),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                    buffers: &buffers,
                },
                primitive: desc.primitive,
                depth_stencil: desc.depth_stencil.clone(),
                multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
                fragment: Some(wgpu::FragmentState {
                    module: &key.0,
                    entry_point: Some(&desc.fragment_entry),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                    targets: &targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        })?;
        inner.render_pipelines.insert(key, pipeline.clone());
        Ok(CachedPipeline { pipeline, bind_group_layouts })
    }

    /// The full-screen pipeline for (module source, fragment entry, target format, layout,
    /// overrides) and its bind-group layout. A failure (a shader that does not compile) is not
    /// cached.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn fullscreen(
        &self,
        device: &wgpu::Device,
        label: &str,
        source: &str,
        entry: &str,
        format: PixelFormat,
        layout: LayoutKey,
        overrides: &Overrides,
    ) -> Result<(wgpu::RenderPipeline, wgpu::BindGroupLayout), String> {
        let mut inner = self.lock();
        let module = inner.module(device, label, source)?;
        let (bind_layout, pipeline_layout) = match inner.layouts.get(&layout) {
            Some(l) => l.clone(),
            None => {
                let l = validated(device, || create_layout(device, layout))?;
                inner.layouts.insert(layout, l.clone());
                l
            }
        };
        let key = PipelineKey { module, entry: entry.to_owned(), format, layout, overrides: overrides.clone() };
        if let Some(p) = inner.pipelines.get(&key) {
            return Ok((p.clone(), bind_layout));
        }
        let pipeline = validated(device, || {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &key.module,
                    entry_point: Some("vs_fullscreen"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &key.module,
                    entry_point: Some(entry),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &overrides.with_target_formats(&[Some(format)]), ..Default::default() },
                    targets: &[Some(wgpu::ColorTargetState {
                        format: crate::texture_format(format),
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        })?;
        inner.pipelines.insert(key, pipeline.clone());
        Ok((pipeline, bind_layout))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        // The maps stay consistent even if a holder panicked: entries are inserted whole.
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Inner {
    /// The module of `source`, compiled on first use.
    fn module(&mut self, device: &wgpu::Device, label: &str, source: &str) -> Result<wgpu::ShaderModule, String> {
        if let Some(m) = self.modules.get(source) {
            return Ok(m.clone());
        }
        let m = validated(device, || {
            device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(label), source: wgpu::ShaderSource::Wgsl(source.into()) })
        })?;
        self.modules.insert(source.to_owned(), m.clone());
        Ok(m)
    }
}

fn create_layout(device: &wgpu::Device, key: LayoutKey) -> (wgpu::BindGroupLayout, wgpu::PipelineLayout) {
    let mut entries = Vec::with_capacity(key.inputs as usize + 1);
    if let Some(size) = NonZeroU64::new(key.uniform_size) {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: Some(size) },
            count: None,
        });
    }
    entries.extend((0..key.inputs).map(|i| texture_load_entry(1 + i)));
    let label = format!("mirage fullscreen {}in {}B", key.inputs, key.uniform_size);
    let bind = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(&label), entries: &entries });
    let pipeline = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(&label),
        bind_group_layouts: &[Some(&bind)],
        immediate_size: 0,
    });
    (bind, pipeline)
}

/// Runs a creation call in a validation scope, so a broken shader is an error, not a cache entry.
fn validated<T>(device: &wgpu::Device, create: impl FnOnce() -> T) -> Result<T, String> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let value = create();
    match pollster::block_on(scope.pop()) {
        None => Ok(value),
        Some(e) => Err(crate::context::error_text(&e)),
    }
}

/// A fragment-stage 2D float texture read with `textureLoad`: no sampler, so Rgba32Float needs
/// no FLOAT32_FILTERABLE, and filtering (where a node wants it) is the CPU's arithmetic in WGSL.
pub fn texture_load_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// The format code (common.wgsl's `round_to`) of each target, as the fragment stage's
/// `TARGET_FORMAT_i` overrides: by them a pass rounds what it stores as the CPU does.
pub(crate) fn target_formats(targets: &[Option<PixelFormat>]) -> Vec<(&'static str, f64)> {
    const NAMES: [&str; 8] = ["TARGET_FORMAT_0", "TARGET_FORMAT_1", "TARGET_FORMAT_2", "TARGET_FORMAT_3", "TARGET_FORMAT_4", "TARGET_FORMAT_5", "TARGET_FORMAT_6", "TARGET_FORMAT_7"];
    NAMES.iter().zip(targets).filter_map(|(&name, f)| Some((name, crate::format_code((*f)?) as f64))).collect()
}
