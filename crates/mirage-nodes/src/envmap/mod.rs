//! Environment mapping: `EnvMap` makes an environment map in a layout from a file, six cube
//! faces or a formula (a bake, on either backend); `EnvReflect` reflects it in the scene's
//! mirror-like surfaces and shows it behind them; `EnvBackground` is the map as the camera
//! sees it; `SphereTexgen` is OpenGL's per-vertex sphere mapping, for comparison. The layouts, lookups and procedural
//! environments are mirage_core::envmap's (shaders/envmap.wgsl).

mod background;
mod background_gpu;
mod bake_cpu;
mod bake_gpu;
mod diffuse;
mod diffuse_cpu;
mod diffuse_gpu;
mod irradiance;
mod irradiance_cpu;
mod irradiance_gpu;
mod reflect;
mod reflect_cpu;
mod reflect_gpu;
mod texgen;
mod texgen_gpu;

#[cfg(test)]
pub(crate) use bake_gpu::uniform_mirrors;
pub use background::background_kind;
pub use diffuse::diffuse_kind;
pub use irradiance::irradiance_kind;
#[cfg(test)]
pub(crate) use irradiance::IrradianceSettings;
pub use reflect::reflect_kind;
pub use texgen::texgen_kind;
pub(crate) use reflect::{fixed_reflectivity, reflectivity_param};
#[cfg(test)]
pub(crate) use reflect::trilinear_of;

use crate::NodeKind;
use mirage_core::envmap::{EnvImage, Layout, Procedural};
use mirage_core::{Rgba, RgbaImage};
use mirage_graph::param::ParamError;
use mirage_graph::param::{ParamType, ParamValue};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Params, Plan, PortType, Step, VariantSpec};
use std::sync::Arc;

/// The `layout` parameter's variants and resolution bounds.
const MAX_RESOLUTION: i64 = 4096;

/// The `layout` parameter, with the default resolution of each layout (latitude-longitude
/// height, cube face, sphere side).
pub(crate) fn layout_param(defaults: [i64; 3]) -> ParamSpec {
    let n = |name, default, doc| vec![ParamSpec::int(name, default, 1, MAX_RESOLUTION, doc)];
    let [latlong, cube, sphere] = defaults;
    ParamSpec::choice(
        "layout",
        "LatLong",
        vec![
            VariantSpec::with(
                "LatLong",
                "latitude-longitude (equirectangular), 2·height × height: +y up (the top row), the centre column looking down −z, u = ¾ along +x, the seam (u = 0 = 1) along +z",
                n("height", latlong, "rows (the map is twice as wide)"),
            ),
            VariantSpec::with(
                "Cube",
                "cube (box) map, size × 6·size: the faces +x, −x, +y, −y, +z, −z stacked top to bottom, each as in the Vulkan/OpenGL face-selection table (s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2, t = 0 the face's top row as stored)",
                n("size", cube, "a face's side"),
            ),
            VariantSpec::with(
                "Sphere",
                "sphere map in eye space (GL_SPHERE_MAP: m = 2·sqrt(rx² + ry² + (rz + 1)²), s = rx/m + ½, t = ry/m + ½, t = 1 the top row), size × size; converted to and from world space as seen from +z looking down −z",
                n("size", sphere, "its side"),
            ),
        ],
        "the layout and resolution of the map made (an environment map's shape says its layout: 2:1 latitude-longitude, 1:6 cube, 1:1 sphere)",
    )
}

/// A list of (x, y, z) triples.
fn points(name: &'static str, default: Vec<[f32; 3]>, doc: &'static str) -> ParamSpec {
    ParamSpec { name, ty: ParamType::Points, default: Some(ParamValue::Points(default)), doc }
}

/// At most this many area lights (envmap.wgsl's `EnvProcedural` holds eight).
pub(crate) const MAX_LIGHTS: usize = 8;

/// A `Lights` source: as many colours as directions, at most [`MAX_LIGHTS`], none of them zero.
fn check_source(params: &Params) -> Result<(), (&'static str, String)> {
    let e = |e: ParamError| ("source", e.to_string());
    let (name, f) = params.variant("source").map_err(e)?;
    if name != "Lights" {
        return Ok(());
    }
    let (directions, colors) = (f.points("directions").map_err(e)?, f.points("colors").map_err(e)?);
    if directions.len() != colors.len() {
        return Err(("source", format!("{} light directions but {} colours: give one colour per direction", directions.len(), colors.len())));
    }
    if directions.len() > MAX_LIGHTS {
        return Err(("source", format!("{} lights; a Lights environment has at most {MAX_LIGHTS}", directions.len())));
    }
    if let Some(d) = directions.iter().find(|d| *d == &[0.0; 3]) {
        return Err(("source", format!("light direction {d:?} is zero: it points nowhere")));
    }
    Ok(())
}

fn source_param() -> ParamSpec {
    let deg = |name, default, min, max, doc| ParamSpec::float(name, default, min, max, doc);
    let face = |name| ParamSpec::path(name, "a square face image in the table's orientation");
    ParamSpec::choice(
        "source",
        "Sky",
        vec![
            VariantSpec::with(
                "File",
                "an image file (.hdr, .exr, .png, .jpg) whose shape says its layout: 2:1 latitude-longitude, 1:6 a cube's faces stacked, 4:3 a horizontal cross (−x, +z, +x, −z across the middle, +y above +z, −y below, faces as the table orients them), 3:4 a vertical cross (−x, +z, +x across, +y above, −y below +z and −z below −y turned by 180°), 1:1 a sphere map (a photo of a mirror ball, the top of the file up)",
                vec![ParamSpec::path("path", "the file, relative to the graph file")],
            ),
            VariantSpec::with("Faces", "six square cube faces of one size (px nx py ny pz nz)", ["px", "nx", "py", "ny", "pz", "nz"].map(face).to_vec()),
            VariantSpec::with(
                "Sky",
                "above the horizon horizon + (zenith − horizon)·y, below it ground; a sun disk adding sun_color",
                vec![
                    ParamSpec::color("zenith", [0.1, 0.3, 0.9, 1.0], "straight up"),
                    ParamSpec::color("horizon", [0.8, 0.85, 0.95, 1.0], "at the horizon"),
                    ParamSpec::color("ground", [0.25, 0.2, 0.15, 1.0], "below the horizon"),
                    deg("sun_elevation", 35.0, -90.0, 90.0, "degrees above the horizon"),
                    deg("sun_azimuth", 150.0, -360.0, 360.0, "degrees from −z towards +x (the latitude-longitude longitude)"),
                    deg("sun_radius", 3.0, 0.0, 90.0, "the disk's angular radius, degrees"),
                    ParamSpec::color("sun_color", [8.0, 7.0, 6.0, 1.0], "radiance added inside the disk"),
                ],
            ),
            VariantSpec::with(
                "Lights",
                "coloured area lights: disks of angular `radius` around each of `directions`, adding the colour at the same place in `colors` (at most 8 lights), over `background`",
                vec![
                    ParamSpec::color("background", [0.02, 0.02, 0.03, 1.0], "radiance outside the lights"),
                    points("directions", vec![[0.0, 1.0, 0.0], [1.0, 0.3, 0.5], [-0.8, 0.4, 0.6]], "(x, y, z) towards each light, world space"),
                    points("colors", vec![[6.0, 5.0, 4.0], [0.0, 2.0, 6.0], [5.0, 1.0, 0.5]], "(r, g, b) radiance of each light"),
                    deg("radius", 12.0, 0.0, 90.0, "each disk's angular radius, degrees"),
                ],
            ),
            VariantSpec::with(
                "Checker",
                "a checker of directions: `cells` bands of polar angle from +y, 2·cells of longitude; a where the band indices sum to an even number",
                vec![ParamSpec::int("cells", 8, 1, 1024, ""), ParamSpec::color("a", [1.0; 4], ""), ParamSpec::color("b", [0.0, 0.0, 0.0, 1.0], "")],
            ),
        ],
        "what the map shows",
    )
}

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "EnvMap",
        "Makes an environment map: the source (a file in any layout, six cube faces, or a procedural environment) baked into `layout` at its resolution. Each texel is the mean of samples × samples lookups of the source spread over the texel (bilinear, with the seams handled: the latitude-longitude map wraps in longitude and clamps at the poles, cube taps past a face's edge read the face they fall onto, a sphere map clamps at its edges); a procedural source is evaluated exactly at each sample.",
    )
    .numbers("the source's values as they are (an EXR may hold NaN and ±∞, which spread to the texels whose samples read them); procedural sources are finite")
    .output_sized("out", PortType::EnvMap, OutputFormat::FromParam, output_size, "the environment map, linear, alpha 1 for procedural sources")
    .param(source_param())
    .param(layout_param([256, 128, 256]))
    .param(ParamSpec::int("samples", 4, 1, 16, "samples per texel side (the bake's box filter)"))
    .param(crate::color_format_param())
    .check(check_source)
    // Each texel is samples² lookups.
    .work_per_pixel(|p| p.int("samples").map_or(1, |k| (k * k).max(1) as u64));
    NodeKind { spec, cpu: Arc::new(bake_cpu::create), gpu: Arc::new(bake_gpu::create) }
}

/// The layout and resolution the `layout` parameter asks for.
pub(crate) fn layout_of(params: &Params) -> Result<(Layout, u32), ParamError> {
    let (name, fields) = params.variant("layout")?;
    let (layout, field) = match name {
        "LatLong" => (Layout::LatLong, "height"),
        "Cube" => (Layout::Cube, "size"),
        _ => (Layout::Sphere, "size"),
    };
    Ok((layout, fields.int(field)?.clamp(1, MAX_RESOLUTION) as u32))
}

pub(crate) fn output_size(params: &Params) -> (u32, u32) {
    layout_of(params).map_or((1, 1), |(layout, n)| layout.size(n))
}

/// The formula of a procedural `source` (Sky, Lights, Checker); an error for a file source.
pub(crate) fn procedural_of(params: &Params) -> Result<Procedural, ParamError> {
    let (name, f) = params.variant("source")?;
    let rgb = |c: [f32; 4]| [f64::from(c[0]), f64::from(c[1]), f64::from(c[2])];
    let triple = |c: [f32; 3]| [f64::from(c[0]), f64::from(c[1]), f64::from(c[2])];
    let radians = |name: &str| f.float(name).map(|d| f64::from(d).to_radians());
    Ok(match name {
        "Sky" => {
            let (e, a) = (radians("sun_elevation")?, radians("sun_azimuth")?);
            Procedural::Sky {
                zenith: rgb(f.color("zenith")?),
                horizon: rgb(f.color("horizon")?),
                ground: rgb(f.color("ground")?),
                sun: [e.cos() * a.sin(), e.sin(), -e.cos() * a.cos()],
                sun_radius: radians("sun_radius")?,
                sun_color: rgb(f.color("sun_color")?),
            }
        }
        "Lights" => {
            let radius = radians("radius")?;
            let lights = f.points("directions")?.iter().zip(f.points("colors")?).map(|(d, c)| (triple(*d), radius, triple(*c))).collect();
            Procedural::Lights { background: rgb(f.color("background")?), lights }
        }
        "Checker" => Procedural::Checker { cells: f.int("cells")?.clamp(1, 1024) as u32, a: rgb(f.color("a")?), b: rgb(f.color("b")?) },
        other => return Err(ParamError(format!("`source` {other} is a file, not a formula"))),
    })
}

/// What a bake reads.
pub(crate) enum Source {
    Map(EnvImage),
    Procedural(Procedural),
}

impl Source {
    /// Decodes the `source` parameter (reading its files within the plan's input limits).
    pub(crate) fn new(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        let node = &step.node;
        let (name, f) = step.params.variant("source").map_err(|e| NodeError::param(node, e))?;
        let p = |e: ParamError| NodeError::param(node, e);
        match name {
            "File" => {
                let image = crate::image_file::load(node, f.path("path").map_err(p)?, plan)?;
                let (w, h) = image.size();
                if let Some(strip) = mirage_core::envmap::cross::cube_from_cross(&image) {
                    return Ok(Source::Map(EnvImage { layout: Layout::Cube, image: strip }));
                }
                EnvImage::new(image).map(Source::Map).ok_or_else(|| {
                    NodeError::user(node, format!("the image is {w}×{h}: an environment map is 2:1 (latitude-longitude), 1:6 (cube faces stacked), 4:3 or 3:4 (a cube's cross) or 1:1 (a sphere map)"))
                })
            }
            "Faces" => {
                let mut faces = Vec::new();
                for name in ["px", "nx", "py", "ny", "pz", "nz"] {
                    let path = f.path(name).map_err(p)?;
                    let face = crate::image_file::load(node, path, plan)?;
                    faces.push((name, face));
                }
                let n = faces[0].1.width();
                if let Some((name, face)) = faces.iter().find(|(_, face)| face.size() != (n, n)) {
                    return Err(NodeError::user(node, format!("cube face `{name}` is {}×{}; every face must be square and the size of `px` ({n}×{n})", face.width(), face.height())));
                }
                let pixels: Vec<Rgba> = faces.into_iter().flat_map(|(_, face)| face.into_pixels()).collect();
                let image = RgbaImage::from_pixels(n, 6 * n, pixels).ok_or_else(|| NodeError::internal(node, "six faces of n² texels"))?;
                Ok(Source::Map(EnvImage { layout: Layout::Cube, image }))
            }
            _ => procedural_of(&step.params).map_err(p).map(Source::Procedural),
        }
    }

    /// The radiance from direction `d`: the map's bilinear lookup, or the formula (in f64,
    /// rounded to f32; alpha 1).
    pub(crate) fn radiance(&self, d: glam::Vec3) -> Rgba {
        match self {
            Source::Map(map) => map.lookup(d),
            Source::Procedural(p) => {
                let c = p.radiance(d.as_dvec3());
                [c.x as f32, c.y as f32, c.z as f32, 1.0]
            }
        }
    }
}
