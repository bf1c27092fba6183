//! `Fog` composites colour towards a fog colour by a distance-dependent factor; `VertexFog`
//! is the classic per-vertex evaluation (f at the vertices, interpolated), feeding `Fog`.

mod cpu;
mod gpu;

#[cfg(test)]
pub(crate) use gpu::uniform_mirrors;

use crate::NodeKind;
use mirage_core::PixelFormat;
use mirage_core::fog::{FogMode, apply_fog, fog_factor};
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, Params, PortPattern, PortType, VariantSpec};
use std::sync::Arc;

fn mode_param() -> ParamSpec {
    let inf = f64::INFINITY;
    ParamSpec::choice(
        "mode",
        "Exp2",
        vec![
            VariantSpec::with(
                "Linear",
                "f = (end − d) / (end − start)",
                vec![
                    ParamSpec::float("start", 0.0, -inf, inf, "distance where fog begins"),
                    ParamSpec::float("end", 10.0, -inf, inf, "distance where fog is complete (≠ start)"),
                ],
            ),
            VariantSpec::with("Exp", "f = exp(−density · d)", vec![ParamSpec::float("density", 0.1, 0.0, inf, "")]),
            VariantSpec::with("Exp2", "f = exp(−(density · d)²), Gaussian", vec![ParamSpec::float("density", 0.1, 0.0, inf, "")]),
        ],
        "the fog function of distance d (f = 1: no fog)",
    )
}

fn distance_param() -> ParamSpec {
    ParamSpec::choice(
        "distance",
        "EyeZ",
        vec![VariantSpec::unit("EyeZ", "|z| in eye space (OpenGL's default)"), VariantSpec::unit("Radial", "distance from the eye")],
        "what d measures",
    )
}

/// The `mode` variants the spec declares.
const MODES: &Variants<FogMode> = &[
    ("Linear", |f| Ok(FogMode::Linear { start: f.float("start")?, end: f.float("end")? })),
    ("Exp", |f| Ok(FogMode::Exp { density: f.float("density")? })),
    ("Exp2", |f| Ok(FogMode::Exp2 { density: f.float("density")? })),
];

/// The `distance` variants: whether d is the distance from the eye (else |z|).
const DISTANCES: &Variants<bool> = &[("EyeZ", |_| Ok(false)), ("Radial", |_| Ok(true))];

/// The `background` variants: whether empty pixels become the fog colour.
const BACKGROUNDS: &Variants<bool> = &[("Fog", |_| Ok(true)), ("Keep", |_| Ok(false))];

/// Linear fog with start = end has no slope: an error naming both values.
fn check_mode(params: &Params) -> Result<(), (&'static str, String)> {
    if let FogMode::Linear { start, end } = params.decode("mode", MODES).map_err(|e| ("mode", e.to_string()))? {
        if start == end {
            return Err(("mode", format!("linear fog needs start ≠ end, but start = end = {start}")));
        }
        // f divides by end − start in f32: it must not overflow.
        if !(end - start).is_finite() {
            return Err(("mode", format!("linear fog's end − start ({end} − {start}) overflows a 32-bit float")));
        }
    }
    Ok(())
}

pub fn fog_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "Fog",
        "C' = f·Cs + (1 − f)·Cf per pixel, f from the distance in `depth` (or from `factor`, a VertexFog). Alpha is not fogged: premultiplied colour becomes f·Cs + (1 − f)·α·Cf. Pixels no object covers become the fog colour (background: Fog) or keep theirs (Keep).",
    )
    .numbers("f·C + (1 − f)·α·fog in f32: NaN and ±∞ in the colour propagate through f·C (∞·0 is NaN where f = 0); a NaN distance means no fog (f = 1); f is clamped to [0, 1]")
    .per_pixel()
    .input("color", PortPattern::COLOR, "the image to fog")
    .input("depth", PortPattern::Exactly(PortType::Depth), "a Raster's depth: eye z, distance, coverage")
    .optional_input("factor", PortPattern::Exactly(PortType::Scalar), "per-vertex fog factors (VertexFog); replaces `mode`")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the fogged image")
    .param(mode_param())
    .param(ParamSpec::color("fog_color", [0.7, 0.75, 0.8, 1.0], "Cf, linear RGB"))
    .param(distance_param())
    .param(ParamSpec::choice(
        "background",
        "Fog",
        vec![VariantSpec::unit("Fog", "empty pixels become the opaque fog colour"), VariantSpec::unit("Keep", "empty pixels keep their colour")],
        "what pixels with no geometry get",
    ))
    .param(crate::color_format_param())
    .reads_channels_by(|p, input| match input {
        // Coverage, and eye z or the eye distance (FogSettings::pixel).
        "depth" if p.decode("distance", DISTANCES).unwrap_or(true) => 0b1100,
        "depth" => 0b1010,
        "factor" => 0b0001,
        _ => 0b1111,
    })
    .check(check_mode);
    NodeKind { spec, cpu: Arc::new(cpu::create_fog), gpu: Arc::new(gpu::create_fog) }
}

pub fn vertex_fog_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "VertexFog",
        "The classic per-vertex fog: the fog factor f computed at each vertex from its distance and interpolated across triangles (perspective-correct), drawn like a Raster. Feed it to Fog's `factor`; r: f, 1 where nothing is drawn.",
    )
    .numbers("reads only the scene (finite by validation); a NaN distance means no fog (f = 1); f is clamped to [0, 1]")
    .writes_rows()
    .output("factor", PortType::Scalar, OutputFormat::Fixed(PixelFormat::R32Float), "the interpolated fog factor")
    .param(mode_param())
    .param(distance_param())
    .check(check_mode);
    let spec = crate::raster::per_vertex_scene_params(spec);
    NodeKind { spec, cpu: Arc::new(cpu::create_vertex_fog), gpu: Arc::new(gpu::create_vertex_fog) }
}

/// The fog function of distance both fog nodes declare (`mode` and `distance`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FogFunction {
    pub mode: FogMode,
    pub radial: bool,
}

impl FogFunction {
    pub fn new(params: &Params) -> Result<Self, ParamError> {
        Ok(Self { mode: params.decode("mode", MODES)?, radial: params.decode("distance", DISTANCES)? })
    }
}

/// What a Fog step computes, from its parameters (shared by both backends).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FogSettings {
    pub function: FogFunction,
    pub color: [f32; 3],
    pub fog_background: bool,
}

impl FogSettings {
    pub fn new(params: &Params) -> Result<Self, ParamError> {
        let c = params.color("fog_color")?;
        Ok(Self { function: FogFunction::new(params)?, color: [c[0], c[1], c[2]], fog_background: params.decode("background", BACKGROUNDS)? })
    }

    /// The distance a depth texel measures: eye z (g) or eye distance (b).
    pub fn distance(&self, depth: [f32; 4]) -> f32 {
        if self.function.radial { depth[2] } else { depth[1] }
    }

    /// One fogged pixel (mirrored by `fs_fog`); `factor` overrides the computed f.
    pub fn pixel(&self, color: [f32; 4], depth: [f32; 4], factor: Option<f32>) -> [f32; 4] {
        self.pixel_in(self.function.mode, color, depth, factor)
    }

    /// [`pixel`](Self::pixel) with the fog function `mode` (this fog's own): a loop that calls it
    /// with a mode of known kind computes no `match` per pixel.
    #[inline(always)]
    pub fn pixel_in(&self, mode: FogMode, color: [f32; 4], depth: [f32; 4], factor: Option<f32>) -> [f32; 4] {
        if depth[3] <= 0.0 {
            return if self.fog_background { [self.color[0], self.color[1], self.color[2], 1.0] } else { color };
        }
        let f = factor.unwrap_or_else(|| fog_factor(mode, self.distance(depth)));
        apply_fog(color, self.color, f)
    }
}
