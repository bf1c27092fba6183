//! A full-screen triangle with a fragment shader: the shape of every per-pixel technique.

use crate::pipeline::{LayoutKey, Overrides};
use crate::{GpuContext, GpuPass};
use mirage_core::PixelFormat;
use mirage_graph::NodeError;

/// One node's full-screen pass. The pipeline comes from the device's cache; the uniform buffer
/// is this instance's own, so nodes writing theirs before the frame's single submit never
/// collide.
///
/// Shader convention: `@group(0) @binding(0)` the uniform block (when `uniform_size > 0`),
/// then the inputs as `texture_2d<f32>` at bindings 1, 2, …, read with `textureLoad` at the
/// fragment's pixel (every resource has the plan's size). The vertex stage is common.wgsl's
/// `vs_fullscreen`.
pub struct FullscreenPass {
    label: String,
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniforms: Option<wgpu::Buffer>,
    uniform_size: u64,
    inputs: usize,
    /// The bind group of the views last drawn with: slots are fixed per execution, so this is
    /// built once, not per frame.
    bind_group: Option<(Vec<wgpu::TextureView>, wgpu::BindGroup)>,
}

impl FullscreenPass {
    /// `source` is the whole module (see [`crate::shader_source`]); `uniform_size` a multiple of
    /// 16 bytes (0 for none).
    pub fn new(
        gpu: &GpuContext,
        label: &str,
        source: &str,
        entry: &str,
        inputs: usize,
        uniform_size: u64,
        target: PixelFormat,
    ) -> Result<Self, NodeError> {
        Self::specialized(gpu, label, source, entry, inputs, uniform_size, target, &Overrides::default())
    }

    /// [`Self::new`] with values for the fragment stage's `override` declarations.
    #[allow(clippy::too_many_arguments)]
    pub fn specialized(
        gpu: &GpuContext,
        label: &str,
        source: &str,
        entry: &str,
        inputs: usize,
        uniform_size: u64,
        target: PixelFormat,
        overrides: &Overrides,
    ) -> Result<Self, NodeError> {
        if !uniform_size.is_multiple_of(16) {
            return Err(NodeError::internal(label, format!("uniform block of {uniform_size} bytes is not a multiple of 16")));
        }
        let key = LayoutKey { inputs: inputs as u32, uniform_size };
        let (pipeline, layout) = gpu
            .pipelines()
            .fullscreen(&gpu.device, label, source, entry, target, key, overrides)
            .map_err(|e| NodeError::internal(label, format!("cannot build the `{entry}` pipeline: {e}")))?;
        let uniforms = (uniform_size > 0).then(|| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: uniform_size,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        Ok(Self { label: label.to_owned(), pipeline, layout, uniforms, uniform_size, inputs, bind_group: None })
    }

    /// Records the draw into the frame's encoder; `uniforms` is uploaded before the submit.
    pub fn draw(
        &mut self,
        pass: &mut GpuPass<'_>,
        uniforms: &[u8],
        inputs: &[&wgpu::TextureView],
        target: &wgpu::TextureView,
    ) -> Result<(), NodeError> {
        if uniforms.len() as u64 != self.uniform_size || inputs.len() != self.inputs {
            return Err(NodeError::internal(
                &self.label,
                format!(
                    "draw with {} uniform bytes and {} inputs; the pass was built for {} and {}",
                    uniforms.len(),
                    inputs.len(),
                    self.uniform_size,
                    self.inputs
                ),
            ));
        }
        if let Some(buffer) = &self.uniforms {
            pass.gpu.queue.write_buffer(buffer, 0, uniforms);
        }
        let bind_group = self.bind_group(&pass.gpu.device, inputs);
        // The triangle covers every pixel: nothing to load.
        draw_fullscreen(pass.encoder, &self.label, &self.pipeline, &[&bind_group], &[target]);
        Ok(())
    }

    fn bind_group(&mut self, device: &wgpu::Device, inputs: &[&wgpu::TextureView]) -> wgpu::BindGroup {
        if let Some((views, group)) = &self.bind_group
            && views.iter().eq(inputs.iter().copied())
        {
            return group.clone();
        }
        let mut entries = Vec::with_capacity(inputs.len() + 1);
        if let Some(buffer) = &self.uniforms {
            entries.push(wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() });
        }
        for (i, view) in inputs.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry { binding: 1 + i as u32, resource: wgpu::BindingResource::TextureView(view) });
        }
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(&self.label), layout: &self.layout, entries: &entries });
        self.bind_group = Some((inputs.iter().map(|v| (*v).clone()).collect(), group.clone()));
        group
    }
}

/// Colour attachments for `views`, loaded and stored: for a pass that writes every pixel of its
/// targets, so their old contents are only overwritten. (A clear would write every byte once
/// more: on lavapipe it costs as much as the draw of a simple full-screen pass.)
pub fn overwritten_attachments<'a>(views: &[&'a wgpu::TextureView]) -> Vec<Option<wgpu::RenderPassColorAttachment<'a>>> {
    views
        .iter()
        .map(|view| Some(wgpu::RenderPassColorAttachment { view, depth_slice: None, resolve_target: None, ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store } }))
        .collect()
}

/// Colour attachments for `views`, each cleared to its value in `clear` (transparent past its
/// end) and stored.
pub fn attachments_cleared_to<'a>(views: &[&'a wgpu::TextureView], clear: &[wgpu::Color]) -> Vec<Option<wgpu::RenderPassColorAttachment<'a>>> {
    views
        .iter()
        .enumerate()
        .map(|(i, view)| {
            let color = clear.get(i).copied().unwrap_or(wgpu::Color::TRANSPARENT);
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(color), store: wgpu::StoreOp::Store },
            })
        })
        .collect()
}

/// Records one full-screen triangle with `pipeline` and `groups` (from group 0 on) into
/// `targets`, every pixel written.
pub fn draw_fullscreen(encoder: &mut wgpu::CommandEncoder, label: &str, pipeline: &wgpu::RenderPipeline, groups: &[&wgpu::BindGroup], targets: &[&wgpu::TextureView]) {
    let mut rpass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &overwritten_attachments(targets),
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    rpass.set_pipeline(pipeline);
    for (i, group) in groups.iter().enumerate() {
        rpass.set_bind_group(i as u32, *group, &[]);
    }
    rpass.draw(0..3, 0..1);
}
