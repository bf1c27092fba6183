//! The flat mirror (graphs/scenes/flat_mirror.ron) against a ray tracer, on both backends.
//!
//! The tracer (mirage::trace) knows nothing of reflected cameras, winding or clip planes: it
//! shoots the main camera's ray through each pixel centre at the scene's own triangles (in f64), and where the
//! nearest one is the mirror's it reflects the ray there and traces on. The view the graph
//! draws with the camera reflected in the mirror must see, at every such pixel, the object the
//! traced ray meets, at the traced path length (eye → mirror → object), and nothing where the
//! ray escapes. A reflected camera that kept its right-handed frame would show the image
//! mirrored; one that did not reverse the winding would show the far sides of the objects
//! (longer paths); one that did not clip at the mirror's plane would show the floor behind
//! the wall and the yellow ball hidden there, in front of everything.

use mirage::Registry;
use mirage::trace::Tracer;
use mirage::backend::Backend;
use mirage_core::RgbaImage;
use mirage_graph::{Limits, Plan, compile_text};
use mirage_scene::Scene;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(Registry::with_builtins)
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const SIZE: (u32, u32) = (160, 120);

/// The main view's and the reflected view's G-buffers.
fn graph() -> String {
    format!(
        r#"Graph(
    size: ({}, {}),
    scene: "scenes/flat_mirror.ron",
    nodes: {{
        "view":     Raster(camera: "main"),
        "mirrored": Raster(camera: "in_mirror"),
    }},
    outputs: {{ "view_uv": "view.uv", "view_depth": "view.depth", "mirrored_uv": "mirrored.uv", "mirrored_depth": "mirrored.depth" }},
)"#,
        SIZE.0, SIZE.1
    )
}

fn run(plan: &Arc<Plan>, on_gpu: bool) -> Vec<(String, RgbaImage)> {
    let backend = if on_gpu {
        Backend::gpu(registry()).unwrap_or_else(|e| panic!("the GPU backend is required for these tests: {e}"))
    } else {
        Backend::cpu(registry(), None).expect("CPU backend")
    };
    backend.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("{} run: {e}", backend.name()))
}

fn output<'a>(images: &'a [(String, RgbaImage)], name: &str) -> &'a RgbaImage {
    &images.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no output `{name}`")).1
}

/// What the tracer sees at pixel (x, y): whether the main ray meets the mirror first, and then
/// the object the reflected ray meets and the whole path's length.
fn traced(scene: &Scene, tracer: &Tracer, mirror: usize, x: u32, y: u32) -> Option<Option<(f64, usize)>> {
    let camera = scene.camera("main").unwrap();
    let d = mirage::trace::camera_ray(camera, SIZE, x, y);
    let eye = camera.position.as_dvec3();
    let first = tracer.nearest(eye, d)?;
    if first.object != mirror {
        return None;
    }
    let m = scene.camera("in_mirror").unwrap().mirror.unwrap();
    let n = m.plane.truncate().as_dvec3();
    let r = d - 2.0 * n.dot(d) * n;
    // The reflected ray leaves the mirror's plane: it cannot meet the mirror again.
    Some(tracer.nearest(first.point, r).map(|hit| (first.t + hit.t, hit.object)))
}

#[test]
fn the_mirror_shows_what_a_ray_tracer_sees_on_both_backends() {
    let plan = Arc::new(compile_text("t.ron", &graph(), &root().join("graphs"), &registry().specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
    let scene = plan.scene.clone().expect("a scene");
    let mirror = scene.object_index("glass").unwrap();
    let hidden = scene.object_index("hidden").unwrap();
    let tracer = Tracer::new(&scene, mirage_core::envmap::Procedural::Lights { background: [0.0; 3], lights: Vec::new() });
    let truth: Vec<Option<Option<(f64, usize)>>> = (0..SIZE.1).flat_map(|y| (0..SIZE.0).map(move |x| (x, y))).map(|(x, y)| traced(&scene, &tracer, mirror, x, y)).collect();
    let on_mirror = truth.iter().filter(|t| t.is_some()).count();
    let sees = |o: usize| truth.iter().filter(|t| matches!(t, Some(Some((_, k))) if *k == o)).count();
    // The mirror fills a good part of the view and shows the floor, the ball, the box and the pole.
    assert!(on_mirror > 1500, "{on_mirror} mirror pixels");
    for name in ["ground", "ball", "box", "pole"] {
        assert!(sees(scene.object_index(name).unwrap()) > 30, "the mirror shows `{name}` on {} pixels", sees(scene.object_index(name).unwrap()));
    }
    assert_eq!(sees(hidden), 0);
    // Without the clip the hidden ball would be in the reflected view: it is in front of the
    // reflected camera, inside its frustum, and nearer than the plane.
    let reflected = scene.camera("in_mirror").unwrap();
    let centre = scene.objects[hidden].transform.translation;
    let ndc = reflected.clip_from_world(SIZE.0 as f32 / SIZE.1 as f32, glam::Vec2::ZERO, glam::Vec2::ZERO).project_point3(centre);
    assert!(ndc.x.abs() < 1.0 && ndc.y.abs() < 1.0 && ndc.z > 0.0 && ndc.z < 1.0, "{ndc}");

    for on_gpu in [false, true] {
        let out = run(&plan, on_gpu);
        let (view_uv, view_depth) = (output(&out, "view_uv"), output(&out, "view_depth"));
        let (uv, depth) = (output(&out, "mirrored_uv"), output(&out, "mirrored_depth"));
        let (mut agree, mut mirror_pixels, mut worst_path) = (0usize, 0usize, 0.0f64);
        for (i, t) in truth.iter().enumerate() {
            let drawn_on_mirror = view_depth.pixels()[i][3] > 0.0 && view_uv.pixels()[i][3] == mirror as f32;
            let Some(seen) = t else { continue };
            mirror_pixels += 1;
            let d = depth.pixels()[i];
            let drawn = (d[3] > 0.0).then(|| (f64::from(d[2]), uv.pixels()[i][3] as usize));
            match (seen, drawn) {
                (None, None) if drawn_on_mirror => agree += 1,
                (Some((path, o)), Some((distance, k))) if *o == k && drawn_on_mirror => {
                    agree += 1;
                    worst_path = worst_path.max((distance - path).abs() / path);
                }
                _ => {}
            }
        }
        let backend = if on_gpu { "GPU" } else { "CPU" };
        println!("{backend}: {agree} of {mirror_pixels} mirror pixels as traced, worst relative path error {worst_path:.2e}");
        // Only pixels whose centre lies within a rounding of a silhouette or the mirror's edge
        // may differ.
        assert!(agree as f64 >= 0.995 * mirror_pixels as f64, "{backend}: {agree} of {mirror_pixels}");
        assert!(worst_path < 1e-5, "{backend}: path length off by {worst_path:.2e}");
        // Nothing behind the mirror is drawn in its view.
        assert!(uv.pixels().iter().zip(depth.pixels()).all(|(u, d)| d[3] == 0.0 || u[3] as usize != hidden), "{backend}: the hidden ball shows");
    }
}
