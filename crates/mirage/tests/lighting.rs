//! Phong and Blinn-Phong lighting against the formula evaluated independently per pixel, from
//! the analytic surface: each pixel centre's ray meets the exact plane or the exact sphere (in
//! f64), and the lighting formula `mirage nodes` states is evaluated there. The plane is the
//! exact surface the raster draws, so there the only differences are roundings; the sphere's
//! mesh only approaches it, so there the error is the tessellation's and falls as its square.

use glam::DVec3;
use mirage::Registry;
use mirage::backend::Backend;
use mirage::trace::camera_ray;
use mirage_core::RgbaImage;
use mirage_graph::{Limits, compile_text};
use std::path::Path;
use std::sync::Arc;

const SIZE: (u32, u32) = (128, 96);

fn graph(model: &str, segments: u32) -> String {
    format!(
        r#"Graph(
    size: ({}, {}),
    scene: Scene(
        cameras: {{ "main": (position: (0, 1.2, 3.5), look_at: (0, 0.4, 0), fov_y: 40, near: 0.1, far: 20) }},
        materials: {{
            "floor": (base_color: (0.6, 0.6, 0.55), specular: (0.3, 0.3, 0.3), shininess: 16),
            "ball":  (base_color: (0.7, 0.2, 0.15), specular: (0.8, 0.8, 0.8), shininess: 32),
        }},
        objects: {{
            "ground": (mesh: Plane(size: (6, 6)), material: "floor"),
            "ball":   (mesh: Sphere(radius: 0.5, segments: {segments}, rings: {}), material: "ball", translate: (0, 0.5, 0)),
        }},
        lights: [
            Directional(direction: (-0.3, -1, -0.4), color: (1, 0.95, 0.9), intensity: 1),
            Point(position: (1.5, 2, 1.5), color: (0.9, 0.9, 1), intensity: 4),
            Ambient(color: (1, 1, 1), intensity: 0.2),
        ],
    ),
    nodes: {{
        "gbuf": Raster,
        "lit":  Shade(gbuffer: "gbuf", model: {model}),
    }},
    outputs: {{ "lit": "lit", "uv": "gbuf.uv", "depth": "gbuf.depth" }},
)"#,
        SIZE.0,
        SIZE.1,
        segments / 2
    )
}

/// The formula of `Shade`'s spec in f64: albedo·(ambient + Σ E·max(0, n·l)) + specular·Σ E·S.
fn formula(blinn: bool, p: DVec3, n: DVec3, eye: DVec3, albedo: DVec3, specular: DVec3, shininess: f64) -> DVec3 {
    let v = (eye - p).normalize();
    let sun = DVec3::new(0.3, 1.0, 0.4).normalize();
    let bulb = DVec3::new(1.5, 2.0, 1.5) - p;
    let lights = [(sun, DVec3::new(1.0, 0.95, 0.9)), (bulb.normalize(), DVec3::new(0.9, 0.9, 1.0) * 4.0 / bulb.length_squared())];
    let (mut diffuse, mut spec) = (DVec3::splat(0.2), DVec3::ZERO);
    for (l, e) in lights {
        let nl = n.dot(l);
        diffuse += e * nl.max(0.0);
        if nl > 0.0 {
            let s = if blinn { n.dot((l + v).normalize()) } else { (n * (2.0 * nl) - l).dot(v) };
            spec += e * s.max(0.0).powf(shininess);
        }
    }
    albedo * diffuse + specular * spec
}

/// Per pixel, what the ray meets (object index: 0 ground, 1 ball) and the exact lit colour.
fn truth(blinn: bool, scene: &mirage_scene::Scene) -> Vec<Option<(usize, DVec3)>> {
    let camera = scene.camera("main").unwrap();
    let eye = camera.position.as_dvec3();
    let centre = DVec3::new(0.0, 0.5, 0.0);
    (0..SIZE.0 * SIZE.1)
        .map(|i| {
            let d = camera_ray(camera, SIZE, i % SIZE.0, i / SIZE.0);
            let oc = eye - centre;
            let b = oc.dot(d);
            let disc = b * b - (oc.length_squared() - 0.25);
            let ball = (disc >= 0.0).then(|| -b - disc.sqrt()).filter(|t| *t > 0.0);
            let ground = (d.y < 0.0).then(|| -eye.y / d.y).filter(|t| {
                let p = eye + d * *t;
                p.x.abs() <= 3.0 && p.z.abs() <= 3.0
            });
            match (ball, ground) {
                (Some(t), g) if g.is_none_or(|g| t < g) => {
                    let p = eye + d * t;
                    Some((1, formula(blinn, p, (p - centre).normalize(), eye, DVec3::new(0.7, 0.2, 0.15), DVec3::splat(0.8), 32.0)))
                }
                (_, Some(t)) => Some((0, formula(blinn, eye + d * t, DVec3::Y, eye, DVec3::new(0.6, 0.6, 0.55), DVec3::splat(0.3), 16.0))),
                _ => None,
            }
        })
        .collect()
}

/// The worst error per object (ground, ball) over the pixels whose 3 × 3 neighbourhood is the
/// same object in mirage's picture and the tracer's (no silhouette).
fn worst(out: &[(String, RgbaImage)], truth: &[Option<(usize, DVec3)>]) -> [f64; 2] {
    let get = |name: &str| &out.iter().find(|(n, _)| n == name).unwrap().1;
    let (lit, uv, depth) = (get("lit"), get("uv"), get("depth"));
    let (w, h) = (SIZE.0 as i64, SIZE.1 as i64);
    let object_at = |x: i64, y: i64| -> Option<usize> {
        let i = (y * w + x) as usize;
        let drawn = (depth.pixels()[i][3] == 1.0).then(|| uv.pixels()[i][3] as usize);
        (drawn == truth[i].map(|t| t.0)).then_some(drawn).flatten()
    };
    let mut worst = [0.0f64; 2];
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let Some(object) = object_at(x, y) else { continue };
            if (-1..=1).any(|dy| (-1..=1).any(|dx| object_at(x + dx, y + dy) != Some(object))) {
                continue;
            }
            let i = (y * w + x) as usize;
            let p = lit.pixels()[i];
            let e = truth[i].unwrap().1;
            worst[object] = worst[object].max((DVec3::new(p[0].into(), p[1].into(), p[2].into()) - e).abs().max_element());
        }
    }
    worst
}

#[test]
fn phong_and_blinn_phong_match_the_formula_on_the_exact_surfaces() {
    let registry = Registry::with_builtins();
    let backends = [Backend::cpu(&registry, None).expect("CPU backend"), Backend::gpu(&registry).unwrap_or_else(|e| panic!("the GPU backend is required: {e}"))];
    for (model, blinn) in [("Phong", false), ("BlinnPhong", true)] {
        let mut previous = [f64::INFINITY; 2];
        for segments in [64, 128, 256] {
            let plan = Arc::new(compile_text("t.ron", &graph(model, segments), Path::new("."), &registry.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
            let truth = truth(blinn, plan.scene.as_ref().unwrap());
            let errors = backends.each_ref().map(|b| worst(&b.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap(), &truth));
            println!("{model}, ball of {segments} segments: worst ground CPU {:.1e} GPU {:.1e}; ball CPU {:.1e} GPU {:.1e}", errors[0][0], errors[1][0], errors[0][1], errors[1][1]);
            // The plane is the exact surface: only roundings (f32 interpolation and arithmetic;
            // the GPU's pow is its own). Measured 2.8e-7 (CPU) and 3.3e-7 (GPU) for Phong, 3.0e-7
            // and 3.5e-7 for Blinn-Phong; the issue's bounds.
            assert!(errors[0][0] < 1e-5, "{model}: the CPU's ground is off by {}", errors[0][0]);
            assert!(errors[1][0] < 1e-4, "{model}: the GPU's ground is off by {}", errors[1][0]);
            // The ball converges to the sphere as its mesh refines, as the square of the step
            // (measured 6.9e-3, 1.9e-3, 3.5e-4 for Phong; 5.3e-3, 1.5e-3, 3.5e-4 for Blinn-Phong,
            // both backends): each doubling at least 2.5× lower.
            for b in 0..2 {
                assert!(errors[b][1] * 2.5 < previous[b], "{model} at {segments}: {} after {}", errors[b][1], previous[b]);
                previous[b] = errors[b][1];
            }
        }
    }
}

#[test]
fn gouraud_converges_to_per_pixel_lighting_as_the_mesh_refines() {
    // The same ball lit per vertex (Gouraud) and per pixel (Shade): the difference is the
    // interpolation of the lighting across triangles, which falls as the triangles shrink; a
    // highlight, which varies fastest, keeps more of it.
    let registry = Registry::with_builtins();
    let backends = [Backend::cpu(&registry, None).expect("CPU backend"), Backend::gpu(&registry).unwrap_or_else(|e| panic!("the GPU backend is required: {e}"))];
    let graph = |model: &str, segments: u32| {
        format!(
            r#"Graph(size: (96, 96),
    scene: Scene(
        cameras: {{ "main": (position: (0, 0, 3), look_at: (0, 0, 0), fov_y: 45) }},
        materials: {{ "red": (base_color: (0.8, 0.15, 0.1), specular: (0.6, 0.6, 0.6), shininess: 24) }},
        objects: {{ "ball": (mesh: Sphere(radius: 1, segments: {segments}, rings: {}), material: "red") }},
        lights: [Directional(direction: (-0.5, -0.6, -0.6), color: (1, 1, 1), intensity: 1.2), Ambient(color: (1, 1, 1), intensity: 0.1)],
    ),
    nodes: {{
        "vertex": Gouraud(model: {model}),
        "gbuf":   Raster,
        "pixel":  Shade(gbuffer: "gbuf", model: {model}),
    }},
    outputs: {{ "vertex": "vertex", "pixel": "pixel", "depth": "gbuf.depth" }},
)"#,
            segments / 2
        )
    };
    // Measured at 16…128 segments: Lambert 9.9e-3, 3.2e-3, 9.4e-4, 2.6e-4; Phong 7.7e-2, 4.1e-2,
    // 1.1e-2, 3.0e-3 (both backends alike): about the square of the step once the triangles are
    // small, the highlight's ten times the diffuse light's. Bounds: 3× the finest.
    for (model, finest) in [("Lambert", 8e-4), ("Phong", 9e-3)] {
        let mut previous = [f64::INFINITY; 2];
        for segments in [16, 32, 64, 128] {
            let plan = Arc::new(compile_text("t.ron", &graph(model, segments), Path::new("."), &registry.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
            let rmse = backends.each_ref().map(|b| {
                let out = b.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap();
                let get = |name: &str| &out.iter().find(|(n, _)| n == name).unwrap().1;
                let (v, p, d) = (get("vertex"), get("pixel"), get("depth"));
                let (mut sum, mut n) = (0.0, 0usize);
                for i in 0..d.pixels().len() {
                    if d.pixels()[i][3] == 1.0 {
                        sum += (0..3).map(|c| f64::from(v.pixels()[i][c] - p.pixels()[i][c]).powi(2)).sum::<f64>() / 3.0;
                        n += 1;
                    }
                }
                (sum / n as f64).sqrt()
            });
            println!("{model}, {segments} segments: Gouraud against per pixel, RMSE CPU {:.2e} GPU {:.2e}", rmse[0], rmse[1]);
            for b in 0..2 {
                assert!(rmse[b] < previous[b], "{model} at {segments}: {} after {}", rmse[b], previous[b]);
                previous[b] = rmse[b];
            }
        }
        assert!(previous[0] < finest && previous[1] < finest, "{model}: {previous:?}");
    }
}
