//! Reading an output texture back: texture → buffer with rows padded to 256 bytes, map, unpad,
//! convert to linear f32 RGBA. Buffers are made once per execution and reused every run.

use mirage_core::format::{Precision, widen};
use mirage_core::{PixelFormat, Rgba, RgbaImage};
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
pub(crate) type MapResult = (usize, usize, Result<(), wgpu::BufferAsyncError>);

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
    pub fn map(&self, index: usize, done: &mpsc::Sender<MapResult>) {
        for (b, band) in self.bands.iter().enumerate() {
            let done = done.clone();
            band.buffer.map_async(wgpu::MapMode::Read, .., move |r| {
                // The receiver outlives the poll that runs this; a send error cannot happen.
                let _ = done.send((index, b, r));
            });
        }
    }

    pub fn band_count(&self) -> usize {
        self.bands.len()
    }

    /// Converts the mapped bands into an image, then unmaps them for the next run.
    /// Decodes the mapped buffers into `image` (of the output's size) and unmaps them.
    pub fn read_into(&self, image: &mut RgbaImage) -> Result<(), String> {
        let w = self.size.0 as usize;
        let row_bytes = w * self.format.bytes_per_pixel() as usize;
        if image.size() != self.size {
            self.unmap();
            return Err(format!("output `{}` is {}×{}, not {}×{}", self.name, self.size.0, self.size.1, image.width(), image.height()));
        }
        let mut rows = image.rows_mut();
        let mut result = Ok(());
        for band in &self.bands {
            match band.buffer.get_mapped_range(..) {
                Ok(data) => {
                    for (src, dst) in data.chunks(self.padded_row as usize).zip(rows.by_ref().take(band.rows as usize)) {
                        decode_row(self.format, &src[..row_bytes], dst);
                    }
                }
                Err(e) => result = Err(format!("cannot read output `{}` back: {e}", self.name)),
            }
        }
        self.unmap();
        result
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

/// One row of texels (tightly packed, little-endian) to linear f32 RGBA, missing channels as
/// a sampler reads them ([`widen`]).
fn decode_row(format: PixelFormat, src: &[u8], dst: &mut [Rgba]) {
    let f32_at = |b: &[u8], i: usize| f32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]]);
    let f16_at = |b: &[u8], i: usize| half::f16::from_bits(u16::from_le_bytes([b[2 * i], b[2 * i + 1]])).to_f32();
    let channels = format.channels();
    let texels = src.chunks_exact(format.bytes_per_pixel() as usize);
    for (px, t) in dst.iter_mut().zip(texels) {
        let p: Rgba = std::array::from_fn(|i| match (i < channels, format.precision()) {
            (false, _) => 0.0,
            (true, Precision::F32) => f32_at(t, i),
            (true, Precision::F16) => f16_at(t, i),
            (true, Precision::Unorm8) => t[i] as f32 / 255.0,
        });
        *px = widen(channels, p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_decode_in_every_format() {
        let mut px = [[9.0; 4]; 2];
        let bytes: Vec<u8> = [0.5f32, -1.0, 2.0, 1.0, 0.0, 0.25, 3.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect();
        decode_row(PixelFormat::Rgba32Float, &bytes, &mut px);
        assert_eq!(px, [[0.5, -1.0, 2.0, 1.0], [0.0, 0.25, 3.0, 0.0]]);

        let halves: Vec<u8> = [1.0f32, 0.5, -2.0, 65504.0].iter().flat_map(|&f| half::f16::from_f32(f).to_bits().to_le_bytes()).collect();
        decode_row(PixelFormat::Rgba16Float, &halves, &mut px[..1]);
        assert_eq!(px[0], [1.0, 0.5, -2.0, 65504.0]);

        decode_row(PixelFormat::Rgba8Unorm, &[0, 255, 51, 128], &mut px[..1]);
        assert_eq!(px[0], [0.0, 1.0, 0.2, 128.0 / 255.0]);

        decode_row(PixelFormat::R32Float, &bytes[..8], &mut px);
        assert_eq!(px, [[0.5, 0.0, 0.0, 1.0], [-1.0, 0.0, 0.0, 1.0]]);
    }
}
