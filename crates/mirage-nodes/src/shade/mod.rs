//! `Shade`: unlit, Lambert, Phong or Blinn-Phong shading of a G-buffer with the scene's lights,
//! so a raster graph makes a picture.

mod cpu;
mod gouraud;
mod gouraud_gpu;
mod gpu;

pub use gouraud::gouraud_kind;
pub(crate) use gpu::{SHADER, Uniforms, uniforms};
#[cfg(test)]
pub(crate) use gpu::uniform_mirrors;

use crate::NodeKind;
use glam::Vec3;
use mirage_core::shading::{blinn_phong, lambert, phong};
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, Params, PortPattern, PortType, VariantSpec};
use mirage_scene::{Light, Scene};
use std::sync::Arc;

/// At most this many lights reach the GPU's uniform block (more is an error, not a silent cut).
pub const MAX_LIGHTS: usize = 16;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "Shade",
        "Shades a G-buffer with the scene's lights. Unlit: the albedo. Lambert: albedo ⊙ (Σ ambient radiance + Σ E·max(0, n·l)). Phong and Blinn-Phong add specular ⊙ Σ E·S, with S = max(0, r·v)^shininess, r = 2(n·l)n − l (Phong), or S = max(0, n·h)^shininess, h = normalize(l + v) (Blinn-Phong), S = 0 where n·l ≤ 0 (no highlight from a light behind the surface), x^0 = 1. n is the unit G-buffer normal, l the unit direction to the light (−direction for a directional light), v the unit direction from the surface point to the `camera`'s position, E a light's colour × intensity, divided by d² at distance d for a point light (a moving one where it is at the subframe's time); `specular` and `shininess` are the material's (the G-buffer's `material`); the specular term is added as light, not scaled by the material's alpha or opacity. Pixels no object covers get `background` (straight alpha); a multisampled edge's coverage lets it show through.",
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
            ("material", PortPattern::Exactly(PortType::GBuffer("material"))),
        ],
        "a Raster node",
    )
    .output("out", PortType::COLOR, OutputFormat::FromParam, "shaded colour, premultiplied")
    .param(model_param())
    .param(ParamSpec::string("camera", Some("main"), "the scene camera whose position is the eye of the specular models (the one the G-buffer was drawn with)"))
    .param(ParamSpec::color("background", [0.0, 0.0, 0.0, 0.0], "colour where nothing is drawn"))
    .param(crate::color_format_param())
    // A moving light's position is that of the subframe's time.
    .reads(mirage_core::ContextDims::TIME)
    .unread_inputs_by(|p, _| match p.decode("model", MODELS).unwrap_or(Model::BlinnPhong) {
        Model::Unlit => &["position", "normal", "material"],
        Model::Lambert => &["material"],
        Model::Phong | Model::BlinnPhong => &[],
    })
    // Of depth only the coverage; of positions and normals xyz (ShadeSettings::shade).
    .reads_channels_by(|_, input| match input {
        "depth" => 0b1000,
        "position" | "normal" => 0b0111,
        _ => 0b1111,
    })
    .scene_check(check_scene);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// The `model` parameter of Shade and Gouraud.
pub(crate) fn model_param() -> ParamSpec {
    ParamSpec::choice(
        "model",
        "Lambert",
        vec![
            VariantSpec::unit("Unlit", "the albedo as it is"),
            VariantSpec::unit("Lambert", "diffuse lighting by the scene's lights"),
            VariantSpec::unit("Phong", "Lambert plus Phong's specular term, max(0, r·v)^shininess"),
            VariantSpec::unit("BlinnPhong", "Lambert plus Blinn's specular term, max(0, n·h)^shininess"),
        ],
        "shading model",
    )
}

/// A shading model, in the order of its code (`shade_model` in shade.wgsl).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Model {
    Unlit,
    Lambert,
    Phong,
    BlinnPhong,
}

impl Model {
    /// Whether the scene's lights take part.
    pub fn lit(self) -> bool {
        self != Model::Unlit
    }
    /// Whether the model has a specular term (and so needs the eye and the material).
    pub fn specular(self) -> bool {
        matches!(self, Model::Phong | Model::BlinnPhong)
    }
}

/// The `model` variants.
const MODELS: &Variants<Model> = &[("Unlit", |_| Ok(Model::Unlit)), ("Lambert", |_| Ok(Model::Lambert)), ("Phong", |_| Ok(Model::Phong)), ("BlinnPhong", |_| Ok(Model::BlinnPhong))];

pub(crate) fn check_scene(params: &Params, scene: Option<&Scene>) -> Result<(), (&'static str, String)> {
    let model = params.decode("model", MODELS).map_err(|e| ("model", e.to_string()))?;
    if model.specular() {
        crate::raster::check_camera(params, scene)?;
    }
    let lit = model.lit();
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
    pub model: Model,
    /// The eye of the specular models: the camera's position (world).
    pub eye: Vec3,
    /// Premultiplied background.
    pub background: [f32; 4],
    pub lights: Vec<Light>,
}

impl ShadeSettings {
    /// Whether a light moves, so that the lights are those of each subframe's time.
    pub fn lights_move(&self) -> bool {
        self.lit() && self.lights.iter().any(Light::moves)
    }

    /// The settings with the lights where they are at `time`.
    pub fn at(&self, time: f32) -> Self {
        Self { lights: self.lights.iter().map(|l| l.at(time)).collect(), ..self.clone() }
    }

    pub fn new(params: &Params, scene: Option<&Scene>) -> Result<Self, ParamError> {
        Self::with_background(params, scene, mirage_core::color::premultiply(params.color("background")?))
    }

    /// The settings of a node that shades fragments it draws itself (TransparentPass): its
    /// `model` and `camera`, and a premultiplied `background` of its own choosing.
    pub fn with_background(params: &Params, scene: Option<&Scene>, background: [f32; 4]) -> Result<Self, ParamError> {
        let model = params.decode("model", MODELS)?;
        let lights = scene.map(|s| s.lights.clone()).unwrap_or_default();
        let camera = params.str("camera")?;
        let eye = scene.and_then(|s| s.camera(camera)).map_or(Vec3::ZERO, |c| c.position);
        Ok(Self { model, eye, background, lights })
    }

    /// Whether the scene's lights take part.
    pub fn lit(&self) -> bool {
        self.model.lit()
    }

    /// The irradiance at world point `p` with unit normal `n`, and (with a specular model) the
    /// lights' specular sum Σ E·S for unit direction to the eye `v` and `shininess` (mirrored
    /// by `shade_irradiance`).
    pub fn irradiance(&self, p: Vec3, n: Vec3, v: Vec3, shininess: f32) -> (Vec3, Vec3) {
        self.lights.iter().fold((Vec3::ZERO, Vec3::ZERO), |(diffuse, specular), light| match light.incident(p) {
            None if matches!(light, Light::Ambient { .. }) => (diffuse + light.radiance(), specular),
            None => (diffuse, specular),
            Some((l, falloff)) => {
                let s = match self.model {
                    Model::Phong => phong(n, l, v, shininess),
                    Model::BlinnPhong => blinn_phong(n, l, v, shininess),
                    Model::Unlit | Model::Lambert => 0.0,
                };
                (diffuse + light.radiance() * (lambert(n, l) * falloff), specular + light.radiance() * (s * falloff))
            }
        })
    }

    /// One shaded pixel from the G-buffer texels (depth, position, normal, albedo, material).
    /// Coverage (depth.a) below 1 — a multisampled edge — lets the background show through; the
    /// resolved albedo and specular colour already carry the coverage, the resolved position and
    /// shininess are divided by it, and a resolved normal is renormalised.
    #[inline]
    pub fn shade(&self, depth: [f32; 4], position: [f32; 4], normal: [f32; 4], albedo: [f32; 4], material: [f32; 4]) -> [f32; 4] {
        if !self.lit() {
            return self.shade_unlit(depth, albedo);
        }
        let coverage = depth[3].clamp(0.0, 1.0);
        if coverage <= 0.0 {
            return self.background;
        }
        let p = Vec3::new(position[0], position[1], position[2]) / coverage;
        let n = Vec3::new(normal[0], normal[1], normal[2]).normalize_or_zero();
        let v = (self.eye - p).normalize_or_zero();
        let (e, s) = self.irradiance(p, n, v, material[3] / coverage);
        let k = if self.model.specular() { [material[0], material[1], material[2]] } else { [0.0; 3] };
        let lit = [albedo[0] * e.x + k[0] * s.x, albedo[1] * e.y + k[1] * s.y, albedo[2] * e.z + k[2] * s.z, albedo[3]];
        self.over_background(lit, coverage)
    }

    /// [`shade`](Self::shade) for a model that does not light: the albedo, with the background
    /// through where coverage is partial. Small, so that a row of it inlines.
    #[inline(always)]
    pub fn shade_unlit(&self, depth: [f32; 4], albedo: [f32; 4]) -> [f32; 4] {
        let coverage = depth[3].clamp(0.0, 1.0);
        if coverage <= 0.0 {
            return self.background;
        }
        self.over_background(albedo, coverage)
    }

    /// A shaded colour of `coverage` with the background showing through the rest.
    #[inline(always)]
    fn over_background(&self, c: [f32; 4], coverage: f32) -> [f32; 4] {
        // In one SIMD register (each lane c + background · k, as four scalar lines would be).
        let k = 1.0 - coverage;
        (glam::Vec4::from_array(c) + glam::Vec4::from_array(self.background) * k).to_array()
    }
}
