//! `EnvDiffuse`: the G-buffer's surfaces lit by an environment's diffuse lighting (an
//! `EnvIrradiance` map), looked up along each surface's normal.

use crate::NodeKind;
use glam::Vec3;
use mirage_core::Rgba;
use mirage_core::envmap::irradiance::lit_diffuse;
use mirage_core::envmap::{EnvImage, Layout};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, PortPattern, PortType, Step, Plan};
use std::sync::Arc;

pub fn diffuse_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "EnvDiffuse",
        "Diffuse lighting by an environment: out = color + albedo · D(n) in RGB (alpha: color's, or the albedo's without `color`), with n the unit world normal and D the `irradiance` map (an EnvIrradiance: D(n) = (1/π) ∫ L(ω) max(0, n·ω) dω) looked up bilinearly along n in the map's own convention (world space in every layout). Pixels no object covers keep `color` (transparent black without it). The lecture's CG object in a real scene is lit by the same probe it reflects: EnvDiffuse, then EnvReflect over it.",
    )
    .numbers("finite inputs give finite results; a zero normal looks up nothing (D = 0: the colour alone)")
    .bundle(
        "gbuffer",
        &[
            ("depth", PortPattern::Exactly(PortType::Depth)),
            ("normal", PortPattern::Exactly(PortType::GBuffer("normal"))),
            ("albedo", PortPattern::COLOR),
        ],
        "a Raster node",
    )
    .input("irradiance", PortPattern::Exactly(PortType::EnvMap), "the diffuse lighting: an EnvIrradiance")
    .optional_input("color", PortPattern::COLOR, "light the surfaces already have (a Shade), added to")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "lit colour, premultiplied")
    .param(crate::color_format_param())
    // Of depth only the coverage; of normals xyz.
    .reads_channels_by(|_, input| match input {
        "depth" => 0b1000,
        "normal" => 0b0111,
        _ => 0b1111,
    });
    NodeKind { spec, cpu: Arc::new(super::diffuse_cpu::create), gpu: Arc::new(super::diffuse_gpu::create) }
}

/// What an EnvDiffuse step computes, for both backends.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DiffuseSettings {
    /// The irradiance map's layout, from its shape.
    pub layout: Layout,
    /// Whether `color` is connected.
    pub has_color: bool,
}

impl DiffuseSettings {
    pub fn new(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        let size = step.inputs[3].map(|r| plan.resources[r].size).ok_or_else(|| NodeError::internal(&step.node, "`irradiance` is not connected"))?;
        let layout = Layout::of_size(size.0, size.1).ok_or_else(|| NodeError::user(&step.node, format!("`irradiance` is {}×{}, which is no environment map's shape", size.0, size.1)))?;
        Ok(Self { layout, has_color: step.inputs[4].is_some() })
    }

    /// One pixel (env_diffuse.wgsl mirrors it).
    pub fn pixel(&self, depth: Rgba, normal: Rgba, albedo: Rgba, color: Rgba, irradiance: &EnvImage) -> Rgba {
        let color = if self.has_color { color } else { [0.0, 0.0, 0.0, albedo[3]] };
        if !(depth[3].clamp(0.0, 1.0) > 0.0) {
            return if self.has_color { color } else { [0.0; 4] };
        }
        let n = Vec3::new(normal[0], normal[1], normal[2]).normalize_or_zero();
        lit_diffuse(color, albedo, irradiance.lookup(n))
    }
}
