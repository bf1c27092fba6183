use super::{Source, layout_of};
use mirage_core::envmap::bake::bake;
use mirage_core::RgbaImage;
use mirage_cpu::{CpuNode, CpuPass};
use mirage_graph::{NodeError, Plan, Step};

/// The baked map, made once per execution; each run stores it in the output's format.
struct EnvMapCpu(RgbaImage);

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let (layout, n) = layout_of(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let samples = step.params.int("samples").map_err(|e| NodeError::param(&step.node, e))?;
    let source = Source::new(step, plan)?;
    Ok(Box::new(EnvMapCpu(bake(|d| source.radiance(d), layout, n, samples.clamp(1, 16) as u32))))
}

impl CpuNode for EnvMapCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        pass.outputs[0].write(0, self.0.pixels());
        Ok(())
    }
}
