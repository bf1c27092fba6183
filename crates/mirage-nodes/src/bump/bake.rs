//! `BakeNormalMap`: a height field baked into a tangent-space normal map.

use super::height::{HeightSource, check_height, height_param};
use super::normal_map::{green_of, green_param};
use crate::NodeKind;
use mirage_core::Rgba;
use mirage_core::normal_map::{Green, encode, from_height};
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Params, Plan, PortType, Step, VariantSpec};
use std::sync::Arc;

pub fn bake_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "BakeNormalMap",
        "Bakes a height field into a tangent-space normal map, as a baker does from the displaced geometry itself: texel (x, y) of the n × n map lies at (u, v) = ((x + 0.5)/n, (y + 0.5)/n) and holds rgb = t·0.5 + 0.5, alpha 1, with t the exact normal of the displaced surface P' = P + b·N (b = scale · h in world units; the b·N_u, b·N_v terms bump mapping drops included) in the `surface`'s tangent frame: t = normalize(−b_u / (s·|P_u|), ±b_v / (s·|P_v|), 1) (+ for green up), s = 1 + κ·b, for a Plane (|P_u|, |P_v| its size, κ = 0) or a Sphere as the Sphere mesh parametrises it (|P_u| = 2πr·sin πv, |P_v| = πr, κ = 1/r). Read back through NormalMap on that surface it is the displaced surface's normal; on a plane the same as BumpMap's; on another surface it is the bump of the one it was made for. Rgba8Unorm stores each channel to 1/510; written as a graph output the map is data (no sRGB encoding: png16 keeps 16 bits).",
    )
    .numbers("finite parameters give finite texels in [0, 1]; a height file's NaN or ±∞ make the flat texel (0.5, 0.5, 1)")
    .output_sized("out", PortType::GBuffer("normal_map"), OutputFormat::FromParam, |p| p.int("resolution").map_or((1, 1), |n| (n as u32, n as u32)), "the normal map (tangent space, encoded)")
    .param(height_param())
    .param(ParamSpec::float("scale", 0.02, -1e3, 1e3, "world units of displacement per unit of height (b = scale · h)"))
    .param(ParamSpec::choice(
        "surface",
        "Plane",
        vec![
            VariantSpec::with(
                "Plane",
                "a flat surface with orthogonal ∂P/∂u and ∂P/∂v of these lengths (a Plane of this size)",
                vec![ParamSpec::float("size_u", 1.0, 1e-6, 1e6, "|∂P/∂u|: a Plane's size along x"), ParamSpec::float("size_v", 1.0, 1e-6, 1e6, "|∂P/∂v|: a Plane's size along z")],
            ),
            VariantSpec::with("Sphere", "a Sphere mesh of this radius", vec![ParamSpec::float("radius", 1.0, 1e-6, 1e6, "")]),
        ],
        "the surface the map is made for",
    ))
    .param(green_param())
    .param(ParamSpec::int("resolution", 256, 1, 8192, "the map's side in texels"))
    .param(crate::color_format_param())
    .check(check_height);
    NodeKind { spec, cpu: Arc::new(super::bake_cpu::create), gpu: Arc::new(super::bake_gpu::create) }
}

/// The surface a map is baked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Surface {
    Plane { size: [f32; 2] },
    Sphere { radius: f32 },
}

impl Surface {
    /// |P_u|, |P_v| at (u, v) and the curvature κ (bake_normal_map.wgsl's `bake_frame`).
    #[inline]
    pub fn frame(self, v: f32) -> ([f32; 2], f32) {
        match self {
            Surface::Plane { size } => (size, 0.0),
            Surface::Sphere { radius } => {
                let pi = std::f32::consts::PI;
                ([2.0 * pi * radius * (pi * v).sin(), pi * radius], 1.0 / radius)
            }
        }
    }
}

const SURFACES: &Variants<Surface> = &[
    ("Plane", |f| Ok(Surface::Plane { size: [f.float("size_u")?, f.float("size_v")?] })),
    ("Sphere", |f| Ok(Surface::Sphere { radius: f.float("radius")? })),
];

pub(crate) fn surface_of(params: &Params) -> Result<Surface, ParamError> {
    params.decode("surface", SURFACES)
}

/// What a BakeNormalMap step computes, for both backends.
pub(crate) struct BakeSettings {
    pub source: HeightSource,
    pub scale: f32,
    pub surface: Surface,
    pub green: Green,
}

impl BakeSettings {
    pub fn new(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        let p: &Params = &step.params;
        let param = |e| NodeError::param(&step.node, e);
        Ok(Self {
            source: HeightSource::new(step, plan)?,
            scale: p.float("scale").map_err(param)?,
            surface: surface_of(p).map_err(param)?,
            green: green_of(p).map_err(param)?,
        })
    }

    /// Texel (x, y) of an n × n map (bake_normal_map.wgsl mirrors it).
    #[inline]
    pub fn texel(&self, x: u32, y: u32, n: u32) -> Rgba {
        let (u, v) = ((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
        let h = self.source.sample(u, v);
        let (size, curvature) = self.surface.frame(v);
        encode(from_height(h.h * self.scale, h.du * self.scale, h.dv * self.scale, size, curvature, self.green))
    }
}
