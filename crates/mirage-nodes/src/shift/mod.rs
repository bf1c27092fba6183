//! `Shift`: its input moved by the subframe's image-space offset (bilinear, clamped at the
//! edges), so an Accumulate with `offset` filters by summing shifted copies.

mod cpu;
mod gpu;

#[cfg(test)]
pub(crate) use gpu::uniform_mirrors;

use crate::NodeKind;
use mirage_core::{ContextDims, Rgba, RgbaImage};
use mirage_graph::{NodeSpec, OutputFormat, PortPattern, PortType};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new("Shift", "Its input moved by the subframe context's image offset, in pixels (bilinear, clamped at the edges); reads the offset, so an Accumulate with `offset` re-runs it per subframe.")
    .numbers("bilinear a + (b − a)·t with a texel of weight 0 left out: at a whole-pixel offset the image moves as it is, NaN and ±∞ included; between texels they spread to their neighbours by IEEE arithmetic")
        .input("input", PortPattern::COLOR, "the image to move")
        .output("out", PortType::COLOR, OutputFormat::FromParam, "the moved image")
        .param(crate::color_format_param())
        .reads(ContextDims::OFFSET);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// The shifted image's pixel (x, y): the input at (x + 0.5 − dx, y + 0.5 − dy) (mirrored by `fs_shift`).
#[inline]
pub(crate) fn shifted(input: &RgbaImage, x: u32, y: u32, offset: [f32; 2]) -> Rgba {
    let (w, h) = (input.width() as f32, input.height() as f32);
    input.bilinear((x as f32 + 0.5 - offset[0]) / w, (y as f32 + 0.5 - offset[1]) / h)
}
