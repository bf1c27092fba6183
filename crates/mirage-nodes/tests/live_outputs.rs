//! Live outputs: a Raster computes and stores only the G-buffer outputs something reads. The
//! outputs it does compute must be exactly what the full G-buffer holds, on each backend, single-
//! and multisampled; the culled ones are not allocated.

use mirage_core::RgbaImage;
use mirage_gpu::GpuBackend;
use mirage_graph::{Limits, Plan, compile_text};
use mirage_nodes::Registry;
use std::path::Path;
use std::sync::{Arc, OnceLock};

fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(Registry::with_builtins)
}

const PORTS: [&str; 8] = ["depth", "position", "normal", "tangent", "bitangent", "uv", "albedo", "material"];

fn plan(samples: u32, ports: &[&str]) -> Arc<Plan> {
    let outputs: String = ports.iter().map(|p| format!("\"{p}\": \"gbuf.{p}\", ")).collect();
    let text = format!(
        r#"Graph(size: (40, 28),
            scene: Scene(
                cameras: {{ "main": (position: (0.3, 0.8, 4), look_at: (0, 0, 0), fov_y: 35, near: 0.1, far: 20) }},
                materials: {{ "m": (base_color: (0.8, 0.3, 0.1), specular: (0.4, 0.4, 0.4), shininess: 20), "f": (base_color: (0.2, 0.5, 0.7), double_sided: true) }},
                objects: {{
                    "ball": (mesh: Sphere(radius: 0.7, segments: 16, rings: 8), material: "m"),
                    "ring": (mesh: Torus(major: 0.9, minor: 0.15), material: "m", rotate: (axis: (1, 0, 0), degrees: 60)),
                    "ground": (mesh: Plane(size: (6, 6)), material: "f", translate: (0, -0.7, 0)),
                }},
                lights: [],
            ),
            nodes: {{ "gbuf": Raster(samples: {samples}) }},
            outputs: {{ {outputs} }})"#
    );
    Arc::new(compile_text("live.ron", &text, Path::new("."), &registry().specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
}

fn run(plan: &Arc<Plan>, gpu: bool) -> Vec<(String, RgbaImage)> {
    if gpu {
        let backend = GpuBackend::new(registry().gpu.clone()).unwrap_or_else(|e| panic!("the GPU backend is required for these tests: {e}"));
        backend.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("GPU run: {e}"))
    } else {
        let cpu = mirage_cpu::CpuBackend::new(registry().cpu.clone(), None).expect("CPU backend");
        cpu.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).expect("CPU run")
    }
}

#[test]
fn culled_outputs_are_not_allocated() {
    let full = plan(1, &PORTS);
    assert!(full.culled_outputs.is_empty());
    let lean = plan(1, &["depth", "albedo"]);
    assert_eq!(lean.culled_outputs, ["gbuf.position", "gbuf.normal", "gbuf.tangent", "gbuf.bitangent", "gbuf.uv", "gbuf.material"]);
    assert_eq!(lean.resources.len(), 2);
    let gbuf = lean.step("gbuf").unwrap();
    assert_eq!((0..8).filter(|&i| gbuf.is_live(i)).collect::<Vec<_>>(), [0, 6]);
    // Two Rgba32Float images of 40 × 28 instead of eight.
    assert_eq!(lean.memory.aliased_bytes, 2 * 40 * 28 * 16);
    assert_eq!(full.memory.aliased_bytes, 8 * 40 * 28 * 16);
}

/// Every subset tried computes, bit for bit, what the full G-buffer holds in those outputs.
#[test]
fn live_subsets_equal_the_full_gbuffer_on_both_backends() {
    let subsets: [&[&str]; 5] = [&["depth"], &["albedo"], &["depth", "albedo"], &["normal", "uv", "material"], &["tangent", "bitangent", "position"]];
    for gpu in [false, true] {
        for samples in [1, 4] {
            let full = run(&plan(samples, &PORTS), gpu);
            for subset in subsets {
                for (name, image) in run(&plan(samples, subset), gpu) {
                    let (_, want) = full.iter().find(|(n, _)| *n == name).unwrap();
                    let differ = image.pixels().iter().zip(want.pixels()).position(|(a, b)| a.map(f32::to_bits) != b.map(f32::to_bits));
                    assert!(differ.is_none(), "{} samples {samples}, subset {subset:?}: `{name}` differs at pixel {differ:?}", if gpu { "GPU" } else { "CPU" });
                }
            }
        }
    }
}

/// An input its parameters leave unread is no use: unlit shading reads neither positions,
/// normals nor the material, Lambert no material, so the raster computes none of them.
#[test]
fn unlit_shading_leaves_positions_and_normals_unread() {
    let text = |model: &str| {
        format!(
            r#"Graph(size: (8, 8),
                scene: Scene(cameras: {{ "main": (position: (0, 0, 4), look_at: (0, 0, 0)) }}, materials: {{ "m": () }}, objects: {{ "b": (mesh: Sphere(), material: "m") }}),
                nodes: {{
                    "gbuf": Raster,
                    "lit": Shade(gbuffer: "gbuf", model: {model}),
                }},
                outputs: {{ "beauty": "lit" }})"#
        )
    };
    let compile = |model: &str| compile_text("unread.ron", &text(model), Path::new("."), &registry().specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}"));
    let unlit = compile("Unlit");
    let lit = unlit.step("lit").expect("lit");
    assert_eq!(lit.inputs.iter().map(Option::is_some).collect::<Vec<_>>(), [true, false, false, true, false]);
    for culled in ["gbuf.position", "gbuf.normal", "gbuf.material"] {
        assert!(unlit.culled_outputs.iter().any(|c| c == culled), "{culled} computed: {unlit}");
    }
    let lambert = compile("Lambert");
    assert_eq!(lambert.step("lit").expect("lit").inputs.iter().map(Option::is_some).collect::<Vec<_>>(), [true, true, true, true, false]);
    assert!(!lambert.culled_outputs.iter().any(|c| c == "gbuf.normal"));
    assert!(lambert.culled_outputs.iter().any(|c| c == "gbuf.material"));
    for specular in ["Phong", "BlinnPhong"] {
        assert!(compile(specular).step("lit").expect("lit").inputs.iter().all(Option::is_some), "{specular} reads the whole G-buffer");
    }
    // Unlit, both backends shade without them, as the full G-buffer would.
    let (cpu, gpu) = (run(&Arc::new(unlit.clone()), false), run(&Arc::new(unlit), true));
    assert!(cpu[0].1.pixels().iter().any(|p| p[3] > 0.0), "the sphere is drawn");
    let diff = cpu[0].1.pixels().iter().zip(gpu[0].1.pixels()).map(|(a, b)| (0..4).map(|c| (a[c] - b[c]).abs()).fold(0.0, f32::max)).fold(0.0, f32::max);
    assert!(diff <= 1e-6, "unlit CPU and GPU differ by {diff}");
}

/// Channels too: a resource's channels are the union of what its readers read (fog: eye z or
/// distance, and coverage; shading: coverage), all four for a graph output, and the raster
/// computes no more of depth than that, without changing what its readers see.
#[test]
fn the_raster_computes_only_the_depth_channels_its_readers_read() {
    let text = |distance: &str, outputs: &str| {
        format!(
            r#"Graph(size: (24, 16),
                scene: Scene(cameras: {{ "main": (position: (0, 0.5, 4), look_at: (0, 0, 0)) }}, materials: {{ "m": () }}, objects: {{ "b": (mesh: Sphere(), material: "m") }}),
                nodes: {{
                    "gbuf": Raster,
                    "lit": Shade(gbuffer: "gbuf", model: Unlit),
                    "fogged": Fog(color: "lit", depth: "gbuf.depth", mode: Exp(density: 0.3), distance: {distance}),
                }},
                outputs: {{ {outputs} }})"#
        )
    };
    let compile = |t: String| Arc::new(compile_text("channels.ron", &t, Path::new("."), &registry().specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
    let depth = |p: &Plan| p.resources.iter().find(|r| r.name == "gbuf.depth").expect("depth").channels;
    for (distance, read) in [("EyeZ", 0b1010), ("Radial", 0b1100)] {
        let lean = compile(text(distance, r#""fogged": "fogged""#));
        assert_eq!(depth(&lean), read, "{distance}: {lean}");
        let full = compile(text(distance, r#""fogged": "fogged", "depth": "gbuf.depth""#));
        assert_eq!(depth(&full), 0b1111);
        let (a, b) = (run(&lean, false), run(&full, false));
        assert!(a[0].1.pixels().iter().any(|p| p[3] > 0.0 && p[0] > 0.0), "the sphere is drawn");
        assert_eq!(a[0], b[0], "{distance}: fog sees the same depth either way");
    }
}

/// Connections count too: a reflection at per-vertex sphere-map coordinates reads neither
/// positions nor normals, and one fixed reflectivity no material index, so the raster computes
/// none of them; the image is what the materials' own (equal) reflectivity gives, on both
/// backends.
#[test]
fn texgen_and_a_fixed_reflectivity_leave_the_gbuffer_mostly_unread() {
    let text = |texgen: bool, reflectivity: &str| {
        let texgen = if texgen { ", texgen: \"st\"" } else { "" };
        format!(
            r#"Graph(size: (24, 16),
                scene: Scene(cameras: {{ "main": (position: (0, 0.3, 4), look_at: (0, 0, 0)) }}, materials: {{ "m": (reflectivity: 0.6) }}, objects: {{ "b": (mesh: Sphere(segments: 16, rings: 8), material: "m") }}),
                nodes: {{
                    "map": EnvMap(source: Checker(cells: 4), layout: Sphere(size: 32)),
                    "gbuf": Raster,
                    "st": SphereTexgen,
                    "lit": Shade(gbuffer: "gbuf", model: Unlit),
                    "out": EnvReflect(gbuffer: "gbuf", color: "lit", env: "map"{texgen}, reflectivity: {reflectivity}),
                }},
                outputs: {{ "beauty": "out" }})"#
        )
    };
    let compile = |texgen: bool, reflectivity: &str| Arc::new(compile_text("unread.ron", &text(texgen, reflectivity), Path::new("."), &registry().specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
    let connected = |plan: &Plan| plan.step("out").expect("out").inputs.iter().map(Option::is_some).collect::<Vec<_>>();
    // depth, position, normal, uv, color, env, texgen
    let fixed = compile(true, "Fixed(value: 0.6)");
    assert_eq!(connected(&fixed), [true, false, false, false, true, true, true]);
    for culled in ["gbuf.position", "gbuf.normal", "gbuf.uv"] {
        assert!(fixed.culled_outputs.iter().any(|c| c == culled), "{culled} computed: {fixed}");
    }
    let material = compile(true, "Material");
    assert_eq!(connected(&material), [true, false, false, true, true, true, true]);
    assert_eq!(connected(&compile(false, "Fixed(value: 0.6)")), [true, true, true, false, true, true, false]);
    assert_eq!(connected(&compile(false, "Material")), [true, true, true, true, true, true, false]);
    for gpu in [false, true] {
        let (a, b) = (run(&fixed, gpu), run(&material, gpu));
        assert!(a[0].1.pixels().iter().any(|p| p[3] > 0.0 && p[0] > 0.0), "the sphere reflects the map");
        assert!(a[0].1.pixels() == b[0].1.pixels(), "{}: a fixed reflectivity differs from the materials' equal one", if gpu { "GPU" } else { "CPU" });
    }
}
