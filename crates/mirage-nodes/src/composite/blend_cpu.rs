use super::blend::BlendSettings;
use mirage_core::blend::blend;
use mirage_core::{Rgba, SubframeContext};
use mirage_cpu::{CpuNode, PixelKernel, PixelNode};
use mirage_graph::{NodeError, Plan, Step};

struct BlendKernel(BlendSettings);

pub fn create(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(PixelNode(BlendKernel(BlendSettings::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?))))
}

impl PixelKernel for BlendKernel {
    fn row(&self, _y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        let BlendSettings { state, unorm } = &self.0;
        for ((o, s), d) in outputs[0].iter_mut().zip(inputs[0]).zip(inputs[1]) {
            *o = blend(*s, *d, state, *unorm);
        }
    }

    /// Each pixel from the same pixel of the inputs alone.
    fn reads_position(&self) -> bool {
        false
    }
}
