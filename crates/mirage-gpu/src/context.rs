//! The adapter, device and queue, and turning wgpu's errors into [`NodeError`]s.

use crate::pipeline::PipelineCache;
use mirage_core::PixelFormat;
use mirage_graph::NodeError;
use std::sync::{Arc, Mutex};

/// The device, queue and caches a GPU node is created against.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    /// Formats the adapter can render to (and so can hold a plan resource).
    renderable: Vec<PixelFormat>,
    pipelines: PipelineCache,
    errors: Arc<ErrorLog>,
}

/// Errors wgpu reports outside an error scope, and the reason the device was lost.
#[derive(Default)]
struct ErrorLog {
    uncaptured: Mutex<Vec<String>>,
    lost: Mutex<Option<String>>,
}

/// The wgpu texture format a plan's pixel format is stored in.
pub fn texture_format(format: PixelFormat) -> wgpu::TextureFormat {
    match format {
        PixelFormat::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
        PixelFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
        PixelFormat::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
        PixelFormat::R32Float => wgpu::TextureFormat::R32Float,
        PixelFormat::Rg32Float => wgpu::TextureFormat::Rg32Float,
        PixelFormat::Rg16Float => wgpu::TextureFormat::Rg16Float,
        PixelFormat::R16Float => wgpu::TextureFormat::R16Float,
        PixelFormat::R8Unorm => wgpu::TextureFormat::R8Unorm,
    }
}

impl GpuContext {
    /// Opens a headless device: Vulkan first (lavapipe where there is no GPU), then any backend.
    pub(crate) fn new() -> Result<Self, NodeError> {
        let adapter = request_adapter()?;
        let info = adapter.get_info();
        let adapter_limits = adapter.limits();
        // The WebGPU defaults where the adapter has them, downlevel ones where not; the largest
        // textures and buffers the adapter allows, since image size is the user's choice.
        let base = if wgpu::Limits::default().check_limits(&adapter_limits) {
            wgpu::Limits::default()
        } else {
            wgpu::Limits::downlevel_defaults()
        };
        // Every colour attachment the adapter allows, at full width: a G-buffer pass writes
        // eight Rgba32Float targets (128 bytes per sample, where WebGPU's default is 32).
        let required_limits = wgpu::Limits {
            max_buffer_size: adapter_limits.max_buffer_size,
            max_color_attachments: adapter_limits.max_color_attachments,
            max_color_attachment_bytes_per_sample: adapter_limits.max_color_attachment_bytes_per_sample,
            ..base.using_resolution(adapter_limits)
        };
        // The adapter's own format capabilities where it has them: 4× multisampled Rgba32Float
        // targets (MSAA G-buffers) are not in WebGPU's guaranteed set.
        // Timestamps written between passes, for `run_timed`, where the adapter has them (both
        // features together: `CommandEncoder::write_timestamp` needs the second).
        let timestamps = wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS;
        let timestamps = if adapter.features().contains(timestamps) { timestamps } else { wgpu::Features::empty() };
        let required_features = (adapter.features() & wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES) | timestamps;
        let desc = wgpu::DeviceDescriptor { label: Some("mirage"), required_limits, required_features, ..Default::default() };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| NodeError::environment("-", format!("cannot open the GPU device on {}: {e}", describe(&info))))?;

        // wgpu's default handler panics; record instead, and report at the next check.
        let errors = Arc::new(ErrorLog::default());
        let log = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| lock(&log.uncaptured).push(error_text(&e))));
        let log = errors.clone();
        device.set_device_lost_callback(move |reason, message| {
            if reason != wgpu::DeviceLostReason::Destroyed {
                *lock(&log.lost) = Some(format!("{reason:?}: {message}"));
            }
        });

        let renderable = PixelFormat::ALL
            .into_iter()
            .filter(|&f| {
                let usages = adapter.get_texture_format_features(texture_format(f)).allowed_usages;
                usages.contains(wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING)
            })
            .collect();
        Ok(Self { device, queue, info, renderable, pipelines: PipelineCache::default(), errors })
    }

    /// e.g. "llvmpipe (LLVM 15.0.6, 256 bits) via Vulkan".
    pub fn adapter_name(&self) -> String {
        describe(&self.info)
    }

    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The largest width or height of a texture on this device.
    pub fn max_dimension(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }

    /// Whether a resource of this format can be rendered to and read from.
    pub fn is_renderable(&self, format: PixelFormat) -> bool {
        self.renderable.contains(&format)
    }

    /// Whether commands can be timed on the GPU: timestamp queries written into command
    /// encoders, with a tick period to convert them.
    pub fn has_timestamp_queries(&self) -> bool {
        let needed = wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS;
        self.device.features().contains(needed) && self.queue.get_timestamp_period() > 0.0
    }

    pub fn pipelines(&self) -> &PipelineCache {
        &self.pipelines
    }

    /// Runs `f` inside error scopes and turns whatever wgpu reported into a [`NodeError`] for
    /// `node`: validation errors are bugs (internal), out-of-memory and driver errors are the
    /// machine's (environment). `f`'s own error wins, since it came first.
    pub fn capture<T>(&self, node: &str, f: impl FnOnce() -> Result<T, NodeError>) -> Result<T, NodeError> {
        let scopes = [wgpu::ErrorFilter::OutOfMemory, wgpu::ErrorFilter::Validation, wgpu::ErrorFilter::Internal]
            .map(|filter| self.device.push_error_scope(filter));
        let result = f();
        // Scopes pop innermost first.
        let mut reported = None;
        for scope in scopes.into_iter().rev() {
            if let Some(e) = pollster::block_on(scope.pop()) {
                reported.get_or_insert(e);
            }
        }
        let value = result?;
        if let Some(e) = reported {
            let text = error_text(&e);
            return Err(match e {
                wgpu::Error::Validation { .. } => NodeError::internal(node, format!("GPU validation error: {text}")),
                wgpu::Error::OutOfMemory { .. } => NodeError::environment(node, format!("the GPU is out of memory: {text}")),
                wgpu::Error::Internal { .. } => NodeError::environment(node, format!("GPU driver error: {text}")),
            });
        }
        self.check(node)?;
        Ok(value)
    }

    /// Fails if the device was lost or an error escaped every scope since the last check.
    pub fn check(&self, node: &str) -> Result<(), NodeError> {
        if let Some(reason) = lock(&self.errors.lost).clone() {
            return Err(NodeError::environment(node, format!("the GPU device was lost ({reason})")));
        }
        let errors = std::mem::take(&mut *lock(&self.errors.uncaptured));
        if !errors.is_empty() {
            return Err(NodeError::internal(node, format!("GPU error: {}", errors.join("; "))));
        }
        Ok(())
    }
}

fn request_adapter() -> Result<wgpu::Adapter, NodeError> {
    let mut tried = Vec::new();
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::all()] {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends,
            flags: wgpu::InstanceFlags::from_env_or_default(),
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let options = wgpu::RequestAdapterOptions { power_preference: wgpu::PowerPreference::HighPerformance, ..Default::default() };
        match pollster::block_on(instance.request_adapter(&options)) {
            Ok(adapter) => return Ok(adapter),
            Err(e) => tried.push(format!("{backends:?}: {e}")),
        }
    }
    Err(NodeError::environment(
        "-",
        format!(
            "no GPU adapter found ({}); on a machine without a GPU, install Mesa's Vulkan drivers for lavapipe \
             (Debian/Ubuntu: mesa-vulkan-drivers) or use the CPU backend",
            tried.join("; ")
        ),
    ))
}

/// The error with its causes (wgpu's description is often just "Validation Error").
pub(crate) fn error_text(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let line = s.to_string();
        if !text.contains(&line) {
            text = format!("{text}: {line}");
        }
        source = s.source();
    }
    text
}

fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} via {:?}", info.name, info.backend)
}

/// A poisoned lock only means another thread panicked while recording an error: keep going.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}
