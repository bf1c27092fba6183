use super::{FogFunction, FogSettings};
use crate::raster::cpu::draw;
use crate::raster::{FrameSetup, RasterJob};
use mirage_core::fog::fog_factor;
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

struct FogCpu(FogSettings);

pub fn create_fog(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(FogCpu(FogSettings::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?)))
}

impl CpuNode for FogCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let (color, depth, factor) = (pass.input(0)?, pass.input(1)?, pass.inputs[2]);
        let s = self.0;
        let w = color.width() as usize;
        par_rows(&mut pass.outputs[0], |y, row| {
            let start = y as usize * w;
            let (c, d) = (&color.pixels()[start..start + w], &depth.pixels()[start..start + w]);
            let f = factor.map(|f| &f.pixels()[start..start + w]);
            for (x, o) in row.iter_mut().enumerate() {
                *o = s.pixel(c[x], d[x], f.map(|f| f[x][0]));
            }
        });
        Ok(())
    }
}

struct VertexFogCpu {
    job: RasterJob,
    settings: FogFunction,
}

pub fn create_vertex_fog(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = FogFunction::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    // Single-sampled: VertexFog has no `samples`.
    Ok(Box::new(VertexFogCpu { job: RasterJob::new(step, plan, 1)?, settings }))
}

impl CpuNode for VertexFogCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let frame = FrameSetup::new(&self.job, pass.subframe);
        let s = self.settings;
        let eye = frame.eye_from_world;
        // f at each vertex from the vertex's own distance; the rasteriser interpolates it.
        let vertex_factor = |v: &crate::raster::Varyings| {
            let p = eye.transform_point3(v.position);
            fog_factor(s.mode, if s.radial { p.length() } else { -p.z })
        };
        draw(&self.job, &frame, pass.outputs, &[[1.0, 0.0, 0.0, 1.0]], vertex_factor, |_, v, _| [[v.extra, 0.0, 0.0, 1.0]]);
        Ok(())
    }
}
