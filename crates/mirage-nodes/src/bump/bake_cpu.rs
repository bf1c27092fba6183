use super::bake::BakeSettings;
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

struct BakeCpu(BakeSettings);

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(BakeCpu(BakeSettings::new(step, plan)?)))
}

impl CpuNode for BakeCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let n = pass.outputs[0].size().0;
        par_rows(&mut pass.outputs[0], |y, row| {
            for (x, px) in row.iter_mut().enumerate() {
                *px = self.0.texel(x as u32, y, n);
            }
        });
        Ok(())
    }
}
