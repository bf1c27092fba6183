//! The bump-mapping measurement: a unit ball displaced by 8 × 4 round bumps of height `scale`
//! (`Bumps(repeat_u: 8, repeat_v: 4)`: b = scale·sin²(8πu)·sin²(4πv)), drawn four ways — its
//! geometric normals, BumpMap, NormalMap of an exact bake, and the displaced geometry itself —
//! and each way's normals against the displaced surface's exact normal ±P'_u × P'_v, evaluated in
//! f64 from the analytic surface where each pixel centre's ray meets it (the undisplaced sphere
//! for the three that shade it, the displaced one for the geometry). The bump charts and the
//! tests share it.

use crate::MirageError;
use crate::trace::camera_ray;
use glam::DVec3;
use mirage_core::RgbaImage;
use std::f64::consts::{PI, TAU};

/// How the ball's detail is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Technique {
    /// The undisplaced ball's own normals: no detail.
    Geometric,
    /// BumpMap with the height's analytic derivatives.
    Bump,
    /// NormalMap of a BakeNormalMap for the sphere (f32 texels) of this side.
    NormalMap { resolution: u32 },
    /// The ball tessellated with this many segments (half as many rings) and displaced.
    Displaced { segments: u32 },
}

impl Technique {
    pub fn name(&self) -> String {
        match self {
            Technique::Geometric => "geometric normals".into(),
            Technique::Bump => "bump map".into(),
            Technique::NormalMap { resolution } => format!("normal map {resolution}²"),
            Technique::Displaced { segments } => format!("displaced mesh, {segments} segments"),
        }
    }
}

/// The picture's side in pixels.
pub const SIZE: u32 = 128;
/// The undisplaced ball's segments (and half as many rings) in [`graph`]: fine enough that its
/// own normal error (~4e-5 rad) stays below what is measured.
pub const SEGMENTS: u32 = 512;
const HEIGHT: &str = "Bumps(repeat_u: 8, repeat_v: 4)";
const EYE: DVec3 = DVec3::new(0.0, 0.5, 3.2);

/// The graph of `technique` at height `scale`: a G-buffer, the technique's normal, Blinn-Phong
/// shading with it (so that a timing includes what a frame does); outputs `normal`, `depth`, `lit`.
pub fn graph(technique: Technique, scale: f64) -> String {
    graph_on(technique, scale, SEGMENTS)
}

/// [`graph`] with an undisplaced ball of `base` segments for the techniques that shade it.
pub fn graph_on(technique: Technique, scale: f64, base: u32) -> String {
    let (segments, displace) = match technique {
        Technique::Displaced { segments } => (segments, format!(", displace: (height: {HEIGHT}, scale: {scale})")),
        _ => (base, String::new()),
    };
    let (nodes, normal) = match technique {
        Technique::Geometric | Technique::Displaced { .. } => (String::new(), "gbuf.normal"),
        Technique::Bump => (format!(r#""bump": BumpMap(gbuffer: "gbuf", height: {HEIGHT}, scale: {scale}),"#), "bump.normal"),
        Technique::NormalMap { resolution } => (
            format!(
                r#""bake": BakeNormalMap(height: {HEIGHT}, scale: {scale}, surface: Sphere(radius: 1), resolution: {resolution}),
        "map":  NormalMap(gbuffer: "gbuf", map: "bake"),"#
            ),
            "map.normal",
        ),
    };
    format!(
        r#"Graph(
    size: ({SIZE}, {SIZE}),
    scene: Scene(
        cameras: {{ "main": (position: ({}, {}, {}), look_at: (0, 0, 0), fov_y: 40) }},
        materials: {{ "clay": (base_color: (0.7, 0.45, 0.3), specular: (0.4, 0.4, 0.4), shininess: 32) }},
        objects: {{ "ball": (mesh: Sphere(radius: 1, segments: {segments}, rings: {}{displace}), material: "clay") }},
        lights: [Directional(direction: (-0.5, -0.6, -0.7), color: (1, 1, 1), intensity: 1), Ambient(color: (1, 1, 1), intensity: 0.2)],
    ),
    nodes: {{
        "gbuf": Raster,
        {nodes}
        "lit":  Shade(gbuffer: "gbuf", normal: "{normal}", model: BlinnPhong),
    }},
    outputs: {{ "normal": "{normal}", "depth": "gbuf.depth", "lit": "lit" }},
)"#,
        EYE.x,
        EYE.y,
        EYE.z,
        segments / 2
    )
}

/// A graph of the ball's exact normal map alone (output `map`), as [`graph`]'s NormalMap bakes it.
pub fn bake_graph(resolution: u32, scale: f64) -> String {
    format!(
        r#"Graph(size: ({resolution}, {resolution}), nodes: {{ "bake": BakeNormalMap(height: {HEIGHT}, scale: {scale}, surface: Sphere(radius: 1), resolution: {resolution}) }}, outputs: {{ "map": "bake" }})"#
    )
}

/// The unit sphere's direction at (u, v), as the Sphere mesh parametrises it (φ = 2πu around +y
/// from −x towards +z, θ = πv from +y), and its derivatives.
fn frame(u: f64, v: f64) -> [DVec3; 3] {
    let ((sp, cp), (st, ct)) = ((TAU * u).sin_cos(), (PI * v).sin_cos());
    [DVec3::new(-cp * st, ct, sp * st), TAU * DVec3::new(sp * st, 0.0, cp * st), PI * DVec3::new(-cp * ct, -st, sp * ct)]
}

/// (u, v) of a unit direction.
fn uv_of(d: DVec3) -> (f64, f64) {
    let u = d.z.atan2(-d.x) / TAU;
    (u.rem_euclid(1.0), d.y.clamp(-1.0, 1.0).acos() / PI)
}

/// b, b_u, b_v at (u, v).
fn height(scale: f64, u: f64, v: f64) -> [f64; 3] {
    let (a, c) = ((PI * 8.0 * u).sin(), (PI * 4.0 * v).sin());
    [scale * a * a * c * c, scale * 8.0 * PI * (TAU * 8.0 * u).sin() * c * c, scale * a * a * 4.0 * PI * (TAU * 4.0 * v).sin()]
}

/// The displaced surface's exact unit normal at (u, v): P' = (1 + b) D, so
/// P'_u = b_u D + (1 + b) D_u and P'_v = b_v D + (1 + b) D_v, oriented outwards.
pub fn exact_normal(scale: f64, u: f64, v: f64) -> DVec3 {
    let [d, d_u, d_v] = frame(u, v);
    let [b, b_u, b_v] = height(scale, u, v);
    let c = (d * b_u + d_u * (1.0 + b)).cross(d * b_v + d_v * (1.0 + b));
    // At a pole the cross product vanishes: the normal is the direction itself there.
    c.try_normalize().map_or(d, |n| n * n.dot(d).signum())
}

/// Where the ray from the eye along unit `dir` meets the surface `technique` draws: the unit
/// sphere, or (displaced geometry) the displaced one, by marching between the spheres of radius
/// 1 + scale and 1 (the bumps are ≥ 0) and bisecting the first crossing. Its (u, v).
fn hit(technique: Technique, scale: f64, dir: DVec3) -> Option<(f64, f64)> {
    let sphere = |r: f64| {
        let b = EYE.dot(dir);
        let disc = b * b - (EYE.length_squared() - r * r);
        (disc >= 0.0).then(|| (-b - disc.sqrt(), -b + disc.sqrt()))
    };
    if !matches!(technique, Technique::Displaced { .. }) {
        let (t, _) = sphere(1.0)?;
        return Some(uv_of((EYE + dir * t).normalize()));
    }
    let inside = |t: f64| {
        let p = EYE + dir * t;
        let (u, v) = uv_of(p.normalize());
        p.length() - (1.0 + height(scale, u, v)[0]) < 0.0
    };
    let (t0, t1) = sphere(1.0 + scale)?;
    let steps = 400;
    let step = (t1 - t0) / f64::from(steps);
    let mut t = t0;
    for _ in 0..steps {
        if inside(t + step) {
            let (mut lo, mut hi) = (t, t + step);
            for _ in 0..50 {
                let mid = 0.5 * (lo + hi);
                if inside(mid) { hi = mid } else { lo = mid }
            }
            return Some(uv_of((EYE + dir * hi).normalize()));
        }
        t += step;
    }
    None
}

/// RMS angle (radians) between the `normal` output of [`graph`]'s run and the exact normal, over
/// the pixels whose 3 × 3 neighbourhood the drawn ball and the traced surface both cover (no
/// silhouette); `scene` is the graph's.
pub fn normal_error(outputs: &[(String, RgbaImage)], scene: &mirage_scene::Scene, technique: Technique, scale: f64) -> Result<f64, MirageError> {
    let get = |name: &str| outputs.iter().find(|(n, _)| n == name).map(|(_, i)| i).ok_or_else(|| MirageError::Internal(format!("bump measurement: no output `{name}`")));
    let (normal, depth) = (get("normal")?, get("depth")?);
    let camera = scene.camera("main").ok_or_else(|| MirageError::Internal("bump measurement: no camera `main`".into()))?;
    let n = SIZE as usize;
    let truth: Vec<Option<DVec3>> = (0..n * n)
        .map(|i| hit(technique, scale, camera_ray(camera, (SIZE, SIZE), (i % n) as u32, (i / n) as u32)).map(|(u, v)| exact_normal(scale, u, v)))
        .collect();
    let covered = |x: usize, y: usize| depth.pixels()[y * n + x][3] == 1.0 && truth[y * n + x].is_some();
    let (mut sum, mut count) = (0.0, 0usize);
    for y in 1..n - 1 {
        for x in 1..n - 1 {
            if !(y - 1..=y + 1).all(|yy| (x - 1..=x + 1).all(|xx| covered(xx, yy))) {
                continue;
            }
            let p = normal.pixels()[y * n + x];
            let got = DVec3::new(p[0].into(), p[1].into(), p[2].into());
            let exact = truth[y * n + x].unwrap_or_default();
            // By atan2: acos of a dot product near 1 would turn f32 rounding into 4e-4 rad.
            let angle = got.cross(exact).length().atan2(got.dot(exact));
            sum += angle * angle;
            count += 1;
        }
    }
    if count == 0 {
        return Err(MirageError::Internal("bump measurement: the ball covers no pixel".into()));
    }
    Ok((sum / count as f64).sqrt())
}

/// The least-squares slope of log(error) against log(scale): the rate at which the error falls.
pub fn fitted_rate(points: &[(f64, f64)]) -> f64 {
    let logs: Vec<(f64, f64)> = points.iter().map(|&(s, e)| (s.ln(), e.ln())).collect();
    let n = logs.len() as f64;
    let (mx, my) = (logs.iter().map(|p| p.0).sum::<f64>() / n, logs.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}
