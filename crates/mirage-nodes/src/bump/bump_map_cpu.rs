use super::bump_map::BumpSettings;
use mirage_core::RgbaImage;
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

/// The settings, and the G-buffer widened to f32 RGBA, kept across runs.
struct BumpMapCpu {
    settings: BumpSettings,
    inputs: [RgbaImage; 5],
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(BumpMapCpu { settings: BumpSettings::new(step, plan)?, inputs: std::array::from_fn(|_| RgbaImage::filled(0, 0, [0.0; 4])) }))
}

impl CpuNode for BumpMapCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        for (i, image) in self.inputs.iter_mut().enumerate() {
            pass.input(i)?.read_into(image);
        }
        let (s, [depth, normal, tangent, bitangent, uv]) = (&self.settings, &self.inputs);
        par_rows(&mut pass.outputs[0], |y, row| {
            for (x, px) in row.iter_mut().enumerate() {
                *px = s.pixel(depth.row(y)[x], normal.row(y)[x], tangent.row(y)[x], bitangent.row(y)[x], uv.row(y)[x]);
            }
        });
        Ok(())
    }
}
