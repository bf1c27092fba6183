//! Colour spaces as files state them: an ACEScg EXR is converted into mirage's linear Rec. 709
//! and back out with its tag, a linear PNG (gAMA 1) is not sRGB-decoded, outputs are tagged,
//! and what mirage cannot convert is a located error. The files are written with the exr and
//! png crates, the expected values from the published ACEScg matrix, not from mirage's.

use exr::image::{Encoding, Image, Layer, SpecificChannels};
use exr::math::Vec2;
use exr::meta::attribute::{Chromaticities, IntegerBounds};
use exr::meta::header::{ImageAttributes, LayerAttributes};
use exr::prelude::WritableImage as _;
use mirage::{Backend, Registry, SubframeContext};
use std::path::Path;

const W: usize = 6;
const H: usize = 4;

/// ACEScg test colours: saturated primaries, a grey, an HDR value, one per pixel, repeating.
fn acescg(i: usize) -> [f32; 4] {
    let colours = [[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.5], [0.18, 0.18, 0.18, 1.0], [4.0, 2.0, 0.5, 1.0], [0.3, 0.6, 0.1, 0.25]];
    colours[i % colours.len()]
}

fn write_exr(path: &Path, chromaticities: [[f32; 2]; 4]) {
    let channels = SpecificChannels::rgba(|Vec2(x, y): Vec2<usize>| {
        let p = acescg(y * W + x);
        (p[0], p[1], p[2], p[3])
    });
    let mut attributes = ImageAttributes::new(IntegerBounds::from_dimensions((W, H)));
    let [r, g, b, white] = chromaticities;
    attributes.chromaticities = Some(Chromaticities { red: Vec2(r[0], r[1]), green: Vec2(g[0], g[1]), blue: Vec2(b[0], b[1]), white: Vec2(white[0], white[1]) });
    Image::new(attributes, Layer::new((W, H), LayerAttributes::default(), Encoding::FAST_LOSSLESS, channels)).write().to_file(path).unwrap();
}

const AP1: [[f32; 2]; 4] = [[0.713, 0.293], [0.165, 0.830], [0.128, 0.044], [0.32168, 0.33767]];

/// OpenColorIO's ACES 1.2 `ACEScg` → `Linear - sRGB` (Bradford).
const ACESCG_TO_REC709: [[f64; 3]; 3] = [[1.705051, -0.621792, -0.083259], [-0.130256, 1.140805, -0.010548], [-0.024003, -0.128969, 1.152972]];

fn render(text: &str, backend: &Backend, registry: &Registry, out: &Path) -> Vec<mirage::Output> {
    let loaded = mirage::load_text("colour.ron", text, registry).unwrap_or_else(|e| panic!("{e}"));
    let outputs = backend.prepare(loaded.plan.clone()).unwrap().render(&SubframeContext::default()).unwrap();
    mirage::write_outputs(&loaded.plan, &outputs, out).unwrap();
    outputs
}

#[test]
fn an_acescg_exr_is_converted_in_and_round_trips_out_with_its_tag() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("plate_acescg.exr");
    write_exr(&input, AP1);
    let registry = Registry::with_builtins();
    let text = format!(
        r#"Graph(size: ({W}, {H}), nodes: {{ "plate": ImageFile(path: "{}") }},
            outputs: {{ "linear": "plate", "aces": (from: "plate", file: "aces.exr", color_space: AcesCg) }})"#,
        input.display()
    );
    for backend in [Backend::cpu(&registry, None).unwrap(), Backend::gpu(&registry).expect("a GPU adapter (lavapipe in CI)")] {
        let out = dir.path().join(backend.name());
        let outputs = render(&text, &backend, &registry, &out);
        // Inside: linear Rec. 709, as the published matrix gives it (to its rounding).
        let linear = outputs.iter().find(|o| o.name == "linear").unwrap().image.pixels().clone();
        for (i, p) in linear.pixels().iter().enumerate() {
            let a = acescg(i);
            for row in 0..3 {
                let want: f64 = (0..3).map(|k| ACESCG_TO_REC709[row][k] * a[k] as f64).sum();
                assert!((p[row] as f64 - want).abs() < 2e-4 * (1.0 + want.abs()), "{} pixel {i}: {p:?}, channel {row} should be {want}", backend.name());
            }
            assert_eq!(p[3], a[3]);
        }
        // Out again: the ACEScg values to f32 rounding, tagged AP1.
        let meta = exr::meta::MetaData::read_from_file(out.join("aces.exr"), true).unwrap();
        let c = meta.headers[0].shared_attributes.chromaticities.expect("tagged");
        assert_eq!([[c.red.0, c.red.1], [c.green.0, c.green.1], [c.blue.0, c.blue.1], [c.white.0, c.white.1]], AP1);
        let back = mirage::core::io::load_image_as(&out.join("aces.exr"), "", 1 << 20, mirage::core::io::Reading::Data).unwrap();
        for (i, p) in back.pixels().iter().enumerate() {
            let a = acescg(i);
            assert!(p.iter().zip(a).all(|(x, y)| (x - y).abs() <= 2e-6 * (1.0 + y.abs())), "{} pixel {i}: {p:?} against {a:?}", backend.name());
        }
        // A linear Rec. 709 output says so.
        let meta = exr::meta::MetaData::read_from_file(out.join("linear.exr"), true).unwrap();
        assert_eq!(meta.headers[0].shared_attributes.chromaticities.map(|c| (c.red.0, c.white.1)), Some((0.64, 0.3290)));
    }
}

fn write_png(path: &Path, codes: &[u8], chunk: Option<&str>) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut encoder = png::Encoder::new(file, (codes.len() / 4) as u32, 1);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    match chunk {
        Some("gAMA 1") => encoder.set_source_gamma(png::ScaledFloat::new(1.0)),
        Some("gAMA 0.5") => encoder.set_source_gamma(png::ScaledFloat::new(0.5)),
        Some("sRGB") => encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual),
        _ => {}
    }
    let mut writer = encoder.write_header().unwrap();
    writer.write_image_data(codes).unwrap();
    writer.finish().unwrap();
}

#[test]
fn png_chunks_say_whether_codes_are_srgb_or_linear() {
    let dir = tempfile::tempdir().unwrap();
    let codes = [51u8, 128, 204, 255, 0, 255, 10, 255];
    let registry = Registry::with_builtins();
    let cpu = Backend::cpu(&registry, None).unwrap();
    let read = |chunk: Option<&str>, space: &str| {
        let path = dir.path().join(format!("{}-{space}.png", chunk.unwrap_or("none").replace(' ', "")));
        write_png(&path, &codes, chunk);
        let text = format!(r#"Graph(size: (2, 1), nodes: {{ "i": ImageFile(path: "{}", color_space: {space}) }}, outputs: {{ "o": "i" }})"#, path.display());
        render(&text, &cpu, &registry, &dir.path().join("out"))[0].image.pixels().pixels().to_vec()
    };
    let linear: Vec<[f32; 4]> = codes.chunks(4).map(|c| [c[0], c[1], c[2], c[3]].map(|v| v as f32 / 255.0)).collect();
    let srgb: Vec<[f32; 4]> = linear.iter().map(|p| [mirage::core::color::srgb_decode(p[0]), mirage::core::color::srgb_decode(p[1]), mirage::core::color::srgb_decode(p[2]), p[3]]).collect();
    assert_eq!(read(Some("gAMA 1"), "Auto"), linear, "gAMA 1.0: linear codes");
    assert_eq!(read(Some("sRGB"), "Auto"), srgb);
    assert_eq!(read(None, "Auto"), srgb, "no chunk: sRGB, as PNG's default");
    assert_eq!(read(Some("gAMA 1"), "Srgb"), srgb, "stated by the graph, whatever the file says");
    assert_eq!(read(Some("sRGB"), "Raw"), linear, "data: codes / 255, untouched");

    // mirage's PNG outputs carry the sRGB chunk; data outputs do not.
    let out = dir.path().join("tagged");
    let text = r#"Graph(size: (4, 4), nodes: { "p": Pattern, "t": Tonemap(input: "p") }, outputs: { "o": (from: "t", file: "o.png") })"#;
    render(text, &cpu, &registry, &out);
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(out.join("o.png")).unwrap()));
    assert!(decoder.read_info().unwrap().info().srgb.is_some(), "the sRGB chunk");
}

#[test]
fn what_cannot_be_converted_is_a_located_error() {
    let dir = tempfile::tempdir().unwrap();
    let p3 = dir.path().join("p3.exr");
    write_exr(&p3, [[0.680, 0.320], [0.265, 0.690], [0.150, 0.060], [0.3127, 0.3290]]);
    let gamma = dir.path().join("gamma.png");
    write_png(&gamma, &[1, 2, 3, 4], Some("gAMA 0.5"));
    let registry = Registry::with_builtins();
    let problem = |node: &str, outputs: &str| {
        let text = format!("Graph(size: (4, 4), nodes: {{\n \"i\": {node} }},\n outputs: {{ {outputs} }})");
        let e = mirage::load_text("bad.ron", text.clone(), &registry).err().unwrap_or_else(|| panic!("{text} loads"));
        let p = e.problems()[0].clone();
        (p.message, p.line)
    };
    let (message, line) = problem(&format!("ImageFile(path: \"{}\")", p3.display()), r#""o": "i""#);
    assert!(message.contains("none of Rec. 709, ACEScg (AP1) or ACES2065-1 (AP0)") && message.contains("set `color_space:`"), "{message}");
    assert_eq!(line, Some(2));
    // Stated by the graph, it loads.
    mirage::load_text("ok.ron", format!("Graph(size: (4, 4), nodes: {{ \"i\": ImageFile(path: \"{}\", color_space: LinearRec709) }}, outputs: {{ \"o\": \"i\" }})", p3.display()), &registry).unwrap_or_else(|e| panic!("{e}"));
    let (message, _) = problem(&format!("ImageFile(path: \"{}\")", gamma.display()), r#""o": "i""#);
    assert!(message.contains("gamma 0.5, neither sRGB's (1/2.2) nor linear (1)"), "{message}");
    let (message, line) = problem("Pattern", r#""o": (from: "i", file: "o.png", color_space: AcesCg)"#);
    assert!(message.contains("a PNG output is sRGB, not AcesCg"), "{message}");
    assert_eq!(line, Some(3));
    let (message, _) = problem("Pattern", r#""o": (from: "i", file: "o.exr", color_space: Srgb)"#);
    assert!(message.contains("an EXR output holds linear light"), "{message}");
}
