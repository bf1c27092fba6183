//! `Gouraud`: the classic fixed-function lighting, Shade's formula evaluated at each vertex and
//! the colours interpolated across triangles, for comparison with per-pixel shading.

use super::ShadeSettings;
use crate::NodeKind;
use crate::raster::cpu::{DrawScratch, FragmentShader, Hit, Needs, draw};
use crate::raster::{FrameSetup, RasterJob, Varyings};
use mirage_core::Rgba;
use mirage_cpu::raster::Fragment;
use mirage_cpu::{BAND_ROWS, Bands, CpuNode, CpuPass, store_bands};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Plan, PortType, Step};
use std::sync::Arc;

pub fn gouraud_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "Gouraud",
        "Gouraud shading, drawn like a Raster: Shade's formula for `model` (see Shade) evaluated at each vertex, with the vertex's world position and unit normal, the material's base colour × alpha × opacity as the albedo (textures are not applied) and its specular and shininess, the eye at the camera's position; the colours interpolated across triangles (perspective-correct). Pixels no object covers get `background` (straight alpha).",
    )
    .numbers("reads only the scene (finite by validation); Shade's numeric rules at each vertex")
    .writes_rows()
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the interpolated lit colour, premultiplied")
    .param(super::model_param())
    .param(ParamSpec::color("background", [0.0, 0.0, 0.0, 0.0], "colour where nothing is drawn"))
    .param(crate::color_format_param());
    let spec = crate::raster::per_vertex_scene_params(spec).scene_check(|params, scene| {
        crate::raster::check_per_vertex_scene(params, scene)?;
        super::check_scene(params, scene)?;
        // Its lights are one uniform block for every vertex of every subframe.
        match scene.and_then(|s| s.lights.iter().find(|l| l.moves())) {
            Some(_) => Err(("model", "the scene has a moving light, which Gouraud does not follow: light it with Shade".into())),
            None => Ok(()),
        }
    });
    NodeKind { spec, cpu: Arc::new(create), gpu: Arc::new(super::gouraud_gpu::create) }
}

/// The vertex's colour: Shade's formula at a fully covered texel with the vertex's position and
/// normal and the object's material (gouraud.wgsl mirrors it).
pub(crate) fn vertex_color(settings: &ShadeSettings, job: &RasterJob, object: usize, v: &Varyings) -> Rgba {
    let Some(m) = job.scene.material_of(&job.scene.objects[object]) else { return [0.0; 4] };
    let k = m.base_color.w * m.opacity;
    let c = m.base_color;
    // As Raster's `texel` stores albedo with an untextured material (the texture's 1 included).
    let albedo = [c.x * 1.0 * k, c.y * 1.0 * k, c.z * 1.0 * k, k * 1.0];
    let p = v.position;
    let n = v.normal;
    settings.shade([0.0, 0.0, 0.0, 1.0], [p.x, p.y, p.z, 1.0], [n.x, n.y, n.z, 1.0], albedo, [m.specular.x, m.specular.y, m.specular.z, m.shininess])
}

struct GouraudCpu {
    job: RasterJob,
    settings: ShadeSettings,
    scratch: DrawScratch,
}

fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = ShadeSettings::new(&step.params, plan.scene.as_deref()).map_err(|e| NodeError::param(&step.node, e))?;
    Ok(Box::new(GouraudCpu { job: RasterJob::new(step, plan, 1)?, settings, scratch: DrawScratch::default() }))
}

impl CpuNode for GouraudCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let outputs = std::mem::take(&mut pass.outputs);
        store_bands(outputs, BAND_ROWS, |bands| self.run_bands(pass, bands))
    }

    fn run_bands(&mut self, pass: &mut CpuPass<'_>, bands: &Bands<'_>) -> Result<(), NodeError> {
        let frame = FrameSetup::new(&self.job, pass.subframe);
        let needs = Needs { position: false, normal: false, tangent: false, bitangent: false, uv: false, extra: true };
        let (settings, job) = (&self.settings, &self.job);
        let color = |object: usize, v: &Varyings| glam::Vec4::from_array(vertex_color(settings, job, object, v));
        draw(job, &frame, &[pass.step.is_live(0)], needs, &[settings.background], color, bands, &ColorShader, &mut self.scratch);
        Ok(())
    }
}

/// The interpolated per-vertex colour.
struct ColorShader;

impl FragmentShader<1> for ColorShader {
    #[inline(always)]
    fn shade(&self, _: &Fragment, v: &Varyings, _: &Hit<'_>, mut store: impl FnMut(usize, Rgba)) {
        store(0, v.extra.to_array());
    }
}
