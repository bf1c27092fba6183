//! `NormalMap`: the G-buffer's normals replaced by a tangent-space normal map's.

use super::surfaces::{MaterialMask, check_materials, materials_param};
use crate::NodeKind;
use glam::Vec3;
use mirage_core::normal_map::{Green, decode, to_world};
use mirage_core::{Rgba, RgbaImage};
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Params, Plan, PortPattern, PortType, Step, VariantSpec};
use std::sync::Arc;

pub fn normal_map_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "NormalMap",
        "A tangent-space normal map on the G-buffer's surfaces: the map's texel at (u, v), bilinear with repeat (texel centres at +0.5), decoded t = 2·rgb − 1, its x and y times `strength`, renormalised after filtering; N' = normalize(t.x·T + t.y·Y + t.z·N) with N the G-buffer's unit normal, T = normalize(tangent − N (N·tangent)) from the Raster's tangent (MikkTSpace's for an OBJ mesh, ∂P/∂u for the procedural shapes) and Y up the image: −w (N × T), w the tangent's handedness (OpenGL's convention, as Blender and MikkTSpace bakers write maps; `green: Down` is DirectX's, +w (N × T)). A zero-length texel, and a tangent along N or zero (a sphere's poles, a mesh without uvs), keep the normal. Pixels no object covers, and those of materials `materials` does not name, keep the input normal.",
    )
    .numbers("the output normal is unit, or the input normal where the texel is zero or not finite or the frame degenerate")
    .bundle(
        "gbuffer",
        &[
            ("depth", PortPattern::Exactly(PortType::Depth)),
            ("normal", PortPattern::Exactly(PortType::GBuffer("normal"))),
            ("tangent", PortPattern::Exactly(PortType::GBuffer("tangent"))),
            ("uv", PortPattern::Exactly(PortType::GBuffer("uv"))),
        ],
        "a Raster node",
    )
    .optional_input("map", PortPattern::Exactly(PortType::GBuffer("normal_map")), "the map, for `source: Input` (a BakeNormalMap)")
    .output("normal", PortType::GBuffer("normal"), OutputFormat::FromParam, "the mapped unit world normal, a: the input normal's")
    .param(ParamSpec::choice(
        "source",
        "Input",
        vec![
            VariantSpec::unit("Input", "the `map` input"),
            VariantSpec::with(
                "File",
                "an image file of the map, read as data (8- and 16-bit PNG channels are code / 255 and code / 65535, no sRGB decoding)",
                vec![ParamSpec::path("path", "the file, relative to the graph file")],
            ),
        ],
        "where the map comes from",
    ))
    .param(green_param())
    .param(ParamSpec::float("strength", 1.0, 0.0, 1e3, "scales the map's tilt: x and y of the decoded vector before it is renormalised (0: the surface's own normal)"))
    .param(materials_param())
    .param(crate::color_format_param())
    .scene_check(check_materials)
    .connection_check(|params, connected| match is_file(params) {
        Ok(true) if connected("map") => Err(("source", "`source: File(...)` reads the map from its file: disconnect the `map` input, or use `source: Input`".into())),
        Ok(false) if !connected("map") => Err(("source", "`source: Input` needs the `map` input connected (a BakeNormalMap), or use `source: File(path: \"…\")`".into())),
        Ok(_) => Ok(()),
        Err(e) => Err(("source", e.to_string())),
    })
    .reads_channels_by(|_, input| match input {
        "depth" => 0b1000,
        "uv" => 0b0111,
        _ => 0b1111,
    });
    NodeKind { spec, cpu: Arc::new(super::normal_map_cpu::create), gpu: Arc::new(super::normal_map_gpu::create) }
}

/// The `green` parameter of NormalMap and BakeNormalMap.
pub(crate) fn green_param() -> ParamSpec {
    ParamSpec::choice(
        "green",
        "Up",
        vec![VariantSpec::unit("Up", "green points up the image (OpenGL, Blender, MikkTSpace bakers)"), VariantSpec::unit("Down", "green points down the image (DirectX)")],
        "the map's y axis",
    )
}

/// The `source` variants: whether the map is a file.
const SOURCES: &Variants<bool> = &[("Input", |_| Ok(false)), ("File", |_| Ok(true))];

pub(crate) fn is_file(params: &Params) -> Result<bool, ParamError> {
    params.decode("source", SOURCES)
}

const GREENS: &Variants<Green> = &[("Up", |_| Ok(Green::Up)), ("Down", |_| Ok(Green::Down))];

pub(crate) fn green_of(params: &Params) -> Result<Green, ParamError> {
    params.decode("green", GREENS)
}

/// What a NormalMap step computes, for both backends.
pub(crate) struct NormalMapSettings {
    pub green: Green,
    pub strength: f32,
    /// The decoded file of `source: File`; `None` for the `map` input.
    pub file: Option<RgbaImage>,
    pub materials: MaterialMask,
}

impl NormalMapSettings {
    pub fn new(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        let param = |e| NodeError::param(&step.node, e);
        // Validation (the connection check) matched `source` to the `map` input.
        let file = match is_file(&step.params).map_err(param)? {
            true => {
                let (_, fields) = step.params.variant("source").map_err(param)?;
                Some(crate::image_file::load_data(&step.node, fields.path("path").map_err(param)?, plan)?)
            }
            false if step.inputs[4].is_none() => return Err(NodeError::internal(&step.node, "`source: Input` without the `map` input (validation should have caught this)")),
            false => None,
        };
        Ok(Self { green: green_of(&step.params).map_err(param)?, strength: step.params.float("strength").map_err(param)?, file, materials: MaterialMask::new(step, plan)? })
    }

    /// One pixel (normal_map.wgsl mirrors it), with the map's filtered texel at (u, v).
    #[inline]
    pub fn pixel(&self, depth: Rgba, normal: Rgba, tangent: Rgba, uv: Rgba, texel: impl FnOnce(f32, f32) -> Rgba) -> Rgba {
        if !(depth[3].clamp(0.0, 1.0) > 0.0) || !self.materials.selects(uv[2]) {
            return normal;
        }
        let n = Vec3::new(normal[0], normal[1], normal[2]).normalize_or_zero();
        let m = decode(texel(uv[0], uv[1]), self.strength).map_or(n, |t| to_world(n, Vec3::new(tangent[0], tangent[1], tangent[2]), tangent[3], t, self.green));
        [m.x, m.y, m.z, normal[3]]
    }
}
