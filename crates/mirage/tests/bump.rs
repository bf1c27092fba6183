//! Bump and normal mapping against the surface they stand in for. On a plane the bump formula is
//! exact, so BumpMap must give the displaced plane's normal, computed here in f64 from the
//! analytic surface, to rounding; on a ball the formula drops b·N_u, b·N_v, so its error against
//! the displaced ball's exact normal must fall as the square of the height while the geometric
//! normal's falls only linearly; a normal map baked from the exact displaced surface and the
//! displaced geometry itself converge to it (bump_truth holds the measurement).

use glam::DVec3;
use mirage::Registry;
use mirage::backend::Backend;
use mirage::bump_truth::{Technique, fitted_rate, graph, normal_error};
use mirage::trace::camera_ray;
use mirage_core::RgbaImage;
use mirage_graph::{Limits, Plan, compile_text};
use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;

fn backends(registry: &Registry) -> [Backend; 2] {
    [Backend::cpu(registry, None).expect("CPU backend"), Backend::gpu(registry).unwrap_or_else(|e| panic!("the GPU backend is required: {e}"))]
}

fn compile(registry: &Registry, text: &str) -> Arc<Plan> {
    Arc::new(compile_text("t.ron", text, Path::new("."), &registry.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}\n{text}")))
}

fn run(backend: &Backend, plan: &Arc<Plan>) -> Vec<(String, RgbaImage)> {
    backend.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("{}: {e}", backend.name()))
}

fn output<'a>(out: &'a [(String, RgbaImage)], name: &str) -> &'a RgbaImage {
    &out.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no output {name}")).1
}

const PLANE: (f64, f64) = (4.0, 3.0);
const PLANE_PX: (u32, u32) = (96, 80);

/// A 4 × 3 plane seen from above at a slant, with `nodes` after its G-buffer and `outputs`.
fn plane_graph(nodes: &str, outputs: &str) -> String {
    format!(
        r#"Graph(
    size: ({}, {}),
    scene: Scene(
        cameras: {{ "main": (position: (0.4, 2.6, 2.4), look_at: (0, 0, -0.1), fov_y: 50) }},
        materials: {{ "stone": (base_color: (0.6, 0.6, 0.6)) }},
        objects: {{ "wall": (mesh: Plane(size: ({}, {})), material: "stone") }},
    ),
    nodes: {{
        "gbuf": Raster,
        {nodes}
    }},
    outputs: {{ "depth": "gbuf.depth", {outputs} }},
)"#,
        PLANE_PX.0, PLANE_PX.1, PLANE.0, PLANE.1
    )
}

/// Per pixel of the plane graph, the (u, v) where the pixel centre's ray meets the plane, if it
/// does (the plane: ((u − ½)·4, 0, (v − ½)·3)).
fn plane_uv(plan: &Plan) -> Vec<Option<(f64, f64)>> {
    let camera = plan.scene.as_ref().unwrap().camera("main").unwrap();
    let eye = camera.position.as_dvec3();
    (0..PLANE_PX.0 * PLANE_PX.1)
        .map(|i| {
            let d = camera_ray(camera, PLANE_PX, i % PLANE_PX.0, i / PLANE_PX.0);
            let p = eye + d * (-eye.y / d.y);
            let (u, v) = (p.x / PLANE.0 + 0.5, p.z / PLANE.1 + 0.5);
            (d.y < 0.0 && (0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v)).then_some((u, v))
        })
        .collect()
}

/// The displaced plane's exact normal for height derivatives (b_u, b_v): P'_u = (4, b_u, 0),
/// P'_v = (0, b_v, 3), the upward side of their cross product.
fn plane_normal(b_u: f64, b_v: f64) -> DVec3 {
    DVec3::new(4.0, b_u, 0.0).cross(DVec3::new(0.0, b_v, 3.0)).normalize() * -1.0
}

/// The largest |normal − exact| over pixels whose 3 × 3 neighbourhood lies on the plane, `exact`
/// given each pixel's index and (u, v).
fn worst_on_plane(out: &[(String, RgbaImage)], name: &str, uv: &[Option<(f64, f64)>], exact: impl Fn(usize, f64, f64) -> DVec3) -> f64 {
    let (normal, depth) = (output(out, name), output(out, "depth"));
    let (w, h) = (PLANE_PX.0 as usize, PLANE_PX.1 as usize);
    let on = |x: usize, y: usize| depth.pixels()[y * w + x][3] == 1.0 && uv[y * w + x].is_some();
    let mut worst = 0.0f64;
    let mut count = 0;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            if !(y - 1..=y + 1).all(|yy| (x - 1..=x + 1).all(|xx| on(xx, yy))) {
                continue;
            }
            let (u, v) = uv[y * w + x].unwrap();
            let p = normal.pixels()[y * w + x];
            worst = worst.max((DVec3::new(p[0].into(), p[1].into(), p[2].into()) - exact(y * w + x, u, v)).length());
            count += 1;
        }
    }
    assert!(count > 2000, "only {count} pixels on the plane");
    worst
}

#[test]
fn on_a_plane_bump_mapping_is_the_displaced_surface_s_normal() {
    // Round bumps 0.05 high (b = 0.05·sin²(6πu)·sin²(5πv), written out here, independently of
    // mirage-core's Height), steep enough to tilt the normal by up to 0.2 rad.
    let registry = Registry::with_builtins();
    let scale = 0.05;
    let plan = compile(&registry, &plane_graph(&format!(r#""bump": BumpMap(gbuffer: "gbuf", height: Bumps(repeat_u: 6, repeat_v: 5), scale: {scale}),"#), r#""bump": "bump.normal", "flat": "gbuf.normal""#));
    let uv = plane_uv(&plan);
    let exact = |_: usize, u: f64, v: f64| {
        let (a, c) = ((6.0 * PI * u).sin(), (5.0 * PI * v).sin());
        plane_normal(scale * 6.0 * PI * (12.0 * PI * u).sin() * c * c, scale * a * a * 5.0 * PI * (10.0 * PI * v).sin())
    };
    for (backend, bound) in backends(&registry).iter().zip([1e-5, 1e-4]) {
        let out = run(backend, &plan);
        let bump = worst_on_plane(&out, "bump", &uv, exact);
        let flat = worst_on_plane(&out, "flat", &uv, exact);
        println!("{}: bump-mapped plane against the displaced plane's normal: worst {bump:.1e} (geometric normal {flat:.1e})", backend.name());
        // Rounding only: the pixel's uv (f32 barycentrics) times the height's second derivative.
        assert!(bump < bound, "{}: {bump}", backend.name());
        // The bumps are there to find: the geometric normal is far off.
        assert!(flat > 0.1, "{}: the geometric normal is off by only {flat}", backend.name());
    }
}

/// [`normal_error`] of `technique` at `scale` on both backends.
fn ball_error(registry: &Registry, backends: &[Backend; 2], technique: Technique, scale: f64) -> [f64; 2] {
    let plan = compile(registry, &graph(technique, scale));
    backends.each_ref().map(|b| normal_error(&run(b, &plan), plan.scene.as_ref().unwrap(), technique, scale).unwrap())
}

#[test]
fn on_a_ball_the_bump_formula_s_error_falls_as_the_square_of_the_height() {
    let registry = Registry::with_builtins();
    let backends = backends(&registry);
    let scales = [0.08, 0.04, 0.02, 0.01];
    let techniques = [Technique::Geometric, Technique::Bump, Technique::NormalMap { resolution: 1024 }];
    let errors: Vec<Vec<[f64; 2]>> = techniques.iter().map(|&t| scales.iter().map(|&s| ball_error(&registry, &backends, t, s)).collect()).collect();
    for (t, e) in techniques.iter().zip(&errors) {
        for b in 0..2 {
            let points: Vec<(f64, f64)> = scales.iter().zip(e).map(|(&s, e)| (s, e[b])).collect();
            println!("{} ({}): RMS angle {:?}, fitted rate {:.2}", t.name(), backends[b].name(), points.iter().map(|p| format!("{:.2e}", p.1)).collect::<Vec<_>>(), fitted_rate(&points));
        }
    }
    for b in 0..2 {
        let rate = |e: &[[f64; 2]]| fitted_rate(&scales.iter().zip(e).map(|(&s, e)| (s, e[b])).collect::<Vec<_>>());
        // Measured (both backends alike): geometric 1.97e-1 … 2.60e-2, rate 0.97; bump 6.93e-3,
        // 1.89e-3, 4.91e-4, 1.29e-4, rate 1.92; the exact bake 7.1e-5 … 3.6e-5 (the mesh's floor).
        // The geometric normal ignores the bumps: off by their slope, O(h).
        let geometric = rate(&errors[0]);
        assert!((0.9..1.1).contains(&geometric), "{}: the geometric normal's error falls at rate {geometric}", backends[b].name());
        // The bump formula drops b·N_u, b·N_v: off by b·|∇b|, O(h²), until the mesh's own
        // normal error (~4e-5 at 512 segments) shows at the smallest heights.
        let bump = rate(&errors[1]);
        assert!((1.8..2.2).contains(&bump), "{}: the bump formula's error falls at rate {bump}", backends[b].name());
        // The exact bake: what is left is the map's bilinear filtering and the mesh.
        for (i, &s) in scales.iter().enumerate() {
            assert!(errors[1][i][b] < errors[0][i][b] * 0.5, "{} at {s}: bump {} against geometric {}", backends[b].name(), errors[1][i][b], errors[0][i][b]);
        }
        assert!(errors[2][0][b] < errors[1][0][b] * 0.5, "{}: the exact bake {} against the bump formula {} at the largest height", backends[b].name(), errors[2][0][b], errors[1][0][b]);
    }
}

#[test]
fn displaced_geometry_converges_to_its_surface_as_it_is_tessellated() {
    let registry = Registry::with_builtins();
    let backends = backends(&registry);
    let mut previous = [f64::INFINITY; 2];
    // Measured 4.95e-3, 1.26e-3, 3.20e-4, 8.09e-5 on both backends: the square of the step.
    for segments in [64, 128, 256, 512] {
        let e = ball_error(&registry, &backends, Technique::Displaced { segments }, 0.02);
        println!("displaced ball, {segments} segments: RMS angle CPU {:.2e} GPU {:.2e}", e[0], e[1]);
        for b in 0..2 {
            assert!(e[b] * 2.5 < previous[b], "{} at {segments}: {} after {}", backends[b].name(), e[b], previous[b]);
            previous[b] = e[b];
        }
    }
}

/// The covered pixels' normals of output `name`, with the geometric normal beside each.
fn covered_normals<'a>(out: &'a [(String, RgbaImage)], name: &str) -> impl Iterator<Item = (DVec3, DVec3)> + 'a {
    let (n, g, d) = (output(out, name), output(out, "geometric"), output(out, "depth"));
    let v = |p: [f32; 4]| DVec3::new(p[0].into(), p[1].into(), p[2].into());
    (0..d.pixels().len()).filter(move |&i| d.pixels()[i][3] == 1.0).map(move |i| (v(n.pixels()[i]), v(g.pixels()[i])))
}

#[test]
fn growing_heights_lay_the_normal_down_but_never_through_the_surface() {
    // Bricks on a ball (seen from above, so a pole and the seam at u = 0 are in view) at heights
    // from 2 cm to absurd: every normal stays finite and unit, on the viewer's side of the
    // surface, and tilts further as the height grows (the bump's N component, |P_u × P_v|, is
    // never outweighed into a flip; its tilt tends to 90°).
    let registry = Registry::with_builtins();
    let backends = backends(&registry);
    let graph = |scale: f64| {
        format!(
            r#"Graph(size: (96, 96),
    scene: Scene(
        cameras: {{ "main": (position: (-1.6, 2.2, 0.4), look_at: (0, 0, 0), fov_y: 45) }},
        materials: {{ "m": (base_color: (1, 1, 1)) }},
        objects: {{ "ball": (mesh: Sphere(radius: 1, segments: 96, rings: 48), material: "m") }},
    ),
    nodes: {{
        "gbuf": Raster,
        "bump": BumpMap(gbuffer: "gbuf", height: Bricks(columns: 16, rows: 8, mortar: 0.004, bevel: 0.01), scale: {scale}),
    }},
    outputs: {{ "bump": "bump.normal", "geometric": "gbuf.normal", "depth": "gbuf.depth" }},
)"#
        )
    };
    for backend in &backends {
        let mut previous = 0.0;
        for scale in [0.02, 1.0, 100.0, 1000.0] {
            let out = run(backend, &compile(&registry, &graph(scale)));
            let (mut tilt, mut count) = (0.0, 0);
            for (n, g) in covered_normals(&out, "bump") {
                assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-5, "{} at {scale}: normal {n}", backend.name());
                assert!(n.dot(g) > 0.0, "{} at {scale}: {n} turned through the surface ({g})", backend.name());
                tilt += n.dot(g).clamp(-1.0, 1.0).acos();
                count += 1;
            }
            let mean = tilt / count as f64;
            println!("{}: bricks at {scale}: mean tilt {mean:.3} rad", backend.name());
            assert!(mean > previous && mean < std::f64::consts::FRAC_PI_2, "{} at {scale}: mean tilt {mean} after {previous}", backend.name());
            previous = mean;
        }
    }
}

#[test]
fn degenerate_frames_and_empty_texels_keep_the_surface_s_normal() {
    // An OBJ quad whose corners share one uv (zero-area uvs: ∂P/∂u = ∂P/∂v = 0) beside a Plane,
    // bump-mapped and normal-mapped with EXR maps of zero vectors (0.5, 0.5, 0.5), of NaN, and
    // of a real tilt towards +u: where the frame or the texel is empty the normal is the
    // surface's own, and nothing is NaN.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("flat.obj"), "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvt 0.5 0.5\nvn 0 1 0\nf 1/1/1 4/1/1 3/1/1 2/1/1\n").unwrap();
    for (name, texel) in [("zero", [0.5, 0.5, 0.5, 1.0]), ("nan", [f32::NAN, 0.5, 1.0, 1.0]), ("tilt", [0.8, 0.5, 0.9, 1.0])] {
        let map = RgbaImage::from_pixels(2, 2, vec![texel; 4]).unwrap();
        let file = dir.path().join(format!("{name}.exr"));
        mirage_core::io::stage_image(&file, &map, mirage_core::io::FileFormat::EXR, mirage_core::io::Content::Data).unwrap().commit().unwrap();
    }
    let text = r#"Graph(size: (96, 48),
    scene: Scene(
        cameras: { "main": (position: (0, 3, 2.5), look_at: (0, 0, 0), fov_y: 60) },
        materials: { "m": (base_color: (1, 1, 1)) },
        objects: {
            "obj":   (mesh: Obj(path: "flat.obj"), material: "m", translate: (-1.1, 0, 0)),
            "plane": (mesh: Plane(size: (2, 2)), material: "m", translate: (1.1, 0, 0)),
        },
    ),
    nodes: {
        "gbuf": Raster,
        "bump": BumpMap(gbuffer: "gbuf", height: Bumps(repeat_u: 3, repeat_v: 3), scale: 0.3),
        "zero": NormalMap(gbuffer: "gbuf", source: File(path: "zero.exr")),
        "nan":  NormalMap(gbuffer: "gbuf", source: File(path: "nan.exr")),
        "tilt": NormalMap(gbuffer: "gbuf", source: File(path: "tilt.exr")),
    },
    outputs: { "bump": "bump.normal", "zero": "zero.normal", "nan": "nan.normal", "tilt": "tilt.normal", "geometric": "gbuf.normal", "depth": "gbuf.depth", "uv": "gbuf.uv" },
)"#;
    let registry = Registry::with_builtins();
    let plan = Arc::new(compile_text("t.ron", text, dir.path(), &registry.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
    for backend in &backends(&registry) {
        let out = run(backend, &plan);
        let (uv, depth) = (output(&out, "uv"), output(&out, "depth"));
        let at = |name: &str, i: usize| {
            let p = output(&out, name).pixels()[i];
            DVec3::new(p[0].into(), p[1].into(), p[2].into())
        };
        let mut counts = [0; 2];
        for i in 0..depth.pixels().len() {
            if depth.pixels()[i][3] != 1.0 {
                continue;
            }
            let (g, object) = (at("geometric", i), uv.pixels()[i][3] as usize);
            counts[object] += 1;
            for name in ["bump", "zero", "nan", "tilt"] {
                let n = at(name, i);
                assert!(n.is_finite(), "{}: {name} at pixel {i}: {n}", backend.name());
                // The OBJ's zero-area uvs: no frame, so nothing tilts; a zero or NaN texel: no tilt.
                if object == 0 || name == "zero" || name == "nan" {
                    assert!((n - g).length() < 1e-6, "{}: {name} at pixel {i} of object {object}: {n} against {g}", backend.name());
                }
            }
            if object == 1 {
                // The real texel on the plane's frame: towards +u, which is +x.
                assert!(at("tilt", i).x > 0.5, "{}: the tilted map at pixel {i} gives {}", backend.name(), at("tilt", i));
            }
        }
        assert!(counts[0] > 300 && counts[1] > 300, "{}: pixels per object {counts:?}", backend.name());
    }
}

#[test]
fn normal_maps_from_8_and_16_bit_files_lose_only_their_quantisation() {
    // The ball's exact bake (1024²) as f32 in the graph, and read back from 8- and 16-bit PNG
    // files: a channel to 1/255 costs ~2.6e-3 rad, one to 1/65535 next to nothing.
    use mirage::bump_truth::bake_graph;
    use mirage_core::io::{Content, FileFormat, stage_image};
    let registry = Registry::with_builtins();
    let backends = backends(&registry);
    let dir = tempfile::tempdir().unwrap();
    let (scale, resolution) = (0.04, 1024);
    let t = Technique::NormalMap { resolution };
    let bake = compile(&registry, &bake_graph(resolution, scale));
    let map = output(&run(&backends[0], &bake), "map").clone();
    let f32_error = ball_error(&registry, &backends, t, scale);
    for (format, bits) in [(FileFormat::Png8, 8), (FileFormat::Png16, 16)] {
        let file = dir.path().join(format!("map{bits}.png"));
        stage_image(&file, &map, format, Content::Data).unwrap().commit().unwrap();
        let text = graph(t, scale).replace(r#""map":  NormalMap(gbuffer: "gbuf", map: "bake")"#, &format!(r#""map":  NormalMap(gbuffer: "gbuf", source: File(path: "{}"))"#, file.display()));
        let plan = compile(&registry, &text);
        for (b, backend) in backends.iter().enumerate() {
            let e = normal_error(&run(backend, &plan), plan.scene.as_ref().unwrap(), t, scale).unwrap();
            println!("{}: normal map from a {bits}-bit file: {e:.2e} (f32 in the graph {:.2e})", backend.name(), f32_error[b]);
            // Measured 2.63e-3 (8-bit) and 4.74e-5 (16-bit) against 4.65e-5 in f32, both backends.
            match bits {
                8 => assert!((1e-3..5e-3).contains(&e), "{}: 8-bit file {e}", backend.name()),
                _ => assert!(e < f32_error[b] * 1.2, "{}: 16-bit file {e} against f32 {}", backend.name(), f32_error[b]),
            }
        }
    }
}

#[test]
fn a_height_file_is_differentiated_as_its_formula_is() {
    // Bumps(repeat 2 × 2) written to a 512² EXR, BumpMap'd from the file on the plane: its
    // central differences against the analytic derivatives, O(texel²).
    let registry = Registry::with_builtins();
    let dir = tempfile::tempdir().unwrap();
    let n = 512;
    let h = mirage_core::height::Height::Bumps { repeat: [2, 2] };
    let pixels = (0..n * n).map(|i| [h.sample(((i % n) as f32 + 0.5) / n as f32, ((i / n) as f32 + 0.5) / n as f32).h, 0.0, 0.0, 1.0]).collect();
    let image = RgbaImage::from_pixels(n as u32, n as u32, pixels).unwrap();
    mirage_core::io::stage_image(&dir.path().join("h.exr"), &image, mirage_core::io::FileFormat::EXR, mirage_core::io::Content::Data).unwrap().commit().unwrap();
    let text = plane_graph(
        r#""file": BumpMap(gbuffer: "gbuf", height: File(path: "h.exr"), scale: 0.05),
        "formula": BumpMap(gbuffer: "gbuf", height: Bumps(repeat_u: 2, repeat_v: 2), scale: 0.05),"#,
        r#""file": "file.normal", "formula": "formula.normal""#,
    );
    let plan = Arc::new(compile_text("t.ron", &text, dir.path(), &registry.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
    let uv = plane_uv(&plan);
    for backend in &backends(&registry) {
        let out = run(backend, &plan);
        let formula = output(&out, "formula");
        let worst = worst_on_plane(&out, "file", &uv, |i, _, _| {
            let p = formula.pixels()[i];
            DVec3::new(p[0].into(), p[1].into(), p[2].into())
        });
        println!("{}: a height file's bump against its formula's: worst {worst:.1e}", backend.name());
        // Central differences of sin² at 512 texels a unit, plus bilinear filtering: measured
        // 2.2e-5 on both backends.
        assert!(worst < 1e-4, "{}: {worst}", backend.name());
    }
}

#[test]
fn a_normal_map_on_an_obj_mesh_reads_in_its_mikktspace_frame() {
    // An OBJ quad on the floor whose u runs along +z (its uvs turned by 90°): a map tilted
    // towards +u must tilt the normal towards +z, whatever the mesh's x axis.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("quad.obj"), "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvt 0 0\nvt 0 1\nvt 1 1\nvt 1 0\nvn 0 1 0\nf 1/1/1 4/4/1 3/3/1 2/2/1\n").unwrap();
    let map = RgbaImage::from_pixels(2, 2, vec![[0.8, 0.5, 0.9, 1.0]; 4]).unwrap();
    mirage_core::io::stage_image(&dir.path().join("tilt.exr"), &map, mirage_core::io::FileFormat::EXR, mirage_core::io::Content::Data).unwrap().commit().unwrap();
    let text = r#"Graph(size: (48, 48),
    scene: Scene(
        cameras: { "main": (position: (0, 3, 0.5), look_at: (0, 0, 0), fov_y: 50) },
        materials: { "m": (base_color: (1, 1, 1)) },
        objects: { "quad": (mesh: Obj(path: "quad.obj"), material: "m") },
    ),
    nodes: { "gbuf": Raster, "tilt": NormalMap(gbuffer: "gbuf", source: File(path: "tilt.exr")) },
    outputs: { "tilt": "tilt.normal", "depth": "gbuf.depth" },
)"#;
    let registry = Registry::with_builtins();
    let plan = Arc::new(compile_text("t.ron", text, dir.path(), &registry.specs, &Limits::default()).unwrap_or_else(|e| panic!("{e}")));
    for backend in &backends(&registry) {
        let out = run(backend, &plan);
        let (n, d) = (output(&out, "tilt"), output(&out, "depth"));
        let covered: Vec<[f32; 4]> = (0..d.pixels().len()).filter(|&i| d.pixels()[i][3] == 1.0).map(|i| n.pixels()[i]).collect();
        assert!(covered.len() > 500, "{}: {} pixels", backend.name(), covered.len());
        for p in covered {
            // The texel decodes to (0.6, 0, 0.8): 0.6 along +u, which is +z here.
            assert!((p[2] - 0.6).abs() < 1e-4 && p[0].abs() < 1e-4 && (p[1] - 0.8).abs() < 1e-4, "{}: {p:?}", backend.name());
        }
    }
}

#[test]
fn the_sphere_s_uv_seam_shows_no_joint() {
    // The ball seen from −x, where u wraps from 1 to 0 (the −x meridian), bump-mapped with
    // periodic noise: across the seam neighbouring normals differ no more than anywhere else.
    let registry = Registry::with_builtins();
    let text = r#"Graph(size: (96, 96),
    scene: Scene(
        cameras: { "main": (position: (-3, 0.4, 0), look_at: (0, 0, 0), fov_y: 45) },
        materials: { "m": (base_color: (1, 1, 1)) },
        objects: { "ball": (mesh: Sphere(radius: 1, segments: 128, rings: 64), material: "m") },
    ),
    nodes: { "gbuf": Raster, "bump": BumpMap(gbuffer: "gbuf", height: Noise(repeat: 5, octaves: 3, seed: 3), scale: 0.05) },
    outputs: { "bump": "bump.normal", "depth": "gbuf.depth", "uv": "gbuf.uv" },
)"#;
    let plan = compile(&registry, text);
    for backend in &backends(&registry) {
        let out = run(backend, &plan);
        let (n, d, uv) = (output(&out, "bump"), output(&out, "depth"), output(&out, "uv"));
        let (mut seam, mut elsewhere, mut pairs) = (0.0f64, 0.0f64, 0);
        for y in 0..96 {
            for x in 0..95 {
                let (a, b) = (y * 96 + x, y * 96 + x + 1);
                if d.pixels()[a][3] != 1.0 || d.pixels()[b][3] != 1.0 {
                    continue;
                }
                let jump = (0..3).map(|c| f64::from(n.pixels()[a][c] - n.pixels()[b][c]).powi(2)).sum::<f64>().sqrt();
                let (ua, ub) = (uv.pixels()[a][0], uv.pixels()[b][0]);
                if (ua - ub).abs() > 0.5 {
                    seam = seam.max(jump);
                    pairs += 1;
                } else if [ua, ub].iter().all(|u| !(0.04..0.96).contains(u)) {
                    // Neighbours beside the seam, on either side of it.
                    elsewhere = elsewhere.max(jump);
                }
            }
        }
        println!("{}: {pairs} pixel pairs across the seam: largest step {seam:.3}, beside it {elsewhere:.3}", backend.name());
        assert!(pairs > 40, "{}: the seam is not in view ({pairs} pairs)", backend.name());
        assert!(seam <= elsewhere * 1.5, "{}: the seam's step {seam} against {elsewhere} beside it", backend.name());
    }
}

#[test]
fn grazing_light_and_view_fall_off_gracefully() {
    // A bump-mapped plane (bumps tilting its normal by up to 0.26 rad) lit by one sun at
    // decreasing elevations and seen almost edge-on: every pixel finite and non-negative, the
    // mean light falling steadily as the sun sets; below the horizon by more than the bumps tilt
    // only the ambient light is left. (Between, bump mapping's known limit: the bumps facing the
    // sun still catch it, where the true surface would shadow itself.)
    let registry = Registry::with_builtins();
    let backends = backends(&registry);
    let graph = |elevation: f64, eye_height: f64| {
        let (c, s) = (elevation.to_radians().cos(), elevation.to_radians().sin());
        format!(
            r#"Graph(size: (96, 64),
    scene: Scene(
        cameras: {{ "main": (position: (0, {eye_height}, 3), look_at: (0, 0, 0), fov_y: 50, near: 0.01) }},
        materials: {{ "m": (base_color: (1, 1, 1), specular: (0.5, 0.5, 0.5), shininess: 16) }},
        objects: {{ "wall": (mesh: Plane(size: (4, 3)), material: "m") }},
        lights: [Directional(direction: ({}, {}, 0), intensity: 1), Ambient(color: (1, 1, 1), intensity: 0.1)],
    ),
    nodes: {{
        "gbuf": Raster,
        "bump": BumpMap(gbuffer: "gbuf", height: Bumps(repeat_u: 6, repeat_v: 5), scale: 0.05),
        "lit":  Shade(gbuffer: "gbuf", normal: "bump.normal", model: BlinnPhong),
    }},
    outputs: {{ "lit": "lit", "depth": "gbuf.depth" }},
)"#,
            -c, -s
        )
    };
    let mean_light = |out: &[(String, RgbaImage)]| {
        let (lit, depth) = (output(out, "lit"), output(out, "depth"));
        let covered: Vec<[f32; 4]> = (0..lit.pixels().len()).filter(|&i| depth.pixels()[i][3] == 1.0).map(|i| lit.pixels()[i]).collect();
        assert!(covered.iter().flatten().all(|c| c.is_finite() && *c >= 0.0), "a pixel is not finite or negative");
        covered.iter().map(|p| f64::from(p[0])).sum::<f64>() / covered.len() as f64
    };
    for backend in &backends {
        // The view from 2° above the plane to 1 m up.
        for eye in [0.1, 1.0] {
            let mut previous = f64::INFINITY;
            let mut last = 0.0;
            for elevation in [45.0, 10.0, 2.0, 0.0, -2.0, -20.0] {
                let light = mean_light(&run(backend, &compile(&registry, &graph(elevation, eye))));
                println!("{}: eye {eye} m, sun at {elevation}°: mean light {light:.4}", backend.name());
                assert!(light <= previous, "{} (eye {eye}): the light rose to {light} as the sun went down to {elevation}°", backend.name());
                previous = light;
                last = light;
            }
            // 20° below the horizon, beyond the bumps' tilt: the ambient light alone.
            assert!((last - 0.1).abs() < 1e-6, "{} (eye {eye}): {last} with the sun set", backend.name());
        }
    }
}
