//! A step's height field on the GPU: height.wgsl's `HeightParams` and the height file's texture
//! (a 1 × 1 texture stands in for a procedural height's).

use super::height::HeightSource;
use mirage_core::RgbaImage;
use mirage_gpu::{GpuContext, wgpu};

/// Mirrors `HeightParams` in height.wgsl; kind 3 is the file (bump.wgsl's `height_at`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct HeightUniform {
    kind: u32,
    a: u32,
    b: u32,
    c: u32,
    mortar: f32,
    bevel: f32,
    _pad: [f32; 2],
}

impl HeightUniform {
    fn new([kind, a, b, c]: [u32; 4], [mortar, bevel, ..]: [f32; 4]) -> Self {
        Self { kind, a, b, c, mortar, bevel, _pad: [0.0; 2] }
    }
}

/// height.wgsl's kind for a height file.
const FILE: u32 = 3;

pub(crate) struct HeightGpu {
    pub uniform: HeightUniform,
    pub map: wgpu::TextureView,
}

impl HeightGpu {
    pub fn new(gpu: &GpuContext, label: &str, source: &HeightSource) -> Self {
        match source {
            HeightSource::Procedural(h) => {
                let (words, floats) = h.gpu_words();
                Self { uniform: HeightUniform::new(words, floats), map: gpu.upload_image(label, &RgbaImage::filled(1, 1, [0.0; 4])) }
            }
            HeightSource::Map(image) => Self { uniform: HeightUniform::new([FILE, 0, 0, 0], [0.0; 4]), map: gpu.upload_image(label, image) },
        }
    }
}

#[cfg(test)]
impl crate::uniform_layout::Words for HeightUniform {
    fn words() -> Vec<crate::uniform_layout::Word> {
        crate::uniform_layout::rust_layout!(HeightUniform { kind, a, b, c, mortar, bevel, _pad }).words()
    }
}

/// `HeightParams` as the module `source` lays it out.
#[cfg(test)]
pub(crate) fn uniform_mirror(source: String) -> crate::uniform_layout::Mirror {
    crate::uniform_layout::Mirror { source, wgsl: "HeightParams", rust: crate::uniform_layout::rust_layout!(HeightUniform { kind, a, b, c, mortar, bevel, _pad }) }
}
