//! CPU vs GPU parity of `Raster` and `Shade`, on whatever adapter wgpu finds (lavapipe where
//! there is no GPU). A missing adapter fails these tests; it never skips them.
//!
//! Both backends rasterise by the same rules (8-bit sub-pixel snapping, top-left fill,
//! near/far clipping, depth LESS), so coverage must agree; over pixels both cover, the
//! interpolated attributes differ only by rounding. Bounds (each case prints what it measured
//! with `--nocapture`):
//! * coverage (depth.a) and the visible object (uv.w) agree on ≥ 99.99 % of pixels: where two
//!   surfaces touch, depths equal to an ulp decide the depth test either way;
//! * over pixels where both see the same object: NDC depth within 2e-6; normal within 1e-4,
//!   tangent and bitangent (∂P/∂u, ∂P/∂v) within 1e-4 · (1 + |value|); position within 1e-4 · (1 + |p|), eye depth and distance within
//!   3e-5 · (1 + value), uv and albedo within 5e-5 (the texture is filtered with the CPU's
//!   arithmetic in the shader, so albedo differs only as uv does). On at most 0.01 % of those
//!   pixels an attribute other than depth may exceed its bound by what it changes over 1/256
//!   px there (the snapping grid), never more: lavapipe evaluates its interpolation planes in
//!   f32, and on a silhouette's sliver triangles, where a normal turns by 0.4–1 per pixel, that
//!   is ~2e-4 px of sample position, so a plain max-abs bound would fail on one pixel in 40000;
//! * handedness (from the first vertex), material index and material texel identical;
//! * uncovered pixels hold exactly the background on both;
//! * Shade: RMSE ≤ 2e-6 over the same pixels, Lambert and Unlit;
//! * no NaN or infinity in any output of either backend.
//!
//! Measured on lavapipe (llvmpipe 15 via Vulkan) against a CPU rasteriser that interpolates
//! depth and attributes with weights from the *unsnapped* screen positions (snapping only for
//! the coverage edge functions), as lavapipe's triangle setup does: coverage agrees on
//! ≥ 99.998 % (one pixel at worst), no other-object pixel in these cases, depth ≤ 6.0e-7
//! (1.7e-5 in the one grazing extreme), eye depth ≤ 9.1e-6 (relative), normal ≤ 7.8e-5 but
//! for ≤ 2 sliver pixels an image (≤ 2.3e-4), position ≤ 5.8e-5 (relative), uv ≤ 2.3e-5,
//! albedo ≤ 1.6e-5, shade rmse ≤ 6e-7. Each bound is that times 1.3–3.3 (below).
//! A CPU that takes the weights from the snapped positions (D3D's rule, and mirage-cpu's
//! `SetupTriangle::scan` when this was written) differs from lavapipe by up to 1/512 px of
//! vertex position everywhere: normals exceed 1e-4 on ~2 % of the pixels (up to 4.5e-3) and
//! depth by up to 2.2e-5 near the near plane, and these tests fail, by design.

use mirage_core::color::{Alpha, Transfer};
use mirage_core::io::{FileFormat, write_image};
use mirage_core::{RgbaImage, SubframeContext};
use mirage_gpu::GpuBackend;
use mirage_graph::{Limits, Plan, compile_text};
use mirage_nodes::Registry;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// Disagreement ≤ 1e-4 of the pixels: measured one pixel of 65536 (1.5e-5) to one of 23751
/// (4.2e-5, 4× MSAA), ×2.4–6.5. Also the share of pixels an attribute may exceed its plain
/// bound on (sliver pixels): measured 2 of 41000 (4.9e-5), ×2.
const COVERAGE: f64 = 0.9999;
/// Measured 6.0e-7; ×3.3.
const DEPTH: f64 = 2e-6;
/// One documented extreme (see `triangles_crossing_the_near_plane`): measured 1.7e-5, ×1.8.
const GRAZING_DEPTH: f64 = 3e-5;
/// Measured 7.8e-5 (tangent 7.2e-5) off the sliver pixels; ×1.3.
const NORMAL: f64 = 1e-4;
/// Relative to 1 + |value|: measured 5.8e-5; ×1.7.
const POSITION: f64 = 1e-4;
/// Measured 2.3e-5; ×2.2.
const UV: f64 = 5e-5;
/// Where an attribute changes fast (silhouettes of thin triangles), a difference may also be
/// what moving the sample point by this much (pixels) changes it by: the sub-pixel grid both
/// rasterisers snap vertices to, 1/256.
const SUBPIXEL: f64 = 1.0 / 256.0;
/// Eye depth and distance, relative to 1 + the value: measured 9.1e-6; ×3.3.
const FRAME: f64 = 3e-5;
/// The texture is filtered with the CPU's own arithmetic, so albedo differs only through uv:
/// UV × the test texture's steepest change per unit uv (≈ 5) would allow 2.5e-4; measured
/// 1.6e-5, ×3.1.
const ALBEDO: f64 = 5e-5;
/// Measured 6.0e-7; ×3.3.
const SHADE_RMSE: f64 = 2e-6;

const GBUFFER: [&str; 8] = ["depth", "position", "normal", "tangent", "bitangent", "uv", "albedo", "material"];

fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(Registry::with_builtins)
}

/// One device for the whole file: opening one on lavapipe is slow, and tests share it in turn.
fn gpu() -> MutexGuard<'static, GpuBackend> {
    static GPU: OnceLock<Result<Mutex<GpuBackend>, String>> = OnceLock::new();
    match GPU.get_or_init(|| GpuBackend::new(registry().gpu.clone()).map(Mutex::new).map_err(|e| e.to_string())) {
        Ok(m) => m.lock().unwrap_or_else(|p| p.into_inner()),
        Err(e) => panic!("the GPU backend is required for these tests: {e}"),
    }
}

fn plan(text: &str, dir: &Path) -> Arc<Plan> {
    let reg = registry();
    Arc::new(compile_text("t.ron", &text, dir, &reg.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
}

fn graphs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../graphs")
}

/// A Raster of `camera` (and `objects`, when given) at `size`, with every G-buffer port and
/// both shading models as outputs.
fn graph(size: (u32, u32), scene: &str, camera: &str, objects: Option<&str>) -> String {
    let objects = objects.map(|o| format!(", objects: [{o}]")).unwrap_or_default();
    let ports: Vec<String> = GBUFFER.iter().map(|p| format!("\"{p}\": \"g.{p}\"")).collect();
    format!(
        r#"Graph(
            size: ({}, {}),
            scene: {scene},
            nodes: {{
                "g": Raster(camera: "{camera}"{objects}),
                "lit": Shade(gbuffer: "g", model: Lambert, background: (0.2, 0.3, 0.4, 1)),
                "flat": Shade(gbuffer: "g", model: Unlit, background: (0.5, 0.3, 0.1, 0.5)),
            }},
            outputs: {{ {}, "lit": "lit", "flat": "flat" }},
        )"#,
        size.0,
        size.1,
        ports.join(", ")
    )
}

type Outputs = Vec<(String, RgbaImage)>;

fn run_both(plan: &Arc<Plan>, ctx: &SubframeContext) -> (Outputs, Outputs) {
    let cpu = mirage_cpu::CpuBackend::new(registry().cpu.clone(), None).expect("CPU backend");
    let c = cpu.prepare(plan.clone()).and_then(|mut e| e.run(ctx, |_, _| {})).expect("CPU run");
    let g = gpu().prepare(plan.clone()).and_then(|mut e| e.run(ctx, |_, _| {})).unwrap_or_else(|e| panic!("GPU run: {e}"));
    (c, g)
}

fn output<'a>(outputs: &'a Outputs, name: &str) -> &'a RgbaImage {
    &outputs.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no output `{name}`")).1
}

/// One attribute's differences over the pixels where both backends see the same object.
#[derive(Clone, Copy, Debug, Default)]
struct Diff {
    /// The largest difference.
    max: f64,
    /// The largest ratio of difference to what is allowed at that pixel (≤ 1 passes).
    worst: f64,
    /// Pixels whose difference exceeds the plain bound.
    over: usize,
}

impl Diff {
    /// Adds one pixel's difference `e` against `bound`, plus what moving the sample point by
    /// [`SUBPIXEL`] changes the attribute by there (`change` per pixel, 0 for none).
    fn add(&mut self, e: f64, bound: f64, change: f64) {
        self.max = self.max.max(e);
        self.worst = self.worst.max(e / (bound + change * SUBPIXEL));
        self.over += (e > bound) as usize;
    }
}

/// What one case measured.
#[derive(Debug, Default)]
struct Report {
    pixels: usize,
    covered_cpu: usize,
    covered_gpu: usize,
    covered_both: usize,
    /// Pixels covered on both where the backends see different objects (depth-test ties where
    /// surfaces touch).
    other_object: usize,
    /// Pixels whose coverage and visible object agree, as a fraction.
    agreement: f64,
    depth: Diff,
    /// Eye depth and distance, relative to 1 + the value.
    eye: Diff,
    /// Relative to 1 + |p|.
    position: Diff,
    normal: Diff,
    tangent: Diff,
    bitangent: Diff,
    uv: Diff,
    albedo: Diff,
    /// Handedness or material index that differ on the same object.
    index_mismatches: usize,
    material: f64,
    /// Pixels uncovered on both whose texels are not exactly the background.
    background_mismatches: usize,
    non_finite: usize,
    lit_rmse: f64,
    flat_rmse: f64,
}

fn max_abs(p: &[f32; 4], q: &[f32; 4], channels: std::ops::Range<usize>) -> f64 {
    channels.map(|i| (p[i] as f64 - q[i] as f64).abs()).fold(0.0, f64::max)
}

fn max_rel(p: &[f32; 4], q: &[f32; 4], channels: std::ops::Range<usize>) -> f64 {
    channels.map(|i| (p[i] as f64 - q[i] as f64).abs() / (1.0 + (p[i] as f64).abs())).fold(0.0, f64::max)
}

fn measure(cpu: &Outputs, gpu: &Outputs, far: f32, size: (u32, u32), depth_bound: f64) -> Report {
    let mut r = Report::default();
    for (name, image) in cpu.iter().chain(gpu) {
        let bad = image.pixels().iter().filter(|p| p.iter().any(|c| !c.is_finite())).count();
        if bad > 0 {
            println!("    {bad} non-finite pixels in `{name}`");
        }
        r.non_finite += bad;
    }
    let [cd, cp, cn, ct, cb, cu, ca, cm] = GBUFFER.map(|n| output(cpu, n).pixels());
    let [gd, gp, gn, gt, gb, gu, ga, gm] = GBUFFER.map(|n| output(gpu, n).pixels());
    let (cl, gl) = (output(cpu, "lit").pixels(), output(gpu, "lit").pixels());
    let (cf, gf) = (output(cpu, "flat").pixels(), output(gpu, "flat").pixels());
    let (w, h) = (size.0 as usize, size.1 as usize);
    r.pixels = cd.len();
    let mut background = [[0.0f32; 4]; 8];
    background[0] = [1.0, far, far, 0.0];
    // How fast a CPU image changes at pixel i: the largest difference (by `diff`) to a
    // neighbour on the same object.
    let change = |image: &[[f32; 4]], i: usize, diff: &dyn Fn(&[f32; 4], &[f32; 4]) -> f64| {
        let (x, y) = (i % w, i / w);
        let mut c = 0.0f64;
        for (nx, ny) in [(x.wrapping_sub(1), y), (x + 1, y), (x, y.wrapping_sub(1)), (x, y + 1)] {
            if nx < w && ny < h {
                let j = ny * w + nx;
                if cd[j][3] > 0.0 && cu[j][3] == cu[i][3] {
                    c = c.max(diff(&image[j], &image[i]));
                }
            }
        }
        c
    };
    let (mut lit, mut flat, mut same) = (0.0f64, 0.0f64, 0usize);
    for i in 0..r.pixels {
        let (a, b) = (cd[i][3] > 0.0, gd[i][3] > 0.0);
        r.covered_cpu += a as usize;
        r.covered_gpu += b as usize;
        if a != b {
            continue;
        }
        if !a {
            let texels = [cd[i], cp[i], cn[i], ct[i], cb[i], cu[i], ca[i], cm[i]];
            let gtexels = [gd[i], gp[i], gn[i], gt[i], gb[i], gu[i], ga[i], gm[i]];
            if texels != background || gtexels != background {
                r.background_mismatches += 1;
            }
            continue;
        }
        r.covered_both += 1;
        if cu[i][3] != gu[i][3] {
            r.other_object += 1;
            continue;
        }
        same += 1;
        let abs3 = |p: &[f32; 4], q: &[f32; 4]| max_abs(p, q, 0..3);
        r.depth.add((cd[i][0] as f64 - gd[i][0] as f64).abs(), depth_bound, 0.0);
        r.eye.add(max_rel(&cd[i], &gd[i], 1..3), FRAME, change(cd, i, &|p, q| max_rel(p, q, 1..3)));
        r.position.add(max_rel(&cp[i], &gp[i], 0..3), POSITION, change(cp, i, &|p, q| max_rel(p, q, 0..3)));
        r.normal.add(abs3(&cn[i], &gn[i]), NORMAL, change(cn, i, &abs3));
        // ∂P/∂u and ∂P/∂v keep the surface's scale (an 8 m floor's is 8): relative to 1 + |value|.
        let rel3 = |p: &[f32; 4], q: &[f32; 4]| abs3(p, q) / (1.0 + (0..3).map(|c| f64::from(p[c]).powi(2)).sum::<f64>().sqrt());
        r.tangent.add(rel3(&ct[i], &gt[i]), NORMAL, change(ct, i, &rel3));
        r.bitangent.add(rel3(&cb[i], &gb[i]), NORMAL, change(cb, i, &rel3));
        r.uv.add(max_abs(&cu[i], &gu[i], 0..2), UV, change(cu, i, &|p, q| max_abs(p, q, 0..2)));
        r.albedo.add(max_abs(&ca[i], &ga[i], 0..4), ALBEDO, change(ca, i, &|p, q| max_abs(p, q, 0..4)));
        if ct[i][3] != gt[i][3] || cu[i][2] != gu[i][2] || cn[i][3] != gn[i][3] || cb[i][3] != gb[i][3] {
            r.index_mismatches += 1;
        }
        r.material = r.material.max(max_abs(&cm[i], &gm[i], 0..4));
        for k in 0..4 {
            lit += (cl[i][k] as f64 - gl[i][k] as f64).powi(2);
            flat += (cf[i][k] as f64 - gf[i][k] as f64).powi(2);
        }
    }
    let coverage_mismatches = r.covered_cpu + r.covered_gpu - 2 * r.covered_both;
    r.agreement = (r.pixels - coverage_mismatches - r.other_object) as f64 / r.pixels as f64;
    let n = (4 * same).max(1) as f64;
    (r.lit_rmse, r.flat_rmse) = ((lit / n).sqrt(), (flat / n).sqrt());
    r
}

/// Runs a case on both backends, prints what it measured and checks every bound.
/// `covered` is the range of the covered fraction a sane picture of this case has.
fn check(label: &str, text: &str, dir: &Path, ctx: &SubframeContext, far: f32, covered: std::ops::RangeInclusive<f64>) -> Report {
    check_with(label, text, dir, ctx, far, covered, DEPTH)
}

/// [`check`] with another bound on NDC depth.
fn check_with(
    label: &str,
    text: &str,
    dir: &Path,
    ctx: &SubframeContext,
    far: f32,
    covered: std::ops::RangeInclusive<f64>,
    depth_bound: f64,
) -> Report {
    let plan = plan(text, dir);
    let (cpu, gpu) = run_both(&plan, ctx);
    let r = measure(&cpu, &gpu, far, plan.size, depth_bound);
    let d = |d: &Diff| format!("{:.1e}{}", d.max, if d.over > 0 { format!(" ({} px over)", d.over) } else { String::new() });
    println!(
        "{label:<34} covered cpu {:>5} gpu {:>5} of {:>5}; agree {:.5} (other object {}); max diff: depth {} eye {} position {} normal {} \
         tangent {} bitangent {} uv {} albedo {}; shade rmse lambert {:.1e} unlit {:.1e}",
        r.covered_cpu,
        r.covered_gpu,
        r.pixels,
        r.agreement,
        r.other_object,
        d(&r.depth),
        d(&r.eye),
        d(&r.position),
        d(&r.normal),
        d(&r.tangent),
        d(&r.bitangent),
        d(&r.uv),
        d(&r.albedo),
        r.lit_rmse,
        r.flat_rmse
    );
    assert_eq!(r.non_finite, 0, "{label}: non-finite values");
    let fraction = r.covered_cpu as f64 / r.pixels as f64;
    assert!(covered.contains(&fraction), "{label}: the CPU covers {fraction:.4} of the image, expected {covered:?}");
    assert!(r.agreement >= COVERAGE, "{label}: coverage and visible object agree on {:.5} of the pixels", r.agreement);
    let rare = (r.covered_both as f64 * (1.0 - COVERAGE)).floor() as usize;
    for (name, diff) in [
        ("depth", r.depth),
        ("eye depth or distance", r.eye),
        ("position", r.position),
        ("normal", r.normal),
        ("tangent", r.tangent),
        ("bitangent", r.bitangent),
        ("uv", r.uv),
        ("albedo", r.albedo),
    ] {
        assert!(diff.worst <= 1.0, "{label}: {name} differs by {:e}, {:.2}× what is allowed there", diff.max, diff.worst);
        assert!(diff.over <= rare, "{label}: {name} exceeds its bound on {} pixels (at most {rare})", diff.over);
    }
    assert_eq!(r.index_mismatches, 0, "{label}: handedness, coverage channels or material index differ on the same object");
    assert_eq!(r.material, 0.0, "{label}: material texels differ");
    assert_eq!(r.background_mismatches, 0, "{label}: uncovered pixels that are not the background");
    assert!(r.lit_rmse <= SHADE_RMSE, "{label}: Lambert shading rmse {:e}", r.lit_rmse);
    assert!(r.flat_rmse <= SHADE_RMSE, "{label}: unlit shading rmse {:e}", r.flat_rmse);
    r
}

fn still() -> SubframeContext {
    SubframeContext::default()
}

#[test]
fn gallery_matches_from_both_cameras() {
    let dir = graphs_dir();
    let scene = "\"scenes/gallery.ron\"";
    check("gallery main", &graph((256, 256), scene, "main", None), &dir, &still(), 50.0, 0.5..=1.0);
    check("gallery low", &graph((256, 256), scene, "low", None), &dir, &still(), 30.0, 0.5..=1.0);
    // A subset in a chosen order, at a size that is neither square nor a multiple of 16.
    check("gallery low, 3 objects, 203×117", &graph((203, 117), scene, "low", Some("\"donut\", \"ball\", \"ground\"")), &dir, &still(), 30.0, 0.3..=1.0);
}

/// Halton(2, 3) point `i` (from 1), in [0, 1)².
fn halton(i: u32) -> glam::Vec2 {
    let radical = |base: u32, mut i: u32| {
        let (mut f, mut r) = (1.0f32, 0.0f32);
        while i > 0 {
            f /= base as f32;
            r += f * (i % base) as f32;
            i /= base;
        }
        r
    };
    glam::Vec2::new(radical(2, i), radical(3, i))
}

#[test]
fn gallery_moving_with_jitter_and_lens() {
    let dir = graphs_dir();
    let scene = "\"scenes/gallery.ron\"";
    for (label, ctx) in [
        ("gallery t=0.37 jitter".to_owned(), SubframeContext { time: 0.37, jitter: glam::Vec2::new(0.31, -0.27), ..still() }),
        ("gallery t=-1.5 jitter".to_owned(), SubframeContext { time: -1.5, jitter: glam::Vec2::new(-0.5, 0.5), ..still() }),
        ("gallery t=2 jitter lens".to_owned(), SubframeContext { time: 2.0, jitter: glam::Vec2::new(0.125, 0.4), lens: glam::Vec2::new(0.6, -0.3), ..still() }),
    ]
    .into_iter()
    // A shutter and pixel sweep, as an accumulation would draw it.
    .chain((1..=12).map(|i| {
        let ctx = SubframeContext { jitter: halton(i) - 0.5, time: i as f32 * 0.13 - 0.8, ..still() };
        (format!("gallery subframe {i}"), ctx)
    })) {
        check(&label, &graph((256, 256), scene, "main", None), &dir, &ctx, 50.0, 0.5..=1.0);
    }
}

/// Non-uniform scale, rotation, a textured and partly transparent material, a double-sided
/// plane seen from below, lights of every kind (one point light inside an object).
fn inline_scene(texture: &str) -> String {
    format!(
        r#"Scene(
            cameras: {{
                "main": (position: (1.5, 1.2, 4), look_at: (0, 0.4, 0), fov_y: 50, near: 0.2, far: 20, aperture: 0.3),
                "below": (position: (0.3, -1.5, 2.5), look_at: (0, 0.5, 0), fov_y: 60, near: 0.05, far: 10),
            }},
            materials: {{
                "tex": (base_color: (0.9, 0.8, 0.7, 0.9), texture: "{texture}", opacity: 0.8, specular: (0.2, 0.3, 0.4), shininess: 12),
                "sheet": (base_color: (0.3, 0.7, 0.4), double_sided: true),
                "plain": (),
            }},
            objects: {{
                "egg": (mesh: Sphere(radius: 0.6, segments: 40, rings: 20), material: "tex", translate: (-0.6, 0.6, 0),
                        scale: (1, 1.5, 0.7), rotate: (axis: (1, 0, 1), degrees: 35), spin: (axis: (0, 1, 0), degrees_per_second: 40)),
                "ring": (mesh: Torus(major: 0.5, minor: 0.15, segments: 64, sides: 24), material: "tex", translate: (0.8, 0.5, 0.2),
                         scale: (1.2, 0.6, 1.2), rotate: (axis: (1, 0, 0), degrees: 60), velocity: (0.2, 0.1, 0)),
                "sheet": (mesh: Plane(size: (3, 3), subdivisions: (3, 2)), material: "sheet", rotate: (axis: (1, 0, 0), degrees: 10)),
                "block": (mesh: Cube(size: 0.5), material: "plain", translate: (0.1, 0.25, -0.9), scale: (2, 1, 0.5)),
            }},
            lights: [
                Directional(direction: (0.3, -1, -0.2), color: (1, 0.9, 0.8), intensity: 1.1),
                Point(position: (1, 2, 1.5), color: (0.7, 0.8, 1), intensity: 3),
                Point(position: (-0.6, 0.6, 0), intensity: 2),
                Ambient(color: (0.2, 0.25, 0.3)),
            ],
        )"#
    )
}

/// A 5×4 texture with sharp steps (so the bilinear weights matter) and alpha.
fn write_texture(dir: &Path) -> &'static str {
    let pixels = (0..20)
        .map(|i| {
            let (x, y) = (i % 5, i / 5);
            let a = if (x + y) % 2 == 0 { 1.0 } else { 0.5 };
            [(x as f32 / 4.0) * a, (y as f32 / 3.0) * a, if x == 2 { a } else { 0.1 * a }, a]
        })
        .collect();
    let image = RgbaImage::from_pixels(5, 4, pixels).expect("image size");
    write_image(&dir.join("tex.exr"), &image, FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).expect("write exr");
    "tex.exr"
}

#[test]
fn inline_scene_with_texture_scale_and_double_sided_plane() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = inline_scene(write_texture(dir.path()));
    let objects = "\"egg\", \"ring\", \"sheet\", \"block\"";
    let moving = SubframeContext { time: 0.8, jitter: glam::Vec2::new(-0.2, 0.35), lens: glam::Vec2::new(-0.4, 0.5), ..still() };
    check("inline main", &graph((256, 256), &scene, "main", Some(objects)), dir.path(), &still(), 20.0, 0.3..=1.0);
    check("inline main moving", &graph((256, 256), &scene, "main", Some(objects)), dir.path(), &moving, 20.0, 0.3..=1.0);
    check("inline below (back of the sheet)", &graph((256, 256), &scene, "below", Some(objects)), dir.path(), &still(), 10.0, 0.3..=1.0);
}

/// A floor of `quads` × `quads` and a wall beside the eye, both reaching behind the camera, and
/// a small double-sided box cut open by the near plane.
fn near_plane_scene(quads: u32) -> String {
    format!(
        r#"Scene(
            cameras: {{
                "eye": (position: (0, 0.3, 0), look_at: (0.2, 0.25, -1), near: 0.1, far: 40),
                "grazing": (position: (0, 0.02, 3), look_at: (0, 0, -5), near: 0.01, far: 100),
            }},
            materials: {{ "floor": (base_color: (0.5, 0.5, 0.5)), "wall": (base_color: (0.8, 0.2, 0.2), double_sided: true) }},
            objects: {{
                "floor": (mesh: Plane(size: (20, 20), subdivisions: ({quads}, {quads})), material: "floor"),
                "wall": (mesh: Plane(size: (8, 3)), material: "wall", translate: (0.6, 0.5, 0), rotate: (axis: (0, 0, 1), degrees: 90)),
                "box": (mesh: Cube(size: 0.1), material: "wall", translate: (0.03, 0.28, -0.12)),
            }},
            lights: [ Directional(direction: (0, -1, -0.5)), Ambient(color: (0.3, 0.3, 0.3)) ],
        )"#
    )
}

#[test]
fn triangles_crossing_the_near_plane() {
    let (one, tessellated) = (near_plane_scene(1), near_plane_scene(8));
    let here = Path::new(".");
    check("near plane: eye", &graph((256, 256), &one, "eye", None), here, &still(), 40.0, 0.3..=1.0);
    let ctx = SubframeContext { jitter: glam::Vec2::new(0.45, -0.45), ..still() };
    check("near plane: eye, jittered", &graph((256, 256), &one, "eye", None), here, &ctx, 40.0, 0.3..=1.0);
    check("near plane: grazing, 8×8 floor", &graph((256, 256), &tessellated, "grazing", None), here, &still(), 100.0, 0.2..=1.0);
    // The extreme: the eye 0.02 above one 20×20 quad with the near plane at 0.01. The GPU
    // clips in f32 (lavapipe's clipper), the CPU in f64, and the clipped vertex of a triangle
    // this large lands ~0.01 px apart; at the bottom rows depth changes by 1.6e-3 per row, so
    // NDC depth differs by up to ~1.7e-5 there (eye depth, which is perspective-interpolated,
    // still agrees to 3e-6). This one case is held to GRAZING_DEPTH instead of DEPTH.
    check_with("near plane: grazing, one quad", &graph((256, 256), &one, "grazing", None), here, &still(), 100.0, 0.2..=1.0, GRAZING_DEPTH);
}

#[test]
fn camera_inside_a_sphere() {
    for (label, double_sided, covered) in [("inside double-sided sphere", true, 0.999..=1.0), ("inside single-sided sphere", false, 0.0..=0.0)] {
        let scene = format!(
            r#"Scene(
                cameras: {{ "in": (position: (0.1, 0.2, 0.3), look_at: (1, 0.5, -1), fov_y: 90, near: 0.05, far: 10) }},
                materials: {{ "m": (base_color: (0.6, 0.5, 0.4), double_sided: {double_sided}) }},
                objects: {{ "s": (mesh: Sphere(radius: 2, segments: 24, rings: 12), material: "m") }},
                lights: [ Point(position: (0, 0, 0), intensity: 2), Directional(direction: (0, -1, 0)), Ambient(color: (0.1, 0.1, 0.1)) ],
            )"#
        );
        check(label, &graph((256, 256), &scene, "in", None), Path::new("."), &still(), 10.0, covered);
    }
}

#[test]
fn zero_area_triangles() {
    let dir = tempfile::tempdir().expect("temp dir");
    // A quad, then triangles with a repeated vertex, three collinear points, one vertex three
    // times, and a sliver far thinner than a sub-pixel step.
    let obj = "\
v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv 0 0 0\nv 0.5 0 0.5\nv 0.25 0 0.25\nv 0.25 1e-7 0.2500001\n\
vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\nvt 0.7 0.7\nvt 0.6 0.6\nvt 0.6 0.6\n\
f 1/1 4/4 3/3\nf 1/1 3/3 2/2\n\
f 1/1 1/1 2/2\nf 5/5 6/6 7/7\nf 5/5 5/5 5/5\nf 5/5 6/6 8/8\nf 2/2 3/3 3/3\n";
    std::fs::write(dir.path().join("degenerate.obj"), obj).expect("write obj");
    let mesh = mirage_scene::Mesh::from_obj_bytes(obj.as_bytes()).expect("the OBJ parses");
    assert!(mesh.is_finite(), "degenerate triangles give finite attributes");
    let scene = r#"Scene(
        cameras: { "top": (position: (0.2, 2, 1.5), look_at: (0, 0, 0), near: 0.1, far: 10) },
        materials: { "m": (base_color: (0.7, 0.7, 0.2), double_sided: true) },
        objects: { "d": (mesh: Obj(path: "degenerate.obj"), material: "m") },
        lights: [ Directional(direction: (0, -1, 0)) ],
    )"#;
    check("zero-area triangles", &graph((256, 256), scene, "top", None), dir.path(), &still(), 10.0, 0.1..=1.0);
}

/// Triangles whose vertices disagree on tangent handedness (a texture mirrored across a quad's
/// diagonal), in each of the three rotations of their index order: the handedness output is
/// the first vertex's on both backends (wgpu's provoking vertex is the first).
#[test]
fn handedness_comes_from_the_first_vertex() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut obj = String::new();
    for q in 0..3 {
        let o = 1.2 * q as f32;
        obj += &format!("v {o} 0 0\nv {} 0 0\nv {} 0 -1\nv {o} 0 -1\n", o + 1.0, o + 1.0);
    }
    // The second triangle's uvs wind the other way: its texture is mirrored.
    obj += "vt 0 1\nvt 1 1\nvt 1 0\nvt 1 1\n";
    for q in 0..3 {
        let v = |i: usize| format!("{}/{}", 4 * q + i, i);
        let rotate = |t: [usize; 3]| [t[q % 3], t[(q + 1) % 3], t[(q + 2) % 3]];
        for t in [rotate([1, 2, 3]), rotate([1, 3, 4])] {
            obj += &format!("f {} {} {}\n", v(t[0]), v(t[1]), v(t[2]));
        }
    }
    std::fs::write(dir.path().join("mirrored.obj"), &obj).expect("write obj");
    let mesh = mirage_scene::Mesh::from_obj_bytes(obj.as_bytes()).expect("the OBJ parses");
    let mixed = mesh.triangles().filter(|t| t.iter().any(|&i| mesh.tangents[i].w > 0.0) && t.iter().any(|&i| mesh.tangents[i].w < 0.0)).count();
    assert!(mixed >= 3, "expected triangles of mixed handedness, found {mixed}");
    let scene = r#"Scene(
        cameras: { "top": (position: (1.7, 3, 1.2), look_at: (1.7, 0, -0.5), near: 0.1, far: 10) },
        materials: { "m": () },
        objects: { "q": (mesh: Obj(path: "mirrored.obj"), material: "m") },
    )"#;
    let text = graph((256, 256), scene, "top", None);
    check("mixed handedness", &text, dir.path(), &still(), 10.0, 0.1..=1.0);
    // Both signs are in the picture.
    let (_, gpu) = run_both(&plan(&text, dir.path()), &still());
    let tangent = output(&gpu, "tangent").pixels();
    let (plus, minus) = (tangent.iter().filter(|t| t[3] > 0.0).count(), tangent.iter().filter(|t| t[3] < 0.0).count());
    println!("mixed handedness: {plus} pixels +1, {minus} pixels −1");
    assert!(plus > 1000 && minus > 1000, "handedness +1 on {plus} pixels, −1 on {minus}");
}

#[test]
fn an_empty_scene_is_all_background() {
    let scene = r#"Scene(cameras: { "c": (position: (0, 0, 5), look_at: (0, 0, 0), far: 7.5) }, objects: {})"#;
    let r = check("empty scene", &graph((64, 48), scene, "c", None), Path::new("."), &still(), 7.5, 0.0..=0.0);
    assert_eq!((r.covered_cpu, r.covered_gpu), (0, 0));
}

/// Root-mean-square difference of channels `channels` over the pixels where `keep` holds.
fn rmse_where(a: &RgbaImage, b: &RgbaImage, channels: std::ops::Range<usize>, keep: impl Fn(usize) -> bool) -> (f64, usize) {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for (i, (p, q)) in a.pixels().iter().zip(b.pixels()).enumerate() {
        if !keep(i) {
            continue;
        }
        for c in channels.clone() {
            let e = p[c] as f64 - q[c] as f64;
            sum += e * e;
        }
        n += 1;
    }
    ((sum / (n.max(1) * channels.len()) as f64).sqrt(), n)
}

fn assert_finite(label: &str, outputs: &Outputs) {
    for (name, image) in outputs {
        assert!(image.pixels().iter().flatten().all(|v| v.is_finite()), "{label}: `{name}` holds NaN or infinity");
    }
}

/// `Raster(samples: 4)`: the covered fraction (depth.a, a multiple of 1/4) agrees on ≥ 99.99 %
/// of pixels (as single-sampled coverage does: a sample exactly on a shared edge goes either
/// way), and over the pixels where it agrees the resolved albedo is identical (the samples
/// hold the same texels, evaluated once per pixel at its centre on both, and the gallery's
/// materials are plain colours). Measured on lavapipe: coverage agrees on all pixels but one
/// sample of one pixel in 4 cases, albedo RMSE 0 there; the RMSE over all pixels, that pixel
/// included, is 1.2e-3.
#[test]
fn multisampled_raster_matches() {
    let dir = graphs_dir();
    for (camera, size) in [("main", (256u32, 256u32)), ("low", (203, 117))] {
        let text = format!(
            r#"Graph(size: ({}, {}), scene: "scenes/gallery.ron",
                nodes: {{ "g": Raster(camera: "{camera}", samples: 4) }},
                outputs: {{ "depth": "g.depth", "albedo": "g.albedo", "uv": "g.uv" }})"#,
            size.0, size.1
        );
        let p = plan(&text, &dir);
        for (label, ctx) in [("still", still()), ("jittered", SubframeContext { jitter: glam::Vec2::new(0.21, -0.37), ..still() })] {
            let label = format!("msaa {camera} {label}");
            let (cpu, gpu) = run_both(&p, &ctx);
            assert_finite(&label, &cpu);
            assert_finite(&label, &gpu);
            let (cd, gd) = (output(&cpu, "depth"), output(&gpu, "depth"));
            let pixels = cd.pixels().len();
            let agree = cd.pixels().iter().zip(gd.pixels()).filter(|(c, g)| (c[3] - g[3]).abs() < 1e-6).count();
            let fractions = cd.pixels().iter().filter(|c| c[3] > 0.0 && c[3] < 1.0).count();
            let partial_gpu = gd.pixels().iter().filter(|c| c[3] > 0.0 && c[3] < 1.0).count();
            for c in cd.pixels().iter().chain(gd.pixels()) {
                assert!((c[3] * 4.0 - (c[3] * 4.0).round()).abs() < 1e-6, "{label}: coverage {} is not a multiple of 1/4", c[3]);
            }
            let same = |i: usize| (cd.pixels()[i][3] - gd.pixels()[i][3]).abs() < 1e-6;
            let (albedo, _) = rmse_where(output(&cpu, "albedo"), output(&gpu, "albedo"), 0..4, same);
            let (albedo_all, _) = rmse_where(output(&cpu, "albedo"), output(&gpu, "albedo"), 0..4, |_| true);
            let (coverage_rmse, _) = rmse_where(cd, gd, 3..4, |_| true);
            let (depth_rmse, n) = rmse_where(cd, gd, 0..1, |i| cd.pixels()[i][3] > 0.0 && gd.pixels()[i][3] > 0.0);
            println!(
                "{label}: coverage agrees on {agree}/{pixels} ({fractions} partial on the CPU, {partial_gpu} on the GPU), coverage rmse {coverage_rmse:.3e}, albedo rmse {albedo:.3e} where coverage agrees ({albedo_all:.3e} over all), ndc depth rmse {depth_rmse:.3e} over {n}"
            );
            assert!(fractions > 0 && partial_gpu > 0, "{label}: no partially covered pixel: not multisampled");
            assert!(agree as f64 >= COVERAGE * pixels as f64, "{label}: coverage agrees on only {agree} of {pixels} pixels");
            assert!(albedo == 0.0, "{label}: resolved albedo rmse {albedo:e} where coverage agrees");
        }
    }
}

/// `VertexFog`: the interpolated factor agrees to RMSE ≤ 7.5e-7 over pixels both backends' Raster
/// covers (measured 2.4e-7 on lavapipe, ×3), and is exactly 1 where neither does.
#[test]
fn vertex_fog_matches() {
    let dir = graphs_dir();
    let cases = [
        ("fog_alley EyeZ Exp2", "scenes/fog_alley.ron", "main", "mode: Exp2(density: 0.045)", (256u32, 160u32)),
        ("fog_alley Radial Linear", "scenes/fog_alley.ron", "main", "mode: Linear(start: 2, end: 30), distance: Radial", (256, 160)),
        ("gallery low Exp", "scenes/gallery.ron", "low", "mode: Exp(density: 0.08)", (203, 117)),
    ];
    for (label, scene, camera, mode, size) in cases {
        let text = format!(
            r#"Graph(size: ({}, {}), scene: "{scene}",
                nodes: {{ "g": Raster(camera: "{camera}"), "vf": VertexFog(camera: "{camera}", {mode}) }},
                outputs: {{ "depth": "g.depth", "vf": "vf" }})"#,
            size.0, size.1
        );
        let p = plan(&text, &dir);
        let (cpu, gpu) = run_both(&p, &still());
        assert_finite(label, &cpu);
        assert_finite(label, &gpu);
        let (cd, gd) = (output(&cpu, "depth"), output(&gpu, "depth"));
        let (cf, gf) = (output(&cpu, "vf"), output(&gpu, "vf"));
        let both = |i: usize| cd.pixels()[i][3] > 0.0 && gd.pixels()[i][3] > 0.0;
        let (rmse, n) = rmse_where(cf, gf, 0..1, both);
        let max = (0..cf.pixels().len()).filter(|&i| both(i)).map(|i| (cf.pixels()[i][0] - gf.pixels()[i][0]).abs()).fold(0.0f32, f32::max);
        let range = (0..cf.pixels().len()).filter(|&i| both(i)).map(|i| cf.pixels()[i][0]).fold((1.0f32, 0.0f32), |(lo, hi), f| (lo.min(f), hi.max(f)));
        println!("{label}: factor rmse {rmse:.3e}, max {max:.3e} over {n} covered pixels (f in {:.3}..{:.3})", range.0, range.1);
        assert!(n > 0 && range.0 < range.1, "{label}: nothing fogged to compare");
        assert!(rmse <= 7.5e-7, "{label}: factor rmse {rmse:e}");
        for i in 0..cf.pixels().len() {
            if cd.pixels()[i][3] == 0.0 && gd.pixels()[i][3] == 0.0 {
                assert_eq!((cf.pixels()[i], gf.pixels()[i]), ([1.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]), "{label}: uncovered pixel {i}");
            }
        }
    }
}
