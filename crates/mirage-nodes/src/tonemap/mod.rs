//! `Tonemap`: exposure in stops, a tone curve, and the sRGB encode for display.

mod cpu;
mod gpu;

#[cfg(test)]
pub(crate) use gpu::uniform_mirrors;

use crate::NodeKind;
use mirage_core::tonemap::{ToneCurve, exposure_scale};
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::types::{Alpha, Transfer};
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, Params, PortPattern, PortType, VariantSpec};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "Tonemap",
        "Exposure (2^stops), a tone curve on the colour channels, then sRGB encode. Takes premultiplied linear colour, gives sRGB-encoded colour with straight alpha, ready for an 8-bit file.",
    )
    .numbers("Linear: the sRGB encoding of max(c·2^exposure, 0): NaN and negatives 0, +∞ stays +∞, huge values finite (above 1 the encoder's pow differs between backends by a few ulps); Reinhard, Aces and PbrNeutral: NaN and negatives 0, huge values and +∞ 1; Agx: NaN 0, ±∞ as ±1e30, into [0, 1]")
    .per_pixel()
    .input("input", PortPattern::COLOR, "linear premultiplied colour")
    .output("out", PortType::Color { alpha: Alpha::Straight, transfer: Transfer::Srgb }, OutputFormat::FromParam, "display-encoded colour")
    .param(ParamSpec::float("exposure", 0.0, -32.0, 32.0, "exposure in stops"))
    .param(ParamSpec::choice(
        "curve",
        "Aces",
        vec![
            VariantSpec::unit("Linear", "no curve (values above 1 clip in 8-bit files)"),
            VariantSpec::unit("Reinhard", "c / (1 + c); NaN and negative c give 0, +∞ gives 1"),
            VariantSpec::unit("Aces", "Narkowicz's ACES filmic fit x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14), clamped to [0, 1]; NaN and negative x give 0, huge and +∞ give 1"),
            VariantSpec::unit("PbrNeutral", "the Khronos PBR Neutral tone mapper, on the colour as a whole: base colours in [0.08, 0.8] come out as they went in, less F90 = 0.04, brighter ones compress toward white without hue shifts; NaN and negatives 0, +∞ white"),
            VariantSpec::unit("Agx", "AgX as three.js ships it, on the colour as a whole: in Rec. 2020, a log2 encoding over 16.5 stops around middle grey, a sigmoid contrast curve, bright saturated colours desaturating toward white; into [0, 1]; NaN 0, ±∞ as ±1e30"),
        ],
        "tone curve",
    ))
    .param(crate::color_format_param());
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// The `curve` variants the spec declares.
const CURVES: &Variants<ToneCurve> = &[
    ("Linear", |_| Ok(ToneCurve::Linear)),
    ("Reinhard", |_| Ok(ToneCurve::Reinhard)),
    ("Aces", |_| Ok(ToneCurve::Aces)),
    ("PbrNeutral", |_| Ok(ToneCurve::PbrNeutral)),
    ("Agx", |_| Ok(ToneCurve::Agx)),
];

/// (exposure scale, curve) from a step's parameters, for both backends.
pub(crate) fn settings(params: &Params) -> Result<(f32, ToneCurve), ParamError> {
    Ok((exposure_scale(params.float("exposure")?), params.decode("curve", CURVES)?))
}
