//! `ImageFile`: PNG (8/16-bit, sRGB), OpenEXR or Radiance HDR, resampled to the graph size.

mod cpu;
mod gpu;

use crate::NodeKind;
use mirage_core::RgbaImage;
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Plan, PortType, Step};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "ImageFile",
        "Loads an image file, decoded to linear premultiplied RGBA and resampled (bilinear) to the graph size. PNG is taken as sRGB with straight alpha; EXR and HDR as linear.",
    )
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the decoded image")
    .param(ParamSpec::path("path", "the file, relative to the graph file (.png, .exr, .hdr)"))
    .param(crate::color_format_param())
    .check(check);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// `check` reads the file's header: an unsupported kind of file, or one too large to decode, is
/// a located error before anything runs (not a failure in `run`).
fn check(params: &mirage_graph::Params) -> Result<(), (&'static str, String)> {
    let path = params.path("path").map_err(|e| ("path", e.to_string()))?;
    mirage_core::io::probe_image(path).map(drop).map_err(|e| ("path", e.to_string()))
}

/// Decodes the file once per execution, on the host, for either backend.
pub(crate) fn decode(step: &Step, plan: &Plan) -> Result<RgbaImage, NodeError> {
    let path = step.params.path("path").map_err(|e| NodeError::param(&step.node, e))?;
    let image = mirage_core::io::load_image(path).map_err(|e| NodeError::user(&step.node, e.to_string()))?;
    Ok(image.resized(plan.size.0, plan.size.1))
}
