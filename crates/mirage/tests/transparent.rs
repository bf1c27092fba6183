//! The order-dependent transparent pass against a hand-computed sequence of blend equations:
//! three translucent panes one behind another over an opaque wall, each pixel's expected colour
//! computed here from the panes a ray through its centre meets (in f64, exact rectangles) and
//! the blend formula applied in the order the panes are submitted, rounded to 8 bits after each
//! blend on an 8-bit target.

use glam::DVec3;
use mirage::Registry;
use mirage::backend::Backend;
use mirage::trace::camera_ray;
use mirage_core::RgbaImage;
use mirage_graph::{Limits, Plan, compile_text};
use std::path::Path;
use std::sync::Arc;

const SIZE: (u32, u32) = (96, 72);

/// A pane: centre z, half extents in x and y, straight colour, opacity.
struct Pane {
    name: &'static str,
    z: f64,
    centre: (f64, f64),
    half: (f64, f64),
    color: [f64; 3],
    opacity: f64,
}

const PANES: [Pane; 3] = [
    Pane { name: "red", z: -1.0, centre: (-0.25, 0.1), half: (0.6, 0.45), color: [0.9, 0.15, 0.1], opacity: 0.5 },
    Pane { name: "green", z: -1.5, centre: (0.1, -0.1), half: (0.6, 0.5), color: [0.1, 0.8, 0.2], opacity: 0.35 },
    Pane { name: "blue", z: -2.0, centre: (0.3, 0.15), half: (0.65, 0.5), color: [0.15, 0.25, 0.95], opacity: 0.7 },
];
/// The opaque wall behind them all (unlit), and the occluder in front of part of them.
const WALL: [f64; 3] = [0.55, 0.5, 0.45];
const OCCLUDER: [f64; 3] = [0.2, 0.2, 0.2];

fn graph(objects: &[&str], order: &str, format: &str) -> String {
    let panes: String = PANES
        .iter()
        .map(|p| {
            // A Plane faces +y: turned by 90° about x it faces +z, the camera.
            format!(r#""{}": (mesh: Plane(size: ({}, {})), material: "{}", translate: ({}, {}, {}), rotate: (axis: (1, 0, 0), degrees: 90)),"#, p.name, 2.0 * p.half.0, 2.0 * p.half.1, p.name, p.centre.0, p.centre.1, p.z)
        })
        .collect();
    let materials: String = PANES.iter().map(|p| format!(r#""{}": (base_color: ({}, {}, {}), opacity: {}, double_sided: true),"#, p.name, p.color[0], p.color[1], p.color[2], p.opacity)).collect();
    let list = objects.iter().map(|o| format!(r#""{o}""#)).collect::<Vec<_>>().join(", ");
    format!(
        r#"Graph(
    size: ({}, {}),
    scene: Scene(
        cameras: {{ "main": (position: (0, 0, 1.5), look_at: (0, 0, -1), fov_y: 60) }},
        materials: {{ {materials} "wall": (base_color: ({}, {}, {})), "occluder": (base_color: ({}, {}, {})) }},
        objects: {{
            {panes}
            "wall": (mesh: Plane(size: (8, 8)), material: "wall", translate: (0, 0, -3), rotate: (axis: (1, 0, 0), degrees: 90)),
            "occluder": (mesh: Plane(size: (0.3, 2)), material: "occluder", translate: (-0.55, 0, -1.25), rotate: (axis: (1, 0, 0), degrees: 90)),
        }},
    ),
    nodes: {{
        "opaque": Raster,
        "lit":    Shade(gbuffer: "opaque", model: Unlit),
        "glass":  TransparentPass(color: "lit", depth: "opaque.depth", objects: [{list}], order: {order}, model: Unlit, format: {format}),
    }},
    outputs: {{ "glass": "glass" }},
)"#,
        SIZE.0, SIZE.1, WALL[0], WALL[1], WALL[2], OCCLUDER[0], OCCLUDER[1], OCCLUDER[2]
    )
}

/// What the ray through pixel i meets: the occluder's depth if it is hit, and the panes hit
/// (indices into PANES), each with its distance.
fn traced(plan: &Plan, i: u32) -> (Option<f64>, Vec<(usize, f64)>) {
    let camera = plan.scene.as_ref().unwrap().camera("main").unwrap();
    let eye = camera.position.as_dvec3();
    let d = camera_ray(camera, SIZE, i % SIZE.0, i / SIZE.0);
    let at = |z: f64| {
        let t = (z - eye.z) / d.z;
        (eye + d * t, t)
    };
    let inside = |p: DVec3, centre: (f64, f64), half: (f64, f64), margin: f64| (p.x - centre.0).abs() < half.0 - margin && (p.y - centre.1).abs() < half.1 - margin;
    let edge = |p: DVec3, centre: (f64, f64), half: (f64, f64)| inside(p, centre, half, -0.02) && !inside(p, centre, half, 0.02);
    let (po, to) = at(-1.25);
    let occluder = inside(po, (-0.55, 0.0), (0.15, 1.0), 0.0).then_some(to);
    let mut panes = Vec::new();
    for (k, p) in PANES.iter().enumerate() {
        let (q, t) = at(p.z);
        // Pixels near an edge of a pane (or the occluder) are left out: sub-pixel coverage.
        if edge(q, p.centre, p.half) || edge(po, (-0.55, 0.0), (0.15, 1.0)) {
            return (None, vec![(usize::MAX, 0.0)]);
        }
        if inside(q, p.centre, p.half, 0.0) {
            panes.push((k, t));
        }
    }
    (occluder, panes)
}

/// Premultiplied src-over in f64, then (8-bit target) rounded to the nearest of 256 levels.
fn over(src: [f64; 4], dst: [f64; 4], unorm: bool) -> [f64; 4] {
    let out: [f64; 4] = std::array::from_fn(|c| src[c] + dst[c] * (1.0 - src[3]));
    if unorm { out.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() / 255.0) } else { out }
}

/// The expected colour of pixel i with the panes blended in `order` (indices into PANES).
fn expected(plan: &Plan, i: u32, order: &[usize], unorm: bool) -> Option<[f64; 4]> {
    let (occluder, panes) = traced(plan, i);
    if panes.iter().any(|p| p.0 == usize::MAX) {
        return None;
    }
    let round = |p: [f64; 4]| if unorm { p.map(|x| (x * 255.0).round() / 255.0) } else { p };
    let background = occluder.map_or(WALL, |_| OCCLUDER);
    let mut c = round([background[0], background[1], background[2], 1.0]);
    for &k in order {
        let Some(&(_, t)) = panes.iter().find(|p| p.0 == k) else { continue };
        // Behind the occluder: the depth test fails.
        if occluder.is_some_and(|to| to < t) {
            continue;
        }
        let p = &PANES[k];
        let a = p.opacity;
        c = over([p.color[0] * a, p.color[1] * a, p.color[2] * a, a], c, unorm);
    }
    Some(c)
}

fn run(backend: &Backend, plan: &Arc<Plan>) -> RgbaImage {
    let out = backend.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("{}: {e}", backend.name()));
    out.into_iter().find(|(n, _)| n == "glass").unwrap().1
}

fn backends(registry: &Registry) -> [Backend; 2] {
    [Backend::cpu(registry, None).expect("CPU backend"), Backend::gpu(registry).unwrap_or_else(|e| panic!("the GPU backend is required: {e}"))]
}

fn compile(registry: &Registry, text: &str) -> Arc<Plan> {
    Arc::new(compile_text("t.ron", text, Path::new("."), &registry.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}\n{text}")))
}

#[test]
fn submission_order_is_the_hand_computed_sequence_of_blends() {
    let registry = Registry::with_builtins();
    let backends = backends(&registry);
    // Front to back (the wrong order for src-over) and back to front.
    for (names, order) in [(["red", "green", "blue"], [0, 1, 2]), (["blue", "green", "red"], [2, 1, 0])] {
        for (format, unorm) in [("Rgba32Float", false), ("Rgba8Unorm", true)] {
            let plan = compile(&registry, &graph(&names, "Submission", format));
            for backend in &backends {
                let image = run(backend, &plan);
                let (mut sum, mut n, mut worst, mut counts, mut off) = (0.0, 0usize, 0.0f64, [0usize; 4], 0usize);
                for i in 0..SIZE.0 * SIZE.1 {
                    let Some(want) = expected(&plan, i, &order, unorm) else { continue };
                    let got = image.pixels()[i as usize];
                    counts[traced(&plan, i).1.len()] += 1;
                    for c in 0..4 {
                        let e = f64::from(got[c]) - want[c];
                        if unorm && e.abs() > 1e-7 {
                            off += 1;
                        }
                        sum += e * e;
                        worst = worst.max(e.abs());
                        n += 1;
                    }
                }
                let rmse = (sum / n as f64).sqrt();
                println!("{} {format} {names:?}: RMSE {rmse:.1e}, worst {worst:.1e}, {off} of {n} channels off the exact 8-bit sequence; pixels under 0, 1, 2, 3 panes: {counts:?}", backend.name());
                assert!(counts.iter().all(|&c| c > 50), "every depth complexity is in view: {counts:?}");
                assert!(rmse < 1e-4, "{} {format}: RMSE {rmse}", backend.name());
                // On an 8-bit target every blend's result is the 8-bit value: exactly the sequence.
                assert_eq!(off, 0, "{} {format} {names:?}: {off} channels off the 8-bit sequence", backend.name());
            }
        }
    }
}

#[test]
fn the_order_changes_the_picture_and_sorting_removes_the_dependency() {
    let registry = Registry::with_builtins();
    for backend in &backends(&registry) {
        let image = |names: [&str; 3], order: &str| run(backend, &compile(&registry, &graph(&names, order, "Rgba32Float")));
        let (front_first, back_first) = (image(["red", "green", "blue"], "Submission"), image(["blue", "green", "red"], "Submission"));
        let differ = front_first.pixels().iter().zip(back_first.pixels()).filter(|(a, b)| (0..3).any(|c| (a[c] - b[c]).abs() > 0.01)).count();
        println!("{}: {differ} pixels change with the submission order", backend.name());
        // The overlaps of two and three panes: ~340 pixels away from the edges, ~450 with them.
        assert!(differ > 300, "{}: only {differ} pixels differ", backend.name());
        // Sorted back to front, any list gives the back-to-front submission's picture.
        for names in [["red", "green", "blue"], ["green", "red", "blue"]] {
            let sorted = image(names, "BackToFront");
            assert_eq!(sorted.pixels(), back_first.pixels(), "{}: sorting {names:?}", backend.name());
        }
    }
}

#[test]
fn an_object_over_itself_is_rounded_once_on_the_gpu() {
    // A double-sided translucent ball, lit: its back and front faces overlap at each pixel, in
    // one draw. The CPU rounds the 8-bit target after each fragment; the GPU after the object (its
    // fixed-point blend is not exact): they may differ by one level there, nowhere else.
    let registry = Registry::with_builtins();
    let text = r#"Graph(size: (64, 64),
    scene: Scene(
        cameras: { "main": (position: (0, 0, 3), look_at: (0, 0, 0), fov_y: 45) },
        materials: { "glass": (base_color: (0.3, 0.6, 0.9), opacity: 0.37, double_sided: true), "wall": (base_color: (0.8, 0.7, 0.2)) },
        objects: {
            "ball": (mesh: Sphere(radius: 0.8, segments: 32, rings: 16), material: "glass"),
            "wall": (mesh: Plane(size: (6, 6)), material: "wall", translate: (0, 0, -2), rotate: (axis: (1, 0, 0), degrees: 90)),
        },
        lights: [Directional(direction: (-0.3, -0.5, -1), intensity: 1.2), Ambient(color: (1, 1, 1), intensity: 0.1)],
    ),
    nodes: {
        "opaque": Raster,
        "lit":    Shade(gbuffer: "opaque", model: Lambert),
        "glass":  TransparentPass(color: "lit", depth: "opaque.depth", model: Lambert, format: Rgba8Unorm),
    },
    outputs: { "glass": "glass" },
)"#;
    let plan = compile(&registry, text);
    let [cpu, gpu] = backends(&registry).map(|b| run(&b, &plan));
    let (mut off, mut worst) = (0, 0.0f32);
    for (a, b) in cpu.pixels().iter().zip(gpu.pixels()) {
        for c in 0..4 {
            let d = (a[c] - b[c]).abs();
            worst = worst.max(d);
            off += usize::from(d > 0.0);
        }
    }
    // Measured 653 of 16384 channels, by one level (1/255).
    println!("a ball over itself, 8 bits: {off} of {} channels differ between the backends, by at most {worst:.4}", 64 * 64 * 4);
    assert!(worst <= 1.0 / 255.0 + 1e-6, "they differ by {worst}");
}

/// McGuire and Bavoil's weight, equation (7), in f64 (z the eye depth).
fn weight(z: f64, alpha: f64) -> f64 {
    alpha * (10.0 / (1e-5 + (z / 5.0).powi(2) + (z / 200.0).powi(6))).clamp(1e-2, 3e3)
}

/// Weighted blended OIT of pixel i in f64: Σ c·w, Σ α·w, Π (1 − α), resolved over the background.
fn weighted(plan: &Plan, i: u32) -> Option<[f64; 4]> {
    let (occluder, panes) = traced(plan, i);
    if panes.iter().any(|p| p.0 == usize::MAX) {
        return None;
    }
    let background = occluder.map_or(WALL, |_| OCCLUDER);
    let (mut sum, mut r) = ([0.0; 4], 1.0);
    for &(k, t) in &panes {
        if occluder.is_some_and(|to| to < t) {
            continue;
        }
        let p = &PANES[k];
        let a = p.opacity;
        // The camera looks along −z: the eye depth is 1.5 − z.
        let w = weight(1.5 - p.z, a);
        for c in 0..3 {
            sum[c] += p.color[c] * a * w;
        }
        sum[3] += a * w;
        r *= 1.0 - a;
    }
    let k = (1.0 - r) / sum[3].max(1e-5);
    Some([sum[0] * k + background[0] * r, sum[1] * k + background[1] * r, sum[2] * k + background[2] * r, (1.0 - r) + r])
}

/// RMSE over the pixels the traced reference decides (away from edges), and the worst channel.
fn against(image: &RgbaImage, plan: &Plan, truth: impl Fn(u32) -> Option<[f64; 4]>) -> (f64, f64) {
    let (mut sum, mut n, mut worst) = (0.0, 0usize, 0.0f64);
    for i in 0..SIZE.0 * SIZE.1 {
        let Some(want) = truth(i) else { continue };
        let got = image.pixels()[i as usize];
        for c in 0..4 {
            let e = f64::from(got[c]) - want[c];
            sum += e * e;
            worst = worst.max(e.abs());
            n += 1;
        }
    }
    let _ = plan;
    ((sum / n as f64).sqrt(), worst)
}

#[test]
fn depth_peeling_with_enough_layers_is_the_sorted_blend_and_weighted_oit_its_formula() {
    let registry = Registry::with_builtins();
    let backends = backends(&registry);
    // Listed front to back: the order must not matter to either method.
    let names = ["red", "green", "blue"];
    for (format, unorm) in [("Rgba32Float", false), ("Rgba8Unorm", true)] {
        for layers in [1, 2, 3, 6] {
            let plan = compile(&registry, &graph(&names, &format!("DepthPeeling(layers: {layers})"), format));
            for backend in &backends {
                let image = run(backend, &plan);
                // The exact per-pixel sorted blend; with fewer layers than panes, only the nearest.
                let sorted = |i: u32| expected(&plan, i, &[2, 1, 0], unorm);
                let nearest = |i: u32| {
                    let (occluder, panes) = traced(&plan, i);
                    let visible: Vec<usize> = panes.iter().filter(|p| p.0 != usize::MAX && occluder.is_none_or(|to| p.1 < to)).map(|p| p.0).collect();
                    // Pane indices grow with distance: the nearest `layers`, blended back to front.
                    let kept: Vec<usize> = visible.iter().copied().take(layers).rev().collect();
                    expected(&plan, i, &kept, unorm)
                };
                let (rmse, worst) = against(&image, &plan, nearest);
                let (to_sorted, _) = against(&image, &plan, sorted);
                println!("{} {format}: {layers} peeled layers: RMSE {rmse:.1e} (worst {worst:.1e}) against the nearest {layers} sorted; {to_sorted:.1e} against the full sorted blend", backend.name());
                assert!(if unorm { worst < 1e-7 } else { rmse < 1e-6 }, "{} {format}, {layers} layers: {rmse} ({worst})", backend.name());
                if layers >= 3 {
                    assert!(to_sorted < 1e-3, "{} {format}: {layers} layers against the sorted blend: {to_sorted}", backend.name());
                }
            }
        }
        let plan = compile(&registry, &graph(&names, "WeightedBlended", format));
        for backend in &backends {
            let image = run(backend, &plan);
            let (rmse, worst) = against(&image, &plan, |i| weighted(&plan, i).map(|p| if unorm { p.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() / 255.0) } else { p }));
            let (to_sorted, _) = against(&image, &plan, |i| expected(&plan, i, &[2, 1, 0], unorm));
            println!("{} {format}: weighted blended OIT: RMSE {rmse:.1e} (worst {worst:.1e}) against its formula; {to_sorted:.1e} against the sorted blend", backend.name());
            // Measured: 9.7e-9 (float), exact (8-bit), both backends.
            assert!(if unorm { worst < 1e-7 } else { rmse < 1e-6 }, "{} {format}: weighted OIT {rmse} ({worst})", backend.name());
        }
    }
}

#[test]
fn the_exact_reference_sorts_every_pixel_and_runs_on_the_cpu_only() {
    // The tangle (panes through each other, a ball over itself): Exact on the CPU equals depth
    // peeling with more layers than any pixel has fragments, on both backends; the GPU refuses
    // Exact with a clear error.
    let registry = Registry::with_builtins();
    let [cpu, gpu] = backends(&registry);
    let exact = compile(&registry, &mirage::glass::tangle("Exact", "Rgba32Float"));
    let reference = run(&cpu, &exact);
    let peeled = compile(&registry, &mirage::glass::tangle("DepthPeeling(layers: 12)", "Rgba32Float"));
    for backend in [&cpu, &gpu] {
        let image = run(backend, &peeled);
        let m = mirage_core::metrics::compare(&image, &reference).unwrap();
        println!("{}: 12 peeled layers against the exact sort: RMSE {:.1e}, max {:.1e}", backend.name(), m.rmse, m.max_abs);
        // Measured 0 (CPU) and 2.8e-8 (GPU).
        assert!(m.rmse < 1e-6, "{}: {}", backend.name(), m.rmse);
    }
    let refused = gpu.prepare(exact).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(refused.contains("runs on the CPU backend only"), "{refused}");
}

#[test]
fn every_method_stays_finite_where_it_fails() {
    // Opacity near 1, sixteen layers, panes 2 m and 2 km apart (the weights clamp at both ends),
    // and the tangle: every method on both backends gives finite colours in [0, 1.25] (the lit
    // colours' range: albedo below 1 under a sun of 1 and ambient light of 0.25), whatever its
    // error.
    let registry = Registry::with_builtins();
    let backends = backends(&registry);
    let methods = ["Submission", "BackToFront", "DepthPeeling(layers: 3)", "WeightedBlended"];
    let scenes: [(&str, fn(&str) -> String); 5] = [
        ("opacity 0.999", |o: &str| mirage::glass::stack(6, 0.999, 0.25, o, "Rgba32Float")),
        ("16 layers", |o: &str| mirage::glass::stack(16, 0.3, 0.1, o, "Rgba32Float")),
        ("2 m apart", |o: &str| mirage::glass::stack(4, 0.5, 2.0, o, "Rgba32Float")),
        ("2 km apart", |o: &str| mirage::glass::stack(4, 0.5, 2000.0, o, "Rgba32Float")),
        ("the tangle", |o: &str| mirage::glass::tangle(o, "Rgba32Float")),
    ];
    for (scene, text) in scenes {
        let reference = run(&backends[0], &compile(&registry, &text("Exact")));
        for order in methods {
            let plan = compile(&registry, &text(order));
            for backend in &backends {
                let image = run(backend, &plan);
                assert!(image.pixels().iter().flatten().all(|c| c.is_finite() && (-1e-6..=1.25).contains(c)), "{} {scene} {order}: a colour out of range", backend.name());
                let rmse = mirage_core::metrics::compare(&image, &reference).unwrap().rmse;
                println!("{} {scene}, {order}: RMSE {rmse:.1e} against the exact sort", backend.name());
            }
        }
    }
}
