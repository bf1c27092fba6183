use mirage_core::RgbaImage;
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

/// The input widened to f32 RGBA for bilinear lookups, kept across runs.
struct ShiftCpu(RgbaImage);

pub fn create(_step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(ShiftCpu(RgbaImage::filled(0, 0, [0.0; 4]))))
}

impl CpuNode for ShiftCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        pass.input(0)?.read_into(&mut self.0);
        let input = &self.0;
        let o = pass.subframe.offset;
        par_rows(&mut pass.outputs[0], |y, row| {
            for (x, px) in row.iter_mut().enumerate() {
                *px = super::shifted(input, x as u32, y, [o.x, o.y]);
            }
        });
        Ok(())
    }
}
