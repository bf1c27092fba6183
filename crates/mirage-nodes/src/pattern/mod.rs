//! `Pattern`: constant, gradient and checker images, so graphs and tests need no files.

mod cpu;
mod gpu;

#[cfg(test)]
pub(crate) use gpu::uniform_mirrors;

use crate::NodeKind;
use mirage_core::pattern::Pattern;
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, Params, PortType, VariantSpec};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new("Pattern", "A procedural image: constant, gradient or checker. Colours are straight alpha; the output is premultiplied.")
    .numbers("its parameters are finite in f32 (validated); a Gradient's endpoints are exact and every pixel finite up to ±3.4e38")
        .per_pixel()
        .output("out", PortType::COLOR, OutputFormat::FromParam, "the pattern")
        .param(ParamSpec::choice(
            "pattern",
            "Constant",
            vec![
                VariantSpec::with("Constant", "one colour everywhere", vec![ParamSpec::color("color", [0.5, 0.5, 0.5, 1.0], "")]),
                VariantSpec::with(
                    "Gradient",
                    "linear ramp between pixel centres of the first and last column (row)",
                    vec![
                        ParamSpec::color("from", [0.0, 0.0, 0.0, 1.0], "colour at the left (top)"),
                        ParamSpec::color("to", [1.0, 1.0, 1.0, 1.0], "colour at the right (bottom)"),
                        ParamSpec::choice(
                            "direction",
                            "Horizontal",
                            vec![VariantSpec::unit("Horizontal", "left to right"), VariantSpec::unit("Vertical", "top to bottom")],
                            "",
                        ),
                    ],
                ),
                VariantSpec::with(
                    "Checker",
                    "squares of `cell` pixels, `a` at the top-left",
                    vec![
                        ParamSpec::color("a", [1.0, 1.0, 1.0, 1.0], ""),
                        ParamSpec::color("b", [0.0, 0.0, 0.0, 1.0], ""),
                        ParamSpec::int("cell", 8, 1, 1 << 16, "square size in pixels"),
                    ],
                ),
            ],
            "what to draw",
        ))
        .param(crate::color_format_param());
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// The `pattern` variants the spec declares, each with the pattern it describes.
const PATTERNS: &Variants<Pattern> = &[
    ("Constant", |f| Ok(Pattern::Constant { color: f.color("color")? })),
    ("Gradient", |f| Ok(Pattern::Gradient { from: f.color("from")?, to: f.color("to")?, vertical: f.decode("direction", DIRECTIONS)? })),
    ("Checker", |f| Ok(Pattern::Checker { a: f.color("a")?, b: f.color("b")?, cell: f.int("cell")? as u32 })),
];

/// A gradient's `direction`: whether it runs top to bottom.
const DIRECTIONS: &Variants<bool> = &[("Horizontal", |_| Ok(false)), ("Vertical", |_| Ok(true))];

/// The pattern a step's parameters describe (shared by both backends).
pub(crate) fn pattern_of(params: &Params) -> Result<Pattern, ParamError> {
    params.decode("pattern", PATTERNS)
}
