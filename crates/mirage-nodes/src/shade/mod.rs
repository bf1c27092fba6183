//! `Shade`: unlit or Lambert shading of a G-buffer with the scene's lights, so a raster graph
//! makes a picture.

mod cpu;
mod gpu;

#[cfg(test)]
pub(crate) use gpu::uniform_mirrors;

use crate::NodeKind;
use glam::Vec3;
use mirage_core::shading::lambert;
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, Params, PortPattern, PortType, VariantSpec};
use mirage_scene::{Light, Scene};
use std::sync::Arc;

/// At most this many lights reach the GPU's uniform block (more is an error, not a silent cut).
pub const MAX_LIGHTS: usize = 16;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "Shade",
        "Shades a G-buffer: Unlit (the albedo) or Lambert (albedo × (ambient + Σ lights · max(0, n·l) · falloff)). Pixels no object covers get `background` (straight alpha).",
    )
    .numbers("reads only a Raster's G-buffer and the scene's lights (finite by validation)")
    .per_pixel()
    .bundle(
        "gbuffer",
        &[
            ("depth", PortPattern::Exactly(PortType::Depth)),
            ("position", PortPattern::Exactly(PortType::GBuffer("position"))),
            ("normal", PortPattern::Exactly(PortType::GBuffer("normal"))),
            ("albedo", PortPattern::COLOR),
        ],
        "a Raster node",
    )
    .output("out", PortType::COLOR, OutputFormat::FromParam, "shaded colour, premultiplied")
    .param(ParamSpec::choice(
        "model",
        "Lambert",
        vec![VariantSpec::unit("Unlit", "the albedo as it is"), VariantSpec::unit("Lambert", "diffuse lighting by the scene's lights")],
        "shading model",
    ))
    .param(ParamSpec::color("background", [0.0, 0.0, 0.0, 0.0], "colour where nothing is drawn"))
    .param(crate::color_format_param())
    .unread_inputs_by(|p| if p.decode("model", MODELS).unwrap_or(true) { &[] } else { &["position", "normal"] })
    // Of depth only the coverage; of positions and normals xyz (ShadeSettings::shade).
    .reads_channels_by(|_, input| match input {
        "depth" => 0b1000,
        "position" | "normal" => 0b0111,
        _ => 0b1111,
    })
    .scene_check(check_scene);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// The `model` variants: whether the model is lit.
const MODELS: &Variants<bool> = &[("Unlit", |_| Ok(false)), ("Lambert", |_| Ok(true))];

fn check_scene(params: &Params, scene: Option<&Scene>) -> Result<(), (&'static str, String)> {
    let lit = params.decode("model", MODELS).map_err(|e| ("model", e.to_string()))?;
    match scene {
        Some(s) if lit && s.lights.len() > MAX_LIGHTS => {
            Err(("model", format!("the scene has {} lights; Lambert shading takes at most {MAX_LIGHTS}", s.lights.len())))
        }
        _ => Ok(()),
    }
}

/// What a Shade step computes, for both backends.
#[derive(Clone, Debug)]
pub(crate) struct ShadeSettings {
    pub lit: bool,
    /// Premultiplied background.
    pub background: [f32; 4],
    pub lights: Vec<Light>,
}

impl ShadeSettings {
    pub fn new(params: &Params, scene: Option<&Scene>) -> Result<Self, ParamError> {
        let lit = params.decode("model", MODELS)?;
        let background = mirage_core::color::premultiply(params.color("background")?);
        let lights = scene.map(|s| s.lights.clone()).unwrap_or_default();
        Ok(Self { lit, background, lights })
    }

    /// The irradiance at world point `p` with unit normal `n` (mirrored by `fs_shade`).
    pub fn irradiance(&self, p: Vec3, n: Vec3) -> Vec3 {
        self.lights.iter().fold(Vec3::ZERO, |sum, light| match light.incident(p) {
            None if matches!(light, Light::Ambient { .. }) => sum + light.radiance(),
            None => sum,
            Some((l, falloff)) => sum + light.radiance() * (lambert(n, l) * falloff),
        })
    }

    /// One shaded pixel from the G-buffer texels (depth, position, normal, albedo). Coverage
    /// (depth.a) below 1 — a multisampled edge — lets the background show through; the resolved
    /// albedo already carries the coverage, and a resolved normal is renormalised.
    #[inline]
    pub fn shade(&self, depth: [f32; 4], position: [f32; 4], normal: [f32; 4], albedo: [f32; 4]) -> [f32; 4] {
        let coverage = depth[3].clamp(0.0, 1.0);
        if coverage <= 0.0 {
            return self.background;
        }
        let lit = if self.lit {
            let p = Vec3::new(position[0], position[1], position[2]) / coverage;
            let e = self.irradiance(p, Vec3::new(normal[0], normal[1], normal[2]).normalize_or_zero());
            [albedo[0] * e.x, albedo[1] * e.y, albedo[2] * e.z, albedo[3]]
        } else {
            albedo
        };
        let k = 1.0 - coverage;
        std::array::from_fn(|i| lit[i] + self.background[i] * k)
    }
}
