//! `PlanarMirror`: a flat mirror, textured with the view of a camera reflected in its plane.
//!
//! The reflected view is an ordinary `Raster` chain drawn with the scene's reflected camera
//! (`mirror: "object"` on a scene camera); this node lays it on the mirror's pixels of the main
//! view. Both are drawn at the graph's size, so pixel (x, y) of the reflected view is what the
//! mirror shows at (x, y) (see `mirage_scene::mirror`).

mod cpu;
mod gpu;

#[cfg(test)]
pub(crate) use gpu::uniform_mirrors;

use crate::NodeKind;
use mirage_graph::param::ParamError;
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, Params, PortPattern, PortType};
use mirage_scene::Scene;
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "PlanarMirror",
        "A flat mirror: the view of the scene camera `camera`, which is reflected in the mirror's plane (a scene camera with `mirror: \"object\"`), drawn by its own Raster chain at the graph's size, laid on the mirror object's pixels of the main view: out = (1 − w)·color + w·reflection with w = coverage · reflectivity where the G-buffer's object (uv.a) is the mirror, and out = color elsewhere (mirage_core::composite::planar_mirror). No environment-map assumption: nearby objects appear in the mirror with their true parallax.",
    )
    .numbers("finite inputs give finite results; off the mirror the colour passes unchanged (a NaN in the reflection stays there)")
    .per_pixel()
    .bundle(
        "gbuffer",
        &[("depth", PortPattern::Exactly(PortType::Depth)), ("uv", PortPattern::Exactly(PortType::GBuffer("uv")))],
        "the main view's Raster (its uv output carries the object index)",
    )
    .input("color", PortPattern::COLOR, "the main view's shading (premultiplied)")
    .input("reflection", PortPattern::COLOR, "the reflected camera's view, shaded (premultiplied)")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the main view with the mirror's reflection, premultiplied")
    .param(ParamSpec::string("camera", None, "the scene camera reflected in the mirror, that `reflection` was drawn with"))
    .param(crate::envmap::reflectivity_param("how much of its view the mirror reflects (Material: the mirror object's material `reflectivity`)"))
    .param(crate::color_format_param())
    // Of depth the coverage, of uv the object index.
    .reads_channels_by(|_, input| match input {
        "depth" | "uv" => 0b1000,
        _ => 0b1111,
    })
    .scene_check(check_scene);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

fn check_scene(params: &Params, scene: Option<&Scene>) -> Result<(), (&'static str, String)> {
    crate::raster::check_camera(params, scene)?;
    let camera = params.str("camera").ok().and_then(|c| scene?.camera(c));
    match camera {
        Some(c) if c.mirror.is_none() => Err((
            "camera",
            format!("camera `{}` is not reflected in a mirror: give the scene a camera with `mirror: \"object\"` and draw `reflection` with it", c.name),
        )),
        _ => Ok(()),
    }
}

/// What a PlanarMirror step computes, for both backends: the mirror's object index and weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MirrorSettings {
    pub object: f32,
    pub reflectivity: f32,
}

impl MirrorSettings {
    pub fn new(params: &Params, scene: Option<&Scene>) -> Result<Self, ParamError> {
        let name = params.str("camera")?;
        let mirror = scene.and_then(|s| s.camera(name)).and_then(|c| c.mirror);
        // The scene check guarantees a reflected camera; without one nothing is a mirror.
        let Some((scene, mirror)) = scene.zip(mirror) else { return Ok(Self { object: -1.0, reflectivity: 0.0 }) };
        let reflectivity = match crate::envmap::fixed_reflectivity(params)? {
            Some(value) => value,
            None => scene.material_of(&scene.objects[mirror.object]).map_or(0.0, |m| m.reflectivity),
        };
        Ok(Self { object: mirror.object as f32, reflectivity })
    }

    pub fn pixel(&self, depth: mirage_core::Rgba, uv: mirage_core::Rgba, color: mirage_core::Rgba, reflection: mirage_core::Rgba) -> mirage_core::Rgba {
        mirage_core::composite::planar_mirror(color, reflection, depth[3], uv[3], self.object, self.reflectivity)
    }
}
