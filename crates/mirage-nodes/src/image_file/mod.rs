//! `ImageFile`: PNG (8/16-bit, sRGB), OpenEXR or Radiance HDR, resampled to the graph size.

mod cpu;
mod gpu;

use crate::NodeKind;
use mirage_core::RgbaImage;
use mirage_core::color_space::ColorSpace;
use mirage_core::io::Reading;
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Params, Plan, PortType, Step, VariantSpec};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "ImageFile",
        "Loads an image file, decoded to linear Rec. 709 premultiplied RGBA and resampled (bilinear) to the graph size. Its colour space is the file's own (`color_space: Auto`: an EXR's chromaticities, a PNG's sRGB, gAMA and cHRM chunks; PNG and JPEG are otherwise sRGB, EXR and HDR linear Rec. 709) or the one `color_space` names; PNG and JPEG hold straight alpha, EXR premultiplied. An EXR layer is read as RGBA (a missing R, G or B is 0, a missing A is 1), as grey from Y or from its one channel (Z, a mask); its data window is placed in its display window, transparent black around it.",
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
    .param(crate::color_format_param())
    .check(check_file);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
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
    let image = read(&step.node, path, plan, |p, max| mirage_core::io::load_image_as(p, layer, max, reading))?;
    Ok(image.resized(plan.size.0, plan.size.1))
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
