//! Fog against the OpenGL formulas, computed here independently in f64 from each backend's own
//! depth output: a white unlit scene fogged towards black leaves exactly f in the red channel.
//! Bounds, over every covered pixel from the near plane to the far end of the floor: 2e-7 on
//! the CPU, 5.4e-7 on the GPU, CPU against GPU RMSE ≤ 1.5e-7. Measured on lavapipe: 6.6e-8,
//! 1.8e-7 and 5.0e-8 (f32 exp and division, a few ulps); each bound is that ×3. A missing
//! adapter fails the test.

use mirage_core::RgbaImage;
use mirage_graph::{Limits, SourceMap, compile, parse_document, resolve};
use mirage_nodes::Registry;
use std::path::Path;
use std::sync::Arc;

fn graph(mode: &str, distance: &str) -> String {
    format!(
        r#"Graph(
    size: (128, 96),
    scene: Scene(
        cameras: {{ "main": (position: (0, 1.5, 3), look_at: (0, 1, -10), fov_y: 60, near: 0.1, far: 100) }},
        materials: {{ "white": (base_color: (1, 1, 1), double_sided: true) }},
        objects: {{
            "floor": (mesh: Plane(size: (40, 120)), material: "white", translate: (0, 0, -55)),
            "ball":  (mesh: Sphere(radius: 0.5), material: "white", translate: (0.4, 1.3, 1.4)),
        }},
    ),
    nodes: {{
        "gbuf": Raster,
        "flat": Shade(gbuffer: "gbuf", model: Unlit),
        "fog":  Fog(color: "flat", depth: "gbuf.depth", mode: {mode}, distance: {distance}, fog_color: (0, 0, 0)),
    }},
    outputs: {{ "fog": "fog", "depth": "gbuf.depth" }},
)"#
    )
}

/// OpenGL's fog factor, in f64.
fn opengl(mode: &str, d: f64) -> f64 {
    let f = match mode {
        "linear" => (30.0 - d) / (30.0 - 2.0),
        "exp" => (-0.07 * d).exp(),
        _ => (-(0.05 * d) * (0.05 * d)).exp(),
    };
    f.clamp(0.0, 1.0)
}

fn outputs(images: &[(String, RgbaImage)]) -> (&RgbaImage, &RgbaImage) {
    let get = |n: &str| &images.iter().find(|(k, _)| k == n).expect("output").1;
    (get("fog"), get("depth"))
}

/// Largest |f − f_opengl| over covered pixels, and the range of distances covered.
fn worst(images: &[(String, RgbaImage)], mode: &str, radial: bool) -> (f64, f64, f64) {
    let (fog, depth) = outputs(images);
    let (mut err, mut dmin, mut dmax) = (0.0f64, f64::MAX, 0.0f64);
    for (f, d) in fog.pixels().iter().zip(depth.pixels()) {
        if d[3] <= 0.0 {
            continue;
        }
        let dist = if radial { d[2] } else { d[1] } as f64;
        dmin = dmin.min(dist);
        dmax = dmax.max(dist);
        err = err.max((f[0] as f64 - opengl(mode, dist)).abs());
    }
    (err, dmin, dmax)
}

#[test]
fn fog_factors_match_opengl_on_both_backends() {
    let reg = Registry::with_builtins();
    let cpu = mirage_cpu::CpuBackend::new(reg.cpu.clone(), None).expect("CPU backend");
    let gpu = mirage_gpu::GpuBackend::new(reg.gpu.clone()).unwrap_or_else(|e| panic!("the GPU backend is required: {e}"));
    let modes = [("linear", "Linear(start: 2, end: 30)"), ("exp", "Exp(density: 0.07)"), ("exp2", "Exp2(density: 0.05)")];
    for (name, mode) in modes {
        for distance in ["EyeZ", "Radial"] {
            let mut sources = SourceMap::default();
            let id = sources.add("fog.ron", graph(mode, distance), None);
            let doc = parse_document(id, Path::new("."), &reg.specs, &Default::default(), &sources).unwrap_or_else(|d| panic!("{}", d.render(&sources)));
            let g = resolve(&doc, &reg.specs, &Limits::default(), &mut sources).unwrap_or_else(|d| panic!("{}", d.render(&sources)));
            let plan = Arc::new(compile(&g).unwrap_or_else(|d| panic!("{}", d.render(&sources))));
            let c = cpu.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).expect("CPU run");
            let q = gpu.prepare(plan).and_then(|mut e| e.run(&Default::default(), |_, _| {})).expect("GPU run");
            let radial = distance == "Radial";
            let (ec, dmin, dmax) = worst(&c, name, radial);
            let (eg, _, _) = worst(&q, name, radial);
            let rmse = mirage_core::metrics::compare(outputs(&c).0, outputs(&q).0).expect("same size").rmse;
            println!("{name:<6} {distance:<6} d in [{dmin:.2}, {dmax:.2}]: CPU max err {ec:.2e}, GPU max err {eg:.2e}, CPU vs GPU RMSE {rmse:.2e}");
            assert!(dmin < 2.0 && dmax > 60.0, "the scene should span near to far distances: [{dmin}, {dmax}]");
            assert!(ec <= 2e-7, "{name} {distance}: CPU error {ec:e}");
            assert!(eg <= 5.4e-7, "{name} {distance}: GPU error {eg:e}");
            assert!(rmse <= 1.5e-7, "{name} {distance}: CPU vs GPU RMSE {rmse:e}");
        }
    }
}
