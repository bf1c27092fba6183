//! Both backends against formulas evaluated here in f64 from their published constants, so a
//! mistake the CPU and the GPU share (a constant in mirage-core and in the WGSL) fails:
//! `Tonemap` against Narkowicz's ACES fit, Reinhard and IEC 61966-2-1 sRGB, with exposure in
//! stops; `Over` and `Mix` against premultiplied compositing worked per pixel. Each backend's
//! own input image is the formula's input, so only the node under test is measured. A missing
//! adapter fails these tests. The measured errors are printed with `--nocapture`.

use mirage_core::RgbaImage;
use mirage_gpu::GpuBackend;
use mirage_graph::{Limits, Plan, compile_text};
use mirage_nodes::Registry;
use std::path::Path;
use std::sync::Arc;

/// Narkowicz (2015), "ACES Filmic Tone Mapping Curve": x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14).
fn aces(x: f64) -> f64 {
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// IEC 61966-2-1.
fn srgb(c: f64) -> f64 {
    if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

fn curve(name: &str, x: f64) -> f64 {
    match name {
        "Linear" => x,
        "Reinhard" => x / (1.0 + x),
        "Aces" => aces(x),
        other => panic!("no curve {other}"),
    }
}

fn run_both(text: &str) -> [Vec<(String, RgbaImage)>; 2] {
    let reg = Registry::with_builtins();
    let plan: Arc<Plan> = Arc::new(compile_text("t.ron", text, Path::new("."), &reg.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
    let cpu = mirage_cpu::CpuBackend::new(reg.cpu.clone(), None).expect("CPU backend");
    let gpu = GpuBackend::new(reg.gpu.clone()).unwrap_or_else(|e| panic!("the GPU backend is required: {e}"));
    let c = cpu.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).expect("CPU run");
    let g = gpu.prepare(plan).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("GPU run: {e}"));
    [c, g]
}

fn get<'a>(images: &'a [(String, RgbaImage)], name: &str) -> &'a RgbaImage {
    &images.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no output {name}")).1
}

/// Largest |tonemapped − f64 formula of the backend's own input| per backend (relative above 1).
fn tonemap_error(curve_name: &str, exposure: f64) -> [f64; 2] {
    // An HDR ramp with alpha from 0.5 to 1 (the node unpremultiplies), 0 to 16 in linear light.
    let text = format!(
        r#"Graph(size: (512, 2), nodes: {{
            "ramp": Pattern(pattern: Gradient(from: (0, 0, 0, 0.5), to: (16, 4, 0.25, 1))),
            "tm": Tonemap(input: "ramp", exposure: {exposure}, curve: {curve_name}),
        }}, outputs: {{ "ramp": "ramp", "tm": "tm" }})"#
    );
    run_both(&text).map(|images| {
        let (ramp, tm) = (get(&images, "ramp"), get(&images, "tm"));
        let mut worst = 0.0f64;
        for (p, t) in ramp.pixels().iter().zip(tm.pixels()) {
            let a = p[3] as f64;
            for i in 0..3 {
                let want = srgb(curve(curve_name, p[i] as f64 / a * 2f64.powf(exposure)).max(0.0));
                // Absolute below 1, relative above (Linear passes HDR values through).
                worst = worst.max((t[i] as f64 - want).abs() / want.max(1.0));
            }
            assert_eq!(t[3], p[3], "alpha passes through");
        }
        worst
    })
}

#[test]
fn tonemap_matches_the_published_formulas_on_both_backends() {
    // [CPU, GPU] bounds: the measured maximum over the three exposures times 3 (f32 rounding of
    // pow and the division, a few ulps; GPU measured on lavapipe). Measured: Linear 2.2e-7 and
    // 3.0e-7, Reinhard 1.7e-7 and 2.2e-7, ACES 2.1e-7 and 2.2e-7. ACES with 2.515 for 2.51 is
    // off by up to 1.6e-3.
    let bounds = [("Linear", [6.5e-7, 9e-7]), ("Reinhard", [5e-7, 6.5e-7]), ("Aces", [6.5e-7, 7e-7])];
    for (name, [cpu_bound, gpu_bound]) in bounds {
        for exposure in [0.0, 1.5, -2.0] {
            let [cpu, gpu] = tonemap_error(name, exposure);
            println!("Tonemap {name:<8} exposure {exposure:>4}: CPU max abs {cpu:.2e}, GPU max abs {gpu:.2e}");
            assert!(cpu <= cpu_bound, "{name} exposure {exposure}: CPU {cpu:e} > {cpu_bound:e}");
            assert!(gpu <= gpu_bound, "{name} exposure {exposure}: GPU {gpu:e} > {gpu_bound:e}");
        }
    }
}

#[test]
fn over_and_mix_match_premultiplied_compositing_on_both_backends() {
    // Straight-alpha patterns, premultiplied by the Pattern node: a gradient and a checker.
    let text = r#"Graph(size: (64, 16), nodes: {
        "a": Pattern(pattern: Gradient(from: (0, 0.2, 1, 0.25), to: (1, 0.9, 0, 1))),
        "b": Pattern(pattern: Checker(cell: 3, a: (1, 0.5, 0.25, 0.8), b: (0.2, 0.6, 0.9, 0.3))),
        "over": Over(src: "b", dst: "a"),
        "mix": Mix(a: "a", b: "b", t: 0.3),
    }, outputs: { "a": "a", "b": "b", "over": "over", "mix": "mix" })"#;
    for (backend, images) in ["cpu", "gpu"].into_iter().zip(run_both(text)) {
        let (a, b) = (get(&images, "a"), get(&images, "b"));
        let (mut over, mut mix) = (0.0f64, 0.0f64);
        for (i, (p, q)) in a.pixels().iter().zip(b.pixels()).enumerate() {
            let (o, m) = (get(&images, "over").pixels()[i], get(&images, "mix").pixels()[i]);
            for c in 0..4 {
                let (pa, qa) = (p[c] as f64, q[c] as f64);
                over = over.max((o[c] as f64 - (qa + pa * (1.0 - q[3] as f64))).abs());
                mix = mix.max((m[c] as f64 - (0.7 * pa + 0.3 * qa)).abs());
            }
        }
        // The premultiplied inputs themselves, worked by hand at pixel (0, 0): a is
        // (0, 0.2, 1)·0.25 = (0, 0.05, 0.25, 0.25); b is (1, 0.5, 0.25)·0.8.
        let a0 = a.pixels()[0];
        assert!(a0.iter().zip([0.0, 0.05, 0.25, 0.25]).all(|(x, y)| (x - y).abs() <= 3e-8), "{backend}: a(0, 0) = {a0:?}");
        let b0 = b.pixels()[0];
        assert!(b0.iter().zip([0.8, 0.4, 0.2, 0.8]).all(|(x, y)| (x - y).abs() <= 6e-8), "{backend}: b(0, 0) = {b0:?}");
        println!("{backend}: Over max abs {over:.2e}, Mix max abs {mix:.2e}");
        // Measured 4.3e-8 (Over) and 4.2e-8 (Mix) on both; margin 2.8×: about 1 ulp of 1.
        assert!(over <= 1.2e-7 && mix <= 1.2e-7, "{backend}: Over {over:e}, Mix {mix:e}");
    }
}
