//! The WGSL-only example nodes (`wgsl/`: a manifest and a WGSL file each, no Rust) run on both
//! backends from their one source, against independent computations, fused and unfused; broken
//! manifests and files give located errors.

use mirage::Registry;
use mirage::backend::{Backend, Backends};
use mirage::core::RgbaImage;
use mirage::graph::{Limits, SourceMap};
use mirage::testing::run_test_file;
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn crate_path(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// The registry with the example folder's WGSL kinds.
fn registry() -> Registry {
    mirage::plugins::with_plugins(&Registry::with_builtins(), &[crate_path("wgsl")]).unwrap_or_else(|e| panic!("{e}"))
}

fn run(backend: &Backend, plan: &Arc<mirage::Plan>) -> Vec<(String, RgbaImage)> {
    let mut execution = backend.prepare(plan.clone()).unwrap_or_else(|e| panic!("{e}"));
    execution.run(&Default::default(), |_, _| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn image<'a>(images: &'a [(String, RgbaImage)], name: &str) -> &'a RgbaImage {
    &images.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no output {name}")).1
}

fn rmse(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let sum: f64 = a.pixels().iter().zip(b.pixels()).flat_map(|(p, q)| (0..4).map(move |c| (f64::from(p[c]) - f64::from(q[c])).powi(2))).sum();
    (sum / (4 * a.pixels().len()) as f64).sqrt()
}

fn plan(registry: &Registry, text: &str) -> Arc<mirage::Plan> {
    Arc::new(mirage::graph::compile_text("wgsl.ron", text, &crate_path("tests"), &registry.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
}

#[test]
fn the_sepia_graph_test_names_its_manifest_and_passes_on_both_backends() {
    // The stock registry: the file's `plugins: [...]` brings the kind.
    let mut backends = Backends::new(Registry::with_builtins());
    let outcome = run_test_file(&crate_path("tests/graphs/sepia.ron"), &mut backends, false);
    assert!(outcome.passed(), "{:?}", outcome.failures);
}

/// The zoom blur (a loop of bilinear lookups of its input texture) against the same mean
/// computed here with mirage_core's bilinear lookup, on both backends.
#[test]
fn the_zoom_blur_equals_its_formula_on_both_backends() {
    let registry = registry();
    let plan = plan(
        &registry,
        r#"Graph(size: (48, 40),
            nodes: {
                "tiles": Pattern(pattern: Checker(cell: 5, a: (0.9, 0.3, 0.1, 1), b: (0.1, 0.4, 0.8, 0.6))),
                "blur": ZoomBlur(input: "tiles", strength: 0.35, samples: 12, center_x: 0.3, center_y: 0.6),
            },
            outputs: { "tiles": "tiles", "blur": "blur" })"#,
    );
    let cpu = run(&Backend::cpu(&registry, None).unwrap(), &plan);
    let gpu = run(&Backend::gpu(&registry).expect("a GPU adapter (lavapipe where there is no GPU)"), &plan);
    let tiles = image(&cpu, "tiles");
    let (w, h) = tiles.size();
    let (center, strength, samples) = ([0.3f32, 0.6f32], 0.35f32, 12);
    let pixels = (0..w * h).map(|i| {
        let (x, y) = (i % w, i / w);
        let uv = [(x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32];
        let mut sum = [0.0f32; 4];
        for i in 0..samples {
            let s = 1.0 - strength * i as f32 / samples as f32;
            let p = tiles.bilinear(center[0] + (uv[0] - center[0]) * s, center[1] + (uv[1] - center[1]) * s);
            (0..4).for_each(|c| sum[c] += p[c]);
        }
        sum.map(|v| v / samples as f32)
    });
    let want = RgbaImage::from_pixels(w, h, pixels.collect()).unwrap();
    for (name, images) in [("CPU", &cpu), ("GPU", &gpu)] {
        let e = rmse(image(images, "blur"), &want);
        assert!(e <= 1e-5, "{name}: the zoom blur is {e} RMSE from its formula");
    }
    assert!(rmse(image(&cpu, "blur"), image(&gpu, "blur")) <= 1e-5);
    // It blurs: some pixel differs from the checker it started from.
    assert!(rmse(image(&cpu, "blur"), tiles) > 0.01);
}

/// A per-pixel WGSL node fuses like a built-in: Pattern → Sepia → Mix → Sepia is one pass
/// on both backends, and equals the graph run step by step (bit for bit on the CPU).
#[test]
fn a_per_pixel_wgsl_node_fuses_with_the_nodes_around_it() {
    let registry = registry();
    let plan = plan(
        &registry,
        r#"Graph(size: (32, 24),
            nodes: {
                "tiles": Pattern(pattern: Checker(cell: 4, a: (0.9, 0.3, 0.1, 1), b: (0.1, 0.4, 0.8, 0.6))),
                "a": Sepia(input: "tiles", amount: 0.7),
                "b": Mix(a: "a", b: "tiles", t: 0.3),
                "c": Sepia(input: "b", amount: 0.4),
            },
            outputs: { "c": "c" })"#,
    );
    let steps = |plan: &mirage::Plan| -> Vec<Vec<String>> { plan.fused.iter().map(|p| p.steps.iter().map(|&s| plan.steps[s].node.clone()).collect()).collect() };
    assert_eq!(steps(&plan), [["tiles", "a", "b", "c"]]);
    let unfused = Arc::new(plan.unfused());
    let cpu = Backend::cpu(&registry, None).unwrap();
    let (fused_cpu, unfused_cpu) = (run(&cpu, &plan), run(&cpu, &unfused));
    assert!(image(&fused_cpu, "c").pixels() == image(&unfused_cpu, "c").pixels(), "fusing changed the CPU's result");
    let gpu = Backend::gpu(&registry).expect("a GPU adapter");
    let exec = gpu.prepare(plan.clone()).unwrap();
    assert_eq!(steps(exec.plan()), [["tiles", "a", "b", "c"]], "the GPU runs the chain as one pass");
    let (fused_gpu, unfused_gpu) = (run(&gpu, &plan), run(&gpu, &unfused));
    assert!(rmse(image(&fused_gpu, "c"), image(&unfused_gpu, "c")) <= 1e-6);
    assert!(rmse(image(&fused_gpu, "c"), image(&fused_cpu, "c")) <= 1e-5);
}

/// A folder with one manifest `bad.ron` (of `manifest`) and `bad.wgsl` (of `wgsl`); the error
/// loading it.
fn load_error(manifest: &str, wgsl: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.ron"), manifest).unwrap();
    std::fs::write(dir.path().join("bad.wgsl"), wgsl).unwrap();
    let mut sources = SourceMap::default();
    let error = match mirage::nodes::wgsl::load_path(dir.path(), &Default::default(), None, &mut sources) {
        Ok(_) => panic!("the broken node loads"),
        Err(d) => mirage::MirageError::from_diagnostics(&d.into(), &sources).to_string(),
    };
    // Located errors name the file as loaded: strip the temporary folder.
    error.replace(&format!("{}/", dir.path().display()), "")
}

const MANIFEST: &str = r#"WgslNode(kind: "Bad", shader: "bad.wgsl", entry: "pixel", per_pixel: true,
    inputs: [(name: "input")],
    params: [(name: "gain", value: Float(default: 1, min: 0, max: 4))])"#;

#[test]
fn a_type_error_in_the_wgsl_is_located_in_its_file() {
    let e = load_error(MANIFEST, "fn pixel(px: vec2<i32>, input: vec4<f32>) -> vec4<f32> {\n    let k: f32 = px.x;\n    return input * k;\n}\n");
    assert!(e.contains("bad.wgsl:2:"), "{e}");
    assert!(e.contains("WGSL"), "{e}");
}

#[test]
fn a_missing_entry_point_points_at_the_manifest() {
    let e = load_error(MANIFEST, "fn other(px: vec2<i32>, input: vec4<f32>) -> vec4<f32> {\n    return input;\n}\n");
    assert!(e.contains("has no function `pixel`"), "{e}");
    assert!(e.contains("bad.ron:1:"), "{e}");
}

#[test]
fn a_wrong_entry_signature_is_located_and_says_what_is_expected() {
    let e = load_error(MANIFEST, "\nfn pixel(px: vec2<i32>) -> vec4<f32> {\n    return vec4<f32>(params.gain);\n}\n");
    assert!(e.contains("bad.wgsl:2:"), "{e}");
    assert!(e.contains("fn pixel(px: vec2<i32>, input: vec4<f32>) -> vec4<f32>"), "{e}");
}

#[test]
fn an_unsupported_construct_is_named_with_its_line() {
    // Derivatives exist in a fragment shader (the GPU would run it) but not per pixel on the CPU.
    let e = load_error(MANIFEST, "fn pixel(px: vec2<i32>, input: vec4<f32>) -> vec4<f32> {\n    let d = dpdx(input.x);\n    return input * d;\n}\n");
    assert!(e.contains("bad.wgsl:2:"), "{e}");
    assert!(e.contains("dpdx"), "{e}");
}

#[test]
fn a_binding_of_the_files_own_is_refused() {
    let e = load_error(MANIFEST, "@group(0) @binding(3) var extra: texture_2d<f32>;\nfn pixel(px: vec2<i32>, input: vec4<f32>) -> vec4<f32> {\n    return input;\n}\n");
    assert!(e.contains("bad.wgsl:1:"), "{e}");
    assert!(e.contains("declares a binding"), "{e}");
}

#[test]
fn a_broken_manifest_is_located() {
    let e = load_error(&MANIFEST.replace("entry: \"pixel\"", "entri: \"pixel\""), "");
    assert!(e.contains("bad.ron:1:"), "{e}");
    assert!(e.contains("entri"), "{e}");
    let e = load_error(&MANIFEST.replace("default: 1,", "default: 9,"), "");
    assert!(e.contains("min ≤ default ≤ max"), "{e}");
}

#[test]
fn an_unknown_parameter_of_a_wgsl_node_is_located_in_the_graph() {
    let registry = registry();
    let text = r#"Graph(size: (8, 8),
        nodes: { "tiles": Pattern(pattern: Constant(color: (1, 1, 1, 1))), "s": Sepia(input: "tiles", amont: 0.5) },
        outputs: { "s": "s" })"#;
    let e = mirage::graph::compile_text("unknown.ron", text, Path::new("."), &registry.specs, &Limits::default()).unwrap_err();
    assert!(e.contains("unknown.ron:2:"), "{e}");
    assert!(e.contains("amont") && e.contains("amount"), "{e}");
}

/// Every WGSL-only example in `wgsl/`, with its parameters' defaults on a checker per input,
/// gives the same image on both backends (RMSE ≤ 1e-5), and not a blank one.
#[test]
fn every_wgsl_example_agrees_on_both_backends() {
    let mut sources = SourceMap::default();
    let kinds = mirage::nodes::wgsl::load_path(&crate_path("wgsl"), &Default::default(), None, &mut sources).unwrap_or_else(|e| panic!("{e}"));
    assert!(kinds.len() >= 2, "the examples load");
    let registry = registry();
    let cpu = Backend::cpu(&registry, None).unwrap();
    let gpu = Backend::gpu(&registry).expect("a GPU adapter");
    for kind in &kinds {
        let inputs: String = kind.spec.inputs.iter().map(|i| format!("{}: \"tiles\", ", i.name)).collect();
        let text = format!(
            r#"Graph(size: (40, 32),
                nodes: {{ "tiles": Pattern(pattern: Checker(cell: 3, a: (0.9, 0.3, 0.1, 1), b: (0.1, 0.4, 0.8, 0.6))), "node": {}({inputs}) }},
                outputs: {{ "out": "node" }})"#,
            kind.spec.kind
        );
        let plan = plan(&registry, &text);
        let (a, b) = (run(&cpu, &plan), run(&gpu, &plan));
        let e = rmse(image(&a, "out"), image(&b, "out"));
        assert!(e <= 1e-5, "{}: CPU and GPU differ by RMSE {e}", kind.spec.kind);
        assert!(image(&a, "out").pixels().iter().any(|p| p[0] > 0.05), "{}: the image is blank", kind.spec.kind);
    }
}

/// Every parameter type reaches the WGSL as the graph set it, through one uniform layout on both
/// backends: a float after a colour, an int and a bool (as u32) packed between.
#[test]
fn every_parameter_type_reaches_the_wgsl_on_both_backends() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("probe.ron"),
        r#"WgslNode(kind: "ParamProbe", shader: "probe.wgsl", entry: "probe", per_pixel: true,
            inputs: [(name: "input")],
            params: [
                (name: "gain", value: Float(default: 1, min: 0, max: 8)),
                (name: "taps", value: Int(default: 3, min: -10, max: 10)),
                (name: "flip", value: Bool(default: false)),
                (name: "tint", value: Color(default: (1, 1, 1))),
                (name: "bias", value: Float(default: 0, min: -1, max: 1)),
            ])"#,
    )
    .unwrap();
    std::fs::write(
        dir.path().join("probe.wgsl"),
        "fn probe(px: vec2<i32>, input: vec4<f32>) -> vec4<f32> {\n    return vec4<f32>(params.gain * input.r, f32(params.taps), f32(params.flip), params.bias) + params.tint * 0.001;\n}\n",
    )
    .unwrap();
    let registry = mirage::plugins::with_plugins(&Registry::with_builtins(), &[dir.path().to_path_buf()]).unwrap_or_else(|e| panic!("{e}"));
    let plan = plan(
        &registry,
        r#"Graph(size: (4, 4),
            nodes: { "c": Pattern(pattern: Constant(color: (0.5, 0, 0, 1))), "p": ParamProbe(input: "c", gain: 3, taps: -7, flip: true, tint: (10, 20, 30, 0.5), bias: 0.25) },
            outputs: { "p": "p" })"#,
    );
    let want = [1.5 + 0.01, -7.0 + 0.02, 1.0 + 0.03, 0.25 + 0.0005];
    for backend in [Backend::cpu(&registry, None).unwrap(), Backend::gpu(&registry).expect("a GPU adapter")] {
        let images = run(&backend, &plan);
        let p = image(&images, "p").pixels()[5];
        assert!((0..4).all(|c| (p[c] - want[c]).abs() < 1e-5), "{}: {p:?}, want {want:?}", backend.description());
    }
}
