use super::{FogFunction, FogSettings};
use crate::raster::cpu::{DrawScratch, FragmentShader, Hit, Needs, draw};
use crate::raster::Varyings;
use mirage_cpu::raster::Fragment;
use crate::raster::{FrameSetup, RasterJob};
use mirage_core::fog::{FogMode, fog_factor};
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
        let out = &mut *outputs[0];
        if !f.is_empty() {
            for (((o, c), d), f) in out.iter_mut().zip(c).zip(d).zip(f) {
                *o = self.0.pixel(*c, *d, Some(f[0]));
            }
            return;
        }
        // One loop per kind of fog function, each with its kind known.
        match self.0.function.mode {
            mode @ FogMode::Linear { .. } => self.computed(mode, c, d, out),
            mode @ FogMode::Exp { .. } => self.computed(mode, c, d, out),
            mode @ FogMode::Exp2 { .. } => self.computed(mode, c, d, out),
        }
    }

    /// Each pixel from the same pixel of the inputs alone.
    fn reads_position(&self) -> bool {
        false
    }
}

impl FogKernel {
    /// Fogs a row by the factor `mode` gives. Neighbours often measure the same distance to the
    /// bit (a floor's row is at one eye z, give or take rounding): the last distance's factor is
    /// kept, and an equal one reuses it instead of calling `exp` again (the same bits).
    #[inline(always)]
    fn computed(&self, mode: FogMode, color: &[Rgba], depth: &[Rgba], out: &mut [Rgba]) {
        let factor = |distance: f32| fog_factor(mode, distance);
        let mut last = (u32::MAX, factor(f32::from_bits(u32::MAX)));
        for ((o, c), d) in out.iter_mut().zip(color).zip(depth) {
            let distance = self.0.distance(*d);
            if distance.to_bits() != last.0 {
                last = (distance.to_bits(), factor(distance));
            }
            *o = self.0.pixel_in(mode, *c, *d, Some(last.1));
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
        let vertex_factor = |_, v: &crate::raster::Varyings| {
            let p = eye.transform_point3(v.position);
            glam::Vec4::new(fog_factor(s.mode, if s.radial { p.length() } else { -p.z }), 0.0, 0.0, 0.0)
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
    fn shade(&self, _: &Fragment, v: &Varyings, _: &Hit<'_>, mut store: impl FnMut(usize, Rgba)) {
        store(0, [v.extra.x, 0.0, 0.0, 1.0]);
    }
}
