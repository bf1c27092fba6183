//! The blend equation against the Vulkan specification's table, written out here in f64 and
//! independently of mirage-core: every factor as source and as destination factor, every
//! operation, the constant, colour and alpha apart, into float and 8-bit targets, on both
//! backends. On an 8-bit target the expected value is the f64 result clamped and rounded to the
//! nearest of 256 levels, and mirage must give exactly it.

use mirage::Registry;
use mirage::backend::Backend;
use mirage_core::RgbaImage;
use mirage_graph::{Limits, compile_text};
use std::sync::Arc;

const FACTORS: [&str; 13] = [
    "Zero", "One", "SrcColor", "OneMinusSrcColor", "DstColor", "OneMinusDstColor", "SrcAlpha", "OneMinusSrcAlpha", "DstAlpha", "OneMinusDstAlpha", "ConstantColor", "OneMinusConstantColor", "SrcAlphaSaturate",
];
const OPS: [&str; 5] = ["Add", "Subtract", "ReverseSubtract", "Min", "Max"];
const CONSTANT: [f64; 4] = [0.3, 0.6, 0.9, 0.45];

/// The specification's factor for component `i` (3: alpha) in f64.
fn factor(name: &str, i: usize, s: [f64; 4], d: [f64; 4], k: [f64; 4]) -> f64 {
    let alpha = i == 3;
    match name {
        "Zero" => 0.0,
        "One" => 1.0,
        "SrcColor" => s[i],
        "OneMinusSrcColor" => 1.0 - s[i],
        "DstColor" => d[i],
        "OneMinusDstColor" => 1.0 - d[i],
        "SrcAlpha" => s[3],
        "OneMinusSrcAlpha" => 1.0 - s[3],
        "DstAlpha" => d[3],
        "OneMinusDstAlpha" => 1.0 - d[3],
        "ConstantColor" => k[i],
        "OneMinusConstantColor" => 1.0 - k[i],
        "SrcAlphaSaturate" if alpha => 1.0,
        "SrcAlphaSaturate" => s[3].min(1.0 - d[3]),
        other => panic!("no factor {other}"),
    }
}

/// One blend as the specification states it; `unorm` clamps the inputs first.
fn expected(eq: [[&str; 3]; 2], s: [f64; 4], d: [f64; 4], unorm: bool) -> [f64; 4] {
    let c = |p: [f64; 4]| if unorm { p.map(|x| x.clamp(0.0, 1.0)) } else { p };
    let (s, d, k) = (c(s), c(d), c(CONSTANT));
    std::array::from_fn(|i| {
        let [sf, df, op] = eq[usize::from(i == 3)];
        let (ws, wd) = (s[i] * factor(sf, i, s, d, k), d[i] * factor(df, i, s, d, k));
        match op {
            "Add" => ws + wd,
            "Subtract" => ws - wd,
            "ReverseSubtract" => wd - ws,
            "Min" => s[i].min(d[i]),
            "Max" => s[i].max(d[i]),
            other => panic!("no operation {other}"),
        }
    })
}

/// The equations tried: each factor as the colour's source and destination factor and as
/// alpha's, each operation for colour and alpha.
fn cases() -> Vec<[[&'static str; 3]; 2]> {
    let over = ["One", "OneMinusSrcAlpha", "Add"];
    let mut cases = Vec::new();
    for f in FACTORS {
        cases.push([[f, "OneMinusSrcAlpha", "Add"], over]);
        cases.push([["SrcAlpha", f, "Add"], over]);
        cases.push([over, [f, "OneMinusDstAlpha", "Add"]]);
        cases.push([over, ["One", f, "Add"]]);
    }
    for op in OPS {
        cases.push([["SrcColor", "DstAlpha", op], ["OneMinusDstAlpha", "ConstantColor", op]]);
    }
    cases
}

/// Source and destination texels: values in and out of [0, 1] (the 8-bit target clamps them),
/// alphas from transparent to opaque.
fn images() -> [RgbaImage; 2] {
    let src: Vec<[f32; 4]> = (0..16).map(|i| {
        let t = i as f32 / 15.0;
        [0.13 + 0.71 * t, 0.92 - 0.6 * t, if i == 5 { 1.7 } else { 0.37 + 0.2 * (t * 7.0).sin() }, (0.05 + 0.93 * t).min(1.0)]
    }).collect();
    let dst: Vec<[f32; 4]> = (0..16).map(|i| {
        let t = i as f32 / 15.0;
        [0.81 - 0.5 * t, if i == 9 { -0.4 } else { 0.29 + 0.4 * t }, 0.55 + 0.3 * (t * 5.0).cos(), 0.97 - 0.8 * t]
    }).collect();
    [RgbaImage::from_pixels(4, 4, src).unwrap(), RgbaImage::from_pixels(4, 4, dst).unwrap()]
}

/// An f64 channel as an 8-bit target stores it.
fn unorm8(x: f64) -> f32 {
    ((x.clamp(0.0, 1.0) * 255.0).round() / 255.0) as f32
}

#[test]
fn every_factor_and_operation_follows_the_specification() {
    let dir = tempfile::tempdir().unwrap();
    let [src, dst] = images();
    for (name, image) in [("src", &src), ("dst", &dst)] {
        mirage_core::io::stage_image(&dir.path().join(format!("{name}.exr")), image, mirage_core::io::FileFormat::EXR, mirage_core::io::Content::Data).unwrap().commit().unwrap();
    }
    let cases = cases();
    let (mut nodes, mut outputs) = (String::new(), String::new());
    for (i, [c, a]) in cases.iter().enumerate() {
        for (format, tag) in [("Rgba32Float", "f"), ("Rgba8Unorm", "u")] {
            nodes += &format!(
                r#""{tag}{i}": Blend(src: "s", dst: "d", color_src: {}, color_dst: {}, color_op: {}, alpha_src: {}, alpha_dst: {}, alpha_op: {}, constant: ({}, {}, {}, {}), format: {format}),
"#,
                c[0], c[1], c[2], a[0], a[1], a[2], CONSTANT[0], CONSTANT[1], CONSTANT[2], CONSTANT[3]
            );
            outputs += &format!(r#""{tag}{i}": "{tag}{i}", "#);
        }
    }
    let text = format!(r#"Graph(size: (4, 4), nodes: {{ "s": ImageFile(path: "src.exr"), "d": ImageFile(path: "dst.exr"), {nodes} }}, outputs: {{ {outputs} }})"#);
    let registry = Registry::with_builtins();
    let plan = Arc::new(compile_text("blend.ron", &text, dir.path(), &registry.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
    let backends = [Backend::cpu(&registry, None).expect("CPU backend"), Backend::gpu(&registry).unwrap_or_else(|e| panic!("the GPU backend is required: {e}"))];
    let wide = |p: [f32; 4]| p.map(f64::from);
    for backend in &backends {
        let out = backend.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap();
        let get = |name: &str| &out.iter().find(|(n, _)| n == name).unwrap().1;
        let mut worst = 0.0f64;
        for (i, eq) in cases.iter().enumerate() {
            for p in 0..16 {
                let (s, d) = (wide(src.pixels()[p]), wide(dst.pixels()[p]));
                let float = expected(*eq, s, d, false);
                let got = get(&format!("f{i}")).pixels()[p];
                for c in 0..4 {
                    let e = (f64::from(got[c]) - float[c]).abs() / (1.0 + float[c].abs());
                    worst = worst.max(e);
                    assert!(e < 1e-6, "{}: {eq:?} at texel {p}, channel {c}: {} against {}", backend.name(), got[c], float[c]);
                }
                let want8 = expected(*eq, s, d, true).map(unorm8);
                assert_eq!(get(&format!("u{i}")).pixels()[p], want8, "{}: {eq:?} into 8 bits at texel {p}", backend.name());
            }
        }
        println!("{}: {} equations × 16 texels: float targets within {worst:.1e} (relative); 8-bit targets exact", backend.name(), cases.len());
    }
}
