//! EXR files as compositors write them, read by `ImageFile` on both backends: named layers,
//! luminance-only and single-channel files, a data window inside the display window; what a
//! file cannot give is a located error at validation. The files are written here with the exr
//! crate, independently of mirage's writer.

use exr::image::{AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer};
use exr::math::Vec2;
use exr::meta::attribute::IntegerBounds;
use exr::meta::header::{ImageAttributes, LayerAttributes};
use exr::prelude::WritableImage as _;
use mirage::{Backend, Registry, SubframeContext};
use std::path::Path;

const W: usize = 8;
const H: usize = 6;

/// A distinct value per channel and pixel: `base + x + 10 y` hundredths.
fn samples(base: f32, w: usize, h: usize) -> Vec<f32> {
    (0..w * h).map(|i| base + ((i % w) as f32 + 10.0 * (i / w) as f32) / 100.0).collect()
}

fn write(path: &Path, channels: &[(&str, f32)], position: (i32, i32), data: (usize, usize)) {
    let list = channels.iter().map(|(name, base)| AnyChannel::new(*name, FlatSamples::F32(samples(*base, data.0, data.1)))).collect();
    let attributes = LayerAttributes { layer_position: Vec2(position.0, position.1), ..LayerAttributes::default() };
    let layer = Layer::new(data, attributes, Encoding::FAST_LOSSLESS, AnyChannels::sort(list));
    let image = Image::new(ImageAttributes::new(IntegerBounds::new((0, 0), (W, H))), layer);
    image.write().to_file(path).expect("writes the EXR");
}

/// The one output of `ImageFile(path, layer)` at the file's size, on both backends.
fn read(path: &Path, layer: &str) -> Vec<Vec<[f32; 4]>> {
    let registry = Registry::with_builtins();
    let text = format!(r#"Graph(size: ({W}, {H}), nodes: {{ "i": ImageFile(path: "{}", layer: "{layer}") }}, outputs: {{ "o": "i" }})"#, path.display());
    let loaded = mirage::load_text("read.ron", text, &registry).unwrap_or_else(|e| panic!("{e}"));
    [Backend::cpu(&registry, None).unwrap(), Backend::gpu(&registry).expect("a GPU adapter (lavapipe in CI)")]
        .iter()
        .map(|backend| {
            let outputs = backend.prepare(loaded.plan.clone()).unwrap().render(&SubframeContext::default()).unwrap();
            outputs[0].image.pixels().pixels().to_vec()
        })
        .collect()
}

#[test]
fn a_named_layer_of_a_multi_layer_file_is_read_as_rgba() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("passes.exr");
    write(&path, &[("diffuse.R", 0.1), ("diffuse.G", 0.2), ("diffuse.B", 0.3), ("specular.R", 0.5), ("specular.G", 0.6), ("specular.B", 0.7), ("specular.A", 1.0)], (0, 0), (W, H));
    let (r, g, b, a) = (samples(0.1, W, H), samples(0.2, W, H), samples(0.3, W, H), samples(1.0, W, H));
    for pixels in read(&path, "diffuse") {
        // No alpha channel: opaque.
        let want: Vec<[f32; 4]> = (0..W * H).map(|i| [r[i], g[i], b[i], 1.0]).collect();
        assert_eq!(pixels, want);
    }
    let (sr, sg, sb) = (samples(0.5, W, H), samples(0.6, W, H), samples(0.7, W, H));
    for pixels in read(&path, "specular") {
        let want: Vec<[f32; 4]> = (0..W * H).map(|i| [sr[i], sg[i], sb[i], a[i]]).collect();
        assert_eq!(pixels, want, "premultiplied, as EXR stores colour: read as it is");
    }
}

#[test]
fn luminance_and_single_channel_files_are_grey() {
    let dir = tempfile::tempdir().unwrap();
    for (name, channels) in [("y.exr", &[("Y", 0.25)][..]), ("z.exr", &[("Z", 4.0)][..])] {
        let path = dir.path().join(name);
        write(&path, channels, (0, 0), (W, H));
        let l = samples(channels[0].1, W, H);
        for pixels in read(&path, "") {
            let want: Vec<[f32; 4]> = l.iter().map(|&v| [v, v, v, 1.0]).collect();
            assert_eq!(pixels, want, "{name}");
        }
    }
}

#[test]
fn a_data_window_sits_in_its_display_window() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("window.exr");
    // 4 × 3 pixels of data at (3, 2) of an 8 × 6 display window.
    write(&path, &[("R", 0.1), ("G", 0.2), ("B", 0.3), ("A", 0.9)], (3, 2), (4, 3));
    let (r, a) = (samples(0.1, 4, 3), samples(0.9, 4, 3));
    for pixels in read(&path, "") {
        for y in 0..H {
            for x in 0..W {
                let p = pixels[y * W + x];
                if (3..7).contains(&x) && (2..5).contains(&y) {
                    let i = (y - 2) * 4 + (x - 3);
                    assert_eq!((p[0], p[3]), (r[i], a[i]), "({x}, {y})");
                } else {
                    assert_eq!(p, [0.0; 4], "({x}, {y}): outside the data window is transparent black");
                }
            }
        }
    }
}

/// A multi-part file whose parts have data windows of their own: `diffuse` (R, G, B) at (1, 1)
/// as 4 × 3 and `mask` (one channel) at (3, 2) as 5 × 4. Each layer is read in its part's window.
#[test]
fn each_part_of_a_multi_part_file_has_its_own_data_window() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("parts.exr");
    let part = |name: &str, channels: &[(&str, f32)], position: (i32, i32), data: (usize, usize)| {
        let list = channels.iter().map(|(name, base)| AnyChannel::new(*name, FlatSamples::F32(samples(*base, data.0, data.1)))).collect();
        let attributes = LayerAttributes { layer_position: Vec2(position.0, position.1), ..LayerAttributes::named(name) };
        Layer::new(data, attributes, Encoding::FAST_LOSSLESS, AnyChannels::sort(list))
    };
    let layers = vec![part("diffuse", &[("R", 0.1), ("G", 0.2), ("B", 0.3)], (1, 1), (4, 3)), part("mask", &[("A", 0.5)], (3, 2), (5, 4))];
    Image::from_layers(ImageAttributes::new(IntegerBounds::new((0, 0), (W, H))), layers).write().to_file(&path).expect("writes the EXR");
    let (r, b, m) = (samples(0.1, 4, 3), samples(0.3, 4, 3), samples(0.5, 5, 4));
    let inside = |x: usize, y: usize, at: (usize, usize), size: (usize, usize)| (x >= at.0 && x < at.0 + size.0 && y >= at.1 && y < at.1 + size.1).then(|| (y - at.1) * size.0 + (x - at.0));
    for (diffuse, mask) in read(&path, "diffuse").into_iter().zip(read(&path, "mask")) {
        for y in 0..H {
            for x in 0..W {
                let want = inside(x, y, (1, 1), (4, 3)).map_or([0.0; 4], |i| [r[i], 0.0, b[i], 1.0]);
                let p = diffuse[y * W + x];
                assert_eq!([p[0], p[2], p[3]], [want[0], want[2], want[3]], "diffuse ({x}, {y})");
                let want = inside(x, y, (3, 2), (5, 4)).map_or([0.0; 4], |i| [m[i], m[i], m[i], 1.0]);
                assert_eq!(mask[y * W + x], want, "mask ({x}, {y}): one channel is grey");
            }
        }
    }
}

#[test]
fn what_a_file_cannot_give_is_a_located_error_at_validation() {
    let dir = tempfile::tempdir().unwrap();
    let passes = dir.path().join("passes.exr");
    write(&passes, &[("diffuse.R", 0.1), ("diffuse.G", 0.2), ("diffuse.B", 0.3), ("specular.R", 0.5)], (0, 0), (W, H));
    let vectors = dir.path().join("vectors.exr");
    write(&vectors, &[("u", 0.1), ("v", 0.2)], (0, 0), (W, H));
    let png = dir.path().join("p.png");
    mirage::core::io::write_image(&png, &mirage::core::RgbaImage::filled(4, 4, [1.0; 4]), mirage::core::io::FileFormat::Png8, mirage::core::color::Transfer::Linear, mirage::core::color::Alpha::Premultiplied).unwrap();
    let registry = Registry::with_builtins();
    let error = |path: &Path, layer: &str| {
        let text = format!("Graph(size: (8, 6), nodes: {{\n  \"i\": ImageFile(path: \"{}\", layer: \"{layer}\") }}, outputs: {{ \"o\": \"i\" }})", path.display());
        let e = mirage::load_text("bad.ron", text.clone(), &registry).err().unwrap_or_else(|| panic!("{text} loads"));
        let p = e.problems()[0].clone();
        let column = p.column.unwrap();
        let at = &text.lines().nth(1).unwrap()[column - 1..];
        (p.message, at.split([',', ')']).next().unwrap().trim_matches('"').to_string())
    };
    let (message, at) = error(&passes, "diffuse.R");
    assert!(message.contains("no layer `diffuse.R`; its layers: `diffuse`, `specular`"), "{message}");
    assert_eq!(at, "diffuse.R", "located at the layer");
    let (message, at) = error(&passes, "");
    assert!(message.contains("no unnamed layer but several named ones (`diffuse`, `specular`)"), "{message}");
    assert_eq!(at, passes.display().to_string(), "located at the path");
    let (message, _) = error(&vectors, "");
    assert!(message.contains("has channels u, v and none of R, G, B or Y"), "{message}");
    let (message, at) = error(&png, "x");
    assert!(message.contains("only EXR files have layers"), "{message}");
    assert_eq!(at, "x");
}
