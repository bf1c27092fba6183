use mirage_core::composite::{mix, over};
use mirage_core::{Rgba, SubframeContext};
use mirage_cpu::{CpuNode, PixelKernel, PixelNode};
use mirage_graph::{NodeError, Plan, Step};

struct MixKernel(f32);
struct OverKernel;

pub fn create_mix(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(PixelNode(MixKernel(step.params.float("t").map_err(|e| NodeError::param(&step.node, e))?))))
}

pub fn create_over(_step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(PixelNode(OverKernel)))
}

impl PixelKernel for MixKernel {
    fn row(&self, _y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        for ((o, a), b) in outputs[0].iter_mut().zip(inputs[0]).zip(inputs[1]) {
            *o = mix(*a, *b, self.0);
        }
    }
}

impl PixelKernel for OverKernel {
    fn row(&self, _y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        for ((o, s), d) in outputs[0].iter_mut().zip(inputs[0]).zip(inputs[1]) {
            *o = over(*s, *d);
        }
    }
}
