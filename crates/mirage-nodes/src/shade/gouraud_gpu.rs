//! `Gouraud` on the GPU: the objects drawn as Raster draws them (a depth buffer of its own), the
//! colour computed per vertex by shade.wgsl's pixel library in gouraud.wgsl's vertex stage and
//! interpolated by the hardware.

use super::ShadeSettings;
use crate::raster::gpu::{PerVertexDraw, PerVertexShader};
use mirage_gpu::{GpuContext, GpuNode, Overrides, pixel_library, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};

const RASTER: &str = include_str!("../../../../shaders/raster.wgsl");
const GOURAUD: &str = include_str!("../../../../shaders/gouraud.wgsl");

/// raster.wgsl (bindings, vertex layout, helpers), Shade's pixel library, then gouraud.wgsl.
pub(crate) fn shader() -> String {
    shader_source(&[RASTER, pixel_library(super::gpu::SHADER, "shade"), GOURAUD].join("\n"))
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let settings = ShadeSettings::new(&step.params, plan.scene.as_deref()).map_err(|e| NodeError::param(&step.node, e))?;
    let uniforms = super::gpu::uniforms(&settings);
    let shader = PerVertexShader {
        source: shader(),
        vertex: "vs_gouraud",
        fragment: "fs_gouraud",
        format: plan.output_format(step, 0),
        params: Some(bytemuck::bytes_of(&uniforms)),
        overrides: Overrides::new([("shade_model", settings.model as u8 as f64)]),
    };
    let b = settings.background.map(f64::from);
    Ok(Box::new(PerVertexDraw::new(gpu, step, plan, shader, wgpu::Color { r: b[0], g: b[1], b: b[2], a: b[3] })?))
}
