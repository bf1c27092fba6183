//! Reading an output texture back: texture → buffer with rows padded to 256 bytes, map, unpad,
//! copy the texels into a `StoredImage` of the same format. Buffers are made once per execution
//! and reused every run.

use crate::GpuContext;
use mirage_core::{PixelFormat, StoredImage};
use mirage_graph::NodeError;
use std::sync::mpsc;

pub(crate) struct Readback {
    pub name: String,
    pub slot: usize,
    format: PixelFormat,
    size: (u32, u32),
    /// Bytes per row in the buffer (a multiple of `COPY_BYTES_PER_ROW_ALIGNMENT`).
    padded_row: u64,
    /// Row bands, each in its own buffer, so no buffer exceeds the device's `max_buffer_size`.
    bands: Vec<Band>,
}

struct Band {
    first_row: u32,
    rows: u32,
    buffer: wgpu::Buffer,
}

/// A band's map result, sent from wgpu's callback: (readback, band, ok).
type MapResult = (usize, usize, Result<(), wgpu::BufferAsyncError>);

/// Submits `encoder` (whose copies fill `readbacks`), maps every band of them and waits: then
/// each is mapped, ready for [`Readback::read_into`], or the error says why and none is (a
/// mapped buffer would fail the next map). `node` is blamed for a failure.
pub(crate) fn submit_and_map(gpu: &GpuContext, node: &str, encoder: wgpu::CommandEncoder, readbacks: &[Readback]) -> Result<(), NodeError> {
    gpu.queue.submit([encoder.finish()]);
    let (done, results) = mpsc::channel::<MapResult>();
    for (i, r) in readbacks.iter().enumerate() {
        r.map(i, &done);
    }
    gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| NodeError::environment(node, format!("waiting for the GPU failed: {e}")))?;
    let expected: usize = readbacks.iter().map(Readback::band_count).sum();
    let mapped: Vec<MapResult> = results.try_iter().collect();
    if let Some((i, _, Err(e))) = mapped.iter().find(|m| m.2.is_err()) {
        readbacks.iter().for_each(Readback::unmap);
        return Err(NodeError::environment(node, format!("cannot map output `{}`: {e}", readbacks[*i].name)));
    }
    if mapped.len() != expected {
        readbacks.iter().for_each(Readback::unmap);
        return Err(NodeError::internal(node, format!("{} of {expected} readback buffers were mapped", mapped.len())));
    }
    Ok(())
}

impl Readback {
    pub fn new(device: &wgpu::Device, name: &str, slot: usize, format: PixelFormat, size: (u32, u32)) -> Self {
        let padded_row = (size.0 as u64 * format.bytes_per_pixel()).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64);
        let rows_per_band = (device.limits().max_buffer_size / padded_row).clamp(1, size.1.max(1) as u64) as u32;
        let bands = (0..size.1)
            .step_by(rows_per_band as usize)
            .map(|first_row| {
                let rows = rows_per_band.min(size.1 - first_row);
                let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(&format!("mirage readback {name} rows {first_row}+{rows}")),
                    size: padded_row * rows as u64,
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                });
                Band { first_row, rows, buffer }
            })
            .collect();
        Self { name: name.to_owned(), slot, format, size, padded_row, bands }
    }

    pub fn encode_copy(&self, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        for band in &self.bands {
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: 0, y: band.first_row, z: 0 },
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &band.buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(self.padded_row as u32),
                        rows_per_image: Some(band.rows),
                    },
                },
                wgpu::Extent3d { width: self.size.0, height: band.rows, depth_or_array_layers: 1 },
            );
        }
    }

    /// Asks for every band to be mapped; results arrive on `done` during the device poll.
    fn map(&self, index: usize, done: &mpsc::Sender<MapResult>) {
        for (b, band) in self.bands.iter().enumerate() {
            let done = done.clone();
            band.buffer.map_async(wgpu::MapMode::Read, .., move |r| {
                // The receiver outlives the poll that runs this; a send error cannot happen.
                let _ = done.send((index, b, r));
            });
        }
    }

    fn band_count(&self) -> usize {
        self.bands.len()
    }

    /// Copies the mapped bands into `image` (of the output's format and size), then unmaps them
    /// for the next run.
    pub fn read_into(&self, image: &mut StoredImage) -> Result<(), String> {
        let w = self.size.0 as usize;
        let row_bytes = w * self.format.bytes_per_pixel() as usize;
        if image.size() != self.size || image.format() != self.format {
            self.unmap();
            return Err(format!("output `{}` is {}×{} {:?}, not {}×{} {:?}", self.name, self.size.0, self.size.1, self.format, image.width(), image.height(), image.format()));
        }
        let mut result = Ok(());
        for band in &self.bands {
            match band.buffer.get_mapped_range(..) {
                Ok(data) => {
                    for (row, src) in data.chunks(self.padded_row as usize).take(band.rows as usize).enumerate() {
                        image.write_texel_bytes((band.first_row as usize + row) * w, &src[..row_bytes]);
                    }
                }
                Err(e) => result = Err(format!("cannot read output `{}` back: {e}", self.name)),
            }
        }
        self.unmap();
        result
    }

    /// The output's format.
    pub fn format(&self) -> PixelFormat {
        self.format
    }

    /// The output's size.
    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    pub fn unmap(&self) {
        for band in &self.bands {
            band.buffer.unmap();
        }
    }
}
