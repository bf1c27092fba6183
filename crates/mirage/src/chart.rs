//! `mirage chart`: the charts that show a technique's behaviour, as SVG (plotters).

use crate::backend::Backend;
use crate::{MirageError, Registry, load_text};
use mirage_core::SubframeContext;
use mirage_core::fog::{FogMode, fog_factor};
use plotters::prelude::*;
use std::path::Path;

/// Where a chart's legend goes: where its curves leave room.
#[derive(Clone, Copy, Debug)]
pub enum Legend {
    UpperLeft,
    UpperRight,
    LowerRight,
    LowerLeft,
}

/// One curve: a name and its points.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// The Pareto front of error-against-time series: the points no other point beats in both time
/// and error (fastest first), as one more series to draw over them. A slower point must be at
/// least 1 % more accurate to count: equal errors measured a rounding apart are no gain.
pub fn with_pareto_front(mut series: Vec<Series>) -> Vec<Series> {
    let mut all: Vec<(f64, f64)> = series.iter().flat_map(|s| s.points.iter().copied()).filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in all {
        if front.last().is_none_or(|q| p.1 < 0.99 * q.1) {
            front.push(p);
        }
    }
    series.push(Series { name: "Pareto front".into(), points: front });
    series
}

/// The name prefix of a series of failure marks: [`line_chart`] draws them as crosses.
pub const FAILS: &str = "fails: ";

/// The series with their points in the opposite order: a sweep listed from coarse to fine, in
/// the order that drives it into failure (for [`with_failure_marks`]).
pub fn toward_coarse(mut series: Vec<Series>) -> Vec<Series> {
    series.iter_mut().for_each(|s| s.points.reverse());
    series
}

/// Where each method of a stability sweep fails: for each series, in the order it was swept, the
/// first point whose error reaches `threshold` (none for a series that never does), as one more
/// series, named by `what`, to mark them on the chart.
pub fn with_failure_marks(mut series: Vec<Series>, threshold: f64, what: &str) -> Vec<Series> {
    let marks = series.iter().filter_map(|s| s.points.iter().find(|p| p.1 >= threshold).copied()).collect();
    series.push(Series { name: format!("{FAILS}{what}"), points: marks });
    series
}

/// The font every chart is drawn in (DejaVu Sans cut to the characters charts use; its licence
/// beside it): the PNG charts rasterise their text with it, the SVG ones measure it.
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans-subset.ttf");

/// Chart size in pixels, SVG and PNG alike.
const CHART_SIZE: (u32, u32) = (720, 440);

/// Draws line series into an SVG file and the same chart as a PNG beside it (`NAME.png`), each
/// written whole or not at all.
pub fn line_chart(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series], log_xy: bool, legend: Legend) -> Result<(), MirageError> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    if !*REGISTERED.get_or_init(|| plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()) {
        return Err(MirageError::Internal("chart: the embedded font does not load".into()));
    }
    let chart = Chart { title, x_label, y_label, series, log_xy, legend };
    let mut svg = String::new();
    chart.draw(SVGBackend::with_string(&mut svg, CHART_SIZE).into_drawing_area())?;
    let (w, h) = CHART_SIZE;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    chart.draw(BitMapBackend::with_buffer(&mut rgb, CHART_SIZE).into_drawing_area())?;
    // 8-bit values through the linear transfer come back as the same bytes.
    let pixels = rgb.chunks_exact(3).map(|c| [c[0], c[1], c[2], 255].map(|v| f32::from(v) / 255.0)).collect();
    let png = mirage_core::RgbaImage::from_pixels(w, h, pixels).ok_or_else(|| MirageError::Internal("chart: bitmap size".into()))?;
    let png_path = path.with_extension("png");
    mirage_core::io::write_image(&png_path, &png, mirage_core::io::FileFormat::Png8, mirage_core::color::Transfer::Linear, mirage_core::color::Alpha::Straight)
        .map_err(|e| MirageError::Environment(format!("cannot write `{}`: {e}", png_path.display())))?;
    write_atomically(path, svg.as_bytes())
}

/// What [`line_chart`] draws, on any plotters backend.
struct Chart<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: &'a [Series],
    log_xy: bool,
    legend: Legend,
}

impl Chart<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<(), MirageError> {
        let Chart { title, x_label, y_label, series, log_xy, legend } = *self;
        let position = match legend {
            Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
            Legend::UpperRight => SeriesLabelPosition::UpperRight,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
            Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        };
        let fail = |e: &dyn std::fmt::Display| MirageError::Internal(format!("chart: {e}"));
        root.fill(&WHITE).map_err(|e| fail(&e))?;
        let all = series.iter().flat_map(|s| s.points.iter());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in all {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if x0 >= x1 || !x0.is_finite() {
            return Err(MirageError::Internal("chart: no data".into()));
        }
        // Ten distinct colours: a chart of two backends × five techniques names each once.
        let colors = [RED, BLUE, GREEN, MAGENTA, CYAN, BLACK, RGBColor(255, 140, 0), RGBColor(128, 0, 160), RGBColor(0, 128, 128), RGBColor(140, 140, 0)];
        let mut builder = ChartBuilder::on(&root);
        builder.caption(title, ("sans-serif", 20)).margin(14).x_label_area_size(40).y_label_area_size(64);
        let label = |v: &f64| if log_xy { format!("{v:.0e}") } else { format!("{v:.2}") };
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    // Few labels, so that a log axis's many ticks never print over each other.
                    .x_labels(8)
                    .y_labels(8)
                    .x_desc(x_label)
                    .y_desc(y_label)
                    .y_label_formatter(&label)
                    // Whole numbers as they are; a log axis below 1 in exponent form (0.01 is 1e-2).
                    .x_label_formatter(&|v| if log_xy && *v < 1.0 { format!("{v:.0e}") } else { format!("{v:.0}") })
                    .draw()
                    .map_err(|e| fail(&e))?;
                for (i, s) in series.iter().enumerate() {
                    let c = colors[i % colors.len()];
                    // Failure marks (with_failure_marks): crosses, no line between them.
                    if s.name.starts_with(FAILS) {
                        chart
                            .draw_series(s.points.iter().map(|&p| Cross::new(p, 7, c.stroke_width(3))))
                            .map_err(|e| fail(&e))?
                            .label(s.name.as_str())
                            .legend(move |(x, y)| Cross::new((x + 9, y), 5, c.stroke_width(3)));
                        continue;
                    }
                    chart
                        .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
                        .map_err(|e| fail(&e))?
                        .label(s.name.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
                    // Markers only where there are few samples (measurements, not curves).
                    if s.points.len() <= 32 {
                        chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 3, c.filled()))).map_err(|e| fail(&e))?;
                    }
                }
                chart.configure_series_labels().position(position).background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| fail(&e))?;
            }};
        }
        if log_xy {
            let y0 = y0.max(1e-12);
            draw!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0 * 0.8..y1 * 1.25).log_scale()).map_err(|e| fail(&e))?);
        } else {
            draw!(builder.build_cartesian_2d(x0..x1, y0.min(0.0)..y1 * 1.05).map_err(|e| fail(&e))?);
        }
        root.present().map_err(|e| fail(&e))
    }
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), MirageError> {
    let env = |e: std::io::Error| MirageError::Environment(format!("cannot write `{}`: {e}", path.display()));
    let tmp = path.with_extension("svg.tmp");
    std::fs::write(&tmp, bytes).map_err(env)?;
    std::fs::rename(&tmp, path).map_err(env)
}

/// The fog functions the Fog node offers, f against distance (mirage_core::fog::fog_factor).
pub fn fog_functions(far: f32) -> Vec<Series> {
    let modes = [
        ("Linear(start: 4, end: 45)", FogMode::Linear { start: 4.0, end: 45.0 }),
        ("Exp(density: 0.05)", FogMode::Exp { density: 0.05 }),
        ("Exp2(density: 0.045)", FogMode::Exp2 { density: 0.045 }),
    ];
    modes
        .iter()
        .map(|(name, mode)| Series {
            name: name.to_string(),
            points: (0..=200).map(|i| {
                let d = far * i as f32 / 200.0;
                (d as f64, fog_factor(*mode, d) as f64)
            })
            .collect(),
        })
        .collect()
}

/// A floor of `n × 4n` quads receding from the camera, fogged per pixel and per vertex, at
/// `size` (the chart's scene; the convergence tests fit its slopes).
pub fn vertex_fog_graph(n: u32, mode: &str, size: (u32, u32)) -> String {
    vertex_fog_graph_with(n, mode, size, r#""per_vertex": "per_vertex", "per_pixel": "per_pixel""#)
}

/// [`vertex_fog_graph`] with only the `outputs` named (the other branch culled).
fn vertex_fog_graph_with(n: u32, mode: &str, (w, h): (u32, u32), outputs: &str) -> String {
    format!(
        r#"Graph(
    size: ({w}, {h}),
    scene: Scene(
        cameras: {{ "main": (position: (0, 1.6, 4), look_at: (0, 1.0, -10), fov_y: 50, near: 0.1, far: 80) }},
        materials: {{ "floor": (base_color: (0.5, 0.5, 0.5), double_sided: true) }},
        objects: {{ "floor": (mesh: Plane(size: (16, 64), subdivisions: ({n}, {})), material: "floor", translate: (0, 0, -28)) }},
        lights: [ Ambient(color: (1, 1, 1), intensity: 1) ],
    ),
    nodes: {{
        "gbuf": Raster,
        "lit":  Shade(gbuffer: "gbuf", model: Unlit),
        "vf":   VertexFog(mode: {mode}),
        "per_vertex": Fog(color: "lit", depth: "gbuf.depth", factor: "vf", fog_color: (1, 1, 1)),
        "per_pixel":  Fog(color: "lit", depth: "gbuf.depth", mode: {mode}, fog_color: (1, 1, 1)),
    }},
    outputs: {{ {outputs} }},
)"#,
        4 * n
    )
}

/// RMSE of per-vertex against per-pixel fog as the floor's mesh gets finer (CPU backend).
pub fn vertex_fog_error(registry: &Registry) -> Result<Vec<Series>, MirageError> {
    let backend = Backend::cpu(registry, None)?;
    let mut out = Vec::new();
    for (name, mode) in [("Linear", "Linear(start: 4, end: 45)"), ("Exp", "Exp(density: 0.05)"), ("Exp2", "Exp2(density: 0.045)")] {
        let mut points = Vec::new();
        for n in [1u32, 2, 4, 8, 16, 32, 64] {
            let loaded = load_text(format!("vertex-fog-{n}"), vertex_fog_graph(n, mode, (256, 160)), &registry)?;
            let images = backend.prepare(loaded.plan)?.run(&SubframeContext::default(), |_, _| {})?;
            let get = |k: &str| images.iter().find(|(n, _)| n == k).map(|(_, i)| i);
            let (Some(v), Some(p)) = (get("per_vertex"), get("per_pixel")) else {
                return Err(MirageError::Internal("vertex fog chart: missing output".into()));
            };
            let m = mirage_core::metrics::compare(v, p).ok_or_else(|| MirageError::Internal("size mismatch".into()))?;
            let triangles = 2 * n * 4 * n;
            points.push((triangles as f64, m.rmse));
        }
        out.push(Series { name: name.to_string(), points });
    }
    Ok(out)
}

/// Per-vertex fog against the clock: on each of `backends`, the median frame time of the
/// per-vertex branch of [`vertex_fog_graph`] (Exp2) and its RMSE against the per-pixel branch as
/// the floor gets finer (2 … 32,768 triangles, 256 × 160); and the per-pixel branch's time alone,
/// which the caller states beside the chart (its error is the reference's own: none).
pub fn fog_error_time(registry: &Registry, backends: &[Backend]) -> Result<(Vec<Series>, Vec<(String, f64)>), MirageError> {
    let mode = "Exp2(density: 0.045)";
    let (mut series, mut per_pixel) = (Vec::new(), Vec::new());
    for backend in backends {
        let name = backend.name();
        let mut points = Vec::new();
        for n in [1u32, 2, 4, 8, 16, 32, 64] {
            let (reference, ms_pixel, _) = timed_runs(registry, backend, "fog.ron", vertex_fog_graph_with(n, mode, (256, 160), r#""per_pixel": "per_pixel""#), 3)?;
            let (vertex, ms, _) = timed_runs(registry, backend, "fog.ron", vertex_fog_graph_with(n, mode, (256, 160), r#""per_vertex": "per_vertex""#), 3)?;
            points.push((ms, rmse(&vertex[0].1, &reference[0].1)?));
            if n == 1 {
                per_pixel.push((name.to_string(), ms_pixel));
            }
        }
        series.push(Series { name: format!("per-vertex Exp2, 2…32768 triangles ({name})"), points });
    }
    Ok((with_pareto_front(series), per_pixel))
}

/// The anti-aliasing test scene: the gallery's objects, small, so a 1,024-subframe reference
/// stays cheap (the chart's scene; the convergence tests fit its slopes). `accumulate` is the
/// Accumulate node's fields.
pub fn aa_graph(accumulate: &str) -> String {
    format!(
        r#"Graph(
    size: (96, 64),
    scene: Scene(
        cameras: {{ "main": (position: (0, 2.2, 6), look_at: (0, 0.7, 0), fov_y: 40) }},
        materials: {{ "red": (base_color: (0.8, 0.12, 0.1)), "blue": (base_color: (0.15, 0.3, 0.8)), "floor": (base_color: (0.6, 0.6, 0.58), double_sided: true) }},
        objects: {{
            "ball": (mesh: Sphere(radius: 0.8), material: "red", translate: (-1.3, 0.8, 0)),
            "box": (mesh: Cube(size: 0.7), material: "blue", translate: (0.6, 0.35, -0.5), rotate: (axis: (0, 1, 0), degrees: 30)),
            "ground": (mesh: Plane(size: (12, 12)), material: "floor"),
        }},
        lights: [ Directional(direction: (-0.4, -1, -0.6), intensity: 1.3), Ambient(color: (0.25, 0.3, 0.4), intensity: 0.5) ],
    ),
    nodes: {{
        "gbuf": Raster,
        "lit":  Shade(gbuffer: "gbuf", background: (0.55, 0.65, 0.8, 1)),
        "acc":  Accumulate(input: "lit", {accumulate}),
    }},
    outputs: {{ "acc": "acc" }},
)"#
    )
}

fn rmse(a: &mirage_core::RgbaImage, b: &mirage_core::RgbaImage) -> Result<f64, MirageError> {
    mirage_core::metrics::compare(a, b).map(|m| m.rmse).ok_or_else(|| MirageError::Internal("size mismatch".into()))
}

/// Anti-aliasing edge error against the exact covered area of each pixel, per pattern and N, in
/// 8-bit levels ([`aa_truth`](crate::aa_truth)), with the floor no N equal-weight subframes can
/// beat on these edges and its value for evenly spread coverage, 255/(N·√12).
pub fn accumulation_patterns(registry: &Registry) -> Result<Vec<Series>, MirageError> {
    use crate::aa_truth::{COUNTS, floor, pattern_errors, truth, uniform_floor};
    let exact = truth()?;
    let backend = Backend::cpu(registry, None)?;
    let mut out: Vec<Series> = pattern_errors(registry, &backend, &exact)?
        .into_iter()
        .map(|(name, points)| Series { name: name.into(), points: points.into_iter().map(|(n, e)| (n as f64, e)).collect() })
        .collect();
    out.push(Series { name: "4× MSAA".into(), points: vec![(4.0, crate::aa_truth::msaa_error(registry, &backend, &exact)?)] });
    out.push(Series { name: "floor: k/N levels".into(), points: COUNTS.iter().map(|&n| (n as f64, floor(&exact, n))).collect() });
    out.push(Series { name: "255/(N·√12)".into(), points: COUNTS.iter().map(|&n| (n as f64, uniform_floor(n))).collect() });
    Ok(out)
}

/// Accumulation-buffer precision: each buffer against the most exact sum of the same N subframes
/// on the same backend — the CPU's f64 buffer, or on a backend without one (the GPU) its Kahan
/// sum. (The GPU's subframes are not the CPU's to the bit: samples exactly on an edge may fall to
/// the other side, so a comparison across backends would measure the rasterisers.)
pub fn accumulation_precision(registry: &Registry, backends: &[Backend]) -> Result<Vec<Series>, MirageError> {
    let ns = [4usize, 16, 64, 256, 1024];
    let mut out = Vec::new();
    for backend in backends {
        let render = |buffer: &str, n: usize| -> Result<mirage_core::RgbaImage, MirageError> {
            let (outputs, _, _) = run_once(registry, backend, "aa.ron", aa_graph(&format!("subframes: {n}, pattern: R2, buffer: {buffer}")))?;
            outputs.into_iter().last().map(|(_, i)| i).ok_or_else(|| MirageError::Internal("no output".into()))
        };
        let reference = if backend.name() == "cpu" { "Float64" } else { "Kahan" };
        let truths: Vec<_> = ns.iter().map(|&n| render(reference, n)).collect::<Result<_, _>>()?;
        for buffer in ["Rgba8Unorm", "Rgba16Float", "Rgba32Float", "Kahan"].into_iter().filter(|&b| b != reference) {
            let mut points = Vec::new();
            for (&n, truth) in ns.iter().zip(&truths) {
                // A floor keeps exact agreement visible on the log scale.
                points.push((n as f64, rmse(&render(buffer, n)?, truth)?.max(1e-9)));
            }
            out.push(Series { name: format!("{buffer} ({}, against {reference})", backend.name()), points });
        }
    }
    Ok(out)
}

/// One measurement of the environment-map chart.
pub struct EnvPoint {
    pub layout: &'static str,
    pub resolution: u32,
    pub backend: &'static str,
    /// Median wall time of a steady-state frame (the CPU backend bakes the map once per
    /// execution, outside the frame; the GPU bakes it in every frame).
    pub ms: f64,
    pub rmse: f64,
}

/// Environment mapping, error against time: the mirror ball (256²) reflecting the sky baked
/// into each layout at 32…1024, on each of `backends`; the error against the exact sky along
/// the exact reflections ([`mirror_ball`](crate::mirror_ball)), the time the median of five
/// frames after a warm-up.
pub fn envmap_error_time(registry: &Registry, backends: &[Backend]) -> Result<(Vec<Series>, Vec<EnvPoint>), MirageError> {
    let truth = crate::mirror_ball::sky();
    let (mut series, mut points) = (Vec::new(), Vec::new());
    for backend in backends {
        for (layout, field) in [("LatLong", "height"), ("Cube", "size"), ("Sphere", "size")] {
            let mut curve = Vec::new();
            for n in [32u32, 64, 128, 256, 512, 1024] {
                let text = crate::mirror_ball::graph(crate::mirror_ball::SKY, &format!("{layout}({field}: {n})"), 256, false);
                let (outputs, ms, _) = timed_run(registry, backend, &format!("mirror-ball-{layout}-{n}"), text)?;
                let rmse = crate::mirror_ball::reflection_error(&outputs, &truth)?;
                curve.push((ms, rmse));
                points.push(EnvPoint { layout, resolution: n, backend: backend.name(), ms, rmse });
            }
            series.push(Series { name: format!("{layout} ({})", backend.name()), points: curve });
        }
    }
    Ok((series, points))
}

/// What environment mapping assumes away, against distance: the mirror ball (Cube 256, 128²)
/// with an unlit ball beside it at each distance (centre to centre), the environment-mapped
/// reflection against a ray tracer's ([`mirror_ball::traced`](crate::mirror_ball::traced)),
/// on the CPU; and the map's own error with no neighbour, for scale. Also the two pictures at
/// the closest distance (environment-mapped, ray-traced).
pub fn envmap_parallax(registry: &Registry) -> Result<(Vec<Series>, [mirage_core::RgbaImage; 2]), MirageError> {
    use crate::mirror_ball::{Neighbour, SKY, graph, graph_with_neighbour, reflection_error, sky, traced};
    let backend = Backend::cpu(registry, None)?;
    let layout = "Cube(size: 256)";
    let run = |text: String| -> Result<Vec<(String, mirage_core::RgbaImage)>, MirageError> {
        let loaded = load_text("parallax.ron", text, &registry)?;
        Ok(backend.prepare(loaded.plan)?.run(&SubframeContext::default(), |_, _| {})?)
    };
    let alone = reflection_error(&run(graph(SKY, layout, 128, false))?, &sky())?;
    let distances = [8.0, 6.0, 4.0, 3.0, 2.4, 2.0, 1.7, 1.5];
    let (mut errors, mut pictures) = (Vec::new(), None);
    for d in distances {
        let n = Neighbour::at(d);
        let outputs = run(graph_with_neighbour(layout, 128, &n))?;
        let (picture, error) = traced(&outputs, &sky(), &n)?;
        errors.push((d, error));
        let mapped = outputs.into_iter().find(|(k, _)| k == "refl").map(|(_, i)| i).ok_or_else(|| MirageError::Internal("no reflection".into()))?;
        pictures = Some([mapped, picture]);
    }
    let series = vec![
        Series { name: "environment-mapped against ray-traced".into(), points: errors },
        Series { name: "the map's own error (no neighbour)".into(), points: distances.iter().map(|&d| (d, alone)).collect() },
    ];
    Ok((series, pictures.ok_or_else(|| MirageError::Internal("no distances".into()))?))
}

/// Per-vertex against per-pixel sphere mapping as the ball's mesh gets finer (CPU backend, 192²):
/// over the whole ball and over its rim ([`mirror_ball::texgen_error`](crate::mirror_ball::texgen_error)),
/// against the number of triangles.
pub fn sphere_texgen_error(registry: &Registry) -> Result<Vec<Series>, MirageError> {
    let backend = Backend::cpu(registry, None)?;
    let (mut all, mut rim) = (Vec::new(), Vec::new());
    for segments in [8u32, 16, 32, 64, 128, 256] {
        let loaded = load_text(format!("texgen-{segments}"), crate::mirror_ball::texgen_graph(segments, 192), &registry)?;
        let outputs = backend.prepare(loaded.plan)?.run(&SubframeContext::default(), |_, _| {})?;
        let (e_all, e_rim) = crate::mirror_ball::texgen_error(&outputs)?;
        let triangles = f64::from(segments * (segments / 2) * 2);
        all.push((triangles, e_all));
        rim.push((triangles, e_rim));
    }
    Ok(vec![Series { name: "the whole ball".into(), points: all }, Series { name: "its rim (n·v < 0.26)".into(), points: rim }])
}

/// Runs `text` (a graph) on `backend` once: its outputs, 0 ms, and its scene (empty without).
fn run_once(registry: &Registry, backend: &Backend, name: &str, text: String) -> Result<(Vec<(String, mirage_core::RgbaImage)>, f64, std::sync::Arc<mirage_scene::Scene>), MirageError> {
    timed_runs(registry, backend, name, text, 0)
}

/// Runs `text` (a graph) on `backend`: its outputs after a warm-up run, the median of five more
/// runs' wall times (ms), and its scene.
fn timed_run(registry: &Registry, backend: &Backend, name: &str, text: String) -> Result<(Vec<(String, mirage_core::RgbaImage)>, f64, std::sync::Arc<mirage_scene::Scene>), MirageError> {
    timed_runs(registry, backend, name, text, 5)
}

fn timed_runs(registry: &Registry, backend: &Backend, name: &str, text: String, runs: usize) -> Result<(Vec<(String, mirage_core::RgbaImage)>, f64, std::sync::Arc<mirage_scene::Scene>), MirageError> {
    let loaded = load_text(name.to_owned(), text, &registry)?;
    let scene = loaded.plan.scene.clone().unwrap_or_default();
    let (outputs, ms) = timed_plan_runs(backend, loaded.plan, runs)?;
    Ok((outputs, ms, scene))
}

/// Runs `plan` once to warm up, then `runs` times: the last outputs and the median time in ms
/// (0 with no timed run).
fn timed_plan_runs(backend: &Backend, plan: std::sync::Arc<mirage_graph::Plan>, runs: usize) -> Result<(Vec<(String, mirage_core::RgbaImage)>, f64), MirageError> {
    let mut exec = backend.prepare(plan)?;
    let mut outputs = exec.run(&SubframeContext::default(), |_, _| {})?;
    let mut times = Vec::new();
    for _ in 0..runs {
        let start = std::time::Instant::now();
        outputs = exec.run(&SubframeContext::default(), |_, _| {})?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    Ok((outputs, median(times)))
}

fn median(mut times: Vec<f64>) -> f64 {
    times.sort_by(f64::total_cmp);
    times.get(times.len() / 2).copied().unwrap_or(0.0)
}

/// Bump mapping's normal error against the height of the bumps (bump_truth's ball, CPU; the GPU
/// agrees to three digits, tests/bump.rs): geometric normals, the bump formula and a normal map
/// baked from the exact displaced surface, each with its rate fitted over 0.08 … 0.01 (below,
/// the mesh's own error, ~4e-5, takes over).
pub fn bump_error_height(registry: &Registry) -> Result<Vec<Series>, MirageError> {
    use crate::bump_truth::{Technique, fitted_rate, graph, normal_error};
    let backend = Backend::cpu(registry, None)?;
    let scales = [0.16, 0.08, 0.04, 0.02, 0.01, 0.005];
    let mut series = Vec::new();
    for t in [Technique::Geometric, Technique::Bump, Technique::NormalMap { resolution: 1024 }] {
        let mut points = Vec::new();
        for s in scales {
            let (outputs, _, scene) = timed_run(registry, &backend, "bump.ron", graph(t, s))?;
            points.push((s, normal_error(&outputs, &scene, t, s)?));
        }
        let name = match t {
            // The exact bake's error is its filtering's and the mesh's: no rate of the height.
            Technique::NormalMap { .. } => format!("{}, exact bake", t.name()),
            _ => format!("{} (rate {:.2})", t.name(), fitted_rate(&points[1..5])),
        };
        series.push(Series { name, points });
    }
    Ok(series)
}

/// The segments of the ball the error-against-time chart shades (its own normals are off by
/// ~3e-4 rad, below the bump formula's error at its height).
pub const BUMP_TIME_BASE: u32 = 128;

/// One technique's point of the bump error-against-time chart.
pub struct BumpPoint {
    pub technique: String,
    pub backend: String,
    pub ms: f64,
    pub error: f64,
}

/// The ball's normal error against its frame time (bump_truth's ball and graph, bumps 0.04 high)
/// per technique and backend: geometric normals, the bump formula and normal maps read from 8-
/// and 16-bit files baked from the exact displaced surface at 128² … 2048², on a ball of
/// [`BUMP_TIME_BASE`] segments as a real-time scene would draw it, and the displaced geometry at
/// 64 … 1024 segments. The maps are baked once, before the timed runs, into `dir`.
pub fn bump_error_time(registry: &Registry, backends: &[Backend], dir: &Path) -> Result<(Vec<Series>, Vec<BumpPoint>), MirageError> {
    use crate::bump_truth::{Technique, normal_error};
    use mirage_core::io::{Content, FileFormat, stage_image};
    let scale = 0.04;
    let graph = |t: Technique, scale: f64| crate::bump_truth::graph_on(t, scale, BUMP_TIME_BASE);
    let (mut series, mut points) = (Vec::new(), Vec::new());
    for backend in backends {
        let mut measure = |name: String, t: Technique, text: String| -> Result<(f64, f64), MirageError> {
            let (outputs, ms, scene) = timed_run(registry, backend, "bump.ron", text)?;
            let error = normal_error(&outputs, &scene, t, scale)?;
            points.push(BumpPoint { technique: name, backend: backend.name().to_owned(), ms, error });
            Ok((ms, error))
        };
        for t in [Technique::Geometric, Technique::Bump] {
            let p = measure(t.name(), t, graph(t, scale))?;
            series.push(Series { name: format!("{} ({})", t.name(), backend.name()), points: vec![p] });
        }
        for (format, bits) in [(FileFormat::Png8, 8), (FileFormat::Png16, 16)] {
            let mut curve = Vec::new();
            for resolution in [128u32, 256, 512, 1024, 2048] {
                // The exact bake, read back from a file as a map made elsewhere would be.
                let t = Technique::NormalMap { resolution };
                let (baked, _, _) = run_once(registry, backend, "bake.ron", crate::bump_truth::bake_graph(resolution, scale))?;
                let map = baked.iter().find(|(n, _)| n == "map").map(|(_, m)| m).ok_or_else(|| MirageError::Internal("bump chart: no map output".into()))?;
                let file = dir.join(format!("bump-map-{resolution}-{bits}.png"));
                stage_image(&file, map, format, Content::Data).and_then(|s| s.commit()).map_err(|e| MirageError::Environment(e.to_string()))?;
                let text = graph(t, scale).replace(r#""map":  NormalMap(gbuffer: "gbuf", map: "bake")"#, &format!(r#""map":  NormalMap(gbuffer: "gbuf", source: File(path: "{}"))"#, file.display()));
                curve.push(measure(format!("normal map {resolution}², {bits}-bit file"), t, text)?);
            }
            series.push(Series { name: format!("normal map, {bits}-bit files 128²…2048² ({})", backend.name()), points: curve });
        }
        let mut curve = Vec::new();
        for segments in [64u32, 128, 256, 512, 1024] {
            let t = Technique::Displaced { segments };
            curve.push(measure(t.name(), t, graph(t, scale))?);
        }
        series.push(Series { name: format!("displaced mesh 64…1024 segments ({})", backend.name()), points: curve });
    }
    Ok((series, points))
}

/// One method's point of the blending error-against-time chart.
pub struct BlendPoint {
    pub method: String,
    pub backend: String,
    pub ms: f64,
    pub rmse: f64,
}

/// RMSE (linear light, RGBA) of a graph's `glass` output against `reference`'s.
fn glass_rmse(outputs: &[(String, mirage_core::RgbaImage)], reference: &[(String, mirage_core::RgbaImage)]) -> Result<f64, MirageError> {
    let get = |o: &[(String, mirage_core::RgbaImage)]| o.iter().find(|(n, _)| n == "glass").map(|(_, i)| i.clone()).ok_or_else(|| MirageError::Internal("glass: no output".into()));
    let (a, b) = (get(outputs)?, get(reference)?);
    mirage_core::metrics::compare(&a, &b).map(|m| m.rmse).ok_or_else(|| MirageError::Internal("glass: sizes differ".into()))
}

/// The tangle of panes and a ball (`glass::tangle`) drawn by each method of TransparentPass —
/// submission order, sorted back to front, depth peeling with 1…8 layers, weighted blended OIT —
/// on each backend: its RMSE against the CPU's exact per-pixel sorted reference, against its
/// frame time (the median of 5 runs).
pub fn blend_error_time(registry: &Registry, backends: &[Backend]) -> Result<(Vec<Series>, Vec<BlendPoint>), MirageError> {
    let cpu = Backend::cpu(registry, None)?;
    let (reference, _, _) = run_once(registry, &cpu, "tangle.ron", crate::glass::tangle("Exact", "Rgba32Float"))?;
    let (mut series, mut points) = (Vec::new(), Vec::new());
    for backend in backends {
        let mut measure = |name: String, order: String| -> Result<(f64, f64), MirageError> {
            let (outputs, ms, _) = timed_run(registry, backend, "tangle.ron", crate::glass::tangle(&order, "Rgba32Float"))?;
            let rmse = glass_rmse(&outputs, &reference)?;
            points.push(BlendPoint { method: name, backend: backend.name().to_owned(), ms, rmse });
            // An exact result (0) is plotted at 1e-9, the log axis's floor.
            Ok((ms, rmse.max(1e-9)))
        };
        for (name, order) in [("submission order", "Submission"), ("sorted back to front", "BackToFront"), ("weighted blended OIT", "WeightedBlended")] {
            let p = measure(name.into(), order.into())?;
            series.push(Series { name: format!("{name} ({})", backend.name()), points: vec![p] });
        }
        let curve = (1..=8).map(|k| measure(format!("depth peeling, {k} layers"), format!("DepthPeeling(layers: {k})"))).collect::<Result<Vec<_>, _>>()?;
        series.push(Series { name: format!("depth peeling 1…8 layers ({})", backend.name()), points: curve });
    }
    Ok((series, points))
}

/// Panes stacked 1…16 deep (`glass::stack`, opacity 0.4) on the CPU: each method's RMSE against
/// the exact reference as the depth complexity grows (weighted blended OIT's error is its
/// approximation's; depth peeling with 4 layers loses what lies behind the fourth).
pub fn oit_depth(registry: &Registry) -> Result<Vec<Series>, MirageError> {
    let cpu = Backend::cpu(registry, None)?;
    let methods = [("weighted blended OIT", "WeightedBlended"), ("depth peeling, 4 layers", "DepthPeeling(layers: 4)"), ("submission order, front to back", "Submission")];
    let mut series: Vec<Series> = methods.iter().map(|(name, _)| Series { name: name.to_string(), points: Vec::new() }).collect();
    for n in 1..=16u32 {
        let (reference, _, _) = run_once(registry, &cpu, "stack.ron", crate::glass::stack(n, 0.4, 0.25, "Exact", "Rgba32Float"))?;
        for (s, (_, order)) in series.iter_mut().zip(methods) {
            let (outputs, _, _) = run_once(registry, &cpu, "stack.ron", crate::glass::stack(n, 0.4, 0.25, order, "Rgba32Float"))?;
            s.points.push((f64::from(n), glass_rmse(&outputs, &reference)?.max(1e-9)));
        }
    }
    Ok(series)
}

#[cfg(test)]
mod tests {
    use super::{Series, with_pareto_front};

    #[test]
    fn a_failure_is_the_first_point_of_a_sweep_past_the_threshold() {
        let s = |name: &str, points: &[(f64, f64)]| Series { name: name.into(), points: points.to_vec() };
        let series = super::with_failure_marks(vec![s("a", &[(1.0, 0.1), (2.0, 0.5), (3.0, 0.2), (4.0, 0.9)]), s("b", &[(8.0, 0.1), (4.0, 0.2)])], 0.4, "over 0.4");
        assert_eq!(series.last().unwrap().points, [(2.0, 0.5)]);
        assert_eq!(series.last().unwrap().name, "fails: over 0.4");
    }

    #[test]
    fn the_pareto_front_keeps_the_points_nothing_beats_in_both_time_and_error() {
        let s = |name: &str, points: &[(f64, f64)]| Series { name: name.into(), points: points.to_vec() };
        let series = with_pareto_front(vec![s("a", &[(1.0, 5.0), (2.0, 3.0), (8.0, 1.0)]), s("b", &[(1.5, 4.0), (3.0, 3.5), (4.0, 2.0), (9.0, 1.0)])]);
        assert_eq!(series.last().unwrap().points, [(1.0, 5.0), (1.5, 4.0), (2.0, 3.0), (4.0, 2.0), (8.0, 1.0)]);
        assert_eq!(series.len(), 3);
        // Slower and better by less than 1 %: no gain.
        let series = with_pareto_front(vec![s("a", &[(1.0, 2.0), (2.0, 1.995), (3.0, 1.9)])]);
        assert_eq!(series.last().unwrap().points, [(1.0, 2.0), (3.0, 1.9)]);
    }
}

/// A lit ball on a fogged floor at `size`², its shading accumulated over `subframes` (Halton
/// jitter): the graph the scaling chart times.
fn scaling_graph(size: u32, subframes: u32) -> String {
    format!(
        r#"Graph(
    size: ({size}, {size}),
    scene: Scene(
        cameras: {{ "main": (position: (0, 1.2, 4), look_at: (0, 0.3, 0), fov_y: 45) }},
        materials: {{ "ball": (base_color: (0.8, 0.3, 0.1), specular: (0.5, 0.5, 0.5), shininess: 40), "floor": (base_color: (0.5, 0.5, 0.5), double_sided: true) }},
        objects: {{
            "ball": (mesh: Sphere(radius: 0.7, segments: 48, rings: 24), material: "ball", translate: (0, 0.7, 0)),
            "floor": (mesh: Plane(size: (20, 20)), material: "floor"),
        }},
        lights: [ Directional(direction: (-0.4, -1, -0.5), intensity: 1.2), Ambient(color: (0.3, 0.35, 0.4), intensity: 0.4) ],
    ),
    nodes: {{
        "gbuf": Raster,
        "lit":  Shade(gbuffer: "gbuf", model: BlinnPhong, background: (0.5, 0.6, 0.7, 1)),
        "fog":  Fog(color: "lit", depth: "gbuf.depth", mode: Exp2(density: 0.08), fog_color: (0.5, 0.6, 0.7, 1)),
        "acc":  Accumulate(input: "fog", subframes: {subframes}, pattern: Halton),
    }},
    outputs: {{ "acc": "acc" }},
)"#
    )
}

/// The framework's scaling: the median frame time of `scaling_graph` against its pixels
/// (128² … 2048², one subframe) and against its subframes (1 … 256 at 256²), per backend.
pub fn scaling(registry: &Registry, backends: &[Backend]) -> Result<(Vec<Series>, Vec<Series>), MirageError> {
    let (mut by_size, mut by_subframes) = (Vec::new(), Vec::new());
    let by_pixels = |backend: &Backend| -> Result<Vec<(f64, f64)>, MirageError> {
        let mut points = Vec::new();
        for size in [128u32, 256, 512, 1024, 2048] {
            let (_, ms, _) = timed_runs(registry, backend, "scaling.ron", scaling_graph(size, 1), 3)?;
            points.push((f64::from(size * size), ms));
        }
        Ok(points)
    };
    // The CPU backend on one thread beside all of them: what the second core buys.
    by_size.push(Series { name: "cpu, 1 thread".into(), points: by_pixels(&Backend::cpu(registry, Some(1))?)? });
    for backend in backends {
        let name = backend.name();
        by_size.push(Series { name: name.into(), points: by_pixels(backend)? });
        let mut points = Vec::new();
        for subframes in [1u32, 4, 16, 64, 256] {
            let (_, ms, _) = timed_runs(registry, backend, "scaling.ron", scaling_graph(256, subframes), 3)?;
            points.push((f64::from(subframes), ms));
        }
        by_subframes.push(Series { name: name.into(), points });
    }
    Ok((by_size, by_subframes))
}

/// Edge anti-aliasing against the clock: the exact-coverage scene ([`aa_truth`](crate::aa_truth))
/// with N = 1 … 256 subframes of three patterns, and 4× MSAA, on each of `backends`: the edge
/// error in 8-bit levels against the median frame time.
pub fn accum_error_time(registry: &Registry, backends: &[Backend]) -> Result<Vec<Series>, MirageError> {
    use crate::aa_truth::{COUNTS, edge_error, graph, graph_with, truth};
    let exact = truth()?;
    let error_of = |outputs: &[(String, mirage_core::RgbaImage)]| outputs.last().map(|(_, i)| edge_error(i, &exact)).ok_or_else(|| MirageError::Internal("no output".into()));
    let mut series = Vec::new();
    for backend in backends {
        let name = backend.name();
        for (pattern, value) in [("Grid", "Grid"), ("Sobol", "Sobol(seed: 1)"), ("Random", "Random(seed: 1)")] {
            let mut points = Vec::new();
            for n in COUNTS {
                let (outputs, ms, _) = timed_runs(registry, backend, "aa.ron", graph(&format!("subframes: {n}, pattern: {value}, buffer: Rgba32Float")), 3)?;
                points.push((ms, error_of(&outputs)?));
            }
            series.push(Series { name: format!("{pattern} 1…256 ({name})"), points });
        }
        let (outputs, ms, _) = timed_runs(registry, backend, "aa.ron", graph_with("Raster(samples: 4)", "subframes: 1, jitter: false, buffer: Rgba32Float"), 3)?;
        series.push(Series { name: format!("4× MSAA ({name})"), points: vec![(ms, error_of(&outputs)?)] });
    }
    Ok(with_pareto_front(series))
}

/// A chain of `n` per-pixel steps after a pattern, at 16² so that the pixels cost next to nothing
/// and what is left is the framework's own cost per node.
fn chain_graph(n: usize) -> String {
    let mut nodes = String::from("\"n0\": Pattern(pattern: Checker(cell: 4)),\n");
    for i in 1..=n {
        nodes.push_str(&format!("\"n{i}\": Mix(a: \"n{}\", b: \"n0\", t: 0.5),\n", i - 1));
    }
    format!("Graph(size: (16, 16), nodes: {{ {nodes} }}, outputs: {{ \"out\": \"n{n}\" }})")
}

/// The node counts [`framework_costs`] sweeps.
pub const CHAIN_LENGTHS: [usize; 5] = [1, 4, 16, 64, 256];

/// The framework's own costs against the node count of a chain of per-pixel steps
/// (`chain_graph`): parsing, checking and compiling (median of 5), and a frame on each of
/// `backends`, fused and unfused (every step its own pass: the slope is the host cost per pass).
pub fn framework_costs(registry: &Registry, backends: &[Backend]) -> Result<Vec<Series>, MirageError> {
    let mut compile = Vec::new();
    for n in CHAIN_LENGTHS {
        let mut times = Vec::new();
        for _ in 0..5 {
            let start = std::time::Instant::now();
            load_text("chain.ron".to_owned(), chain_graph(n), &registry)?;
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
        compile.push((n as f64, median(times)));
    }
    let mut series = vec![Series { name: "parse + check + compile".into(), points: compile }];
    for backend in backends {
        let name = backend.name();
        let (mut fused, mut unfused) = (Vec::new(), Vec::new());
        for n in CHAIN_LENGTHS {
            let plan = load_text("chain.ron".to_owned(), chain_graph(n), &registry)?.plan;
            fused.push((n as f64, timed_plan_runs(backend, plan.clone(), 5)?.1));
            unfused.push((n as f64, timed_plan_runs(backend, std::sync::Arc::new(plan.unfused()), 5)?.1));
        }
        series.push(Series { name: format!("{name} frame, fused"), points: fused });
        series.push(Series { name: format!("{name} frame, one pass per node"), points: unfused });
    }
    Ok(series)
}

/// The cost of one more point of `points` (least squares slope of y against x).
pub fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = (points.iter().map(|p| p.0).sum::<f64>() / n, points.iter().map(|p| p.1).sum::<f64>() / n);
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + (x - mx) * (y - my), b + (x - mx) * (x - mx)));
    sxy / sxx
}
