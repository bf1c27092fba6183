use super::{FogFunction, FogSettings};
use crate::raster::cpu::{DrawScratch, FragmentShader, Hit, Needs, draw};
use crate::raster::Varyings;
use mirage_cpu::raster::Fragment;
use crate::raster::{FrameSetup, RasterJob};
use mirage_core::fog::fog_factor;
use mirage_core::{Rgba, SubframeContext};
use mirage_cpu::{BAND_ROWS, Bands, CpuNode, CpuPass, PixelKernel, PixelNode, store_bands};
use mirage_graph::{NodeError, Plan, Step};

struct FogKernel(FogSettings);

pub fn create_fog(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(PixelNode(FogKernel(FogSettings::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?))))
}

impl PixelKernel for FogKernel {
    fn row(&self, _y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        let (c, d, f) = (inputs[0], inputs[1], inputs[2]);
        for (x, o) in outputs[0].iter_mut().enumerate() {
            *o = self.0.pixel(c[x], d[x], f.get(x).map(|f| f[0]));
        }
    }
}

struct VertexFogCpu {
    job: RasterJob,
    settings: FogFunction,
    scratch: DrawScratch,
}

pub fn create_vertex_fog(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = FogFunction::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    // Single-sampled: VertexFog has no `samples`.
    Ok(Box::new(VertexFogCpu { job: RasterJob::new(step, plan, 1)?, settings, scratch: DrawScratch::default() }))
}

impl CpuNode for VertexFogCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let outputs = std::mem::take(&mut pass.outputs);
        store_bands(outputs, BAND_ROWS, |bands| self.run_bands(pass, bands))
    }

    fn run_bands(&mut self, pass: &mut CpuPass<'_>, bands: &Bands<'_>) -> Result<(), NodeError> {
        let frame = FrameSetup::new(&self.job, pass.subframe);
        let s = self.settings;
        let eye = frame.eye_from_world;
        // f at each vertex from the vertex's own distance; the rasteriser interpolates it.
        let vertex_factor = |v: &crate::raster::Varyings| {
            let p = eye.transform_point3(v.position);
            fog_factor(s.mode, if s.radial { p.length() } else { -p.z })
        };
        let needs = Needs { position: false, normal: false, tangent: false, bitangent: false, uv: false, extra: true };
        draw(&self.job, &frame, &[pass.step.is_live(0)], needs, &[[1.0, 0.0, 0.0, 1.0]], vertex_factor, bands, &FactorShader, &mut self.scratch);
        Ok(())
    }
}

/// The interpolated per-vertex fog factor.
struct FactorShader;

impl FragmentShader<1> for FactorShader {
    #[inline(always)]
    fn shade(&self, _: &Fragment, v: &Varyings, _: &Hit<'_>) -> [Rgba; 1] {
        [[v.extra, 0.0, 0.0, 1.0]]
    }
}
