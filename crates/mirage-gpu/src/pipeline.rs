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
}

impl PipelineCache {
    pub fn stats(&self) -> CacheStats {
        let inner = self.lock();
        CacheStats { modules: inner.modules.len(), layouts: inner.layouts.len(), pipelines: inner.pipelines.len() }
    }

    /// The full-screen pipeline for (module source, fragment entry, target format, layout) and
    /// its bind-group layout. A failure (a shader that does not compile) is not cached.
    pub(crate) fn fullscreen(
        &self,
        device: &wgpu::Device,
        label: &str,
        source: &str,
        entry: &str,
        format: PixelFormat,
        layout: LayoutKey,
    ) -> Result<(wgpu::RenderPipeline, wgpu::BindGroupLayout), String> {
        let mut inner = self.lock();
        let module = match inner.modules.get(source) {
            Some(m) => m.clone(),
            None => {
                let m = validated(device, || {
                    device.create_shader_module(wgpu::ShaderModuleDescriptor {
                        label: Some(label),
                        source: wgpu::ShaderSource::Wgsl(source.into()),
                    })
                })?;
                inner.modules.insert(source.to_owned(), m.clone());
                m
            }
        };
        let (bind_layout, pipeline_layout) = match inner.layouts.get(&layout) {
            Some(l) => l.clone(),
            None => {
                let l = validated(device, || create_layout(device, layout))?;
                inner.layouts.insert(layout, l.clone());
                l
            }
        };
        let key = PipelineKey { module, entry: entry.to_owned(), format, layout };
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
                    compilation_options: Default::default(),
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
    for i in 0..key.inputs {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 1 + i,
            visibility: wgpu::ShaderStages::FRAGMENT,
            // Read with textureLoad: no sampler, so Rgba32Float needs no FLOAT32_FILTERABLE.
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        });
    }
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
