//! `ImageFile`: PNG (8/16-bit, sRGB), OpenEXR or Radiance HDR, resampled to the graph size.

mod cpu;
mod gpu;

use crate::NodeKind;
use mirage_core::RgbaImage;
use mirage_core::color_space::ColorSpace;
use mirage_core::io::Reading;
use mirage_core::resample::{Filter, Fit, fit_to};
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Params, Plan, PortType, Step, VariantSpec};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "ImageFile",
        "Loads an image file, decoded to linear Rec. 709 premultiplied RGBA and fitted to the graph size (`fit`, filtered by `filter`; a graph may take its size from the file: `size: \"node\"`). Its colour space is the file's own (`color_space: Auto`: an EXR's chromaticities, a PNG's sRGB, gAMA and cHRM chunks; PNG and JPEG are otherwise sRGB, EXR and HDR linear Rec. 709) or the one `color_space` names; PNG and JPEG hold straight alpha, EXR premultiplied. An EXR layer is read as RGBA (a missing R, G or B is 0, a missing A is 1), as grey from Y or from its one channel (Z, a mask); its data window is placed in its display window, transparent black around it.",
    )
    .numbers("the values the file holds (an EXR may hold NaN and ±∞), stored in its format: Rgba32Float as they are, f16 rounded with ±∞ from 65520, 8 bits clamped to [0, 1] with NaN 0")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the decoded image")
    .param(ParamSpec::path("path", "the file, relative to the graph file (.png, .jpg, .exr, .hdr)"))
    .param(ParamSpec::string("layer", Some(""), "an EXR file's layer (`diffuse` for channels `diffuse.R`, …, or a part of that name); \"\" is the channels without a layer name, or the file's only layer"))
    .param(ParamSpec::choice(
        "color_space",
        "Auto",
        vec![
            VariantSpec::unit("Auto", "the space the file states (none stated: sRGB for PNG and JPEG, linear Rec. 709 for EXR and HDR)"),
            VariantSpec::unit("Srgb", "sRGB: Rec. 709 primaries, D65, the sRGB transfer function"),
            VariantSpec::unit("LinearRec709", "linear light, Rec. 709 primaries, D65 (mirage's working space)"),
            VariantSpec::unit("AcesCg", "ACEScg: linear, AP1 primaries, the ACES white; converted to linear Rec. 709 (Bradford)"),
            VariantSpec::unit("Aces2065", "ACES2065-1: linear, AP0 primaries, the ACES white; converted to linear Rec. 709 (Bradford)"),
            VariantSpec::unit("Raw", "data, not colour: the channels as stored, no transfer function, no conversion, no alpha arithmetic"),
        ],
        "what the file's RGB means",
    ))
    .param(ParamSpec::choice(
        "fit",
        "Auto",
        vec![
            VariantSpec::unit("Auto", "the image as it is where its size is the graph's; otherwise Distort, with a warning at check"),
            VariantSpec::unit("Distort", "scaled to the graph's size, each axis on its own"),
            VariantSpec::unit("Fit", "scaled to fit inside, the aspect ratio kept, centred; transparent black around it"),
            VariantSpec::unit("Fill", "scaled to cover, the aspect ratio kept, centred; what overhangs is cropped"),
            VariantSpec::unit("Crop", "not scaled: centred, cropped where larger, transparent black where smaller"),
        ],
        "how an image of another size than the graph's is made to fit",
    ))
    .param(ParamSpec::choice(
        "filter",
        "Mitchell",
        vec![
            VariantSpec::unit("Box", "the mean of the source pixels an output pixel covers"),
            VariantSpec::unit("Bilinear", "a tent filter"),
            VariantSpec::unit("Mitchell", "Mitchell–Netravali cubic (B = C = 1/3): sharp, with little ringing at HDR highlights"),
            VariantSpec::unit("CatmullRom", "Catmull–Rom cubic: sharper, rings more"),
            VariantSpec::unit("Lanczos3", "Lanczos, 3 lobes: sharpest, rings most"),
        ],
        "the resampling filter where the image is scaled (its support widens as it shrinks, so detail finer than an output pixel is averaged, not aliased)",
    ))
    .param(crate::color_format_param())
    .check(check_file)
    .natural_size(file_size)
    .size_warning(unfitted);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// The `fit` variants the spec declares; `Auto` is `None`: the size decides.
const FITS: &Variants<Option<Fit>> = &[
    ("Auto", |_| Ok(None)),
    ("Distort", |_| Ok(Some(Fit::Distort))),
    ("Fit", |_| Ok(Some(Fit::Fit))),
    ("Fill", |_| Ok(Some(Fit::Fill))),
    ("Crop", |_| Ok(Some(Fit::Crop))),
];

const FILTERS: &Variants<Filter> = &[
    ("Box", |_| Ok(Filter::Box)),
    ("Bilinear", |_| Ok(Filter::Bilinear)),
    ("Mitchell", |_| Ok(Filter::Mitchell)),
    ("CatmullRom", |_| Ok(Filter::CatmullRom)),
    ("Lanczos3", |_| Ok(Filter::Lanczos3)),
];

/// How a step fits its image to the graph's size: (fit, filter).
pub(crate) fn fitting_of(params: &Params) -> Result<(Option<Fit>, Filter), ParamError> {
    Ok((params.decode("fit", FITS)?, params.decode("filter", FILTERS)?))
}

/// The file's size, from its header (for `size: "node"`).
fn file_size(params: &Params) -> Result<(u32, u32), String> {
    let path = params.path("path").map_err(|e| e.to_string())?;
    let (w, h) = mirage_core::io::probe_image(path, u64::MAX).map_err(|e| e.to_string())?;
    Ok((u32::try_from(w).map_err(|_| format!("the file is {w} wide"))?, u32::try_from(h).map_err(|_| format!("the file is {h} high"))?))
}

/// A warning where the file's size is not the graph's and no `fit` says what to do about it.
fn unfitted(params: &Params, size: (u32, u32)) -> Option<(&'static str, String)> {
    let (None, _) = fitting_of(params).ok()? else { return None };
    let file = file_size(params).ok()?;
    (file != size).then(|| {
        let path = params.path("path").map_or_else(|_| String::new(), |p| format!("`{}` ", p.display()));
        let distorted = if u64::from(file.0) * u64::from(size.1) == u64::from(file.1) * u64::from(size.0) { "" } else { ", its aspect ratio distorted" };
        ("path", format!("the image {path}is {}×{}, the graph {}×{}: it is scaled to the graph's size{distorted} (state `fit: Distort`, `Fit`, `Fill` or `Crop`, or take the graph's size from it: `size: \"<node>\"`)", file.0, file.1, size.0, size.1))
    })
}

/// The `color_space` variants the spec declares: how to read the file.
const READINGS: &Variants<Reading> = &[
    ("Auto", |_| Ok(Reading::FromFile)),
    ("Srgb", |_| Ok(Reading::As(ColorSpace::Srgb))),
    ("LinearRec709", |_| Ok(Reading::As(ColorSpace::LinearRec709))),
    ("AcesCg", |_| Ok(Reading::As(ColorSpace::AcesCg))),
    ("Aces2065", |_| Ok(Reading::As(ColorSpace::Aces2065))),
    ("Raw", |_| Ok(Reading::Data)),
];

/// How a step's `color_space` says to read its file.
pub(crate) fn reading_of(params: &Params) -> Result<Reading, ParamError> {
    params.decode("color_space", READINGS)
}

/// The layer names one that the file has, with channels that make RGBA, and the colour space
/// the file states is one mirage converts: validated from the header, before anything runs.
fn check_file(params: &Params) -> Result<(), (&'static str, String)> {
    let (Ok(path), Ok(layer)) = (params.path("path"), params.str("layer")) else { return Ok(()) };
    let located = |param: &'static str| move |e: String| (param, format!("`{}`: {e}", path.display()));
    if mirage_core::io::extension(path) == "exr" {
        mirage_core::exr_input::check_exr_layer(path, layer).map_err(located(if layer.is_empty() { "path" } else { "layer" }))?;
    } else if !layer.is_empty() {
        return Err(("layer", format!("`{}` is not an EXR file: only EXR files have layers", path.display())));
    }
    if reading_of(params).map_err(|e| ("color_space", e.to_string()))? == Reading::FromFile {
        mirage_core::io::file_color_space(path).map_err(located("path"))?;
    }
    Ok(())
}

/// Decodes the file once per execution, on the host, for either backend, resampled to the
/// graph's size (see [`load`]).
pub(crate) fn decode(step: &Step, plan: &Plan) -> Result<RgbaImage, NodeError> {
    let path = step.params.path("path").map_err(|e| NodeError::param(&step.node, e))?;
    let layer = step.params.str("layer").map_err(|e| NodeError::param(&step.node, e))?;
    let reading = reading_of(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let (fit, filter) = fitting_of(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let image = read(&step.node, path, plan, |p, max| mirage_core::io::load_image_as(p, layer, max, reading))?;
    Ok(fit_to(&image, plan.size, fit.unwrap_or(Fit::Distort), filter))
}

/// Decodes the image file at `path` for node `node` within the limits the graph was validated
/// against (validation read the header already: an unsupported kind of file, or one too large
/// to decode, is a located error before anything runs). The file is checked against the read
/// policy again: it may have changed since.
pub(crate) fn load(node: &str, path: &std::path::Path, plan: &Plan) -> Result<RgbaImage, NodeError> {
    read(node, path, plan, mirage_core::io::load_image_within)
}

/// [`load`] for a file of data (a normal or height map): the channels as stored, no transfer
/// function, no alpha arithmetic.
pub(crate) fn load_data(node: &str, path: &std::path::Path, plan: &Plan) -> Result<RgbaImage, NodeError> {
    read(node, path, plan, mirage_core::io::load_data_within)
}

fn read(node: &str, path: &std::path::Path, plan: &Plan, decode: impl FnOnce(&std::path::Path, u64) -> Result<RgbaImage, mirage_core::io::IoError>) -> Result<RgbaImage, NodeError> {
    if let Some(why) = plan.inputs.read.problem(path) {
        return Err(NodeError::user(node, format!("file `{}` {why}", path.display())));
    }
    decode(path, plan.inputs.image_pixels).map_err(|e| NodeError::user(node, e.to_string()))
}
