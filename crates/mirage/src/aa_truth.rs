//! Edge anti-aliasing against the exact answer: the covered area of each pixel, from the
//! scene's triangles projected and clipped against the pixel square in f64
//! ([`mirage_core::coverage`]), independent of the rasteriser. Jittered subframes over the pixel
//! (a box filter) converge to it; with N equal-weight subframes a pixel can only hold k/N, so no
//! pattern beats the per-pixel floor |c − round(cN)/N| (about 1/(N√12) RMS over many edges).

use crate::backend::Backend;
use crate::{MirageError, Registry, load_text};
use glam::{DMat4, DVec3, DVec4};
use mirage_core::{RgbaImage, SubframeContext};
use mirage_scene::Scene;

/// The image size of the scene.
pub const SIZE: (u32, u32) = (128, 96);

/// White unlit convex objects on black, apart on screen (a sphere and a turned cube): a pixel's
/// value is its covered fraction. `accumulate` is `Accumulate`'s parameters.
pub fn graph(accumulate: &str) -> String {
    graph_with("Raster", accumulate)
}

/// [`graph`] with `raster` as the raster node (`Raster(samples: 4)`: MSAA).
pub fn graph_with(raster: &str, accumulate: &str) -> String {
    format!(
        r#"Graph(
    size: ({}, {}),
    scene: Scene(
        cameras: {{ "main": (position: (0, 0.4, 5), look_at: (0, 0, 0), fov_y: 35) }},
        materials: {{ "white": (base_color: (1, 1, 1)) }},
        objects: {{
            "ball": (mesh: Sphere(radius: 0.8, segments: 24, rings: 12), material: "white", translate: (-0.95, 0, 0)),
            "box": (mesh: Cube(size: 0.9), material: "white", translate: (1.0, 0.05, -0.2), rotate: (axis: (0.3, 1, 0.2), degrees: 33)),
        }},
    ),
    nodes: {{
        "gbuf": {raster},
        "lit":  Shade(gbuffer: "gbuf", model: Unlit, background: (0, 0, 0, 1)),
        "acc":  Accumulate(input: "lit", {accumulate}),
    }},
    outputs: {{ "acc": "acc" }},
)"#,
        SIZE.0, SIZE.1
    )
}

/// Each pixel's covered fraction (row-major) for camera `main` of `scene`: the front faces
/// (their normal, by winding, towards the eye) projected in f64 and clipped against the pixel
/// squares. The objects are convex and apart, so front faces do not overlap.
pub fn exact_coverage(scene: &Scene, size: (u32, u32)) -> Result<Vec<f64>, MirageError> {
    let camera = scene.camera("main").ok_or_else(|| MirageError::Internal("the scene has no camera `main`".into()))?;
    let clip_from_world = camera.projection(size.0 as f32 / size.1 as f32).as_dmat4() * camera.view_matrix().as_dmat4();
    let eye = camera.position.as_dvec3();
    let (w, h) = (f64::from(size.0), f64::from(size.1));
    let screen = |p: DVec3| {
        let c: DVec4 = clip_from_world * p.extend(1.0);
        [(c.x / c.w + 1.0) * 0.5 * w, (1.0 - c.y / c.w) * 0.5 * h]
    };
    let mut triangles = Vec::new();
    for o in &scene.objects {
        let world: DMat4 = o.world_matrix(0.0).as_dmat4();
        let p: Vec<DVec3> = o.mesh.positions.iter().map(|v| world.transform_point3(v.as_dvec3())).collect();
        for t in o.mesh.indices.chunks_exact(3) {
            let [a, b, c] = [p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]];
            if (b - a).cross(c - a).dot(eye - a) > 0.0 {
                triangles.push([screen(a), screen(b), screen(c)]);
            }
        }
    }
    let mut coverage = vec![0.0; size.0 as usize * size.1 as usize];
    mirage_core::coverage::add_coverage(&triangles, size, &mut coverage);
    // Overlapping front faces would count twice.
    if let Some(c) = coverage.iter().find(|&&c| c > 1.0 + 1e-9) {
        return Err(MirageError::Internal(format!("front faces overlap: a pixel is covered {c} times")));
    }
    Ok(coverage)
}

/// The exact coverage of [`graph`]'s scene.
pub fn truth() -> Result<Vec<f64>, MirageError> {
    let registry = Registry::with_builtins();
    let loaded = load_text("aa.ron", graph("subframes: 1"), &registry)?;
    let scene = loaded.plan.scene.clone().ok_or_else(|| MirageError::Internal("the graph has no scene".into()))?;
    exact_coverage(&scene, loaded.plan.size)
}

/// The pixels on an edge: partly covered.
fn edges(exact: &[f64]) -> impl Iterator<Item = (usize, f64)> + '_ {
    exact.iter().copied().enumerate().filter(|&(_, c)| c > 1e-9 && c < 1.0 - 1e-9)
}

/// RMS error over the edge pixels, in 8-bit levels (255 × the covered fraction), of the red
/// channel of `image` against `exact`.
pub fn edge_error(image: &RgbaImage, exact: &[f64]) -> f64 {
    let (sum, count) = edges(exact).fold((0.0, 0usize), |(s, n), (i, c)| (s + (f64::from(image.pixels()[i][0]) - c).powi(2), n + 1));
    255.0 * (sum / count.max(1) as f64).sqrt()
}

/// The least any N equal-weight subframes can err on these edges, in 8-bit levels: each pixel
/// can only hold k/N, so its error is at least |c − round(cN)/N|.
pub fn floor(exact: &[f64], n: usize) -> f64 {
    let n = n as f64;
    let (sum, count) = edges(exact).fold((0.0, 0usize), |(s, k), (_, c)| (s + (c - (c * n).round() / n).powi(2), k + 1));
    255.0 * (sum / count.max(1) as f64).sqrt()
}

/// The floor for coverage spread evenly between the levels: 255 / (N·√12).
pub fn uniform_floor(n: usize) -> f64 {
    255.0 / (n as f64 * 12f64.sqrt())
}

/// The patterns compared, as `Accumulate`'s `pattern` values.
pub const PATTERNS: [(&str, &str); 7] = [
    ("Grid", "Grid"),
    ("RotatedGrid", "RotatedGrid"),
    ("Stratified", "Stratified(seed: 1)"),
    ("Sobol", "Sobol(seed: 1)"),
    ("Halton", "Halton"),
    ("R2", "R2"),
    ("Random", "Random(seed: 1)"),
];

/// Subframe counts: squares (for the grids) and powers of 2 (for Sobol).
pub const COUNTS: [usize; 5] = [1, 4, 16, 64, 256];

/// 4× MSAA (Vulkan's standard positions, one frame): the edge error of its 4 samples. Jittered
/// subframes over MSAA would not add up to the pixel's box (each subframe's 4 samples spread by
/// the whole jitter square reach into the neighbours), so it is one point.
pub fn msaa_error(registry: &Registry, backend: &Backend, exact: &[f64]) -> Result<f64, MirageError> {
    let image = render(registry, backend, &graph_with("Raster(samples: 4)", "subframes: 1, jitter: false, buffer: Rgba32Float"))?;
    Ok(edge_error(&image, exact))
}

/// The edge error of every pattern at every count, rendered with `backend` in an f32 buffer.
pub fn pattern_errors(registry: &Registry, backend: &Backend, exact: &[f64]) -> Result<Vec<(&'static str, Vec<(usize, f64)>)>, MirageError> {
    PATTERNS
        .iter()
        .map(|&(name, pattern)| {
            let points = COUNTS
                .iter()
                .map(|&n| {
                    let image = render(registry, backend, &graph(&format!("subframes: {n}, pattern: {pattern}, buffer: Rgba32Float")))?;
                    Ok((n, edge_error(&image, exact)))
                })
                .collect::<Result<_, MirageError>>()?;
            Ok((name, points))
        })
        .collect()
}

/// The last output of graph `text` run once on `backend`.
pub(crate) fn render(registry: &Registry, backend: &Backend, text: &str) -> Result<RgbaImage, MirageError> {
    let loaded = load_text("aa.ron", text, &registry)?;
    let mut images = backend.prepare(loaded.plan)?.run(&SubframeContext::default(), |_, _| {})?;
    images.pop().map(|(_, i)| i).ok_or_else(|| MirageError::Internal("the graph has no output".into()))
}
