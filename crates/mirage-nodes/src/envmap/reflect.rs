//! `EnvReflect`: mirror reflection of an environment map on the G-buffer's surfaces, mixed
//! with their shading by reflectivity, and the map itself behind them.

use crate::NodeKind;
use glam::{Mat3, Vec3};
use mirage_core::Rgba;
use mirage_core::envmap::mips::{footprint, level_of_detail};
use mirage_core::envmap::{EnvImage, EnvMips, Layout, reflect};
use mirage_graph::param::ParamError;
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Params, Plan, PortPattern, PortType, Step, VariantSpec};
use mirage_scene::Scene;
use std::sync::Arc;

/// At most this many materials' reflectivities reach the GPU's uniform block.
pub(crate) const MAX_MATERIALS: usize = 64;

pub fn reflect_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "EnvReflect",
        "Mirror reflection of an environment map: per pixel r = e − 2(n·e)n, with e the unit vector from the camera's position to the surface point and n the unit surface normal (world space), looked up in `env` along r (a sphere map along r in the camera's eye space, as it is view-dependent; latitude-longitude and cube maps in world space); out = (1 − w)·color + w·(env(r), 1) with w = coverage · reflectivity. Pixels no object covers show the map along the camera's ray through the pixel centre (background: true) or keep `color`.",
    )
    .numbers("finite G-buffer values give finite directions; a zero normal reflects nothing (r = e); NaN or ±∞ in the map spread to the pixels that look them up")
    .bundle(
        "gbuffer",
        &[
            ("depth", PortPattern::Exactly(PortType::Depth)),
            ("position", PortPattern::Exactly(PortType::GBuffer("position"))),
            ("normal", PortPattern::Exactly(PortType::GBuffer("normal"))),
            ("uv", PortPattern::Exactly(PortType::GBuffer("uv"))),
        ],
        "a Raster node (its uv output carries the material index)",
    )
    .input("color", PortPattern::COLOR, "the surfaces' own shading (premultiplied)")
    .input("env", PortPattern::Exactly(PortType::EnvMap), "an EnvMap (its shape says its layout)")
    .optional_input("texgen", PortPattern::Exactly(PortType::GBuffer("st")), "per-vertex sphere-map coordinates (a SphereTexgen): a sphere map is looked up at them, bilinear at (s, 1 − t), instead of along the per-pixel r (positions and normals are then not read)")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "reflected and shaded colour, premultiplied")
    .param(ParamSpec::string("camera", Some("main"), "the scene camera the G-buffer was drawn with"))
    .param(reflectivity_param("how much of the environment a surface reflects"))
    .param(ParamSpec::bool("background", true, "show the environment where no object is drawn"))
    .param(ParamSpec::choice(
        "filter",
        "Bilinear",
        vec![
            VariantSpec::unit("Bilinear", "the map itself, bilinear"),
            VariantSpec::unit(
                "Trilinear",
                "a mip chain of the map made each run (each level the 2 × 2 box filter of the one before, while the resolution halves), looked up trilinearly at lod = log2(footprint / texel angle): the footprint the larger chord from the pixel's unit r to its x and y neighbours' (the next pixel, or the one before at the image's edge or where the next is not covered), the texel angle π/n (latitude-longitude, n rows), (π/2)/n (cube, face side n) or 4/n (sphere map, side n); chosen by angle, the level has no seam (texture-coordinate derivatives would jump at a seam). Per-vertex `texgen` lookups stay bilinear",
            ),
        ],
        "how the map is filtered",
    ))
    .param(crate::color_format_param())
    // Per-vertex coordinates replace the reflection (no positions or normals); one fixed
    // reflectivity needs no material index.
    .unread_inputs_by(|p, connected| match (connected("texgen"), matches!(fixed_reflectivity(p), Ok(Some(_)))) {
        (true, true) => &["position", "normal", "uv"],
        (true, false) => &["position", "normal"],
        (false, true) => &["uv"],
        (false, false) => &[],
    })
    // Of depth only the coverage; of positions and normals xyz; of uv the material index.
    .reads_channels_by(|_, input| match input {
        "depth" => 0b1000,
        "position" | "normal" => 0b0111,
        "uv" => 0b0100,
        _ => 0b1111,
    })
    .scene_check(check_scene);
    NodeKind { spec, cpu: Arc::new(super::reflect_cpu::create), gpu: Arc::new(super::reflect_gpu::create) }
}

fn check_scene(params: &Params, scene: Option<&Scene>) -> Result<(), (&'static str, String)> {
    crate::raster::check_camera(params, scene)?;
    match scene {
        Some(s) if s.materials.len() > MAX_MATERIALS => Err(("reflectivity", format!("the scene has {} materials; EnvReflect takes at most {MAX_MATERIALS}", s.materials.len()))),
        _ => Ok(()),
    }
}

/// The `reflectivity` parameter of a reflecting node: the materials' or one fixed value.
pub(crate) fn reflectivity_param(doc: &'static str) -> ParamSpec {
    ParamSpec::choice(
        "reflectivity",
        "Material",
        vec![
            VariantSpec::unit("Material", "each surface's material `reflectivity`"),
            VariantSpec::with("Fixed", "one value for every surface", vec![ParamSpec::float("value", 1.0, 0.0, 1.0, "")]),
        ],
        doc,
    )
}

/// The `filter` parameter: whether lookups are trilinear.
pub(crate) fn trilinear_of(params: &Params) -> Result<bool, ParamError> {
    Ok(params.variant("filter")?.0 == "Trilinear")
}

/// The `reflectivity` parameter: one value for every surface, or `None` for the materials'.
pub(crate) fn fixed_reflectivity(params: &Params) -> Result<Option<f32>, ParamError> {
    match params.variant("reflectivity")? {
        ("Fixed", f) => Ok(Some(f.float("value")?)),
        _ => Ok(None),
    }
}

/// A camera's view of an environment map: the rays through the image's pixels, and the
/// direction a world direction is looked up along in the map's layout.
#[derive(Clone, Debug)]
pub(crate) struct EnvCamera {
    /// The camera's position (world) and its world → eye rotation (for sphere maps).
    pub eye: Vec3,
    pub eye_from_world: Mat3,
    /// The camera's frame scaled to the image: the ray through NDC (x, y) is
    /// forward + x·right + y·up.
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    pub size: (u32, u32),
    /// The map's layout, from the shape of the resource `env` reads.
    pub layout: Layout,
}

impl EnvCamera {
    /// The camera `step`'s `camera` parameter names, looking at the map its input `env` reads.
    pub fn new(step: &Step, plan: &Plan, env: usize) -> Result<Self, NodeError> {
        let node = &step.node;
        let scene = plan.scene.as_deref().ok_or_else(|| NodeError::internal(node, "no scene (the scene check requires one)"))?;
        let name = step.params.str("camera").map_err(|e| NodeError::param(node, e))?;
        let camera = scene.camera(name).ok_or_else(|| NodeError::internal(node, format!("no camera `{name}`")))?;
        let env = step.inputs[env].map(|r| plan.resources[r].size).ok_or_else(|| NodeError::internal(node, "`env` is not connected"))?;
        let layout = Layout::of_size(env.0, env.1).ok_or_else(|| NodeError::user(node, format!("`env` is {}×{}, which is no environment map's shape", env.0, env.1)))?;
        let b = camera.basis();
        let (w, h) = (plan.size.0 as f32, plan.size.1 as f32);
        let tan = (camera.fov_y.to_radians() * 0.5).tan();
        Ok(Self {
            eye: camera.position,
            eye_from_world: Mat3::from_mat4(camera.view_matrix()),
            forward: b.forward,
            right: b.right * (tan * w / h),
            up: b.up * tan,
            size: plan.size,
            layout,
        })
    }

    /// The camera's ray (world, not unit length) through the centre of pixel (x, y).
    pub fn ray(&self, x: u32, y: u32) -> Vec3 {
        let ndc_x = 2.0 * (x as f32 + 0.5) / self.size.0 as f32 - 1.0;
        let ndc_y = 1.0 - 2.0 * (y as f32 + 0.5) / self.size.1 as f32;
        self.forward + self.right * ndc_x + self.up * ndc_y
    }

    /// The direction the map is looked up along for world direction `r`: a sphere map's in eye
    /// space (it is view-dependent), the others' in world space.
    pub fn lookup_dir(&self, r: Vec3) -> Vec3 {
        if self.layout == Layout::Sphere { self.eye_from_world * r } else { r }
    }

    /// The map along the ray through pixel (x, y), opaque.
    pub fn background(&self, x: u32, y: u32, env: &EnvImage) -> Rgba {
        let c = env.lookup(self.lookup_dir(self.ray(x, y)));
        [c[0], c[1], c[2], 1.0]
    }
}

/// Everything a pixel's reflection needs, resolved once per execution.
#[derive(Clone, Debug)]
pub(crate) struct ReflectSettings {
    pub camera: EnvCamera,
    /// Per material index.
    pub reflectivity: Vec<f32>,
    /// `reflectivity: Fixed(value)`: every surface's, and no material index is read.
    pub fixed: Option<f32>,
    pub background: bool,
    /// Whether a sphere map is looked up at per-vertex coordinates (`texgen` is connected).
    pub texgen: bool,
    /// `filter: Trilinear`.
    pub trilinear: bool,
}

impl ReflectSettings {
    pub fn new(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        let p = |e: ParamError| NodeError::param(&step.node, e);
        let camera = EnvCamera::new(step, plan, 5)?;
        let materials = plan.scene.as_deref().map_or(&[][..], |s| &s.materials[..]);
        let fixed = fixed_reflectivity(&step.params).map_err(p)?;
        let reflectivity = match fixed {
            Some(value) => vec![value; materials.len().max(1)],
            None => materials.iter().map(|m| m.reflectivity).collect(),
        };
        let texgen = step.inputs[6].is_some();
        if texgen && camera.layout != Layout::Sphere {
            return Err(NodeError::user(&step.node, format!("`texgen` gives sphere-map coordinates, but `env` is a {} map: make it `layout: Sphere(…)`", camera.layout.name())));
        }
        let trilinear = trilinear_of(&step.params).map_err(p)?;
        Ok(Self { camera, reflectivity, fixed, background: step.params.bool("background").map_err(p)?, texgen, trilinear })
    }

    /// The unit reflection at a covered pixel's G-buffer texels (world space), `None` where no
    /// object covers it.
    pub fn reflection(&self, depth: Rgba, position: Rgba, normal: Rgba) -> Option<Vec3> {
        let k = depth[3].clamp(0.0, 1.0);
        if !(k > 0.0) {
            return None;
        }
        let p = Vec3::new(position[0], position[1], position[2]) / k;
        let e = (p - self.camera.eye).normalize_or_zero();
        let n = Vec3::new(normal[0], normal[1], normal[2]).normalize_or_zero();
        Some(reflect(e, n))
    }

    /// The level of detail at a pixel of reflection `r` whose x and y neighbours reflect `rx`
    /// and `ry` (see the `filter` parameter), in a map of resolution `n`; 0 when bilinear.
    pub fn lod(&self, r: Vec3, rx: Option<Vec3>, ry: Option<Vec3>, n: u32) -> f32 {
        if !self.trilinear || self.texgen {
            return 0.0;
        }
        level_of_detail(self.camera.layout, n, footprint(r.normalize_or_zero(), rx.map(Vec3::normalize_or_zero), ry.map(Vec3::normalize_or_zero)))
    }

    /// Pixel (x, y): the node's formula (see its spec) from the G-buffer's texels, the colour,
    /// the per-vertex coordinates (when `texgen`) and the map.
    #[allow(clippy::too_many_arguments)]
    pub fn pixel(&self, x: u32, y: u32, depth: Rgba, position: Rgba, normal: Rgba, uv: Rgba, color: Rgba, texgen: Rgba, env: &EnvMips, lod: f32) -> Rgba {
        let base = &env.levels[0];
        let k = depth[3].clamp(0.0, 1.0);
        if !(k > 0.0) {
            return if self.background { self.camera.background(x, y, base) } else { color };
        }
        let c = match self.texgen {
            true => base.image.bilinear(texgen[0], 1.0 - texgen[1]),
            false => env.lookup(self.camera.lookup_dir(self.reflection(depth, position, normal).unwrap_or_default()), lod),
        };
        let rho = self.fixed.unwrap_or_else(|| self.reflectivity.get((uv[2] / k).round().max(0.0) as usize).copied().unwrap_or(0.0));
        let w = k * rho;
        let keep = 1.0 - w;
        [color[0] * keep + c[0] * w, color[1] * keep + c[1] * w, color[2] * keep + c[2] * w, color[3] * keep + w]
    }
}
