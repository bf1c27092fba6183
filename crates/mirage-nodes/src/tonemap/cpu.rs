use mirage_core::color::unpremultiply;
use mirage_core::tonemap::{ToneCurve, tonemap};
use mirage_cpu::{CpuNode, CpuPass, par_rows_with};
use mirage_graph::{NodeError, Plan, Step};

struct TonemapCpu(f32, ToneCurve);

pub fn create(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let (scale, curve) = super::settings(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    Ok(Box::new(TonemapCpu(scale, curve)))
}

impl CpuNode for TonemapCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let (scale, curve, input) = (self.0, self.1, pass.input(0)?);
        par_rows_with(&mut pass.outputs[0], [input], |_, row, [src]| {
            for (o, s) in row.iter_mut().zip(src) {
                *o = tonemap(unpremultiply(*s), scale, curve, true);
            }
        });
        Ok(())
    }
}
