//! Compositing: `Mix` (linear interpolation), `Over` (Porter-Duff, premultiplied) and `Blend`
//! (the GPU's blend equation).

mod blend;
mod blend_cpu;
mod blend_gpu;
mod cpu;
mod gpu;

pub(crate) use blend::{BlendSettings, blend_params};
pub(crate) use blend_gpu::{SHADER as BLEND_SHADER, overrides as blend_overrides};
pub use blend::blend_kind;

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    [gpu::uniform_mirrors(), blend_gpu::uniform_mirrors()].into_iter().flatten().collect()
}

use crate::NodeKind;
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, PortPattern, PortType};
use std::sync::Arc;

pub fn mix_kind() -> NodeKind {
    let spec = NodeSpec::new("Mix", "Per-channel linear interpolation `a·(1 − t) + b·t` of premultiplied colour.")
    .numbers("a·(1 − t) + b·t in f32: NaN and ±∞ propagate; t = 0 gives a and t = 1 gives b exactly when the other is finite, however large")
        .per_pixel()
        .input("a", PortPattern::COLOR, "at t = 0")
        .input("b", PortPattern::COLOR, "at t = 1")
        .output("out", PortType::COLOR, OutputFormat::FromParam, "the mix")
        .param(ParamSpec::float("t", 0.5, 0.0, 1.0, "weight of b"))
        .param(crate::color_format_param());
    NodeKind { spec, cpu: Arc::new(cpu::create_mix), gpu: Arc::new(gpu::create_mix) }
}

pub fn over_kind() -> NodeKind {
    let spec = NodeSpec::new("Over", "Porter-Duff `src over dst` on premultiplied colour: `src + dst·(1 − src.a)`.")
    .numbers("src + dst·(1 − src.a) in f32: NaN and ±∞ propagate (an opaque src hides a finite dst exactly; ∞·0 is NaN)")
        .per_pixel()
        .input("src", PortPattern::COLOR, "the layer in front")
        .input("dst", PortPattern::COLOR, "the layer behind")
        .output("out", PortType::COLOR, OutputFormat::FromParam, "the composite")
        .param(crate::color_format_param());
    NodeKind { spec, cpu: Arc::new(cpu::create_over), gpu: Arc::new(gpu::create_over) }
}
