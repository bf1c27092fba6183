//! Compositing: `Mix` (linear interpolation), `Over` (Porter-Duff, premultiplied) and `Blend`
//! (the GPU's blend equation).

mod blend;
mod blend_cpu;
mod blend_gpu;

pub(crate) use blend::{BlendSettings, blend_params};
pub(crate) use blend_gpu::{SHADER as BLEND_SHADER, overrides as blend_overrides};
pub use blend::blend_kind;

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    blend_gpu::uniform_mirrors()
}

use crate::{NodeKind, PixelWgsl, pixel_node};
use mirage_core::composite::{mix, over};
use mirage_gpu::pixel_library;
use mirage_graph::{NodeSpec, OutputFormat, PortPattern, PortType};

/// mirage_core::composite's operators in WGSL.
const SHADER: &str = include_str!("../../../../shaders/composite.wgsl");

mirage_graph::node_params! {
    /// `Mix`'s parameters.
    pub struct MixParams {
        /// weight of b
        #[range(0.0, 1.0)]
        t: f32 = 0.5,
    }
}

mirage_graph::node_params! {
    /// `Over` has none.
    pub struct NoParams {}
}

pub fn mix_kind() -> NodeKind {
    let spec = NodeSpec::new("Mix", "Per-channel linear interpolation `a·(1 − t) + b·t` of premultiplied colour.")
        .numbers("a·(1 − t) + b·t in f32: NaN and ±∞ propagate; t = 0 gives a and t = 1 gives b exactly when the other is finite, however large")
        .input("a", PortPattern::COLOR, "at t = 0")
        .input("b", PortPattern::COLOR, "at t = 1")
        .output("out", PortType::COLOR, OutputFormat::FromParam, "the mix")
        .param(crate::color_format_param());
    pixel_node(spec, PixelWgsl { library: pixel_library(SHADER, "mix"), function: "mix_pixel" }, |p: &MixParams, [a, b]| mix(a, b, p.t))
}

pub fn over_kind() -> NodeKind {
    let spec = NodeSpec::new("Over", "Porter-Duff `src over dst` on premultiplied colour: `src + dst·(1 − src.a)`.")
        .numbers("src + dst·(1 − src.a) in f32: NaN and ±∞ propagate (an opaque src hides a finite dst exactly; ∞·0 is NaN)")
        .input("src", PortPattern::COLOR, "the layer in front")
        .input("dst", PortPattern::COLOR, "the layer behind")
        .output("out", PortType::COLOR, OutputFormat::FromParam, "the composite")
        .param(crate::color_format_param());
    pixel_node(spec, PixelWgsl { library: pixel_library(SHADER, "over"), function: "over_pixel" }, |_: &NoParams, [src, dst]| over(src, dst))
}
