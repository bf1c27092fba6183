//! `ImageFile`: PNG (8/16-bit, sRGB), OpenEXR or Radiance HDR, resampled to the graph size.

mod cpu;
mod gpu;

use crate::NodeKind;
use mirage_core::RgbaImage;
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Params, Plan, PortType, Step};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "ImageFile",
        "Loads an image file, decoded to linear premultiplied RGBA and resampled (bilinear) to the graph size. PNG and JPEG are taken as sRGB with straight alpha; EXR and HDR as linear. An EXR layer is read as RGBA (a missing R, G or B is 0, a missing A is 1), as grey from Y or from its one channel (Z, a mask); its data window is placed in its display window, transparent black around it.",
    )
    .numbers("the values the file holds (an EXR may hold NaN and ±∞), stored in its format: Rgba32Float as they are, f16 rounded with ±∞ from 65520, 8 bits clamped to [0, 1] with NaN 0")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the decoded image")
    .param(ParamSpec::path("path", "the file, relative to the graph file (.png, .jpg, .exr, .hdr)"))
    .param(ParamSpec::string("layer", Some(""), "an EXR file's layer (`diffuse` for channels `diffuse.R`, …, or a part of that name); \"\" is the channels without a layer name, or the file's only layer"))
    .param(crate::color_format_param())
    .check(check_layer);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// The layer names one that the file has, with channels that make RGBA: validated from the
/// header, before anything runs.
fn check_layer(params: &Params) -> Result<(), (&'static str, String)> {
    let (Ok(path), Ok(layer)) = (params.path("path"), params.str("layer")) else { return Ok(()) };
    if mirage_core::io::extension(path) == "exr" {
        mirage_core::exr_input::check_exr_layer(path, layer).map_err(|e| (if layer.is_empty() { "path" } else { "layer" }, format!("`{}`: {e}", path.display())))
    } else if !layer.is_empty() {
        Err(("layer", format!("`{}` is not an EXR file: only EXR files have layers", path.display())))
    } else {
        Ok(())
    }
}

/// Decodes the file once per execution, on the host, for either backend, resampled to the
/// graph's size (see [`load`]).
pub(crate) fn decode(step: &Step, plan: &Plan) -> Result<RgbaImage, NodeError> {
    let path = step.params.path("path").map_err(|e| NodeError::param(&step.node, e))?;
    let layer = step.params.str("layer").map_err(|e| NodeError::param(&step.node, e))?;
    let image = read(&step.node, path, plan, |p, max| mirage_core::io::load_image_layer_within(p, layer, max))?;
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
