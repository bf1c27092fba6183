//! Numbers at the edge (issue 10, findings 6 and 7), the same on both backends: tone curves of
//! huge, negative and non-finite values; Mix and Gradient with huge endpoints; Kahan
//! accumulation of infinities. Each expected value is the limit the documented formula has there.

use mirage_core::color::{Alpha, Transfer};
use mirage_core::io::{FileFormat, write_image};
use mirage_core::{Rgba, RgbaImage};
use mirage_gpu::GpuBackend;
use mirage_graph::{Limits, Plan, compile_text};
use mirage_nodes::Registry;
use std::path::Path;
use std::sync::{Arc, OnceLock};

fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(Registry::with_builtins)
}

/// The graph's outputs on the CPU and on the GPU backend.
fn both(text: &str, dir: &Path) -> [Vec<(String, RgbaImage)>; 2] {
    let plan: Arc<Plan> = Arc::new(compile_text("edges.ron", text, dir, &registry().specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
    let cpu = mirage_cpu::CpuBackend::new(registry().cpu.clone(), None).expect("CPU backend");
    let c = cpu.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).expect("CPU run");
    let gpu = GpuBackend::new(registry().gpu.clone()).unwrap_or_else(|e| panic!("the GPU backend is required for these tests: {e}"));
    let g = gpu.prepare(plan).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("GPU run: {e}"));
    [c, g]
}

fn output<'a>(outputs: &'a [(String, RgbaImage)], name: &str) -> &'a RgbaImage {
    &outputs.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no output `{name}`")).1
}

/// A 3 × 1 EXR of opaque pixels whose colour channels are `values` (three per pixel).
fn exr_of(dir: &Path, values: [f32; 9]) {
    let pixels: Vec<Rgba> = values.chunks(3).map(|c| [c[0], c[1], c[2], 1.0]).collect();
    let image = RgbaImage::from_pixels(3, 1, pixels).unwrap();
    write_image(&dir.join("edges.exr"), &image, FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).unwrap();
}

#[test]
fn tone_curves_map_every_float_into_their_range() {
    let dir = tempfile::tempdir().unwrap();
    let inf = f32::INFINITY;
    exr_of(dir.path(), [1e30, -0.5, 1e19, inf, -inf, f32::NAN, -1e30, 0.0, f32::MAX]);
    // Reinhard and ACES take [0, ∞] to [0, 1]: NaN and negatives to 0, huge values and +∞ to
    // the limit 1, which Tonemap then sRGB-encodes (1.055 − 0.055 is 0.99999994 in f32).
    // Before: ACES turned 1e30 black and −0.5 white, Reinhard −1e30 white, and +∞ became 0.
    let one = mirage_core::color::srgb_encode(1.0);
    let want = [one, 0.0, one, one, 0.0, 0.0, 0.0, 0.0, one];
    for curve in ["Reinhard", "Aces"] {
        let text = format!(r#"Graph(size: (3, 1), nodes: {{ "p": ImageFile(path: "edges.exr"), "t": Tonemap(input: "p", curve: {curve}) }}, outputs: {{ "o": "t" }})"#);
        for (backend, outputs) in ["CPU", "GPU"].iter().zip(both(&text, dir.path())) {
            let got: Vec<f32> = output(&outputs, "o").pixels().iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
            assert_eq!(got, want, "{curve} on the {backend}");
        }
    }
    // PbrNeutral and AgX map the colour as a whole (a huge channel whitens the others), into
    // [0, 1], alike on both backends.
    for curve in ["PbrNeutral", "Agx"] {
        let text = format!(r#"Graph(size: (3, 1), nodes: {{ "p": ImageFile(path: "edges.exr"), "t": Tonemap(input: "p", curve: {curve}) }}, outputs: {{ "o": "t" }})"#);
        let [cpu, gpu] = both(&text, dir.path());
        let (cpu, gpu) = (output(&cpu, "o"), output(&gpu, "o"));
        for (c, g) in cpu.pixels().iter().zip(gpu.pixels()) {
            for i in 0..3 {
                assert!((0.0..=1.0).contains(&c[i]) && (c[i] - g[i]).abs() <= 1e-5, "{curve}: CPU {c:?}, GPU {g:?}");
            }
        }
        // The second pixel is (+∞, −∞, NaN). PbrNeutral takes negatives as 0, so +∞ in red
        // whitens it; AgX takes −∞ green through its matrices as −1e30, so red alone is full.
        let p = cpu.pixels()[1];
        match curve {
            "PbrNeutral" => assert!(p[..3].iter().all(|&v| v > 0.99), "{curve}: +∞ in red whitens the pixel: {p:?}"),
            _ => assert!(p[0] > 0.99 && p[1] < 1e-3 && p[2] < 1e-3, "{curve}: (+∞, −∞, NaN) is full red: {p:?}"),
        }
    }
}

#[test]
fn mix_and_gradients_keep_huge_endpoints() {
    let dir = tempfile::tempdir().unwrap();
    // a·(1 − t) + b·t: at t = 1 it is b, however large a is (a + (b − a)·t gave 0).
    let text = r#"Graph(size: (5, 1), nodes: {
        "a": Pattern(pattern: Constant(color: (1e30, -1e30, 3e38, 1))),
        "b": Pattern(pattern: Constant(color: (0.25, 0.5, 0.75, 1))),
        "one": Mix(a: "a", b: "b", t: 1), "zero": Mix(a: "a", b: "b", t: 0),
        "g": Pattern(pattern: Gradient(from: (-1e38, 0, 0, 1), to: (3e38, 1, 0, 1))),
    }, outputs: { "one": "one", "zero": "zero", "g": "g" })"#;
    for (backend, outputs) in ["CPU", "GPU"].iter().zip(both(text, dir.path())) {
        assert_eq!(output(&outputs, "one").pixels()[0], [0.25, 0.5, 0.75, 1.0], "{backend}");
        assert_eq!(output(&outputs, "zero").pixels()[0], [1e30, -1e30, 3e38, 1.0], "{backend}");
        let g = output(&outputs, "g").pixels();
        // Endpoints exact, every pixel finite (to − from overflowed f32 before: NaN and ∞).
        assert_eq!((g[0][0], g[4][0]), (-1e38, 3e38), "{backend}");
        assert!(g.iter().flatten().all(|v| v.is_finite()), "{backend}: {g:?}");
        // The middle is from/2 + to/2 = 1e38.
        assert!((g[2][0] / 1e38 - 1.0).abs() < 1e-6, "{backend}: {}", g[2][0]);
    }
}

#[test]
fn kahan_accumulation_keeps_infinities_as_f32_does() {
    let dir = tempfile::tempdir().unwrap();
    let inf = f32::INFINITY;
    exr_of(dir.path(), [inf, -inf, 0.5, 3e38, 3e38, 0.0, 1.0, 2.0, 4.0]);
    let text = r#"Graph(size: (3, 1), nodes: { "p": ImageFile(path: "edges.exr"),
        "f32": Accumulate(input: "p", subframes: 4, buffer: Rgba32Float),
        "kahan": Accumulate(input: "p", subframes: 4, buffer: Kahan),
    }, outputs: { "f32": "f32", "kahan": "kahan" })"#;
    for (backend, outputs) in ["CPU", "GPU"].iter().zip(both(text, dir.path())) {
        let (plain, kahan) = (output(&outputs, "f32").pixels(), output(&outputs, "kahan").pixels());
        // ±∞ stays ±∞ in both buffers (Kahan's compensation made it NaN); 3e38 × 4 weighted by
        // 1/4 stays finite; finite values agree.
        assert_eq!((kahan[0][0], kahan[0][1]), (inf, -inf), "{backend}: {kahan:?}");
        for (p, k) in plain.iter().zip(kahan) {
            for (a, b) in p.iter().zip(k) {
                assert!(a == b || (a - b).abs() <= 1e-6 * a.abs(), "{backend}: f32 {p:?} against Kahan {k:?}");
            }
        }
    }
}

#[test]
fn f16_stores_overflow_to_infinity_on_both_backends() {
    // IEEE round to nearest: up to 65520 (half a step above the largest f16, 65504) a value
    // stores as 65504, from there on as ∞; NaN stays NaN; ties go to even. lavapipe's own f16
    // store truncates (65504 for any huge value, 1.0 for 1 + 2⁻¹¹·3): mirage rounds in the
    // shader before storing, so the store converts nothing.
    let dir = tempfile::tempdir().unwrap();
    let inf = f32::INFINITY;
    exr_of(dir.path(), [65519.0, 65520.0, 1e30, -1e30, f32::NAN, 1.0 + 3.0 * 2f32.powi(-11), inf, 1.0 + 2f32.powi(-11), -65520.0]);
    let want = [65504.0, inf, inf, -inf, f32::NAN, 1.0 + 2f32.powi(-9), inf, 1.0, -inf];
    // Alone (ImageFile into an f16 output), and at the end of a fused pass (a transparent
    // Pattern over the image: src + dst·(1 − 0) is the image).
    let over = r#""q": ImageFile(path: "edges.exr"), "z": Pattern(pattern: Constant(color: (0, 0, 0, 0))), "h": Over(src: "z", dst: "q", format: Rgba16Float)"#;
    for node in [r#""h": ImageFile(path: "edges.exr", format: Rgba16Float)"#, over] {
        let text = format!(r#"Graph(size: (3, 1), nodes: {{ {node} }}, outputs: {{ "o": "h" }})"#);
        for (backend, outputs) in ["CPU", "GPU"].iter().zip(both(&text, dir.path())) {
            let got: Vec<f32> = output(&outputs, "o").pixels().iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
            let same = got.iter().zip(&want).all(|(g, w)| g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan()));
            assert!(same, "{node} on the {backend}: {got:?}, want {want:?}");
        }
    }
}

/// The edge values every colour node is tried on, three channels a pixel (alpha 1).
const EDGES: [f32; 9] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0, 1e30, -1e30, 0.25, 3e38, 0.0];

/// How a node's output must agree with its documented rule: bit for bit (NaN as NaN), or to a
/// relative error where the rule calls a transcendental function each backend approximates.
#[derive(Clone, Copy, Debug)]
enum Agree {
    Exactly,
    Within(f32),
}

impl Agree {
    fn holds(self, got: f32, want: f32) -> bool {
        match self {
            _ if got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()) => true,
            Agree::Exactly => false,
            Agree::Within(r) => got.is_finite() && want.is_finite() && (got - want).abs() <= r * want.abs(),
        }
    }
}

/// An 8-bit channel as the rule states it: clamped, the nearest of 256 levels, ties to even, NaN 0.
fn unorm8(x: f32) -> f32 {
    if x.is_nan() { 0.0 } else { (x.clamp(0.0, 1.0) * 255.0).round_ties_even() / 255.0 }
}

/// Every colour node, on both backends, over NaN, ±∞, negatives and huge values: each channel of
/// each output is the node's documented rule (the numeric-edge table of the README) applied to
/// the input channel. Shade, VertexFog and Raster read only the scene (finite by validation) and
/// Pattern only its parameters (finite in f32 by validation; huge Gradient endpoints above).
#[test]
fn every_colour_node_follows_its_rule_at_the_edges() {
    let dir = tempfile::tempdir().unwrap();
    exr_of(dir.path(), EDGES);
    let quarter_sum = |x: f32| {
        // LOAD 0.25·x, then three ACCUMs of 0.25·x, each rounded by the buffer's format.
        let (w, mut acc) = (0.25f32, 0.25 * x);
        for _ in 0..3 {
            acc += w * x;
        }
        acc
    };
    let quarter_sum_8 = |x: f32| {
        let mut acc = unorm8(0.25 * x);
        for _ in 0..3 {
            acc = unorm8(acc + 0.25 * x);
        }
        acc
    };
    let srgb = |x: f32| {
        let c = x.max(0.0);
        if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
    };
    let grey = r#""g": Pattern(pattern: Constant(color: (0.5, 0.5, 0.5, 0.5)))"#;
    let cases: Vec<(&str, String, Box<dyn Fn(f32) -> f32>, Agree)> = vec![
        ("ImageFile", r#""o": ImageFile(path: "edges.exr")"#.into(), Box::new(|x| x), Agree::Exactly),
        ("ImageFile into 8 bits", r#""o": ImageFile(path: "edges.exr", format: Rgba8Unorm)"#.into(), Box::new(unorm8), Agree::Exactly),
        // Premultiplied grey at α 0.5 over the edges: 0.25 + x·(1 − 0.5).
        ("Over, edges behind", format!(r#""p": ImageFile(path: "edges.exr"), {grey}, "o": Over(src: "g", dst: "p")"#), Box::new(|x| 0.25 + x * 0.5), Agree::Exactly),
        // Opaque edges in front: x + 0.25·(1 − 1).
        ("Over, edges in front", format!(r#""p": ImageFile(path: "edges.exr"), {grey}, "o": Over(src: "p", dst: "g")"#), Box::new(|x| x + 0.25 * 0.0), Agree::Exactly),
        // Blend's default is premultiplied src-over: Over's rule, term by term.
        ("Blend, edges behind", format!(r#""p": ImageFile(path: "edges.exr"), {grey}, "o": Blend(src: "g", dst: "p")"#), Box::new(|x| 0.25 * 1.0 + x * 0.5), Agree::Exactly),
        // Max applies no factors; max(NaN, 0.25) is the other operand (Rust's max, IEEE maxNum).
        ("Blend, Max", format!(r#""p": ImageFile(path: "edges.exr"), {grey}, "o": Blend(src: "p", dst: "g", color_op: Max)"#), Box::new(|x| x.max(0.25)), Agree::Exactly),
        // Into 8 bits the inputs are clamped first (NaN to 0): clamp(x) + 0.25·(1 − 1), stored.
        ("Blend into 8 bits", format!(r#""p": ImageFile(path: "edges.exr"), {grey}, "o": Blend(src: "p", dst: "g", format: Rgba8Unorm)"#), Box::new(|x| unorm8(if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) })), Agree::Exactly),
        ("Mix", format!(r#""p": ImageFile(path: "edges.exr"), {grey}, "o": Mix(a: "p", b: "g", t: 0.5)"#), Box::new(|x| x * 0.5 + 0.25 * 0.5), Agree::Exactly),
        // At offset 0 every weight but the texel's own is 0: the image as it is.
        ("Shift", r#""p": ImageFile(path: "edges.exr"), "o": Shift(input: "p")"#.into(), Box::new(|x| x), Agree::Exactly),
        ("Accumulate, Rgba32Float", r#""p": ImageFile(path: "edges.exr"), "o": Accumulate(input: "p", subframes: 4, buffer: Rgba32Float)"#.into(), Box::new(quarter_sum), Agree::Exactly),
        ("Accumulate, Rgba8Unorm", r#""p": ImageFile(path: "edges.exr"), "o": Accumulate(input: "p", subframes: 4, buffer: Rgba8Unorm)"#.into(), Box::new(quarter_sum_8), Agree::Exactly),
        // sRGB encode of max(x, 0): NaN and negatives 0, +∞ stays +∞; powf differs by ulps.
        ("Tonemap, Linear", r#""p": ImageFile(path: "edges.exr"), "o": Tonemap(input: "p", curve: Linear)"#.into(), Box::new(srgb), Agree::Within(4e-6)),
    ];
    for (name, nodes, rule, agree) in &cases {
        let text = format!(r#"Graph(size: (3, 1), nodes: {{ {nodes} }}, outputs: {{ "o": "o" }})"#);
        for (backend, outputs) in ["CPU", "GPU"].iter().zip(both(&text, dir.path())) {
            let got: Vec<f32> = output(&outputs, "o").pixels().iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
            for (&x, &g) in EDGES.iter().zip(&got) {
                assert!(agree.holds(g, rule(x)), "{name} on the {backend}: {x} gave {g}, the rule says {}", rule(x));
            }
        }
    }
}

/// Fog of edge colours (linear fog, no transcendental: exact): `f·C + (1 − f)·α·fog`, f from the
/// depth the raster wrote. NaN and ±∞ propagate through f·C.
#[test]
fn fog_of_edge_colours_follows_its_rule() {
    let dir = tempfile::tempdir().unwrap();
    exr_of(dir.path(), EDGES);
    // A wall filling the view at eye depth 3, fog from 1 to 5: f = 0.5.
    let text = r#"Graph(size: (3, 1), scene: Scene(
            cameras: { "main": (position: (0, 0, 0), look_at: (0, 0, -1), near: 0.5, far: 10) },
            materials: { "m": (base_color: (1, 1, 1)) },
            objects: { "wall": (mesh: Plane(size: (40, 40)), material: "m", translate: (0, 0, -3), rotate: (axis: (1, 0, 0), degrees: 90)) }),
        nodes: { "gbuf": Raster, "p": ImageFile(path: "edges.exr"),
            "o": Fog(color: "p", depth: "gbuf.depth", mode: Linear(start: 1, end: 5), fog_color: (0.5, 0.25, 1)) },
        outputs: { "o": "o", "depth": "gbuf.depth" })"#;
    for (backend, outputs) in ["CPU", "GPU"].iter().zip(both(text, dir.path())) {
        let depth = output(&outputs, "depth").pixels();
        let got = output(&outputs, "o").pixels();
        for (i, (p, d)) in got.iter().zip(depth).enumerate() {
            assert_eq!(d[3], 1.0, "{backend}: the wall covers pixel {i}");
            let f = ((5.0 - d[1]) / (5.0 - 1.0)).clamp(0.0, 1.0);
            let k = (1.0 - f) * 1.0;
            for (c, fog) in [0.5f32, 0.25, 1.0].into_iter().enumerate() {
                let (x, want) = (EDGES[i * 3 + c], EDGES[i * 3 + c] * f + fog * k);
                assert!(Agree::Exactly.holds(p[c], want), "{backend}: fog of {x} at eye depth {} gave {}, the rule says {want}", d[1], p[c]);
            }
        }
    }
}

/// `mirage nodes` states every kind's numbers (the table above holds them to it).
#[test]
fn every_kind_states_what_it_does_with_edge_values() {
    for spec in registry().specs.specs() {
        assert!(!spec.numbers.is_empty(), "{} does not say what it does with NaN, ±∞ and huge values", spec.kind);
    }
}
