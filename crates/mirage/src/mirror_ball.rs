//! The mirror-ball measurement of environment mapping: a mirror ball reflecting a procedural
//! environment baked into a layout, and the error of the reflection against the environment's
//! exact value along the exact reflection direction (in f64, from the G-buffer's own position
//! and normal, so only the map's layout, resolution and filtering are measured). The
//! environment-map chart and tests share it.

use crate::MirageError;
use glam::DVec3;
use mirage_core::RgbaImage;
use mirage_core::envmap::Procedural;

/// The sky of the chart and the tests, as a graph states it.
pub const SKY: &str = "Sky(zenith: (0.1, 0.3, 0.9, 1), horizon: (0.8, 0.85, 0.95, 1), ground: (0.3, 0.25, 0.2, 1), sun_elevation: 30, sun_azimuth: 160, sun_radius: 6, sun_color: (4, 3.5, 3, 1))";

/// [`SKY`] as a formula, with the sun's direction as the EnvMap spec documents it:
/// (cos e · sin a, sin e, −cos e · cos a) for elevation e and azimuth a.
pub fn sky() -> Procedural {
    let (e, a) = (30f64.to_radians(), 160f64.to_radians());
    Procedural::Sky {
        zenith: [0.1, 0.3, 0.9],
        horizon: [0.8, 0.85, 0.95],
        ground: [0.3, 0.25, 0.2],
        sun: [e.cos() * a.sin(), e.sin(), -e.cos() * a.cos()],
        sun_radius: 6f64.to_radians(),
        sun_color: [4.0, 3.5, 3.0],
    }
}

/// A mirror ball (reflectivity 1, black) filling most of a `size`² view from the origin,
/// reflecting `source` baked into `layout` (EnvMap's parameters); outputs the reflection, the
/// G-buffer's depth, position and normal, and (`with_map`) the map.
pub fn graph(source: &str, layout: &str, size: u32, with_map: bool) -> String {
    let map = if with_map { r#""map": "env", "# } else { "" };
    format!(
        r#"Graph(
    size: ({size}, {size}),
    scene: Scene(
        cameras: {{ "main": (position: (0, 0, 0), look_at: (0, 0, -3), fov_y: 45) }},
        materials: {{ "mirror": (base_color: (0, 0, 0), reflectivity: 1) }},
        objects: {{ "ball": (mesh: Sphere(radius: 1, segments: 96, rings: 48), material: "mirror", translate: (0, 0, -3)) }},
    ),
    nodes: {{
        "env":  EnvMap(source: {source}, layout: {layout}),
        "gbuf": Raster,
        "lit":  Shade(gbuffer: "gbuf", model: Unlit),
        "refl": EnvReflect(gbuffer: "gbuf", color: "lit", env: "env"),
    }},
    outputs: {{ "refl": "refl", {map}"depth": "gbuf.depth", "position": "gbuf.position", "normal": "gbuf.normal" }},
)"#
    )
}

/// RMSE over RGB of the pixels the ball covers: the reflection against `truth` along the exact
/// reflection of the eye ray (from the origin) by the G-buffer's surface.
pub fn reflection_error(outputs: &[(String, RgbaImage)], truth: &Procedural) -> Result<f64, MirageError> {
    let get = |name: &str| outputs.iter().find(|(n, _)| n == name).map(|(_, i)| i).ok_or_else(|| MirageError::Internal(format!("mirror ball: no output `{name}`")));
    let (refl, depth, position, normal) = (get("refl")?, get("depth")?, get("position")?, get("normal")?);
    let v = |p: [f32; 4]| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..refl.pixels().len() {
        if depth.pixels()[i][3] != 1.0 {
            continue;
        }
        let (e, nrm) = (v(position.pixels()[i]).normalize(), v(normal.pixels()[i]).normalize());
        let r = e - 2.0 * nrm.dot(e) * nrm;
        sum += (v(refl.pixels()[i]) - truth.radiance(r)).length_squared() / 3.0;
        n += 1;
    }
    if n == 0 {
        return Err(MirageError::Internal("mirror ball: the ball covers no pixel".into()));
    }
    Ok((sum / n as f64).sqrt())
}
