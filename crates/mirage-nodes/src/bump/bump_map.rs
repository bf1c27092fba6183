//! `BumpMap`: the G-buffer's normals tilted by a height field through the lecture's bump formula.

use super::height::{HeightSource, check_height, height_param};
use super::surfaces::{MaterialMask, check_materials, materials_param};
use crate::NodeKind;
use glam::Vec3;
use mirage_core::Rgba;
use mirage_core::bump::bump_normal;
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Plan, PortPattern, PortType, Step};
use std::sync::Arc;

pub fn bump_map_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "BumpMap",
        "Bump mapping (Blinn 1978, as the lecture derives it): the G-buffer's normal N tilted as if the surface were displaced to P' = P + b·N, N' = normalize(|P_u × P_v|·N + σ·(b_u (N × P_v) + b_v (P_u × N))), σ = sign(N · (P_u × P_v)), with P_u, P_v the Raster's `tangent` and `bitangent` (world ∂P/∂u and ∂P/∂v with their lengths, so the result does not depend on how the uv parametrisation is scaled; σ turns the result to N's side whichever way the uvs wind) and b = scale · h(u, v) in world units, b_u and b_v analytic for a procedural height. The terms b·N_u and b·N_v of the exact normal P'_u × P'_v are dropped: exact on a plane, off by O(scale²) on a curved surface (the bump itself tilts by O(scale)). Where P_u × P_v = 0 (a sphere's poles, a mesh without uvs) the normal is kept. Pixels no object covers, and those of materials `materials` does not name, keep the input normal.",
    )
    .numbers("the output normal is unit, or the input normal where the frame is degenerate or the result zero or not finite (a height file's NaN or ±∞, an absurd scale)")
    .bundle(
        "gbuffer",
        &[
            ("depth", PortPattern::Exactly(PortType::Depth)),
            ("normal", PortPattern::Exactly(PortType::GBuffer("normal"))),
            ("tangent", PortPattern::Exactly(PortType::GBuffer("tangent"))),
            ("bitangent", PortPattern::Exactly(PortType::GBuffer("bitangent"))),
            ("uv", PortPattern::Exactly(PortType::GBuffer("uv"))),
        ],
        "a Raster node",
    )
    .output("normal", PortType::GBuffer("normal"), OutputFormat::FromParam, "the bump-mapped unit world normal, a: the input normal's")
    .param(height_param())
    .param(ParamSpec::float("scale", 0.02, -1e3, 1e3, "world units of displacement per unit of height (b = scale · h; negative: dents)"))
    .param(materials_param())
    .param(crate::color_format_param())
    .check(check_height)
    .scene_check(check_materials)
    // Of depth the coverage; of the frame xyz; of uv (u, v) and the material.
    .reads_channels_by(|_, input| match input {
        "depth" => 0b1000,
        "tangent" | "bitangent" => 0b0111,
        "uv" => 0b0111,
        _ => 0b1111,
    });
    NodeKind { spec, cpu: Arc::new(super::bump_map_cpu::create), gpu: Arc::new(super::bump_map_gpu::create) }
}

/// What a BumpMap step computes, for both backends.
pub(crate) struct BumpSettings {
    pub source: HeightSource,
    pub scale: f32,
    pub materials: MaterialMask,
}

impl BumpSettings {
    pub fn new(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        let scale = step.params.float("scale").map_err(|e| NodeError::param(&step.node, e))?;
        Ok(Self { source: HeightSource::new(step, plan)?, scale, materials: MaterialMask::new(step, plan)? })
    }

    /// One pixel (bump_map.wgsl mirrors it).
    #[inline]
    pub fn pixel(&self, depth: Rgba, normal: Rgba, tangent: Rgba, bitangent: Rgba, uv: Rgba) -> Rgba {
        if !(depth[3].clamp(0.0, 1.0) > 0.0) || !self.materials.selects(uv[2]) {
            return normal;
        }
        let v3 = |p: Rgba| Vec3::new(p[0], p[1], p[2]);
        let n = v3(normal).normalize_or_zero();
        let h = self.source.sample(uv[0], uv[1]);
        let m = bump_normal(n, v3(tangent), v3(bitangent), h.du * self.scale, h.dv * self.scale);
        [m.x, m.y, m.z, normal[3]]
    }
}
