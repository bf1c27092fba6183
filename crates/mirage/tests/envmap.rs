//! Environment mapping against its ground truth and across backends:
//!
//! * A mirror ball reflecting a procedural sky baked into each layout (`mirage::mirror_ball`,
//!   which the `envmap` chart measures too): the error of the reflection against the sky's exact
//!   value along the exact reflection direction (in f64 from the G-buffer's position and
//!   normal) falls as the map's resolution grows, on both backends; printed as a table with
//!   `--nocapture`.
//! * CPU against GPU: the baked maps and the reflections agree (RMSE ≤ 1e-3) in every layout,
//!   for the sky, the checker of directions and the area lights (the maps of the last two, with
//!   their hard edges, within 3e-3).
//! * Views straight at the latitude-longitude seam and pole and at a cube corner show the smooth
//!   sky without a seam: every pixel within a texel's worth of error of the exact value; and a
//!   map of its own directions, whose smooth content makes a mishandled seam a first-order error.
//! * Near the sphere map's singularity (the ball's rim reflects directions straight away from
//!   the viewer) every value is finite.
//! * The real probe in graphs/assets decodes, and survives the round trip through a cube map.
//! * Diffuse lighting by an environment (EnvIrradiance, EnvDiffuse): the sky's map converges to
//!   the f64 integral of the exact sky as the grid grows, on both backends; a ball under half a
//!   sky shows ρ·c·(1 + n_y)/2 at its normals.
//! * Trilinear lookups (`filter: Trilinear`, a mip chain chosen by the reflection's angle): a
//!   fine checker on the mirror ball nearer a supersampled trace than bilinear lookups in every
//!   layout; the map of its own directions without a seam at the seam, the pole and cube edges.
//! * What environment mapping assumes away: a second ball beside the mirror, which a ray tracer
//!   sees in it (`mirage::mirror_ball::traced`) and the map cannot; the difference grows as it
//!   approaches. And two mirror balls and a matte one traced bounce by bounce over the scene's
//!   triangles (`mirage::trace`): no bounce is the graph's picture, one adds the nearby objects,
//!   more the balls' reflections of each other, converging.

use glam::DVec3;
use mirage::backend::Backend;
use mirage::mirror_ball::{self, SKY, sky};
use mirage::Registry;
use mirage_core::RgbaImage;
use mirage_core::envmap::Procedural;
use mirage_core::metrics::compare;
use mirage_graph::{Limits, Plan, compile_text};
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(Registry::with_builtins)
}

/// The CPU backend, and the GPU one (lavapipe where there is no GPU; a missing adapter fails).
fn backends() -> &'static [Backend; 2] {
    static BACKENDS: OnceLock<[Backend; 2]> = OnceLock::new();
    BACKENDS.get_or_init(|| {
        let cpu = Backend::cpu(registry(), None).expect("CPU backend");
        let gpu = Backend::gpu(registry()).unwrap_or_else(|e| panic!("the GPU backend is required for these tests: {e}"));
        [cpu, gpu]
    })
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn plan(text: &str) -> Arc<Plan> {
    Arc::new(compile_text("t.ron", text, &root().join("graphs"), &registry().specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
}

fn run(plan: &Arc<Plan>, on_gpu: bool) -> Vec<(String, RgbaImage)> {
    // One test at a time on the shared device, as the other GPU test files do (a run's error
    // scopes are the device's).
    static GPU: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one = on_gpu.then(|| GPU.lock().unwrap_or_else(|p| p.into_inner()));
    let backend = &backends()[usize::from(on_gpu)];
    backend.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("{} run: {e}", backend.name()))
}

fn output<'a>(images: &'a [(String, RgbaImage)], name: &str) -> &'a RgbaImage {
    &images.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no output `{name}`")).1
}

fn mirror_ball(source: &str, layout: &str) -> String {
    mirror_ball::graph(source, layout, 96, true)
}

fn reflection_error(out: &[(String, RgbaImage)], truth: &Procedural) -> f64 {
    mirror_ball::reflection_error(out, truth).expect("the mirror ball's outputs")
}

const LAYOUTS: [(&str, &str); 3] = [("LatLong", "height"), ("Cube", "size"), ("Sphere", "size")];

#[test]
fn the_reflection_error_falls_as_the_map_grows_in_every_layout() {
    let truth = sky();
    println!("mirror ball, RMSE of the reflection against the exact sky (linear RGB):");
    println!("| layout | resolution | CPU | GPU |");
    for (layout, field) in LAYOUTS {
        let mut previous = [f64::INFINITY; 2];
        let mut first = [0.0; 2];
        for n in [16, 32, 64, 128, 256] {
            let plan = plan(&mirror_ball(SKY, &format!("{layout}({field}: {n})")));
            let errors = [false, true].map(|on_gpu| reflection_error(&run(&plan, on_gpu), &truth));
            println!("| {layout} | {n} | {:.5} | {:.5} |", errors[0], errors[1]);
            for b in 0..2 {
                assert!(errors[b].is_finite());
                assert!(errors[b] < previous[b], "{layout} at {n}: error {} is not below {} at half the resolution", errors[b], previous[b]);
                if n == 16 {
                    first[b] = errors[b];
                }
                previous[b] = errors[b];
            }
        }
        for b in 0..2 {
            assert!(previous[b] < first[b] / 3.0, "{layout}: from 16 to 256 texels the error only fell from {} to {}", first[b], previous[b]);
        }
    }
}

#[test]
fn both_backends_bake_and_reflect_alike_in_every_layout() {
    for source in [SKY, "Checker(cells: 6, a: (1, 0.8, 0.2, 1), b: (0.05, 0.1, 0.3, 1))", "Lights()"] {
        for (layout, field) in LAYOUTS {
            let plan = plan(&mirror_ball(source, &format!("{layout}({field}: 64)")));
            let (cpu, gpu) = (run(&plan, false), run(&plan, true));
            for name in ["map", "refl"] {
                let m = compare(output(&cpu, name), output(&gpu, name)).expect("same sizes");
                println!("{layout} {name} of {}: CPU vs GPU RMSE {:.2e}, max {:.2e}", &source[..5], m.rmse, m.max_abs);
                // A checker's cell edges: the GPU's acos and atan2 (a Vulkan device may be
                // thousands of ulps off) put some samples in the other cell, each moving its
                // texel by 1/16 of the contrast; measured 1.6e-3 on lavapipe for the cube bake.
                // The lights' disk edges likewise (their cosines are compared in f32 on the GPU).
                let bound = if name == "map" && !source.starts_with("Sky") { 3e-3 } else { 1e-3 };
                assert!(m.rmse <= bound, "{layout} {name}: CPU and GPU differ by RMSE {} (bound {bound})", m.rmse);
            }
        }
    }
}

/// A smooth sky (ground = horizon, no sun) seen by a 90° camera looking along `look`, the
/// background drawn from a `layout` map of resolution 64.
fn background_view(layout: &str, look: [f64; 3], up: [f64; 3]) -> String {
    format!(
        r#"Graph(
            size: (64, 64),
            scene: Scene(
                cameras: {{ "main": (position: (0, 0, 0), look_at: ({}, {}, {}), up: ({}, {}, {}), fov_y: 90) }},
                materials: {{ "grey": (base_color: (0.5, 0.5, 0.5)) }},
                objects: {{ "far": (mesh: Sphere(radius: 0.1), material: "grey", translate: (0, -50, 0)) }},
            ),
            nodes: {{
                "env":  EnvMap(source: Sky(zenith: (0.1, 0.3, 0.9, 1), horizon: (0.9, 0.6, 0.3, 1), ground: (0.9, 0.6, 0.3, 1), sun_radius: 0), layout: {layout}),
                "gbuf": Raster,
                "lit":  Shade(gbuffer: "gbuf", model: Unlit),
                "refl": EnvReflect(gbuffer: "gbuf", color: "lit", env: "env"),
            }},
            outputs: {{ "refl": "refl" }},
        )"#,
        look[0], look[1], look[2], up[0], up[1], up[2]
    )
}

#[test]
fn seams_and_poles_show_no_line() {
    let smooth = Procedural::Sky { zenith: [0.1, 0.3, 0.9], horizon: [0.9, 0.6, 0.3], ground: [0.9, 0.6, 0.3], sun: [0.0, 1.0, 0.0], sun_radius: 0.0, sun_color: [0.0; 3] };
    // The latitude-longitude seam (+z) and pole (+y), a cube corner (three faces and their
    // edges), and a cube face's edge seen across.
    let views = [
        ("LatLong(height: 64)", [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ("LatLong(height: 64)", [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]),
        ("LatLong(height: 64)", [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]),
        ("Cube(size: 64)", [1.0, 1.0, 1.0], [0.0, 1.0, 0.0]),
        ("Cube(size: 64)", [1.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
    ];
    for (layout, look, up) in views {
        let plan = plan(&background_view(layout, look, up));
        for on_gpu in [false, true] {
            let out = run(&plan, on_gpu);
            let image = output(&out, "refl");
            // The node's ray through each pixel centre (EnvReflect's spec): forward + x·right + y·up.
            let f = DVec3::from(look).normalize();
            let r = f.cross(DVec3::from(up)).normalize();
            let u = r.cross(f);
            let mut worst = 0.0f64;
            for (i, p) in image.pixels().iter().enumerate() {
                let (x, y) = ((i % 64) as f64, (i / 64) as f64);
                let d = f + r * (2.0 * (x + 0.5) / 64.0 - 1.0) + u * (1.0 - 2.0 * (y + 0.5) / 64.0);
                let exact = smooth.radiance(d);
                worst = worst.max((DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) - exact).abs().max_element());
            }
            println!("{layout} looking along {look:?} ({}): worst error {worst:.4}", if on_gpu { "GPU" } else { "CPU" });
            // Measured 0.0054 at worst on both backends (the bilinear lookup across the sky's kink
            // at the horizon); a face or column taken from the wrong place is off by the sky's
            // contrast (up to 0.8).
            assert!(worst < 0.012, "{layout} looking along {look:?}: an error of {worst} (a seam?)");
        }
    }
}

#[test]
fn the_sphere_map_singularity_gives_finite_values() {
    // The rim of the ball reflects directions ever closer to straight away from the viewer,
    // where the sphere map's m → 0; the checker makes the rim's worst lookups visible.
    let plan = plan(&mirror_ball("Checker(cells: 8)", "Sphere(size: 64)"));
    for on_gpu in [false, true] {
        let out = run(&plan, on_gpu);
        for name in ["map", "refl"] {
            let bad = output(&out, name).pixels().iter().flatten().filter(|c| !c.is_finite()).count();
            assert_eq!(bad, 0, "{name} holds {bad} non-finite values");
        }
    }
}

#[test]
fn the_real_probe_survives_a_round_trip_through_a_cube_map() {
    // The Venice probe (RLE Radiance scanlines) at 256 rows, and the same probe through a
    // 256² cube map back to 256 rows: one bilinear resampling apart.
    let text = |source: &str| {
        format!(
            r#"Graph(size: (8, 8), nodes: {{
                "a": EnvMap(source: {source}, layout: LatLong(height: 128), samples: 2),
            }}, outputs: {{ "a": "a" }})"#
        )
    };
    let direct = run(&plan(&text(r#"File(path: "assets/venice_sunset_1k.hdr")"#)), false);
    let probe = output(&direct, "a");
    assert!(probe.pixels().iter().flatten().all(|c| c.is_finite() && *c >= 0.0));
    assert!(probe.pixels().iter().flatten().cloned().fold(0.0, f32::max) > 1.0, "an HDR sunset probe has values above 1");
    let cube = r#"Graph(size: (8, 8), nodes: {
        "c": EnvMap(source: File(path: "assets/venice_sunset_1k.hdr"), layout: Cube(size: 256), samples: 2),
    }, outputs: { "c": "c" })"#;
    let cube_map = output(&run(&plan(cube), false), "c").clone();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cube.exr");
    let (linear, premultiplied) = (mirage_core::color::Transfer::Linear, mirage_core::color::Alpha::Premultiplied);
    mirage_core::io::write_image(&path, &cube_map, mirage_core::io::FileFormat::EXR, linear, premultiplied).expect("writes the cube map");
    let back = run(&plan(&text(&format!("File(path: {:?})", path.to_str().unwrap()))), false);
    // The sun is a few texels of radiance in the hundreds, which any resampling moves a lot:
    // compared as a display shows them (each channel clamped to [0, 1]), and by the mean.
    let shown = |image: &RgbaImage| RgbaImage::from_pixels(image.width(), image.height(), image.pixels().iter().map(|p| p.map(|c| c.clamp(0.0, 1.0))).collect()).expect("same size");
    let back = output(&back, "a");
    let m = compare(&shown(probe), &shown(back)).expect("same sizes");
    let mean = |image: &RgbaImage| image.pixels().iter().map(|p| f64::from(p[0] + p[1] + p[2])).sum::<f64>() / (3 * image.pixels().len()) as f64;
    println!("Venice probe (1024×512 RLE, at 128 rows) through a 256² cube map and back: RMSE {:.4} as displayed; mean {:.4} → {:.4}", m.rmse, mean(probe), mean(back));
    assert!(m.rmse < 0.02, "the round trip moved the probe by RMSE {} as displayed", m.rmse);
    assert!((mean(back) / mean(probe) - 1.0).abs() < 0.02, "the round trip changed the mean radiance from {} to {}", mean(probe), mean(back));
}

#[test]
fn what_the_environment_map_assumes_away_grows_as_a_neighbour_approaches() {
    // A second ball beside the mirror: the ray tracer sees it in the mirror, the environment map
    // cannot (it holds only what is far away). The difference grows as it comes closer, from the
    // map's own error when it is far.
    let layout = "Cube(size: 64)";
    let alone = reflection_error(&run(&plan(&mirror_ball::graph(SKY, layout, 96, false)), false), &sky());
    let mut previous = 0.0;
    for d in [8.0, 4.0, 2.4, 1.7, 1.5] {
        let n = mirror_ball::Neighbour::at(d);
        for on_gpu in [false, true] {
            let (_, error) = mirror_ball::traced(&run(&plan(&mirror_ball::graph_with_neighbour(layout, 96, &n)), on_gpu), &sky(), &n).expect("the mirror ball's outputs");
            println!("neighbour {d} apart ({}): environment map against ray tracing RMSE {error:.4} (the map alone {alone:.4})", if on_gpu { "GPU" } else { "CPU" });
            if on_gpu {
                continue;
            }
            assert!(error > previous, "{d} apart: {error} is not above {previous} farther away");
            if d == 8.0 {
                assert!(error < 1.5 * alone, "far away the neighbour should barely matter: {error} against {alone}");
            }
            previous = error;
        }
    }
    // Measured 0.140 at 1.5 apart against the map's own 0.051 (2.8×).
    assert!(previous > 2.0 * alone, "close by the neighbour should dominate: {previous} against {alone}");
}

#[test]
fn per_vertex_sphere_mapping_converges_to_per_pixel_and_is_worst_at_the_rim() {
    // GL_SPHERE_MAP texgen interpolates s, t linearly across triangles: the error against the
    // per-pixel lookup falls about as the triangles' area (O(h²)) once they are small, and is
    // larger near the rim, where r swings fastest towards the map's singularity.
    let mut previous = f64::INFINITY;
    let mut errors = Vec::new();
    for segments in [16u32, 32, 64, 128] {
        let plan = plan(&mirror_ball::texgen_graph(segments, 96));
        let cpu = run(&plan, false);
        let (all, rim) = mirror_ball::texgen_error(&cpu).expect("the texgen graph's outputs");
        let gpu = run(&plan, true);
        let parity = compare(output(&cpu, "per_vertex"), output(&gpu, "per_vertex")).expect("same sizes");
        println!("{segments} segments: per-vertex against per-pixel RMSE {all:.4} (rim {rim:.4}); per-vertex CPU vs GPU RMSE {:.2e}", parity.rmse);
        // The GPU interpolates s and t with the hardware's arithmetic (the CPU raster matches its
        // coverage and depth, not its varyings to the bit): ulps in s, t that the checker's
        // sharp cell edges turn into 1.4e-3 at every mesh size measured.
        assert!(parity.rmse <= 3e-3, "{segments} segments: the backends' per-vertex lookups differ by RMSE {}", parity.rmse);
        assert!(all < previous, "{segments} segments: {all} is not below {previous} with half as many");
        assert!(rim > all, "{segments} segments: the rim ({rim}) is not worse than the whole ball ({all})");
        previous = all;
        errors.push(all);
    }
    // Measured ×3.6 and ×3.9 for the last two refinements (×4 is O(h²)).
    assert!(errors[2] / errors[3] > 3.0, "the last refinement lowered the error only from {} to {}", errors[2], errors[3]);
}

#[test]
fn a_cross_image_is_the_cube_its_faces_make() {
    // The castle's six faces laid out as a horizontal cross (one EXR) bake into the same map as
    // the six files.
    let faces = ["px", "nx", "py", "ny", "pz", "nz"];
    let dir = root().join("graphs/assets/cube_swedish_royal_castle");
    let load = |f: &str| mirage_core::io::load_image(&dir.join(format!("{f}.jpg"))).expect("a cube face");
    let images: Vec<RgbaImage> = faces.iter().map(|f| load(f)).collect();
    let n = images[0].width();
    // Where the table's faces sit in the horizontal cross (in faces): −x, +z, +x, −z across.
    let places = [(2, 1), (0, 1), (1, 0), (1, 2), (1, 1), (3, 1)];
    let mut cross = RgbaImage::filled(4 * n, 3 * n, [0.0; 4]);
    for (face, (fx, fy)) in images.iter().zip(places) {
        for y in 0..n {
            for x in 0..n {
                cross.pixels_mut()[((fy * n + y) * 4 * n + fx * n + x) as usize] = face.pixels()[(y * n + x) as usize];
            }
        }
    }
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("cross.exr");
    let (linear, premultiplied) = (mirage_core::color::Transfer::Linear, mirage_core::color::Alpha::Premultiplied);
    mirage_core::io::write_image(&path, &cross, mirage_core::io::FileFormat::EXR, linear, premultiplied).expect("writes the cross");
    let bake = |source: String| {
        let text = format!(r#"Graph(size: (8, 8), nodes: {{ "m": EnvMap(source: {source}, layout: LatLong(height: 64), samples: 2) }}, outputs: {{ "m": "m" }})"#);
        output(&run(&plan(&text), false), "m").clone()
    };
    let files: Vec<String> = faces.iter().map(|f| format!("{f}: {:?}", dir.join(format!("{f}.jpg")).to_str().unwrap())).collect();
    let from_faces = bake(format!("Faces({})", files.join(", ")));
    let from_cross = bake(format!("File(path: {:?})", path.to_str().unwrap()));
    let m = compare(&from_faces, &from_cross).expect("same sizes");
    assert_eq!(m.max_abs, 0.0, "the cross and the faces bake apart by {}", m.max_abs);
}

/// A 256 × 128 latitude-longitude EXR in `dir` whose every texel holds its own direction.
fn directions_exr(dir: &Path) -> PathBuf {
    let (w, h) = (256u32, 128u32);
    let mut image = RgbaImage::filled(w, h, [0.0; 4]);
    for (i, p) in image.pixels_mut().iter_mut().enumerate() {
        let d = mirage_core::envmap::layout::texel_dir(mirage_core::envmap::Layout::LatLong, (w, h), (i as u32 % w) as f32 + 0.5, (i as u32 / w) as f32 + 0.5);
        *p = [d.x, d.y, d.z, 1.0];
    }
    let path = dir.join("directions.exr");
    let (linear, premultiplied) = (mirage_core::color::Transfer::Linear, mirage_core::color::Alpha::Premultiplied);
    mirage_core::io::write_image(&path, &image, mirage_core::io::FileFormat::EXR, linear, premultiplied).expect("writes the map");
    path
}

#[test]
fn a_map_of_directions_has_no_seam() {
    // A latitude-longitude file whose every texel holds its own direction: smooth content that
    // bilinear filtering reproduces to second order, so a seam handled wrongly (a column clamped
    // instead of wrapped, a cube tap from the wrong face) shows as a first-order error. Seen
    // through EnvBackground straight at the seam (+z), at a pole, and at a cube corner and edge
    // after a bake into a cube map. An odd image size puts the middle column's rays on the seam.
    let tmp = tempfile::tempdir().unwrap();
    let path = directions_exr(tmp.path());
    let views = [
        // Bounds about twice what was measured. At the pole the ray through the middle pixel is
        // the pole itself, which the top row's texels (half a texel, π/256, away from it) can only
        // approach: 0.0123 there, inherent to the layout.
        ("LatLong(height: 128)", [0.0, 0.0, 1.0], [0.0, 1.0, 0.0], 6e-4),
        ("LatLong(height: 128)", [0.0, 1.0, 0.0], [0.0, 0.0, -1.0], 0.016),
        ("Cube(size: 128)", [1.0, 1.0, 1.0], [0.0, 1.0, 0.0], 2.5e-3),
        ("Cube(size: 128)", [1.0, 0.0, 1.0], [0.0, 1.0, 0.0], 2.5e-3),
    ];
    for (layout, look, up, bound) in views {
        let text = format!(
            r#"Graph(size: (63, 63),
                scene: Scene(cameras: {{ "main": (position: (0, 0, 0), look_at: ({}, {}, {}), up: ({}, {}, {}), fov_y: 90) }}),
                nodes: {{
                    "env": EnvMap(source: File(path: {:?}), layout: {layout}, samples: 1),
                    "bg":  EnvBackground(env: "env"),
                }},
                outputs: {{ "bg": "bg" }})"#,
            look[0], look[1], look[2], up[0], up[1], up[2], path.to_str().unwrap()
        );
        let plan = plan(&text);
        let f = DVec3::from(look).normalize();
        let r = f.cross(DVec3::from(up)).normalize();
        let u = r.cross(f);
        for on_gpu in [false, true] {
            let out = run(&plan, on_gpu);
            let mut worst = 0.0f64;
            for (i, p) in output(&out, "bg").pixels().iter().enumerate() {
                let (x, y) = ((i % 63) as f64, (i / 63) as f64);
                let d = (f + r * (2.0 * (x + 0.5) / 63.0 - 1.0) + u * (1.0 - 2.0 * (y + 0.5) / 63.0)).normalize();
                worst = worst.max((DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) - d).abs().max_element());
            }
            println!("{layout} looking along {look:?} ({}): worst error {worst:.5}", if on_gpu { "GPU" } else { "CPU" });
            assert!(worst < bound, "{layout} looking along {look:?}: an error of {worst} (bound {bound}: a seam?)");
        }
    }
}

/// `D(n) = (1/π) ∫ L(ω) max(0, n·ω) dω` of the exact `truth` for each unit normal, by the midpoint
/// rule in f64 on a 1024 × 512 latitude-longitude grid with exact solid angles: independent of
/// mirage's f32 grid (another resolution, the exact radiance rather than a baked map).
fn diffuse_truth(truth: &Procedural, normals: &[DVec3]) -> Vec<DVec3> {
    use std::f64::consts::PI;
    let (w, h) = (1024usize, 512usize);
    let mut weighted = Vec::with_capacity(w * h);
    for y in 0..h {
        let (t0, t1) = (PI * y as f64 / h as f64, PI * (y + 1) as f64 / h as f64);
        let solid = (2.0 * PI / w as f64) * (t0.cos() - t1.cos());
        let theta = 0.5 * (t0 + t1);
        for x in 0..w {
            let phi = 2.0 * PI * (x as f64 + 0.5) / w as f64;
            // Any parametrisation of the sphere will do: this one is not mirage's.
            let d = DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            weighted.push((d, truth.radiance(d) * solid));
        }
    }
    normals.iter().map(|n| weighted.iter().map(|(d, l)| *l * n.dot(*d).max(0.0)).sum::<DVec3>() / PI).collect()
}

#[test]
fn diffuse_lighting_by_the_sky_converges_to_its_integral() {
    // The irradiance map of the sky (a sun of 6° radius in it) at 32 × 16, from grids of 8 to 64
    // rows, against the integral of the exact sky at each texel's centre direction.
    let truth = sky();
    let (w, h) = (32u32, 16u32);
    let centres: Vec<DVec3> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| mirage_core::envmap::layout::texel_dir(mirage_core::envmap::Layout::LatLong, (w, h), x as f32 + 0.5, y as f32 + 0.5).as_dvec3())
        .collect();
    let exact = diffuse_truth(&truth, &centres);
    println!("irradiance of the sky, RMSE against the exact integral (32 × 16 map):");
    let mut previous = [f64::INFINITY; 2];
    for grid in [8, 16, 32, 64] {
        let graph = format!(
            r#"Graph(size: (8, 8), nodes: {{ "sky": EnvMap(source: {SKY}, layout: LatLong(height: 128)), "irr": EnvIrradiance(env: "sky", layout: LatLong(height: {h}), grid: {grid}) }}, outputs: {{ "irr": "irr" }})"#
        );
        let plan = plan(&graph);
        let errors = [false, true].map(|on_gpu| {
            let out = run(&plan, on_gpu);
            let map = output(&out, "irr");
            let sum: f64 = map.pixels().iter().zip(&exact).map(|(p, e)| (DVec3::new(p[0].into(), p[1].into(), p[2].into()) - *e).length_squared() / 3.0).sum();
            (sum / exact.len() as f64).sqrt()
        });
        println!("  grid {grid}: CPU {:.2e}, GPU {:.2e}", errors[0], errors[1]);
        for b in 0..2 {
            assert!(errors[b] < previous[b], "grid {grid}: {} after {}", errors[b], previous[b]);
            previous[b] = errors[b];
        }
        assert!((errors[0] - errors[1]).abs() < 1e-4, "the backends differ at grid {grid}");
    }
    // Measured 6.1e-3, 1.0e-3, 2.7e-4 and 5.1e-5 (GPU 5.3e-5) from 8 to 64 rows, D up to ~0.9.
    assert!(previous[0] < 1.5e-4 && previous[1] < 1.5e-4, "{previous:?}");
}

#[test]
fn a_ball_under_half_a_sky_is_lit_as_the_formula_says() {
    // Radiance c above the horizon, none below (a Sky whose zenith is its horizon, with a black
    // ground and no sun): D(n) = c·(1 + n_y)/2 exactly, so a ball of albedo ρ shows ρ·c·(1 + n_y)/2
    // at the G-buffer's normal. The whole chain: EnvMap, EnvIrradiance, EnvDiffuse over Shade.
    let half = "Sky(zenith: (1, 0.5, 0.25, 1), horizon: (1, 0.5, 0.25, 1), ground: (0, 0, 0, 1), sun_radius: 0, sun_color: (0, 0, 0, 1))";
    let graph = format!(
        r#"Graph(
    size: (96, 96),
    scene: Scene(
        cameras: {{ "main": (position: (0, 0, 0), look_at: (0, 0, -3), fov_y: 45) }},
        materials: {{ "plaster": (base_color: (0.8, 0.6, 0.4)) }},
        objects: {{ "ball": (mesh: Sphere(radius: 1, segments: 96, rings: 48), material: "plaster", translate: (0, 0, -3)) }},
    ),
    nodes: {{
        "sky":  EnvMap(source: {half}, layout: LatLong(height: 128)),
        "irr":  EnvIrradiance(env: "sky", layout: LatLong(height: 32), grid: 64),
        "gbuf": Raster,
        "lit":  EnvDiffuse(gbuffer: "gbuf", irradiance: "irr"),
    }},
    outputs: {{ "lit": "lit", "normal": "gbuf.normal", "depth": "gbuf.depth" }},
)"#
    );
    let plan = plan(&graph);
    for on_gpu in [false, true] {
        let out = run(&plan, on_gpu);
        let (lit, normal, depth) = (output(&out, "lit"), output(&out, "normal"), output(&out, "depth"));
        let (mut worst, mut covered) = (0.0f64, 0);
        for i in 0..lit.pixels().len() {
            if depth.pixels()[i][3] != 1.0 {
                assert_eq!(lit.pixels()[i], [0.0; 4], "uncovered pixels stay transparent");
                continue;
            }
            covered += 1;
            let n = DVec3::new(normal.pixels()[i][0].into(), normal.pixels()[i][1].into(), normal.pixels()[i][2].into()).normalize();
            let d = (1.0 + n.y) / 2.0;
            for (c, (albedo, radiance)) in [(0.8, 1.0), (0.6, 0.5), (0.4, 0.25)].into_iter().enumerate() {
                worst = worst.max((f64::from(lit.pixels()[i][c]) - albedo * radiance * d).abs());
            }
        }
        println!("{}: {covered} pixels, worst {worst:.2e}", if on_gpu { "GPU" } else { "CPU" });
        assert!(covered > 2000);
        // The grid's quadrature and the map's bilinear lookup of the smooth D: measured 4.4e-4
        // (GPU 4.5e-4).
        assert!(worst < 1.5e-3, "{worst}");
    }
}

/// The mirror ball's pixels as a 4 × 4 supersampled ray tracer sees them: each sample's eye
/// ray from the origin meets the exact unit ball at (0, 0, −3) and reflects into the exact
/// `truth`; the mean over the pixel's samples, for pixels all of whose samples hit the ball.
fn supersampled_ball(truth: &Procedural, size: u32) -> Vec<Option<DVec3>> {
    let tan = (22.5f64).to_radians().tan();
    let centre = DVec3::new(0.0, 0.0, -3.0);
    (0..size * size)
        .map(|i| {
            let (x, y) = (i % size, i / size);
            let mut sum = DVec3::ZERO;
            for s in 0..16 {
                let (sx, sy) = ((s % 4) as f64 + 0.5, (s / 4) as f64 + 0.5);
                let ndc_x = 2.0 * (x as f64 + sx / 4.0) / size as f64 - 1.0;
                let ndc_y = 1.0 - 2.0 * (y as f64 + sy / 4.0) / size as f64;
                let d = DVec3::new(ndc_x * tan, ndc_y * tan, -1.0).normalize();
                let b = d.dot(-centre);
                let disc = b * b - (centre.length_squared() - 1.0);
                if disc < 0.0 {
                    return None;
                }
                let p = d * (-b - disc.sqrt());
                let n = (p - centre).normalize();
                sum += truth.radiance(d - 2.0 * n.dot(d) * n);
            }
            Some(sum / 16.0)
        })
        .collect()
}

#[test]
fn trilinear_filtering_takes_the_aliasing_out_of_a_minified_map() {
    // A fine checker of directions on the mirror ball: towards the rim a pixel's reflection
    // spans many texels, and a bilinear lookup aliases. Against the mean over each pixel of a
    // 4 × 4 supersampled exact trace, per layout, both backends.
    let truth = Procedural::Checker { cells: 24, a: [1.0, 0.8, 0.3], b: [0.05, 0.1, 0.3] };
    let source = "Checker(cells: 24, a: (1, 0.8, 0.3, 1), b: (0.05, 0.1, 0.3, 1))";
    let size = 96;
    let exact = supersampled_ball(&truth, size);
    println!("checker on the mirror ball against a 4×4 supersampled trace, RMSE (CPU, GPU):");
    for (layout, field, n) in [("LatLong", "height", 256), ("Cube", "size", 256), ("Sphere", "size", 512)] {
        let mut errors = Vec::new();
        for filter in ["Bilinear", "Trilinear"] {
            let graph = mirror_ball::graph(source, &format!("{layout}({field}: {n})"), size, false).replace(
                r#"EnvReflect(gbuffer: "gbuf", color: "lit", env: "env")"#,
                &format!(r#"EnvReflect(gbuffer: "gbuf", color: "lit", env: "env", filter: {filter})"#),
            );
            assert!(graph.contains(filter));
            let plan = plan(&graph);
            let outs = [false, true].map(|on_gpu| run(&plan, on_gpu));
            let rmse = |out: &[(String, RgbaImage)]| {
                let refl = output(out, "refl");
                let (mut sum, mut count) = (0.0, 0usize);
                for (p, e) in refl.pixels().iter().zip(&exact) {
                    if let Some(e) = e {
                        sum += (DVec3::new(p[0].into(), p[1].into(), p[2].into()) - *e).length_squared() / 3.0;
                        count += 1;
                    }
                }
                (sum / count as f64).sqrt()
            };
            let e = [rmse(&outs[0]), rmse(&outs[1])];
            let parity = compare(output(&outs[0], "refl"), output(&outs[1], "refl")).expect("same size").rmse;
            println!("  {layout} {n}, {filter}: {:.4}, {:.4} (CPU against GPU {parity:.1e})", e[0], e[1]);
            // Trilinear, as the bilinear maps above (the checker's hard edges, where the GPU's
            // trig moves a sample across; measured ≤ 2.3e-3). Bilinear lookups of this finer
            // checker are not this test's subject (4.4e-3 for the cube: three times the edges).
            if filter == "Trilinear" {
                assert!(parity < 3e-3, "{layout} {filter}: CPU against GPU {parity}");
            }
            errors.push(e);
        }
        // Measured 0.74× (latitude-longitude), 0.75× (cube) and 0.90× (sphere map: its texel
        // angle is the centre's, and the rim's texels, which span far more, take most of the
        // ball's rim pixels) of the bilinear error on both backends.
        let bound = if layout == "Sphere" { 0.95 } else { 0.8 };
        for b in 0..2 {
            assert!(errors[1][b] < bound * errors[0][b], "{layout}: trilinear {} against bilinear {}", errors[1][b], errors[0][b]);
        }
    }
}

#[test]
fn trilinear_lookups_choose_their_level_without_a_seam() {
    // The map of its own directions on the mirror ball, trilinear: the ball's centre reflects
    // the latitude-longitude seam (+z, back towards the viewer), higher up it reflects the pole,
    // and in a cube map its reflections cross face edges and corners. A level chosen from
    // texture-coordinate derivatives would jump to the coarsest at the seam (u wraps from 1 to
    // 0) and average the map over half the sphere there; chosen by angle it is the level beside
    // it, and a smooth map comes back close to the exact reflection everywhere.
    let tmp = tempfile::tempdir().unwrap();
    let path = directions_exr(tmp.path());
    // Measured 0.0095 and 0.0055 at worst on both backends (the box-filtered levels of a map that
    // curves, near the pole); the coarsest level at the seam would be off by ~0.5.
    for (layout, bound) in [("LatLong(height: 128)", 0.02), ("Cube(size: 128)", 0.012)] {
        let source = format!("File(path: {:?})", path.to_str().unwrap());
        let graph = mirror_ball::graph(&source, layout, 96, false)
            .replace(r#"EnvReflect(gbuffer: "gbuf", color: "lit", env: "env")"#, r#"EnvReflect(gbuffer: "gbuf", color: "lit", env: "env", filter: Trilinear)"#);
        let plan = plan(&graph);
        for on_gpu in [false, true] {
            let out = run(&plan, on_gpu);
            let (refl, depth, position, normal) = (output(&out, "refl"), output(&out, "depth"), output(&out, "position"), output(&out, "normal"));
            let v = |p: [f32; 4]| DVec3::new(p[0].into(), p[1].into(), p[2].into());
            let (mut worst, mut at_seam) = (0.0f64, 0usize);
            for i in 0..refl.pixels().len() {
                if depth.pixels()[i][3] != 1.0 {
                    continue;
                }
                let e = v(position.pixels()[i]).normalize();
                let n = v(normal.pixels()[i]).normalize();
                // Away from the rim, where the footprint grows without bound.
                if -n.dot(e) < 0.5 {
                    continue;
                }
                let r = (e - 2.0 * n.dot(e) * n).normalize();
                at_seam += usize::from(r.z > 0.5 && r.x.abs() < 0.02);
                worst = worst.max((v(refl.pixels()[i]) - r).abs().max_element());
            }
            println!("{layout} trilinear ({}): worst {worst:.4} over the ball, {at_seam} pixels at the seam", if on_gpu { "GPU" } else { "CPU" });
            assert!(at_seam > 10, "the view reaches the seam");
            assert!(worst < bound, "{layout}: {worst}");
        }
    }
}

#[test]
fn a_tracer_shows_what_environment_mapping_assumes_away_bounce_by_bounce() {
    // Two mirror balls side by side and a matte red ball in front of them, under the sky. The
    // tracer (mirage::trace, the scene's own triangles) with no bounce is environment mapping
    // with the exact sky: the graph's picture must be it, up to the map's resolution. With one
    // bounce the balls show each other and the red ball (parallax: nearby objects in their true
    // places); with more, each other's reflections of each other (inter-reflection), converging
    // as ρ^b.
    let (w, h) = (96u32, 64u32);
    let graph = format!(
        r#"Graph(
    size: ({w}, {h}),
    scene: Scene(
        cameras: {{ "main": (position: (0, 0.2, 0), look_at: (0, 0, -3), fov_y: 40) }},
        materials: {{ "chrome": (base_color: (0.05, 0.05, 0.05), reflectivity: 0.9), "red": (base_color: (0.8, 0.1, 0.1)) }},
        objects: {{
            "left":  (mesh: Sphere(radius: 0.55, segments: 48, rings: 24), material: "chrome", translate: (-0.6, 0, -3)),
            "right": (mesh: Sphere(radius: 0.55, segments: 48, rings: 24), material: "chrome", translate: (0.6, 0, -3)),
            "red":   (mesh: Sphere(radius: 0.2, segments: 24, rings: 12), material: "red", translate: (0, -0.35, -2.3)),
        }},
    ),
    nodes: {{
        "env":  EnvMap(source: {SKY}, layout: Cube(size: 256)),
        "gbuf": Raster,
        "lit":  Shade(gbuffer: "gbuf", model: Unlit),
        "refl": EnvReflect(gbuffer: "gbuf", color: "lit", env: "env", background: false),
    }},
    outputs: {{ "refl": "refl", "depth": "gbuf.depth" }},
)"#
    );
    let plan = plan(&graph);
    let scene = plan.scene.clone().expect("a scene");
    let tracer = mirage::trace::Tracer::new(&scene, sky());
    let traced = tracer.pictures(scene.camera("main").unwrap(), (w, h), 4);
    let rmse = |a: &dyn Fn(usize) -> Option<DVec3>, b: &dyn Fn(usize) -> Option<DVec3>| {
        let (mut sum, mut n) = (0.0, 0usize);
        for i in 0..(w * h) as usize {
            if let (Some(x), Some(y)) = (a(i), b(i)) {
                sum += (x - y).length_squared() / 3.0;
                n += 1;
            }
        }
        (sum / n.max(1) as f64).sqrt()
    };
    let traced = &traced;
    let bounce = |b: usize| move |i: usize| traced[i].as_ref().map(|v| v[b]);
    for on_gpu in [false, true] {
        let out = run(&plan, on_gpu);
        let (refl, depth) = (output(&out, "refl"), output(&out, "depth"));
        // The pixels the raster and the tracer both cover.
        let mirage = |i: usize| (depth.pixels()[i][3] == 1.0).then(|| DVec3::new(refl.pixels()[i][0].into(), refl.pixels()[i][1].into(), refl.pixels()[i][2].into()));
        let errors: Vec<f64> = (0..=4).map(|b| rmse(&mirage, &bounce(b))).collect();
        println!("{}: environment-mapped against traced with 0…4 bounces, RMSE {errors:.4?}", if on_gpu { "GPU" } else { "CPU" });
        // Measured 0.0114 with no bounce on both backends (the cube map's resolution, the
        // balls' silhouettes); 0.058 with one bounce, 0.061 with two to four.
        assert!(errors[0] < 0.035, "the tracer without bounces is not the graph's model: {}", errors[0]);
        // Nearby objects, then inter-reflection, each add to what the map misses.
        assert!(errors[1] > 2.0 * errors[0] && errors[2] > errors[1], "{errors:?}");
    }
    // Converging: the fourth bounce changes far less than the second did (measured 0.0023
    // against 0.0164).
    let step = |b: usize| rmse(&bounce(b), &bounce(b - 1));
    println!("traced, bounce b against b − 1: {:.4?}", (1..=4).map(step).collect::<Vec<_>>());
    assert!(step(4) < 0.3 * step(2), "{} against {}", step(4), step(2));
}
