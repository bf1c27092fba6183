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

/// The mirror ball (reflectivity 1, black, radius 1, `segments` × `segments/2`) at (0, 0, −3),
/// seen from the origin, and the `neighbour` beside it.
fn scene(segments: u32, neighbour: Option<&Neighbour>) -> String {
    let (mut materials, mut objects) = (String::new(), String::new());
    if let Some(n) = neighbour {
        let (c, k) = (n.centre, n.color);
        materials = format!(r#", "paint": (base_color: ({}, {}, {}))"#, k.x, k.y, k.z);
        objects = format!(r#", "near": (mesh: Sphere(radius: {}, segments: 48, rings: 24), material: "paint", translate: ({}, {}, {}))"#, n.radius, c.x, c.y, c.z);
    }
    let rings = (segments / 2).max(2);
    format!(
        r#"Scene(
        cameras: {{ "main": (position: (0, 0, 0), look_at: (0, 0, -3), fov_y: 45) }},
        materials: {{ "mirror": (base_color: (0, 0, 0), reflectivity: 1){materials} }},
        objects: {{ "ball": (mesh: Sphere(radius: 1, segments: {segments}, rings: {rings}), material: "mirror", translate: (0, 0, -3)){objects} }},
    )"#
    )
}

/// A `size`² graph of `scene` with the G-buffer, unlit shading, and `nodes` after them.
fn graph_of(scene: &str, size: u32, nodes: &str, outputs: &str) -> String {
    format!(
        r#"Graph(
    size: ({size}, {size}),
    scene: {scene},
    nodes: {{
        "gbuf": Raster,
        "lit":  Shade(gbuffer: "gbuf", model: Unlit),
        {nodes}
    }},
    outputs: {{ {outputs}"depth": "gbuf.depth", "position": "gbuf.position", "normal": "gbuf.normal" }},
)"#
    )
}

/// The mirror ball filling most of a `size`² view, reflecting `source` baked into `layout`
/// (EnvMap's parameters); outputs the reflection, the G-buffer's depth, position and normal,
/// and (`with_map`) the map.
pub fn graph(source: &str, layout: &str, size: u32, with_map: bool) -> String {
    let nodes = format!(r#""env":  EnvMap(source: {source}, layout: {layout}),
        "refl": EnvReflect(gbuffer: "gbuf", color: "lit", env: "env"),"#);
    graph_of(&scene(96, None), size, &nodes, if with_map { r#""refl": "refl", "map": "env", "# } else { r#""refl": "refl", "# })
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

/// A second ball near the mirror ball, outside the camera's view: what environment mapping
/// assumes away (the environment is far, nothing nearby is reflected). Unlit: its colour is its
/// radiance, as `Shade(model: Unlit)` draws it.
#[derive(Clone, Copy, Debug)]
pub struct Neighbour {
    pub centre: DVec3,
    pub radius: f64,
    pub color: DVec3,
}

impl Neighbour {
    /// At `distance` from the mirror ball's centre, towards the camera's upper right (the side
    /// the mirror shows), radius 0.4, orange.
    pub fn at(distance: f64) -> Self {
        let centre = DVec3::new(0.0, 0.0, -3.0) + DVec3::new(0.6, 0.3, 0.75).normalize() * distance;
        Neighbour { centre, radius: 0.4, color: DVec3::new(1.0, 0.45, 0.1) }
    }

    /// Where the ray from `p` along unit `d` first meets the ball, if it does.
    fn hit(&self, p: DVec3, d: DVec3) -> Option<f64> {
        let oc = p - self.centre;
        let b = oc.dot(d);
        let disc = b * b - (oc.length_squared() - self.radius * self.radius);
        (disc >= 0.0).then(|| -b - disc.sqrt()).filter(|&t| t > 0.0)
    }
}

/// [`graph`] of the sky with `n` in the scene.
pub fn graph_with_neighbour(layout: &str, size: u32, n: &Neighbour) -> String {
    let nodes = format!(r#""env":  EnvMap(source: {SKY}, layout: {layout}),
        "refl": EnvReflect(gbuffer: "gbuf", color: "lit", env: "env"),"#);
    graph_of(&scene(96, Some(n)), size, &nodes, r#""refl": "refl", "#)
}

/// The ray tracer's picture of the mirror ball with `n` beside it: each of the ball's pixels the
/// reflected ray traced from the G-buffer's surface point (the neighbour where it meets it, else
/// the sky's exact value); the other pixels as the graph drew them. And the RMSE over RGB of the
/// ball's pixels between that and the environment-mapped reflection.
pub fn traced(outputs: &[(String, RgbaImage)], sky: &Procedural, n: &Neighbour) -> Result<(RgbaImage, f64), MirageError> {
    let get = |name: &str| outputs.iter().find(|(k, _)| k == name).map(|(_, i)| i).ok_or_else(|| MirageError::Internal(format!("mirror ball: no output `{name}`")));
    let (refl, depth, position, normal) = (get("refl")?, get("depth")?, get("position")?, get("normal")?);
    let v = |p: [f32; 4]| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
    let mut picture = refl.clone();
    let (mut sum, mut count) = (0.0, 0usize);
    for (i, out) in picture.pixels_mut().iter_mut().enumerate() {
        let p = v(position.pixels()[i]);
        // The mirror ball's pixels only (the neighbour is placed outside the view, but be sure).
        if depth.pixels()[i][3] != 1.0 || (p - n.centre).length() < n.radius * 1.1 {
            continue;
        }
        let nrm = v(normal.pixels()[i]).normalize();
        let e = p.normalize();
        let r = (e - 2.0 * nrm.dot(e) * nrm).normalize();
        let c = if n.hit(p, r).is_some() { n.color } else { sky.radiance(r) };
        sum += (v(*out) - c).length_squared() / 3.0;
        count += 1;
        *out = [c.x as f32, c.y as f32, c.z as f32, 1.0];
    }
    if count == 0 {
        return Err(MirageError::Internal("mirror ball: the ball covers no pixel".into()));
    }
    Ok((picture, (sum / count as f64).sqrt()))
}

/// Per-vertex against per-pixel sphere mapping: the mirror ball with `segments` × `segments/2`
/// segments, a checker of directions as a sphere map looked up per pixel (`per_pixel`) and at
/// SphereTexgen's interpolated coordinates (`per_vertex`); the positions and normals too.
pub fn texgen_graph(segments: u32, size: u32) -> String {
    let nodes = r#""env":        EnvMap(source: Checker(cells: 8, a: (1, 0.85, 0.3, 1), b: (0.1, 0.2, 0.5, 1)), layout: Sphere(size: 256)),
        "tg":         SphereTexgen,
        "per_pixel":  EnvReflect(gbuffer: "gbuf", color: "lit", env: "env"),
        "per_vertex": EnvReflect(gbuffer: "gbuf", color: "lit", env: "env", texgen: "tg"),"#;
    graph_of(&scene(segments, None), size, nodes, r#""per_pixel": "per_pixel", "per_vertex": "per_vertex", "#)
}

/// RMSE over RGB between the per-vertex and the per-pixel lookups of [`texgen_graph`]'s outputs:
/// over the whole ball, and over its rim (the pixels whose normal turns more than 75° from the
/// direction to the eye, n·v < 0.26, where r swings towards the sphere map's singularity).
pub fn texgen_error(outputs: &[(String, RgbaImage)]) -> Result<(f64, f64), MirageError> {
    let get = |name: &str| outputs.iter().find(|(k, _)| k == name).map(|(_, i)| i).ok_or_else(|| MirageError::Internal(format!("texgen: no output `{name}`")));
    let (vertex, pixel, depth, position, normal) = (get("per_vertex")?, get("per_pixel")?, get("depth")?, get("position")?, get("normal")?);
    let v = |p: [f32; 4]| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
    let (mut all, mut rim) = ((0.0, 0usize), (0.0, 0usize));
    for i in 0..pixel.pixels().len() {
        if depth.pixels()[i][3] != 1.0 {
            continue;
        }
        let d: f64 = (0..3).map(|c| f64::from(vertex.pixels()[i][c] - pixel.pixels()[i][c]).powi(2)).sum::<f64>() / 3.0;
        all = (all.0 + d, all.1 + 1);
        // The eye is at the origin.
        if v(normal.pixels()[i]).normalize().dot(-v(position.pixels()[i]).normalize()) < 0.26 {
            rim = (rim.0 + d, rim.1 + 1);
        }
    }
    let rmse = |(sum, n): (f64, usize)| if n == 0 { 0.0 } else { (sum / n as f64).sqrt() };
    Ok((rmse(all), rmse(rim)))
}
