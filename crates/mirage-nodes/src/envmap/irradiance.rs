//! `EnvIrradiance`: the diffuse lighting an environment map gives, as a map of its own
//! (mirage_core::envmap::irradiance).

use crate::NodeKind;
use mirage_core::envmap::Layout;
use mirage_graph::param::ParamError;
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, Params, PortPattern, PortType};
use std::sync::Arc;

pub fn irradiance_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "EnvIrradiance",
        "Diffuse lighting by an environment map: a map (in `layout`) whose texel at direction n holds D(n) = (1/π) ∫ L(ω) max(0, n·ω) dω, the radiance a white Lambertian surface of normal n reflects (irradiance / π; `EnvDiffuse` multiplies it by the albedo). Computed each run from a latitude-longitude grid of `env` (2·grid × grid texels, each the mean of samples × samples lookups, as EnvMap bakes) as Σ L_j · Δω_j · max(0, n·ω_j) / π over the grid's texels, ω_j a texel's centre direction and Δω_j = (2π / 2·grid)·(cos θ_top − cos θ_bottom) its exact solid angle; each output texel is D at its centre direction. A constant environment c gives c within the grid's quadrature error (6e-4 at grid 32, falling as the square of the grid's step).",
    )
    .numbers("finite maps give finite values; a NaN or ±∞ texel of the grid spreads to every texel of the result whose hemisphere sees it")
    .input("env", PortPattern::Exactly(PortType::EnvMap), "the environment (an EnvMap, any layout)")
    .output_sized("out", PortType::EnvMap, OutputFormat::FromParam, super::output_size, "the map of D, linear, alpha 1")
    .param(super::layout_param([32, 16, 32]))
    .param(ParamSpec::int("grid", 32, 2, 256, "rows of the latitude-longitude grid the integral is summed over (twice as many columns)"))
    .param(ParamSpec::int("samples", 4, 1, 16, "samples per grid texel side (the grid's box filter)"))
    .param(crate::color_format_param())
    // Each texel sums the grid's 2·grid² texels.
    .work_per_pixel(|p| p.int("grid").map_or(1, |g| (2 * g * g).max(1) as u64));
    NodeKind { spec, cpu: Arc::new(super::irradiance_cpu::create), gpu: Arc::new(super::irradiance_gpu::create) }
}

/// What an EnvIrradiance step computes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct IrradianceSettings {
    pub layout: Layout,
    pub n: u32,
    pub grid: u32,
    pub samples: u32,
}

impl IrradianceSettings {
    pub fn new(params: &Params) -> Result<Self, ParamError> {
        let (layout, n) = super::layout_of(params)?;
        Ok(Self { layout, n, grid: params.int("grid")?.clamp(2, 256) as u32, samples: params.int("samples")?.clamp(1, 16) as u32 })
    }
}
