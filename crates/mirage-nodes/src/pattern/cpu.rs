use mirage_core::color::premultiply;
use mirage_core::pattern::Pattern;
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

struct PatternCpu(Pattern);

pub fn create(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let pattern = super::pattern_of(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    Ok(Box::new(PatternCpu(pattern)))
}

impl CpuNode for PatternCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let out = &mut pass.outputs[0];
        let (w, h) = out.size();
        let pattern = self.0;
        par_rows(out, |y, row| {
            for (x, px) in row.iter_mut().enumerate() {
                *px = premultiply(pattern.eval(x as u32, y, w, h));
            }
        });
        Ok(())
    }
}
