//! `Shade` on the GPU: one full-screen pass over the four G-buffer inputs; the settings and
//! lights are a uniform block written once at creation.

use super::{MAX_LIGHTS, ShadeSettings};
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, PixelParams, PixelShader, pixel_library, shader_source};
use mirage_graph::{NodeError, Plan, Step};
use mirage_scene::Light;

pub(crate) const SHADER: &str = include_str!("../../../../shaders/shade.wgsl");

/// Mirrors `ShadeLight` in shade.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct LightUniform {
    /// xyz: direction towards the light (directional) or position (point); w: kind.
    a: [f32; 4],
    /// rgb: radiance.
    b: [f32; 4],
}

/// Mirrors `ShadeParams` in shade.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Uniforms {
    light_count: u32,
    _pad: [u32; 3],
    background: [f32; 4],
    eye: [f32; 4],
    lights: [LightUniform; MAX_LIGHTS],
}

const DIRECTIONAL: f32 = 0.0;
const POINT: f32 = 1.0;
const AMBIENT: f32 = 2.0;

pub(crate) fn uniforms(s: &ShadeSettings) -> Uniforms {
    let mut u = Uniforms { light_count: 0, _pad: [0; 3], background: s.background, eye: s.eye.extend(0.0).to_array(), lights: [LightUniform::default(); MAX_LIGHTS] };
    // Unlit shading reads no light, so a scene with more than the block holds is fine there.
    if s.lit() {
        for (slot, light) in u.lights.iter_mut().zip(&s.lights) {
            let r = light.radiance();
            let (a, kind) = match light {
                // Light::incident: the direction towards the light is −direction.
                Light::Directional { direction, .. } => (-*direction, DIRECTIONAL),
                Light::Point { position, .. } => (*position, POINT),
                Light::Ambient { .. } => (glam::Vec3::ZERO, AMBIENT),
            };
            *slot = LightUniform { a: [a.x, a.y, a.z, kind], b: [r.x, r.y, r.z, 0.0] };
        }
        u.light_count = s.lights.len().min(MAX_LIGHTS) as u32;
    }
    u
}

struct ShadeGpu {
    pass: FullscreenPass,
    /// With a moving light, the lights are written for each subframe's time.
    settings: ShadeSettings,
    uniforms: Uniforms,
    /// `shade_model`, the library's override.
    overrides: [(&'static str, f64); 1],
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let settings = ShadeSettings::new(&step.params, plan.scene.as_deref()).map_err(|e| NodeError::param(&step.node, e))?;
    if settings.lit() && settings.lights.len() > MAX_LIGHTS {
        // The scene check rejects this graph; never drop lights silently if it gets here.
        return Err(NodeError::internal(&step.node, format!("{} lights; Lambert shading takes at most {MAX_LIGHTS}", settings.lights.len())));
    }
    let size = std::mem::size_of::<Uniforms>() as u64;
    let overrides = [("shade_model", settings.model as u8 as f64)];
    let pass = FullscreenPass::specialized(gpu, &step.node, &shader_source(SHADER), "fs_shade", 5, size, plan.output_format(step, 0), &Overrides::new(overrides))?;
    Ok(Box::new(ShadeGpu { pass, uniforms: uniforms(&settings), settings, overrides }))
}

impl GpuNode for ShadeGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        // What a model does not read (the compiler leaves it unconnected: unlit shading's
        // positions, normals and material, Lambert's material) the depth view stands in for.
        let depth = pass.input(0)?;
        let inputs = [depth, pass.inputs[1].unwrap_or(depth), pass.inputs[2].unwrap_or(depth), pass.input(3)?, pass.inputs[4].unwrap_or(depth)];
        let target = pass.output(0)?;
        if self.settings.lights_move() {
            self.uniforms = uniforms(&self.settings.at(pass.subframe.time));
        }
        self.pass.draw(pass, bytemuck::bytes_of(&self.uniforms), &inputs, target)
    }

    fn pixel_shader(&self) -> Option<PixelShader> {
        // A fused pass's parameters are written once: moving lights run unfused.
        if self.settings.lights_move() {
            return None;
        }
        Some(PixelShader { library: pixel_library(SHADER, "shade"), function: "shade_pixel", params: Some(PixelParams { name: "shade_params", ty: "ShadeParams", bytes: bytemuck::bytes_of(&self.uniforms).to_vec() }), overrides: self.overrides.to_vec() })
    }
}

#[cfg(test)]
impl crate::uniform_layout::Words for LightUniform {
    fn words() -> Vec<crate::uniform_layout::Word> {
        crate::uniform_layout::rust_layout!(LightUniform { a, b }).words()
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    vec![
        Mirror { source: shader_source(SHADER), wgsl: "ShadeParams", rust: rust_layout!(Uniforms { light_count, _pad, background, eye, lights }) },
        Mirror { source: shader_source(SHADER), wgsl: "ShadeLight", rust: rust_layout!(LightUniform { a, b }) },
        // Gouraud and TransparentPass bind the same block in their own shaders.
        Mirror { source: super::gouraud_gpu::shader(), wgsl: "ShadeParams", rust: rust_layout!(Uniforms { light_count, _pad, background, eye, lights }) },
        Mirror { source: crate::transparent::shader(), wgsl: "ShadeParams", rust: rust_layout!(Uniforms { light_count, _pad, background, eye, lights }) },
    ]
}
