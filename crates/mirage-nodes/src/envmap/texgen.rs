//! `SphereTexgen`: OpenGL's classic per-vertex sphere mapping (`GL_SPHERE_MAP` texgen): the
//! sphere-map coordinates computed at each vertex from the eye-space reflection of the view
//! vector and interpolated across triangles, for `EnvReflect(texgen: …)` to look a sphere map up
//! at, against its per-pixel lookup.

use crate::NodeKind;
use crate::raster::cpu::{DrawScratch, FragmentShader, Hit, Needs, draw};
use crate::raster::{FrameSetup, RasterJob, Varyings};
use mirage_core::envmap::layout::sphere_st;
use mirage_core::envmap::reflect;
use mirage_core::{PixelFormat, Rgba};
use mirage_cpu::raster::Fragment;
use mirage_cpu::{BAND_ROWS, Bands, CpuNode, CpuPass, store_bands};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, Plan, PortType, Step};
use std::sync::Arc;

pub fn texgen_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "SphereTexgen",
        "The classic per-vertex sphere mapping (OpenGL's GL_SPHERE_MAP texgen), drawn like a Raster: at each vertex u = the unit eye-space position, n = the unit eye-space normal, r = u − 2(n·u)n, m = 2·sqrt(rx² + ry² + (rz + 1)²), s = rx/m + ½, t = ry/m + ½; s and t interpolated across triangles (perspective-correct). Feed it to EnvReflect's `texgen`. Out: (s, t, 0, 1), 0 where nothing is drawn.",
    )
    .numbers("reads only the scene (finite by validation); at r = (0, 0, −1) (m = 0) s, t = (1, ½), never NaN")
    .writes_rows()
    .output("st", PortType::GBuffer("st"), OutputFormat::Fixed(PixelFormat::Rgba32Float), "the interpolated sphere-map coordinates, and coverage in alpha");
    let spec = crate::raster::per_vertex_scene_params(spec);
    NodeKind { spec, cpu: Arc::new(create), gpu: Arc::new(super::texgen_gpu::create) }
}

/// Sphere-map coordinates of a vertex: its world position and normal seen from `eye_from_world`.
pub(crate) fn vertex_st(eye_from_world: glam::Mat4, v: &Varyings) -> glam::Vec2 {
    let u = eye_from_world.transform_point3(v.position).normalize_or_zero();
    let n = eye_from_world.transform_vector3(v.normal).normalize_or_zero();
    let (s, t) = sphere_st(reflect(u, n));
    glam::Vec2::new(s, t)
}

struct SphereTexgenCpu {
    job: RasterJob,
    scratch: DrawScratch,
}

fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(SphereTexgenCpu { job: RasterJob::new(step, plan, 1)?, scratch: DrawScratch::default() }))
}

impl CpuNode for SphereTexgenCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let outputs = std::mem::take(&mut pass.outputs);
        store_bands(outputs, BAND_ROWS, |bands| self.run_bands(pass, bands))
    }

    fn run_bands(&mut self, pass: &mut CpuPass<'_>, bands: &Bands<'_>) -> Result<(), NodeError> {
        let frame = FrameSetup::new(&self.job, pass.subframe);
        let eye = frame.eye_from_world;
        let needs = Needs { position: false, normal: false, tangent: false, bitangent: false, uv: false, extra: true };
        draw(&self.job, &frame, &[pass.step.is_live(0)], needs, &[[0.0; 4]], |_, v| vertex_st(eye, v).extend(0.0).extend(0.0), bands, &StShader, &mut self.scratch);
        Ok(())
    }
}

/// The interpolated coordinates, covered.
struct StShader;

impl FragmentShader<1> for StShader {
    #[inline(always)]
    fn shade(&self, _: &Fragment, v: &Varyings, _: &Hit<'_>, mut store: impl FnMut(usize, Rgba)) {
        store(0, [v.extra.x, v.extra.y, 0.0, 1.0]);
    }
}
