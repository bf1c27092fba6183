use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

struct ShiftCpu;

pub fn create(_step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(ShiftCpu))
}

impl CpuNode for ShiftCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let input = pass.input(0)?;
        let o = pass.subframe.offset;
        par_rows(&mut pass.outputs[0], |y, row| {
            for (x, px) in row.iter_mut().enumerate() {
                *px = super::shifted(input, x as u32, y, [o.x, o.y]);
            }
        });
        Ok(())
    }
}
