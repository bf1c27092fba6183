//! `Blend`: the GPU's blend equation as an image-space node, colour and alpha set apart.

use crate::NodeKind;
use mirage_core::blend::{BlendState, Equation, Factor, Op};
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, Params, PortPattern, PortType, VariantSpec};
use std::sync::Arc;

pub fn blend_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "Blend",
        "The blend equation of a GPU's fixed-function blend, per component: out = op(src·S, dst·D), the factors S, D and the operation set for the colour (RGB) and for alpha apart. Factors: Zero 0, One 1, SrcColor s, OneMinusSrcColor 1 − s, DstColor d, OneMinusDstColor 1 − d, SrcAlpha s.a, OneMinusSrcAlpha 1 − s.a, DstAlpha d.a, OneMinusDstAlpha 1 − d.a, ConstantColor k, OneMinusConstantColor 1 − k, SrcAlphaSaturate min(s.a, 1 − d.a) (for alpha the colour factors read alpha, and SrcAlphaSaturate is 1). Operations: Add s·S + d·D, Subtract s·S − d·D, ReverseSubtract d·D − s·S, Min min(s, d), Max max(s, d) (Min and Max apply no factors). src and dst are the images as stored: premultiplied colour, as every colour port holds it, so src-over is colour and alpha (One, OneMinusSrcAlpha, Add), the default; the lecture's straight-alpha (SrcAlpha, OneMinusSrcAlpha) reads a premultiplied src as multiplied twice. As on a GPU, an Rgba8Unorm output clamps src, dst and the constant to [0, 1] before blending; the result is stored in the output's format (rounded), so a chain of Blends rounds after each, as blending into an 8-bit target does.",
    )
    .numbers("as the equation gives in f32: NaN propagates through the products and sums, ±∞ too (∞·0 is NaN); Min and Max of NaN and a number give the number (Rust's min and max; WGSL leaves it to the device, and lavapipe agrees); an Rgba8Unorm output clamps its inputs to [0, 1] first (NaN to 0)")
    .per_pixel()
    .input("src", PortPattern::COLOR, "the source: the incoming fragment's colour")
    .input("dst", PortPattern::COLOR, "the destination: what the target holds")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the blended colour")
    .param(crate::color_format_param());
    let spec = blend_params(spec);
    NodeKind { spec, cpu: Arc::new(super::blend_cpu::create), gpu: Arc::new(super::blend_gpu::create) }
}

/// The blend state's parameters (Blend's and TransparentPass's), read by [`BlendSettings::new`].
pub(crate) fn blend_params(spec: NodeSpec) -> NodeSpec {
    spec.param(factor_param("color_src", "One", "the source factor of R, G and B"))
        .param(factor_param("color_dst", "OneMinusSrcAlpha", "the destination factor of R, G and B"))
        .param(op_param("color_op", "the operation of R, G and B"))
        .param(factor_param("alpha_src", "One", "the source factor of alpha"))
        .param(factor_param("alpha_dst", "OneMinusSrcAlpha", "the destination factor of alpha"))
        .param(op_param("alpha_op", "the operation of alpha"))
        .param(ParamSpec::color("constant", [0.0, 0.0, 0.0, 0.0], "the blend constant (ConstantColor), as it is (not premultiplied)"))
}

fn factor_param(name: &'static str, default: &str, doc: &'static str) -> ParamSpec {
    ParamSpec::choice(name, default, FACTORS.iter().map(|(n, _)| VariantSpec::unit(n, "")).collect(), doc)
}

fn op_param(name: &'static str, doc: &'static str) -> ParamSpec {
    ParamSpec::choice(name, "Add", OPS.iter().map(|(n, _)| VariantSpec::unit(n, "")).collect(), doc)
}

const FACTORS: &Variants<Factor> = &[
    ("Zero", |_| Ok(Factor::Zero)),
    ("One", |_| Ok(Factor::One)),
    ("SrcColor", |_| Ok(Factor::SrcColor)),
    ("OneMinusSrcColor", |_| Ok(Factor::OneMinusSrcColor)),
    ("DstColor", |_| Ok(Factor::DstColor)),
    ("OneMinusDstColor", |_| Ok(Factor::OneMinusDstColor)),
    ("SrcAlpha", |_| Ok(Factor::SrcAlpha)),
    ("OneMinusSrcAlpha", |_| Ok(Factor::OneMinusSrcAlpha)),
    ("DstAlpha", |_| Ok(Factor::DstAlpha)),
    ("OneMinusDstAlpha", |_| Ok(Factor::OneMinusDstAlpha)),
    ("ConstantColor", |_| Ok(Factor::ConstantColor)),
    ("OneMinusConstantColor", |_| Ok(Factor::OneMinusConstantColor)),
    ("SrcAlphaSaturate", |_| Ok(Factor::SrcAlphaSaturate)),
];

const OPS: &Variants<Op> = &[("Add", |_| Ok(Op::Add)), ("Subtract", |_| Ok(Op::Subtract)), ("ReverseSubtract", |_| Ok(Op::ReverseSubtract)), ("Min", |_| Ok(Op::Min)), ("Max", |_| Ok(Op::Max))];

/// What a Blend step (or TransparentPass's blending) computes, for both backends: the state, and
/// whether the output is unorm (the inputs clamped first).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BlendSettings {
    pub state: BlendState,
    pub unorm: bool,
}

impl BlendSettings {
    pub fn new(params: &Params) -> Result<Self, ParamError> {
        let equation = |which: &str| -> Result<Equation, ParamError> {
            Ok(Equation { src: params.decode(&format!("{which}_src"), FACTORS)?, dst: params.decode(&format!("{which}_dst"), FACTORS)?, op: params.decode(&format!("{which}_op"), OPS)? })
        };
        let state = BlendState { color: equation("color")?, alpha: equation("alpha")?, constant: params.color("constant")? };
        let unorm = params.pixel_format()?.precision() == mirage_core::format::Precision::Unorm8;
        Ok(Self { state, unorm })
    }
}

/// A factor's code in blend.wgsl (its position in `Factor::ALL`).
pub(crate) fn factor_code(f: Factor) -> f64 {
    Factor::ALL.iter().position(|&x| x == f).unwrap_or(0) as f64
}

/// An operation's code in blend.wgsl (its position in `Op::ALL`).
pub(crate) fn op_code(o: Op) -> f64 {
    Op::ALL.iter().position(|&x| x == o).unwrap_or(0) as f64
}
