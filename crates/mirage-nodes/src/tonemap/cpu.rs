use mirage_core::color::unpremultiply;
use mirage_core::tonemap::{ToneCurve, tonemap};
use mirage_core::{Rgba, SubframeContext};
use mirage_cpu::{CpuNode, PixelKernel, PixelNode};
use mirage_graph::{NodeError, Plan, Step};

struct TonemapKernel(f32, ToneCurve);

pub fn create(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let (scale, curve) = super::settings(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    Ok(Box::new(PixelNode(TonemapKernel(scale, curve))))
}

impl PixelKernel for TonemapKernel {
    fn row(&self, _y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        for (o, s) in outputs[0].iter_mut().zip(inputs[0]) {
            *o = tonemap(unpremultiply(*s), self.0, self.1, true);
        }
    }

    /// Each pixel from the same pixel of the inputs alone.
    fn reads_position(&self) -> bool {
        false
    }
}
