//! The `materials` parameter of BumpMap and NormalMap: which surfaces get the detail (a G-buffer
//! pixel's material is its `uv` texel's third channel).

use mirage_graph::{NodeError, ParamSpec, Params, Plan, Step};
use mirage_scene::Scene;

/// At most this many materials can be told apart (the GPU's mask is 64 bits).
pub(crate) const MAX_MATERIALS: usize = 64;

pub(crate) fn materials_param() -> ParamSpec {
    ParamSpec::names("materials", "the materials whose surfaces get the detail; empty: every surface")
}

pub(crate) fn check_materials(params: &Params, scene: Option<&Scene>) -> Result<(), (&'static str, String)> {
    let names = params.names("materials").map_err(|e| ("materials", e.to_string()))?;
    if names.is_empty() {
        return Ok(());
    }
    let Some(scene) = scene else { return Err(("materials", "`materials` names the scene's materials, and the graph has no scene".into())) };
    for name in names {
        let Some(i) = scene.material_index(name) else {
            let all: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
            return Err(("materials", format!("the scene has no material `{name}`; {}", mirage_graph::diagnostic::suggest(name, all))));
        };
        if i >= MAX_MATERIALS {
            return Err(("materials", format!("material `{name}` is the scene's {}th; `materials` can name only the first {MAX_MATERIALS}", i + 1)));
        }
    }
    Ok(())
}

/// The materials that get the detail, as a bit mask (bit i: material index i).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct MaterialMask(pub u64);

impl MaterialMask {
    pub fn new(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        let names = step.params.names("materials").map_err(|e| NodeError::param(&step.node, e))?;
        if names.is_empty() {
            return Ok(Self(u64::MAX));
        }
        let scene = plan.scene.as_deref().ok_or_else(|| NodeError::internal(&step.node, "no scene (validation should have caught this)"))?;
        Ok(Self(names.iter().filter_map(|n| scene.material_index(n)).filter(|&i| i < MAX_MATERIALS).fold(0, |m, i| m | 1 << i)))
    }

    /// Whether the pixel whose `uv` texel's third channel is `material` gets the detail
    /// (mirrored by bump.wgsl's `material_selected`).
    #[inline]
    pub fn selects(self, material: f32) -> bool {
        (0.0..MAX_MATERIALS as f32).contains(&material) && self.0 >> (material as u32) & 1 == 1
    }

    /// The mask as the GPU's two words (low, high).
    pub fn words(self) -> [u32; 2] {
        [self.0 as u32, (self.0 >> 32) as u32]
    }
}
