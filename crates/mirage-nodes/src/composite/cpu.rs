use mirage_core::composite::{mix, over};
use mirage_cpu::{CpuNode, CpuPass, par_rows_with};
use mirage_graph::{NodeError, Plan, Step};

struct MixCpu(f32);
struct OverCpu;

pub fn create_mix(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(MixCpu(step.params.float("t").map_err(|e| NodeError::param(&step.node, e))?)))
}

pub fn create_over(_step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(OverCpu))
}

impl CpuNode for MixCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let (a, b, t) = (pass.input(0)?, pass.input(1)?, self.0);
        par_rows_with(&mut pass.outputs[0], [a, b], |_, row, [a, b]| {
            for ((o, a), b) in row.iter_mut().zip(a).zip(b) {
                *o = mix(*a, *b, t);
            }
        });
        Ok(())
    }
}

impl CpuNode for OverCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let (src, dst) = (pass.input(0)?, pass.input(1)?);
        par_rows_with(&mut pass.outputs[0], [src, dst], |_, row, [s, d]| {
            for ((o, s), d) in row.iter_mut().zip(s).zip(d) {
                *o = over(*s, *d);
            }
        });
        Ok(())
    }
}
