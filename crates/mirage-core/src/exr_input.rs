//! Reading EXR files as compositors write them: named layers (`diffuse.R`, or one part per
//! layer), RGBA, luminance-only and single-channel layers, and a data window inside the display
//! window. The same rules pick the channels at validation (from the header) and at decoding.

use crate::RgbaImage;
use std::path::Path;

/// A layer of an EXR file: its name (`""` for channels with no layer prefix) and channel names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExrLayer {
    pub name: String,
    pub channels: Vec<String>,
}

/// Where a layer's RGBA comes from: channel indices into [`ExrLayer::channels`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pick {
    /// R, G, B (a missing one reads 0) and A (missing: 1).
    Rgba([Option<usize>; 4]),
    /// Luminance (`Y`, or a layer's one channel, such as `Z`) as grey, with A (missing: 1).
    Grey(usize, Option<usize>),
}

/// A channel's name with its part's name before it (`diffuse` + `R`: `diffuse.R`), as one
/// part with prefixed channels names it.
fn full_name(part: Option<&exr::meta::attribute::Text>, channel: &exr::meta::attribute::Text) -> String {
    match part {
        Some(p) => format!("{p}.{channel}"),
        None => channel.to_string(),
    }
}

/// Splits a full channel name `layer.sub.R` into `("layer.sub", "R")`.
fn split(full: &str) -> (&str, &str) {
    full.rsplit_once('.').unwrap_or(("", full))
}

/// The layers of the file at `path`, read from its header.
pub fn exr_layers(path: &Path) -> Result<Vec<ExrLayer>, String> {
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| e.to_string())?;
    let mut layers: Vec<ExrLayer> = Vec::new();
    for header in &meta.headers {
        for channel in &header.channels.list {
            let full = full_name(header.own_attributes.layer_name.as_ref(), &channel.name);
            let (layer, name) = split(&full);
            match layers.iter_mut().find(|l| l.name == layer) {
                Some(l) => l.channels.push(name.to_string()),
                None => layers.push(ExrLayer { name: layer.to_string(), channels: vec![name.to_string()] }),
            }
        }
    }
    Ok(layers)
}

/// The layer `wanted` names (`""`: the channels without a prefix, or the file's one layer if it
/// has only one) and how it becomes RGBA; an error says what the file has instead.
fn choose<'a>(layers: &'a [ExrLayer], wanted: &str) -> Result<(&'a ExrLayer, Pick), String> {
    let names = || layers.iter().map(|l| if l.name.is_empty() { "(unnamed)".to_string() } else { format!("`{}`", l.name) }).collect::<Vec<_>>().join(", ");
    let layer = match layers.iter().find(|l| l.name == wanted) {
        Some(l) => l,
        None if wanted.is_empty() && layers.len() == 1 => &layers[0],
        None if wanted.is_empty() => return Err(format!("the file has no unnamed layer but several named ones ({}): choose one with `layer: \"NAME\"`", names())),
        None => return Err(format!("the file has no layer `{wanted}`; its layers: {}", names())),
    };
    let at = |c: &str| layer.channels.iter().position(|n| n == c);
    let pick = if ["R", "G", "B"].iter().any(|c| at(c).is_some()) {
        Pick::Rgba([at("R"), at("G"), at("B"), at("A")])
    } else if at("RY").is_some() || at("BY").is_some() {
        return Err("luminance-chroma channels (Y, RY, BY) are not supported: write the layer as RGB".into());
    } else if let Some(y) = at("Y") {
        Pick::Grey(y, at("A"))
    } else if layer.channels.len() == 1 {
        Pick::Grey(0, None)
    } else {
        return Err(format!("layer {} has channels {} and none of R, G, B or Y", if layer.name.is_empty() { "(unnamed)".into() } else { format!("`{}`", layer.name) }, layer.channels.join(", ")));
    };
    Ok((layer, pick))
}

/// Checks from the header alone that `layer` can be read from the file at `path` as RGBA.
pub fn check_exr_layer(path: &Path, layer: &str) -> Result<(), String> {
    choose(&exr_layers(path)?, layer).map(drop)
}

/// Decodes `layer` of the EXR file at `path` as RGBA (linear, as stored): the display window's
/// size, the data window's pixels in their place and transparent black around them.
pub fn load_exr_layer(path: &Path, layer: &str) -> Result<RgbaImage, String> {
    let layers = exr_layers(path)?;
    let (chosen, pick) = choose(&layers, layer)?;
    let image = exr::prelude::read_all_flat_layers_from_file(path).map_err(|e| e.to_string())?;
    let display = image.attributes.display_window;
    let (dw, dh) = (display.size.width(), display.size.height());
    let mut out = RgbaImage::filled(dw as u32, dh as u32, [0.0; 4]);
    // The chosen channels' samples, wherever (in which part) they are.
    let mut samples: Vec<Option<(Vec<f32>, &Part)>> = vec![None; chosen.channels.len()];
    for part in image.layer_data.iter() {
        for channel in &part.channel_data.list {
            let full = full_name(part.attributes.layer_name.as_ref(), &channel.name);
            let (layer_name, name) = split(&full);
            if layer_name != chosen.name {
                continue;
            }
            if channel.sampling != exr::math::Vec2(1, 1) {
                return Err(format!("channel `{full}` is subsampled, which is not supported"));
            }
            if let Some(i) = chosen.channels.iter().position(|c| c == name) {
                samples[i] = Some((channel.sample_data.values_as_f32().collect(), part));
            }
        }
    }
    // The layer's part's data window (each part of a multi-part file has its own; part names
    // are unique, so a layer lies in one), placed in the display window: opaque black where a
    // channel is absent, transparent black outside.
    if samples.iter().all(Option::is_none) {
        return Err("the layer has no samples".into());
    }
    let pixels = out.pixels_mut();
    for (_, part) in samples.iter().flatten() {
        place(part, &display, |o, _| pixels[o] = [0.0, 0.0, 0.0, 1.0]);
    }
    let sources = match pick {
        Pick::Rgba(channels) => channels,
        Pick::Grey(l, a) => [Some(l), Some(l), Some(l), a],
    };
    for (k, source) in sources.into_iter().enumerate() {
        if let Some((values, part)) = source.and_then(|i| samples[i].as_ref()) {
            place(part, &display, |o, i| pixels[o][k] = values[i]);
        }
    }
    Ok(out)
}

type Part = exr::image::Layer<exr::image::AnyChannels<exr::image::FlatSamples>>;

/// Calls `f(display index, sample index)` for each pixel of `part`'s data window that lies in
/// the display window.
fn place(part: &Part, display: &exr::meta::attribute::IntegerBounds, mut f: impl FnMut(usize, usize)) {
    let (origin, size) = (part.attributes.layer_position, part.size);
    let (dw, dh) = (display.size.width() as i64, display.size.height() as i64);
    for y in 0..size.height() {
        let dy = origin.y() as i64 + y as i64 - display.position.y() as i64;
        for x in 0..size.width() {
            let dx = origin.x() as i64 + x as i64 - display.position.x() as i64;
            if dx >= 0 && dy >= 0 && dx < dw && dy < dh {
                f((dy * dw + dx) as usize, y * size.width() + x);
            }
        }
    }
}
