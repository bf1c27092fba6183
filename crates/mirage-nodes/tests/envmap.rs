//! Environment mapping against its ground truth and across backends:
//!
//! * A mirror ball reflecting a procedural sky baked into each layout: the error of the
//!   reflection against the sky's exact value along the exact reflection direction (computed
//!   here in f64 from the G-buffer's position and normal) falls as the map's resolution grows,
//!   on both backends; printed as a table with `--nocapture`.
//! * CPU against GPU: the baked maps and the reflections agree (RMSE ≤ 1e-3) in every layout,
//!   for the sky, the checker of directions and the area lights (the maps of the last two, with
//!   their hard edges, within 3e-3).
//! * Views straight at the latitude-longitude seam and pole and at a cube corner show the smooth
//!   sky without a seam: every pixel within a texel's worth of error of the exact value.
//! * Near the sphere map's singularity (the ball's rim reflects directions straight away from
//!   the viewer) every value is finite.
//! * The real probe and cube map in graphs/assets decode, and a latitude-longitude map survives
//!   the round trip through a cube map.

use glam::DVec3;
use mirage_core::RgbaImage;
use mirage_core::envmap::Procedural;
use mirage_core::metrics::compare;
use mirage_gpu::GpuBackend;
use mirage_graph::{Limits, Plan, compile_text};
use mirage_nodes::Registry;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(Registry::with_builtins)
}

fn gpu() -> MutexGuard<'static, GpuBackend> {
    static GPU: OnceLock<Result<Mutex<GpuBackend>, String>> = OnceLock::new();
    match GPU.get_or_init(|| GpuBackend::new(registry().gpu.clone()).map(Mutex::new).map_err(|e| e.to_string())) {
        Ok(m) => m.lock().unwrap_or_else(|p| p.into_inner()),
        Err(e) => panic!("the GPU backend is required for these tests: {e}"),
    }
}

fn graphs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../graphs")
}

fn plan(text: &str) -> Arc<Plan> {
    Arc::new(compile_text("t.ron", text, &graphs_dir(), &registry().specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
}

fn run(plan: &Arc<Plan>, on_gpu: bool) -> Vec<(String, RgbaImage)> {
    if on_gpu {
        gpu().prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("GPU run: {e}"))
    } else {
        let cpu = mirage_cpu::CpuBackend::new(registry().cpu.clone(), None).expect("CPU backend");
        cpu.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).expect("CPU run")
    }
}

fn output<'a>(images: &'a [(String, RgbaImage)], name: &str) -> &'a RgbaImage {
    &images.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no output `{name}`")).1
}

/// The sky of these tests, as the graph states it and as the EnvMap spec documents the sun's
/// direction: (cos e · sin a, sin e, −cos e · cos a) for elevation e and azimuth a.
const SKY: &str = "Sky(zenith: (0.1, 0.3, 0.9, 1), horizon: (0.8, 0.85, 0.95, 1), ground: (0.3, 0.25, 0.2, 1), sun_elevation: 30, sun_azimuth: 160, sun_radius: 6, sun_color: (4, 3.5, 3, 1))";

fn sky() -> Procedural {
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

/// A mirror ball (reflectivity 1, black) filling most of a 96² view, reflecting `source` baked
/// into `layout`; the G-buffer's depth, position and normal as outputs.
fn mirror_ball(source: &str, layout: &str) -> String {
    format!(
        r#"Graph(
            size: (96, 96),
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
            outputs: {{ "refl": "refl", "map": "env", "depth": "gbuf.depth", "position": "gbuf.position", "normal": "gbuf.normal" }},
        )"#
    )
}

/// RMSE (over RGB of the pixels the ball covers) of the reflection against `truth` along the
/// exact reflection of the eye ray (at the origin) by the G-buffer's surface.
fn reflection_error(out: &[(String, RgbaImage)], truth: &Procedural) -> f64 {
    let (refl, depth, position, normal) = (output(out, "refl"), output(out, "depth"), output(out, "position"), output(out, "normal"));
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..refl.pixels().len() {
        if depth.pixels()[i][3] != 1.0 {
            continue;
        }
        let v = |p: [f32; 4]| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        let (p, nrm) = (v(position.pixels()[i]), v(normal.pixels()[i]).normalize());
        let e = p.normalize();
        let r = e - 2.0 * nrm.dot(e) * nrm;
        let exact = truth.radiance(r);
        let got = v(refl.pixels()[i]);
        sum += (got - exact).length_squared() / 3.0;
        n += 1;
    }
    assert!(n > 3000, "the ball covers only {n} pixels");
    (sum / n as f64).sqrt()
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
    mirage_core::io::write_image(&path, &cube_map, mirage_core::io::FileFormat::Exr, linear, premultiplied).expect("writes the cube map");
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
