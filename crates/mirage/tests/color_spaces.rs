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

/// A matrix/TRC RGB ICC profile (v2): `desc`, the colorants as s15Fixed16 and one tone curve
/// (a `curv` or `para` tag's bytes) for all three channels.
fn icc_profile(desc: &str, colorants: [[f64; 3]; 3], curve: &[u8]) -> Vec<u8> {
    let be = |v: u32| v.to_be_bytes();
    let s15 = |v: f64| ((v * 65536.0).round() as i32).to_be_bytes();
    let xyz = |c: [f64; 3]| [&b"XYZ \0\0\0\0"[..], &s15(c[0]), &s15(c[1]), &s15(c[2])].concat();
    let text = [&b"desc\0\0\0\0"[..], &be(desc.len() as u32 + 1), desc.as_bytes(), &[0]].concat();
    let tags: Vec<(&[u8; 4], Vec<u8>)> = vec![(b"desc", text), (b"rXYZ", xyz(colorants[0])), (b"gXYZ", xyz(colorants[1])), (b"bXYZ", xyz(colorants[2])), (b"rTRC", curve.to_vec()), (b"gTRC", curve.to_vec()), (b"bTRC", curve.to_vec())];
    let mut header = vec![0u8; 128];
    header[12..16].copy_from_slice(b"mntr");
    header[16..20].copy_from_slice(b"RGB ");
    header[20..24].copy_from_slice(b"XYZ ");
    header[36..40].copy_from_slice(b"acsp");
    let mut table = be(tags.len() as u32).to_vec();
    let mut data = Vec::new();
    let start = 128 + 4 + 12 * tags.len();
    for (sig, bytes) in &tags {
        table.extend([&sig[..], &be((start + data.len()) as u32), &be(bytes.len() as u32)].concat());
        data.extend(bytes);
        data.resize(data.len().next_multiple_of(4), 0);
    }
    let mut profile = [header, table, data].concat();
    let size = profile.len() as u32;
    profile[0..4].copy_from_slice(&be(size));
    profile
}

/// Colorants as published: the IEC 61966-2.1 sRGB profile's, and Apple's Display P3's.
const SRGB_COLORANTS: [[f64; 3]; 3] = [[0.4361, 0.2225, 0.0139], [0.3851, 0.7169, 0.0971], [0.1431, 0.0606, 0.7141]];
const P3_COLORANTS: [[f64; 3]; 3] = [[0.5151, 0.2412, -0.0011], [0.2920, 0.6922, 0.0419], [0.1571, 0.0666, 0.7841]];

/// ICC tone curves: sRGB's as ICC v4's parametric function (type 3: g 2.4, a 1/1.055,
/// b 0.055/1.055, c 1/12.92, d 0.04045) and as the 1024-entry table of the IEC profile,
/// identity (`curv` of no entries) and gamma 2.2 (one entry, u8Fixed8 563/256: Adobe RGB's).
fn srgb_parametric() -> Vec<u8> {
    let s15 = |v: f64| ((v * 65536.0).round() as i32).to_be_bytes();
    [&b"para\0\0\0\0\0\x03\0\0"[..], &s15(2.4), &s15(1.0 / 1.055), &s15(0.055 / 1.055), &s15(1.0 / 12.92), &s15(0.04045)].concat()
}
fn srgb_table() -> Vec<u8> {
    let decode = |x: f64| if x <= 0.04045 { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) };
    let entries = (0..1024).flat_map(|i| ((decode(i as f64 / 1023.0) * 65535.0).round() as u16).to_be_bytes());
    [&b"curv\0\0\0\0"[..], &1024u32.to_be_bytes()].concat().into_iter().chain(entries).collect()
}
const IDENTITY_CURVE: &[u8] = b"curv\0\0\0\0\0\0\0\0";
const GAMMA_22_CURVE: &[u8] = b"curv\0\0\0\0\0\0\0\x01\x02\x33";

#[test]
fn an_icc_profile_is_read_for_its_primaries_and_tone_curves() {
    use mirage::core::color_space::ColorSpace;
    use mirage::core::icc::icc_color_space;
    assert_eq!(icc_color_space(&icc_profile("sRGB IEC61966-2.1", SRGB_COLORANTS, &srgb_table())), Ok(ColorSpace::Srgb));
    assert_eq!(icc_color_space(&icc_profile("sRGB v4", SRGB_COLORANTS, &srgb_parametric())), Ok(ColorSpace::Srgb));
    assert_eq!(icc_color_space(&icc_profile("Linear sRGB", SRGB_COLORANTS, IDENTITY_CURVE)), Ok(ColorSpace::LinearRec709));
    let p3 = icc_color_space(&icc_profile("Display P3", P3_COLORANTS, &srgb_parametric())).unwrap_err();
    assert!(p3.contains("`Display P3`") && p3.contains("primaries other than Rec. 709's"), "{p3}");
    let gamma = icc_color_space(&icc_profile("Rec. 709 primaries, gamma 2.2", SRGB_COLORANTS, GAMMA_22_CURVE)).unwrap_err();
    assert!(gamma.contains("neither sRGB's nor linear"), "{gamma}");
    // Truncated anywhere, a profile is an error, never a panic or a guess.
    let whole = icc_profile("sRGB", SRGB_COLORANTS, &srgb_parametric());
    for n in 0..whole.len() {
        assert!(icc_color_space(&whole[..n]).is_err(), "truncated to {n} bytes");
    }
    // Bytes overwritten anywhere (offsets, counts, curve types, parameters): an answer or an
    // error, never a panic.
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    for _ in 0..20_000 {
        let mut mutated = whole.clone();
        for _ in 0..3 {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let at = (seed >> 33) as usize % mutated.len();
            mutated[at] = [0x00, 0xff, 0x7f, 0x80, (seed >> 20) as u8][(seed >> 8) as usize % 5];
        }
        let _ = icc_color_space(&mutated);
    }
}

#[test]
fn a_png_with_an_icc_profile_is_read_in_the_space_it_states() {
    let dir = tempfile::tempdir().unwrap();
    let codes = [51u8, 128, 204, 255];
    let write = |name: &str, profile: Vec<u8>| {
        let path = dir.path().join(name);
        let mut info = png::Info::with_size(1, 1);
        info.color_type = png::ColorType::Rgba;
        info.bit_depth = png::BitDepth::Eight;
        info.icc_profile = Some(profile.into());
        let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut writer = png::Encoder::with_info(file, info).unwrap().write_header().unwrap();
        writer.write_image_data(&codes).unwrap();
        writer.finish().unwrap();
        path
    };
    let linear = write("linear.png", icc_profile("Linear sRGB", SRGB_COLORANTS, IDENTITY_CURVE));
    let p3 = write("p3.png", icc_profile("Display P3", P3_COLORANTS, &srgb_parametric()));
    let registry = Registry::with_builtins();
    let cpu = Backend::cpu(&registry, None).unwrap();
    let graph = |path: &Path, space: &str| format!(r#"Graph(size: (1, 1), nodes: {{ "i": ImageFile(path: "{}", color_space: {space}) }}, outputs: {{ "o": "i" }})"#, path.display());
    let pixel = render(&graph(&linear, "Auto"), &cpu, &registry, &dir.path().join("out"))[0].image.pixels().pixels()[0];
    assert_eq!(pixel, [51.0 / 255.0, 128.0 / 255.0, 204.0 / 255.0, 1.0], "a linear profile: the codes as linear light");
    let e = mirage::load_text("p3.ron", graph(&p3, "Auto"), &registry).err().expect("a P3 profile is refused");
    assert!(e.problems()[0].message.contains("`Display P3`") && e.problems()[0].message.contains("set `color_space:`"), "{e}");
    mirage::load_text("p3.ron", graph(&p3, "Srgb"), &registry).unwrap_or_else(|e| panic!("stated by the graph, it loads: {e}"));
}
