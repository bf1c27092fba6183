//! EXR outputs as compositors expect them: half or float channels and the compression chosen per
//! output, scan lines, the chromaticities of the colour they hold, read back by the OpenEXR
//! crate independently of mirage's writer.

use exr::compression::Compression;
use exr::meta::MetaData;
use exr::meta::attribute::SampleType;
use mirage::core::io::load_image;
use mirage::{Backend, Registry, SubframeContext};

const GRAPH: &str = r#"Graph(
    size: (40, 24),
    nodes: {
        "ramp":  Pattern(pattern: Gradient(from: (0.01, 0.2, 3.0), to: (1.7, 0.4, 0.003))),
        "depth": Raster,
    },
    scene: Scene(
        cameras: { "main": (position: (0, 0, 3), look_at: (0, 0, 0)) },
        materials: { "m": (base_color: (1, 1, 1)) },
        objects: { "b": (mesh: Sphere(radius: 1), material: "m") },
    ),
    outputs: {
        "float": (from: "ramp", file: "float.exr"),
        "half":  (from: "ramp", file: "half.exr", pixels: Half, compression: Piz),
        "plain": (from: "ramp", file: "plain.exr", compression: None),
        "z":     (from: "depth.depth", file: "z.exr", pixels: Half),
    },
)"#;

#[test]
fn each_output_has_its_pixel_type_compression_and_colour_space() {
    let registry = Registry::with_builtins();
    let loaded = mirage::load_text("exr.ron", GRAPH, &registry).unwrap_or_else(|e| panic!("{e}"));
    let outputs = Backend::cpu(&registry, None).unwrap().prepare(loaded.plan.clone()).unwrap().render(&SubframeContext::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    mirage::write_outputs(&loaded.plan, &outputs, dir.path()).unwrap();

    let header = |file: &str| MetaData::read_from_file(dir.path().join(file), true).unwrap_or_else(|e| panic!("{file}: {e}")).headers[0].clone();
    for (file, sample, compression, colour) in [
        ("float.exr", SampleType::F32, Compression::ZIP16, true),
        ("half.exr", SampleType::F16, Compression::PIZ, true),
        ("plain.exr", SampleType::F32, Compression::Uncompressed, true),
        ("z.exr", SampleType::F16, Compression::ZIP16, false),
    ] {
        let h = header(file);
        let names: Vec<String> = h.channels.list.iter().map(|c| c.name.to_string()).collect();
        assert_eq!(names, ["A", "B", "G", "R"], "{file}");
        assert!(h.channels.list.iter().all(|c| c.sample_type == sample), "{file}: {:?}", h.channels.list);
        assert_eq!(h.compression, compression, "{file}");
        assert!(matches!(h.blocks, exr::meta::BlockDescription::ScanLines), "{file}: scan lines, as compositors write");
        assert!(h.own_attributes.software_name.as_ref().is_some_and(|t| t.to_string().starts_with("mirage ")), "{file}");
        // Colour is linear Rec. 709 (sRGB primaries, D65); data (depth) claims no colour space.
        let c = h.shared_attributes.chromaticities;
        if colour {
            let c = c.unwrap_or_else(|| panic!("{file}: colour without chromaticities"));
            assert_eq!((c.red.0, c.red.1, c.green.0, c.green.1, c.blue.0, c.blue.1, c.white.0, c.white.1), (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290), "{file}");
        } else {
            assert!(c.is_none(), "{file}: depth is data");
        }
    }

    // Read back: float is the image as rendered, half the same rounded to binary16 (to nearest
    // even), whatever the compression.
    let rendered = outputs.iter().find(|o| o.name == "float").unwrap().image.linear_premultiplied().unwrap();
    let float = load_image(&dir.path().join("float.exr")).unwrap();
    let plain = load_image(&dir.path().join("plain.exr")).unwrap();
    let half = load_image(&dir.path().join("half.exr")).unwrap();
    assert_eq!(float.pixels(), rendered.pixels());
    assert_eq!(plain.pixels(), rendered.pixels());
    let rounded: Vec<[f32; 4]> = rendered.pixels().iter().map(|p| p.map(|c| half::f16::from_f32(c).to_f32())).collect();
    assert_eq!(half.pixels(), rounded.as_slice());
    assert!(rounded != rendered.pixels(), "the ramp has values that f16 rounds");
}

#[test]
fn exr_settings_on_a_png_output_or_unknown_ones_are_located_errors() {
    let registry = Registry::with_builtins();
    let error = |outputs: &str| {
        let text = format!("Graph(size: (4, 4), nodes: {{ \"p\": Pattern }},\n    outputs: {{ {outputs} }})");
        let e = mirage::load_text("bad.ron", text, &registry).err().expect("an error");
        let p = e.problems()[0].clone();
        (p.message, p.line, p.column)
    };
    let (message, line, column) = error(r#""o": (from: "p", file: "o.png", pixels: Half)"#);
    assert_eq!((line, column), (Some(2), Some(56)));
    assert!(message.contains("`pixels` is an EXR setting, and this output is Png8"), "{message}");
    let (message, _, column) = error(r#""o": (from: "p", file: "o.exr", compression: Zap)"#);
    assert_eq!(column, Some(61));
    assert!(message.contains("unknown EXR compression `Zap`") && message.contains("Zip"), "{message}");
}

/// Outputs that name one EXR file are its layers: `NAME.R`, `NAME.G`, `NAME.B`, `NAME.A`, as
/// the OpenEXR tools list them; each layer holds what the output's own file holds.
#[test]
fn outputs_sharing_an_exr_file_are_its_layers() {
    let text = r#"Graph(
        size: (24, 16),
        scene: Scene(
            cameras: { "main": (position: (0, 0, 3), look_at: (0, 0, 0)) },
            materials: { "m": (base_color: (0.8, 0.3, 0.1)) },
            objects: { "b": (mesh: Sphere(radius: 1), material: "m") },
            lights: [Directional(direction: (-1, -1, -1))],
        ),
        nodes: { "gbuf": Raster, "lit": Shade(gbuffer: "gbuf") },
        outputs: {
            "beauty": (from: "lit", file: "render.exr", pixels: Half),
            "depth":  (from: "gbuf.depth", file: "render.exr", pixels: Half),
            "normal": (from: "gbuf.normal", file: "render.exr", pixels: Half),
            "normal_alone": (from: "gbuf.normal", file: "normal.exr", pixels: Half),
        },
    )"#;
    let registry = Registry::with_builtins();
    let dir = tempfile::tempdir().unwrap();
    for backend in [Backend::cpu(&registry, None).unwrap(), Backend::gpu(&registry).expect("a GPU adapter (lavapipe in CI)")] {
        let out = dir.path().join(backend.name());
        let loaded = mirage::load_text("layers.ron", text, &registry).unwrap_or_else(|e| panic!("{e}"));
        let outputs = backend.prepare(loaded.plan.clone()).unwrap().render(&SubframeContext::default()).unwrap();
        let written = mirage::write_outputs(&loaded.plan, &outputs, &out).unwrap();
        assert_eq!(written.len(), 2, "one file for the three layers, one for the normal alone");

        // The OpenEXR tools' own reading of the header.
        let header = std::process::Command::new("exrheader").arg(out.join("render.exr")).output().expect("exrheader (Debian openexr; the test command installs it)");
        let header = String::from_utf8_lossy(&header.stdout);
        let channels: Vec<&str> = header.lines().filter_map(|l| l.trim().split_once(", 16-bit floating-point")).map(|(name, _)| name.trim()).collect();
        let mut want: Vec<String> = ["beauty", "depth", "normal"].iter().flat_map(|l| ["A", "B", "G", "R"].map(|c| format!("{l}.{c}"))).collect();
        want.sort();
        assert_eq!(channels, want, "{header}");

        // Each layer read back (by mirage's layer reader) is its output, as the single file is.
        let read = |file: &str, layer: &str| mirage::core::io::load_image_as(&out.join(file), layer, 1 << 20, mirage::core::io::Reading::Data).unwrap();
        assert_eq!(read("render.exr", "normal").pixels(), read("normal.exr", "").pixels());
        let depth = outputs.iter().find(|o| o.name == "depth").unwrap().image.pixels();
        let rounded: Vec<[f32; 4]> = depth.pixels().iter().map(|p| p.map(|c| half::f16::from_f32(c).to_f32())).collect();
        assert_eq!(read("render.exr", "depth").pixels(), rounded.as_slice());
    }
}

#[test]
fn outputs_sharing_a_file_must_be_able_to() {
    let registry = Registry::with_builtins();
    let message = |outputs: &str| {
        let text = format!(r#"Graph(size: (4, 4), nodes: {{ "p": Pattern, "q": Pattern }}, outputs: {{ {outputs} }})"#);
        mirage::load_text("bad.ron", text, &registry).err().map(|e| e.problems()[0].message.clone()).unwrap_or_default()
    };
    assert!(message(r#""a": (from: "p", file: "x.png"), "b": (from: "q", file: "x.png")"#).contains("outputs `a` and `b` both write `x.png`: only an EXR file holds several outputs"));
    assert!(message(r#""a": (from: "p", file: "x.exr"), "b": (from: "q", file: "x.exr", pixels: Half)"#).contains("shares `x.exr` with `a`, as a layer of one EXR file, but not its encoding"));
    assert_eq!(message(r#""a": (from: "p", file: "x.exr"), "b": (from: "q", file: "x.exr")"#), "");
}
