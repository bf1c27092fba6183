//! Physical textures: one per slot of the plan, so resources that share a slot share memory.

use mirage_graph::Plan;

pub(crate) struct SlotTexture {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

pub(crate) struct TexturePool {
    slots: Vec<SlotTexture>,
}

impl TexturePool {
    pub fn new(device: &wgpu::Device, plan: &Plan) -> Self {
        let slots = plan
            .slots
            .iter()
            .enumerate()
            .map(|(i, slot)| {
                // A slot of fused intermediates is never written: the fused pass keeps them in
                // its shader. 1×1 stands in for it.
                let (width, height) = if slot.fused { (1, 1) } else { slot.size };
                let texture = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(&format!("mirage slot {i}")),
                    size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: crate::texture_format(slot.format),
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                        | wgpu::TextureUsages::TEXTURE_BINDING
                        | wgpu::TextureUsages::COPY_SRC
                        | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
                SlotTexture { texture, view }
            })
            .collect();
        Self { slots }
    }

    pub fn slot(&self, index: usize) -> &SlotTexture {
        &self.slots[index]
    }
}

impl crate::GpuContext {
    /// Uploads a host image once into a sampled Rgba32Float texture (row 0 at the top), for nodes
    /// whose data comes from the host (files, baked tables).
    pub fn upload_image(&self, label: &str, image: &mirage_core::RgbaImage) -> wgpu::TextureView {
        let (width, height) = image.size();
        let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let bytes_per_row = width * mirage_core::PixelFormat::Rgba32Float.bytes_per_pixel() as u32;
        self.queue.write_texture(
            texture.as_image_copy(),
            bytemuck::cast_slice(image.pixels()),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(bytes_per_row), rows_per_image: Some(height) },
            size,
        );
        texture.create_view(&wgpu::TextureViewDescriptor::default())
    }
}

impl crate::GpuContext {
    /// A texture of `format` and `size` that only its owner renders to and reads (a node's own
    /// state, never a plan resource).
    pub fn render_texture(&self, label: &str, (width, height): (u32, u32), format: mirage_core::PixelFormat) -> wgpu::TextureView {
        self.device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: crate::texture_format(format),
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&wgpu::TextureViewDescriptor::default())
    }

    /// A buffer holding `bytes` from creation (vertex, index or constant data uploaded once);
    /// wgpu pads its size to a multiple of 4 bytes.
    pub fn upload_buffer(&self, label: &str, usage: wgpu::BufferUsages, bytes: &[u8]) -> wgpu::Buffer {
        use wgpu::util::DeviceExt;
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: bytes, usage })
    }

    /// A depth attachment of `size` that only its owner renders to (never a plan resource).
    pub fn depth_texture(&self, label: &str, size: (u32, u32), format: wgpu::TextureFormat) -> wgpu::TextureView {
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: size.0.max(1), height: size.1.max(1), depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        texture.create_view(&wgpu::TextureViewDescriptor::default())
    }
}
