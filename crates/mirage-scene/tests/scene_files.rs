//! Scene files end to end: the documented example, every located error, no panics.

use glam::{Vec2, Vec3, Vec4};
use mirage_core::RgbaImage;
use mirage_core::color::{Alpha, Transfer};
use mirage_core::io::{FileFormat, write_image};
use mirage_scene::{Light, Scene, SceneDesc, SceneError, load_scene, parse_scene};
use std::path::Path;
use std::sync::Arc;

const EXAMPLE: &str = r#"Scene(
    cameras: {
        "main": (position: (0, 1, 4), look_at: (0, 0.5, 0), fov_y: 45, near: 0.1, far: 100,
                 aperture: 0.0, focus_distance: 4.0, shutter: (0.0, 1.0)),
    },
    materials: {
        "red":   (base_color: (0.8, 0.1, 0.1), specular: (0.5, 0.5, 0.5), shininess: 32),
        "floor": (base_color: (0.7, 0.7, 0.7), texture: "checker.png", normal_map: "n.png", height_map: "h.png", height_scale: 0.05,
                  reflectivity: 0.0, opacity: 1.0, double_sided: true),
    },
    objects: {
        "ball":  (mesh: Sphere(radius: 1, segments: 32, rings: 16), material: "red", translate: (0, 1, 0),
                  rotate: (axis: (0, 1, 0), degrees: 30), scale: (1, 1, 1),
                  velocity: (1, 0, 0), spin: (axis: (0, 1, 0), degrees_per_second: 90)),
        "ground": (mesh: Plane(size: (10, 10)), material: "floor"),
        "donut": (mesh: Torus(major: 1, minor: 0.3, segments: 48, sides: 16), material: "red"),
        "box":   (mesh: Cube(size: 1), material: "red"),
        "bunny": (mesh: Obj(path: "bunny.obj"), material: "red"),
    },
    lights: [ Directional(direction: (-1, -1, -1), color: (1, 1, 1), intensity: 1.0),
              Point(position: (0, 3, 0), color: (1, 0.9, 0.8), intensity: 10.0), Ambient(color: (0.05, 0.05, 0.05)) ],
    environment: "studio.hdr",   // optional path
)
"#;

const OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n";

/// A directory with every file the example names.
fn assets() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let checker = RgbaImage::from_pixels(2, 2, vec![[1.0; 4], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0], [1.0; 4]]).unwrap();
    write_image(&d.join("checker.png"), &checker, FileFormat::Png8, Transfer::Linear, Alpha::Premultiplied).unwrap();
    let flat = RgbaImage::from_pixels(1, 1, vec![[0.5, 0.5, 1.0, 1.0]]).unwrap();
    write_image(&d.join("n.png"), &flat, FileFormat::Png8, Transfer::Srgb, Alpha::Straight).unwrap();
    let height = RgbaImage::from_pixels(2, 1, vec![[0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]]).unwrap();
    write_image(&d.join("h.png"), &height, FileFormat::Png8, Transfer::Srgb, Alpha::Straight).unwrap();
    std::fs::write(d.join("bunny.obj"), OBJ).unwrap();
    std::fs::write(d.join("studio.hdr"), b"#?RADIANCE\n").unwrap();
    dir
}

fn parse(text: &str, dir: &Path) -> Result<Scene, SceneError> {
    parse_scene(text, "s.ron", dir, &Default::default())
}

/// (line, col, message) of the error `text` gives (with the example's files at hand).
fn error(text: &str) -> (usize, usize, String) {
    let dir = assets();
    match parse(text, dir.path()) {
        Ok(_) => panic!("parsed without error:\n{text}"),
        Err(e) => {
            assert_eq!(e.path.as_deref(), Some(Path::new("s.ron")));
            assert_eq!(e.to_string(), format!("s.ron:{}:{}: {}", e.line, e.col, e.message));
            (e.line, e.col, e.message)
        }
    }
}

fn assert_error(text: &str, line: usize, col: usize, contains: &str) {
    let (l, c, m) = error(text);
    assert_eq!((l, c), (line, col), "position of `{m}`");
    assert!(m.contains(contains), "`{m}` does not mention `{contains}`");
}

#[test]
fn the_example_parses() {
    let dir = assets();
    let scene = parse(EXAMPLE, dir.path()).unwrap();
    let cam = scene.camera("main").unwrap();
    assert_eq!((cam.position, cam.look_at, cam.up), (Vec3::new(0.0, 1.0, 4.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y));
    assert_eq!((cam.fov_y, cam.near, cam.far, cam.aperture, cam.focus_distance), (45.0, 0.1, 100.0, 0.0, 4.0));
    assert_eq!(cam.shutter, (0.0, 1.0));

    assert_eq!(scene.materials.len(), 2);
    let red = scene.material("red").unwrap();
    assert_eq!(red.base_color, Vec4::new(0.8, 0.1, 0.1, 1.0));
    assert_eq!((red.specular, red.shininess), (Vec3::splat(0.5), 32.0));
    assert!(red.texture.is_none() && !red.double_sided);
    let floor = scene.material("floor").unwrap();
    assert_eq!(floor.texture.as_ref().unwrap().size(), (2, 2));
    // Normal map values are data: 0.5 stays 0.5 (not sRGB-decoded to 0.21). The byte 128
    // survives the sRGB decode and re-encode exactly here (measured 0), 1.0 comes back 1 ulp
    // low (measured 6.0e-8, as in material.rs): 2e-7 for each, ×3 of 6.0e-8.
    let n = floor.normal_map.as_ref().unwrap().pixels()[0];
    assert!((n[0] - 128.0 / 255.0).abs() < 2e-7 && (n[2] - 1.0).abs() < 2e-7);
    assert!((floor.height_map.as_ref().unwrap().pixels()[1][0] - 1.0).abs() < 2e-7);
    assert_eq!((floor.height_scale, floor.reflectivity, floor.opacity, floor.double_sided), (0.05, 0.0, 1.0, true));

    let names: Vec<_> = scene.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["ball", "ground", "donut", "box", "bunny"]);
    let ball = scene.object("ball").unwrap();
    assert_eq!(scene.material_of(ball).unwrap().name, "red");
    assert_eq!(ball.mesh.vertex_count(), 32 * 2 + 15 * 33);
    assert_eq!(ball.velocity, Vec3::X);
    assert_eq!(ball.spin.degrees_per_second, 90.0);
    // Base rotation 30° about Y, then spin 90°/s: 120° at t = 1, and moved by the velocity.
    let m = ball.world_matrix(1.0);
    let expected = glam::Quat::from_rotation_y(120f32.to_radians()) * Vec3::X;
    // Measured 1.2e-7, ×3.
    assert!((m.transform_vector3(Vec3::X) - expected).length() < 4e-7);
    // Exact: the origin maps to the translation, (0, 1, 0) + (1, 0, 0) · 1.
    assert_eq!(m.transform_point3(Vec3::ZERO), Vec3::new(1.0, 1.0, 0.0));
    assert_eq!(scene.object("ground").unwrap().material, scene.material_index("floor").unwrap());
    assert_eq!(scene.object("box").unwrap().mesh.vertex_count(), 24);
    assert_eq!(scene.object("donut").unwrap().mesh.vertex_count(), 49 * 17);
    let bunny = scene.object("bunny").unwrap();
    assert_eq!((bunny.mesh.vertex_count(), bunny.mesh.triangle_count()), (4, 2));
    // Objects with the same shape share one mesh.
    assert!(std::sync::Arc::ptr_eq(&scene.object("box").unwrap().mesh, &scene.objects[3].mesh));

    assert_eq!(scene.lights.len(), 3);
    match &scene.lights[0] {
        // Exact: the parser's try_normalize is the same self · length_recip() as normalize.
        Light::Directional { direction, .. } => assert_eq!(*direction, Vec3::splat(-1.0).normalize()),
        other => panic!("{other:?}"),
    }
    assert_eq!(scene.lights[1], Light::Point { position: Vec3::new(0.0, 3.0, 0.0), velocity: Vec3::ZERO, color: Vec3::new(1.0, 0.9, 0.8), intensity: 10.0 });
    assert_eq!(scene.lights[2], Light::Ambient { color: Vec3::splat(0.05), intensity: 1.0 });
    assert_eq!(scene.environment.as_deref(), Some(dir.path().join("studio.hdr").as_path()));
    assert_eq!(scene.camera_index("main"), Some(0));
    assert_eq!(scene.object_index("bunny"), Some(4));
    assert!(scene.camera("nope").is_none());
}

#[test]
fn load_scene_resolves_paths_against_the_file() {
    let dir = assets();
    let path = dir.path().join("scene.ron");
    std::fs::write(&path, EXAMPLE).unwrap();
    let scene = load_scene(&path).unwrap();
    assert_eq!(scene.objects.len(), 5);
    let e = load_scene(&dir.path().join("missing.ron")).unwrap_err();
    assert_eq!((e.line, e.col), (0, 0));
    assert!(e.to_string().starts_with(&format!("{}: cannot read scene file", dir.path().join("missing.ron").display())));
}

#[test]
fn defaults() {
    let dir = assets();
    let text = r#"Scene(
        cameras: { "c": (position: (0, 0, 5), look_at: (0, 0, 0)) },
        materials: { "m": () },
        objects: { "o": (mesh: Sphere(), material: "m"), "p": (mesh: Plane(), material: "m"),
                   "c": (mesh: Cube(), material: "m"), "t": (mesh: Torus(), material: "m") },
        lights: [ Directional(direction: (0, -1, 0)), Point(position: (1, 2, 3)) ],
    )"#;
    let s = parse(text, dir.path()).unwrap();
    let c = &s.cameras[0];
    assert_eq!((c.up, c.fov_y, c.near, c.far, c.aperture, c.shutter), (Vec3::Y, 45.0, 0.1, 100.0, 0.0, (0.0, 0.0)));
    assert_eq!(c.focus_distance, 5.0, "focus defaults to the look_at distance");
    assert_eq!(s.materials[0], mirage_scene::Material { name: "m".into(), ..Default::default() });
    let o = &s.objects[0];
    assert_eq!(o.transform, mirage_scene::Transform::default());
    assert_eq!((o.velocity, o.spin), (Vec3::ZERO, mirage_scene::Spin::default()));
    assert_eq!(o.mesh.vertex_count(), 32 * 2 + 15 * 33);
    assert_eq!(s.objects[1].mesh.bounds(), Some((Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 0.0, 0.5))));
    assert_eq!(s.objects[2].mesh.bounds(), Some((Vec3::splat(-0.5), Vec3::splat(0.5))));
    assert_eq!(s.objects[3].mesh.vertex_count(), 49 * 17);
    assert_eq!(s.lights[1], Light::Point { position: Vec3::new(1.0, 2.0, 3.0), velocity: Vec3::ZERO, color: Vec3::ONE, intensity: 1.0 });
    assert!(s.environment.is_none());
    // An empty scene is a scene.
    assert_eq!(parse("Scene()", dir.path()).unwrap(), Scene::default());
    assert_eq!(parse("()", dir.path()).unwrap(), Scene::default());
}

#[test]
fn rgba_colours_and_rgb_only_where_alpha_means_nothing() {
    let dir = assets();
    let s = parse(r#"Scene(materials: { "glass": (base_color: (0.1, 0.2, 0.3, 0.25)) })"#, dir.path()).unwrap();
    assert_eq!(s.materials[0].base_color, Vec4::new(0.1, 0.2, 0.3, 0.25));
    assert_error(r#"Scene(materials: { "m": (base_color: (0.1, 0.2)) })"#, 1, 47, "colour");
    assert_error(r#"Scene(materials: { "m": (specular: (0.1, 0.2, 0.3, 1.0)) })"#, 1, 52, "");
}

#[test]
fn malformed_ron_and_type_errors_are_located_by_ron() {
    // Missing comma between fields.
    assert_error("Scene(\n  cameras: {\n    \"c\": (position: (0, 0, 1) look_at: (0, 0, 0)),\n  },\n)", 3, 31, "");
    // A string where a number belongs.
    assert_error("Scene(\n  cameras: {\n    \"c\": (position: (0, 0, 1), look_at: (0, 0, 0), fov_y: \"wide\"),\n  },\n)", 3, 58, "");
    // An unknown field.
    assert_error("Scene(\n  cameras: {\n    \"c\": (position: (0, 0, 1), look_at: (0, 0, 0), fov: 45),\n  },\n)", 3, 52, "fov");
    // An unknown mesh kind names the valid ones.
    assert_error("Scene(objects: { \"o\": (mesh: Cone(), material: \"m\") })", 1, 30, "Sphere");
    // A missing required field.
    assert_error("Scene(\n  cameras: { \"c\": (look_at: (0, 0, 0)) },\n)", 2, 38, "position");
    // Negative segment count is not a u32.
    assert_error("Scene(objects: { \"o\": (mesh: Sphere(segments: -4), material: \"m\") })", 1, 48, "");
    // Not a scene at all.
    assert_error("", 1, 1, "");
    assert_error("Graph()", 1, 1, "Scene");
}

const MAT: &str = "  materials: { \"red\": (), \"green\": () },\n";

#[test]
fn unknown_material_points_at_the_name_and_suggests() {
    let text = format!("Scene(\n{MAT}  objects: {{\n    \"ball\": (mesh: Sphere(), material: \"rde\"),\n  }},\n)");
    let (l, c, m) = error(&text);
    assert_eq!((l, c), (4, 41));
    assert!(m.contains("unknown material `rde`") && m.contains("`red`") && m.contains("object `ball`"), "{m}");
    let (_, _, m) = error("Scene(objects: { \"o\": (mesh: Cube(), material: \"m\") })");
    assert!(m.contains("no materials"), "{m}");
}

#[test]
fn duplicate_names_point_at_the_second() {
    let (l, c, m) = error(
        "Scene(\n  cameras: {\n    \"a\": (position: (0, 0, 1), look_at: (0, 0, 0)),\n    \"a\": (position: (0, 0, 2), look_at: (0, 0, 0)),\n  },\n)",
    );
    assert_eq!((l, c), (4, 6));
    assert!(m.contains("duplicate camera name `a`") && m.contains("first defined at 3:6"), "{m}");
    assert_error(&format!("Scene(\n{MAT}  materials: {{}},\n)"), 3, 3, "duplicate field");
    assert_error("Scene(materials: { \"m\": (), \"m\": () })", 1, 30, "duplicate material name `m`");
    assert_error(
        "Scene(materials: { \"m\": () }, objects: { \"o\": (mesh: Cube(), material: \"m\"), \"o\": (mesh: Cube(), material: \"m\") })",
        1,
        79,
        "duplicate object name",
    );
}

fn camera(fields: &str) -> String {
    format!("Scene(\n  cameras: {{\n    \"cam\": (position: (0, 0, 5), look_at: (0, 0, 0){fields}),\n  }},\n)")
}

#[test]
fn camera_checks_point_at_the_camera() {
    for (fields, contains) in [
        (", near: 0", "near must be greater than 0"),
        (", near: -1", "near must be greater than 0"),
        (", near: 10, far: 10", "far (10) must be greater than near (10)"),
        (", near: 10, far: 1", "must be greater than near"),
        (", fov_y: 0", "fov_y must be in (0, 180)"),
        (", fov_y: 180", "fov_y must be in (0, 180)"),
        (", fov_y: -30", "fov_y"),
        (", fov_y: NaN", "fov_y is not a finite number"),
        (", far: inf", "far is not a finite number"),
        (", aperture: -0.1", "aperture must not be negative"),
        (", focus_distance: 0", "focus_distance must be greater than 0"),
        (", shutter: (1, 0)", "shutter opens"),
        (", up: (0, 0, 1)", "up is parallel"),
        (", up: (0, 0, 0)", "up is parallel"),
        (", up: (0, NaN, 0)", "up is not a finite number"),
    ] {
        let (l, c, m) = error(&camera(fields));
        assert_eq!((l, c), (3, 6), "{m}");
        assert!(m.contains(contains) && m.starts_with("camera `cam`: "), "`{m}` lacks `{contains}`");
    }
    let same = "Scene(\n  cameras: {\n    \"cam\": (position: (1, 2, 3), look_at: (1, 2, 3)),\n  },\n)";
    assert_error(same, 3, 6, "same point");
    // Too large for f32: ron reads infinity, which is caught.
    assert_error(&camera(", far: 1e39"), 3, 6, "far is not a finite number");
    let far = "Scene(\n  cameras: {\n    \"cam\": (position: (3e38, 0, 0), look_at: (-3e38, 0, 0)),\n  },\n)";
    assert_error(far, 3, 6, "too far apart");
}

#[test]
fn a_mirror_must_name_a_flat_object_that_stays_put() {
    let scene = |mirror: &str, objects: &str| {
        format!(
            "Scene(\n  cameras: {{\n    \"cam\": (position: (0, 1, 5), look_at: (0, 1, 0), mirror: \"{mirror}\"),\n  }},\n  materials: {{ \"m\": () }},\n  objects: {{\n{objects}\n  }},\n)"
        )
    };
    let wall = "    \"wall\": (mesh: Plane(size: (2, 2)), material: \"m\", rotate: (axis: (1, 0, 0), degrees: 90)),";
    // The error points at the mirror's name in the camera.
    assert_error(&scene("wal", wall), 3, 63, "no object `wal` (did you mean `wall`?)");
    let ball = "    \"wall\": (mesh: Sphere(radius: 1), material: \"m\"),";
    assert_error(&scene("wall", ball), 3, 63, "not flat");
    let moving = "    \"wall\": (mesh: Plane(), material: \"m\", rotate: (axis: (1, 0, 0), degrees: 90), velocity: (0, 1, 0)),";
    assert_error(&scene("wall", moving), 3, 63, "moves");
    let edge_on = "    \"wall\": (mesh: Plane(), material: \"m\", translate: (0, 1, 0)),";
    assert_error(&scene("wall", edge_on), 3, 63, "edge-on");
    // A wall mirror at z = 0: the reflected camera stands behind it, looking back through it.
    let dir = assets();
    let s = parse(&scene("wall", wall), dir.path()).unwrap_or_else(|e| panic!("{e}"));
    let cam = s.camera("cam").unwrap();
    assert_eq!(cam.mirror.map(|m| m.object), Some(0));
    assert!((cam.position - glam::Vec3::new(0.0, 1.0, -5.0)).length() < 1e-5, "{}", cam.position);
    assert!((cam.look_at - glam::Vec3::new(0.0, 1.0, 0.0)).length() < 1e-5, "{}", cam.look_at);
}

fn object(mesh: &str, fields: &str) -> String {
    format!("Scene(\n{MAT}  objects: {{\n    \"obj\": (mesh: {mesh}, material: \"red\"{fields}),\n  }},\n)")
}

#[test]
fn mesh_parameter_checks_point_at_the_mesh_kind() {
    for (mesh, contains) in [
        ("Sphere(segments: 2)", "segments must be at least 3"),
        ("Sphere(rings: 1)", "rings must be at least 2"),
        ("Sphere(segments: 5000)", "segments must be at most 4096"),
        ("Sphere(radius: 0)", "radius must be greater than 0"),
        ("Sphere(radius: -1)", "radius must be greater than 0"),
        ("Sphere(radius: NaN)", "radius is not a finite number"),
        ("Torus(segments: 2)", "segments must be at least 3"),
        ("Torus(sides: 2)", "sides must be at least 3"),
        ("Torus(major: 0)", "major must be greater than 0"),
        ("Torus(minor: -0.1)", "minor must be greater than 0"),
        ("Cube(size: 0)", "size must be greater than 0"),
        ("Cube(size: -inf)", "size is not a finite number"),
        ("Plane(size: (0, 1))", "size.0 must be greater than 0"),
        ("Plane(size: (1, -1))", "size.1 must be greater than 0"),
        ("Plane(subdivisions: (0, 1))", "subdivisions.0 must be at least 1"),
        ("Plane(subdivisions: (1, 4294967295))", "subdivisions.1 must be at most"),
    ] {
        let (l, c, m) = error(&object(mesh, ""));
        assert_eq!((l, c), (4, 19), "{m}");
        let kind = &mesh[..mesh.find('(').unwrap()];
        assert!(m.contains(contains) && m.starts_with(&format!("object `obj`: {kind}: ")), "`{m}` lacks `{contains}`");
    }
}

#[test]
fn transform_checks_point_at_the_object() {
    for (fields, contains) in [
        (", scale: (1, 0, 1)", "scale must be greater than 0"),
        (", scale: (-1, 1, 1)", "scale must be greater than 0"),
        (", translate: (0, NaN, 0)", "translate is not a finite number"),
        (", velocity: (inf, 0, 0)", "velocity is not a finite number"),
        (", rotate: (axis: (0, 0, 0), degrees: 10)", "rotate.axis must not be zero"),
        (", rotate: (axis: (0, 1, 0), degrees: NaN)", "rotate.degrees is not a finite number"),
        (", spin: (axis: (0, 0, 0), degrees_per_second: 10)", "spin.axis must not be zero"),
        (", spin: (degrees_per_second: -inf)", "spin.degrees_per_second is not a finite number"),
    ] {
        let (l, c, m) = error(&object("Cube()", fields));
        assert_eq!((l, c), (4, 6), "{m}");
        assert!(m.contains(contains) && m.starts_with("object `obj`: "), "`{m}` lacks `{contains}`");
    }
    // A zero axis with no angle is simply no rotation.
    let dir = assets();
    let s = parse(&object("Cube()", ", rotate: (axis: (0, 0, 0), degrees: 0)"), dir.path()).unwrap();
    assert_eq!(s.objects[0].transform.rotation, glam::Quat::IDENTITY);
}

#[test]
fn material_checks_point_at_the_material() {
    for (fields, contains) in [
        ("base_color: (NaN, 0, 0)", "base_color is not a finite number"),
        ("base_color: (-1, 0, 0)", "colours must not be negative"),
        ("base_color: (1, 1, 1, 2)", "base_color alpha must be in [0, 1]"),
        ("specular: (0, inf, 0)", "specular is not a finite number"),
        ("shininess: -1", "shininess must not be negative"),
        ("height_scale: -0.5", "height_scale must not be negative"),
        ("opacity: 1.5", "opacity must be in [0, 1]"),
        ("reflectivity: NaN", "reflectivity is not a finite number"),
    ] {
        let text = format!("Scene(\n  materials: {{\n    \"mat\": ({fields}),\n  }},\n)");
        let (l, c, m) = error(&text);
        assert_eq!((l, c), (3, 6), "{m}");
        assert!(m.contains(contains) && m.starts_with("material `mat`: "), "`{m}` lacks `{contains}`");
    }
}

#[test]
fn light_checks_point_at_the_light_kind() {
    for (light, contains) in [
        ("Directional(direction: (0, 0, 0))", "direction must not be zero"),
        ("Directional(direction: (0, NaN, 0))", "direction is not a finite number"),
        ("Directional(direction: (0, -1, 0), intensity: -1)", "intensity must not be negative"),
        ("Point(position: (0, inf, 0))", "position is not a finite number"),
        ("Point(position: (0, 1, 0), color: (1, -1, 1))", "color must not be negative"),
        ("Ambient(color: (NaN, 0, 0))", "color is not a finite number"),
    ] {
        let text = format!("Scene(\n  lights: [\n    Ambient(color: (0.1, 0.1, 0.1)),\n    {light},\n  ],\n)");
        let (l, c, m) = error(&text);
        assert_eq!((l, c), (4, 5), "{m}");
        let kind = &light[..light.find('(').unwrap()];
        assert!(m.contains(contains) && m.starts_with(&format!("{kind} light: ")), "`{m}` lacks `{contains}`");
    }
}

#[test]
fn missing_files_point_at_the_path() {
    for (text, line, col, contains) in [
        (object("Obj(path: \"nope.obj\")", ""), 4, 30, "nope.obj` does not exist"),
        ("Scene(\n  materials: {\n    \"m\": (texture: \"nope.png\"),\n  },\n)".to_string(), 3, 21, "texture: file"),
        ("Scene(\n  materials: {\n    \"m\": (normal_map: \"nope.png\"),\n  },\n)".to_string(), 3, 24, "normal_map: file"),
        ("Scene(\n  materials: {\n    \"m\": (height_map: \"nope.png\"),\n  },\n)".to_string(), 3, 24, "height_map: file"),
        ("Scene(\n  environment: \"nope.hdr\",\n)".to_string(), 2, 17, "environment: file"),
    ] {
        let (l, c, m) = error(&text);
        assert_eq!((l, c), (line, col), "{m}");
        assert!(m.contains(contains) && m.contains("does not exist"), "`{m}` lacks `{contains}`");
    }
}

#[test]
fn unreadable_files_point_at_the_path() {
    let dir = assets();
    std::fs::write(dir.path().join("bad.obj"), "v 0 0 0\nf 1 2 x\n").unwrap();
    std::fs::write(dir.path().join("bad.png"), "not a png").unwrap();
    let e = parse(&object("Obj(path: \"bad.obj\")", ""), dir.path()).unwrap_err();
    assert_eq!((e.line, e.col), (4, 30));
    assert!(e.message.contains("cannot load OBJ") && e.message.contains("bad.obj"), "{}", e.message);
    let e = parse("Scene(\n  materials: {\n    \"m\": (texture: \"bad.png\"),\n  },\n)", dir.path()).unwrap_err();
    assert_eq!((e.line, e.col), (3, 21));
    assert!(e.message.contains("bad.png"), "{}", e.message);
    // A directory is not a file.
    std::fs::create_dir(dir.path().join("d.obj")).unwrap();
    assert!(parse(&object("Obj(path: \"d.obj\")", ""), dir.path()).unwrap_err().message.contains("d.obj` is a directory, not a file"));
}

#[test]
fn escaped_names_still_give_an_error() {
    // A name with an escape is not a slice of the text: the error has no position but a message.
    let dir = assets();
    let e = parse(&camera(", near: 0").replace("\"cam\"", "\"c\\u{61}m\""), dir.path()).unwrap_err();
    assert!(e.message.contains("camera `cam`"), "{}", e.message);
    assert_eq!(e.to_string(), format!("s.ron: {}", e.message));
}

#[test]
fn a_scene_embedded_in_another_file_is_located_there() {
    // A graph-like file with the scene inline: the caller deserializes the desc, then checks it.
    #[derive(serde::Deserialize)]
    #[serde(rename = "Graph")]
    struct Outer<'a> {
        #[allow(dead_code)]
        size: (u32, u32),
        #[serde(borrow)]
        scene: SceneDesc<'a>,
    }
    let text = "Graph(\n  size: (4, 4),\n  scene: Scene(\n    objects: { \"o\": (mesh: Sphere(rings: 1), material: \"m\") },\n    materials: { \"m\": () },\n  ),\n)";
    let options = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let outer: Outer = options.from_str(text).unwrap();
    let dir = assets();
    let e = Scene::from_desc(outer.scene, text, "graph.ron", dir.path(), &Default::default()).unwrap_err();
    assert_eq!(e.to_string(), "graph.ron:4:28: object `o`: Sphere: rings must be at least 2 (got 1)");
}

#[test]
fn no_input_panics() {
    // Every prefix of the example, and a few mangled copies, parse or fail cleanly.
    let dir = assets();
    let cuts: Vec<usize> = (0..=EXAMPLE.len()).filter(|i| EXAMPLE.is_char_boundary(*i)).collect();
    for &i in &cuts {
        let _ = parse(&EXAMPLE[..i], dir.path());
    }
    for (from, to) in [("1", "NaN"), ("0", "-0"), ("0.", "1e39."), ("(", "(("), (")", ""), ("\"", ""), (",", ",,")] {
        let _ = parse(&EXAMPLE.replacen(from, to, 3), dir.path());
        let _ = parse(&EXAMPLE.replace(from, to), dir.path());
    }
    let huge = object("Sphere(radius: 1e30, segments: 4096, rings: 2)", ", translate: (3e38, -3e38, 0), scale: (3e38, 1e-38, 1)");
    let scene = parse(&huge, dir.path()).unwrap();
    assert!(scene.objects[0].mesh.is_finite());
    assert!(scene.objects[0].normal_matrix(0.0).is_finite());
}

#[test]
fn subframe_matrices_from_a_parsed_camera() {
    // The DoF property through the parsed camera: focal-plane points stay put for any lens sample.
    let dir = assets();
    let s = parse(&camera(", aperture: 0.3, focus_distance: 5"), dir.path()).unwrap();
    let c = &s.cameras[0];
    let base = c.clip_from_world(1.0, Vec2::ZERO, Vec2::ZERO);
    for lens in [Vec2::new(1.0, 0.0), Vec2::new(0.0, -1.0), Vec2::new(0.6, 0.6)] {
        let m = c.clip_from_world(1.0, Vec2::ZERO, lens);
        for p in [Vec3::ZERO, Vec3::new(1.0, -0.5, 0.0)] {
            // Measured 0 for these points; the shear rounds in general (1.3e-7 measured on the
            // points of camera.rs's lens test): 4e-7 as there.
            assert!((base.project_point3(p).truncate() - m.project_point3(p).truncate()).length() < 4e-7);
        }
        let off = Vec3::new(1.0, 0.0, 3.0);
        assert!((base.project_point3(off).truncate() - m.project_point3(off).truncate()).length() > 1e-3);
    }
}

/// Issue 10, finding 3: the triangle cap is per scene, not per mesh. Eight 4096 × 4096 planes
/// (268 M triangles, several GB) are refused before any mesh is built, at the one that crosses
/// the limit; one mesh shared by many objects counts once.
#[test]
fn the_scene_has_a_triangle_budget() {
    let objects: String = (0..8).map(|i| format!("\"p{i}\": (mesh: Plane(size: ({}, 1), subdivisions: (4096, 4096)), material: \"m\"),\n", i + 1)).collect();
    let text = format!("Scene(\n materials: {{ \"m\": () }},\n objects: {{\n{objects} }},\n)");
    // 2 · 4096² = 2^25 triangles a plane: the first plane is over the limit of 2^24 already.
    assert_eq!(mirage_core::inputs::DEFAULT_INPUTS.scene_triangles, 1 << 24);
    assert_error(&text, 4, 14, "object `p0`: the scene's meshes would have 33554432 triangles, more than the limit of 16777216 (raise it with `--limit triangles=N`)");
    let shared: String = (0..8).map(|i| format!("\"p{i}\": (mesh: Sphere(segments: 1024, rings: 512), material: \"m\", translate: ({i}, 0, 0)),\n")).collect();
    let text = format!("Scene(\n materials: {{ \"m\": () }},\n objects: {{\n{shared} }},\n)");
    let scene = parse(&text, Path::new(".")).expect("one 1 M-triangle sphere, eight times");
    assert!(Arc::ptr_eq(&scene.objects[0].mesh, &scene.objects[7].mesh));
}

/// An OBJ file's triangles are counted once it is loaded, so its size is bounded before it is
/// read: a file larger than its share of the triangle budget allows (256 bytes a triangle) is
/// refused where the scene names it, and the same file loads within a larger budget.
#[test]
fn an_obj_file_is_bounded_by_the_triangle_budget_before_it_is_read() {
    let dir = assets();
    // Two triangles and 4 KiB of comments.
    let text = format!("{}v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n", "# padding\n".repeat(410));
    std::fs::write(dir.path().join("padded.obj"), &text).unwrap();
    let scene = object("Obj(path: \"padded.obj\")", "");
    let tight = mirage_core::InputLimits { scene_triangles: 10, ..Default::default() };
    let e = parse_scene(&scene, "s.ron", dir.path(), &tight).unwrap_err();
    assert_eq!((e.line, e.col), (4, 30));
    assert!(e.message.contains(&format!("has {} bytes, more than the 2560 that the triangles left in the budget allow", text.len())), "{}", e.message);
    let roomy = mirage_core::InputLimits { scene_triangles: 100, ..Default::default() };
    assert_eq!(parse_scene(&scene, "s.ron", dir.path(), &roomy).expect("within 100 triangles").objects[0].mesh.triangle_count(), 2);
}
