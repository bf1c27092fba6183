use super::ShadeSettings;
use mirage_cpu::{CpuNode, CpuPass, par_rows_with};
use mirage_graph::{NodeError, Plan, Step};

struct ShadeCpu(ShadeSettings);

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = ShadeSettings::new(&step.params, plan.scene.as_deref()).map_err(|e| NodeError::param(&step.node, e))?;
    Ok(Box::new(ShadeCpu(settings)))
}

impl CpuNode for ShadeCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let inputs = [pass.input(0)?, pass.input(1)?, pass.input(2)?, pass.input(3)?];
        let s = &self.0;
        par_rows_with(&mut pass.outputs[0], inputs, |_, row, [d, p, n, a]| {
            for (i, o) in row.iter_mut().enumerate() {
                *o = s.shade(d[i], p[i], n[i], a[i]);
            }
        });
        Ok(())
    }
}
