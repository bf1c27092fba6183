use super::MirrorSettings;
use mirage_core::{Rgba, SubframeContext};
use mirage_cpu::{CpuNode, PixelKernel, PixelNode};
use mirage_graph::{NodeError, Plan, Step};

struct MirrorKernel(MirrorSettings);

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = MirrorSettings::new(&step.params, plan.scene.as_deref()).map_err(|e| NodeError::param(&step.node, e))?;
    Ok(Box::new(PixelNode(MirrorKernel(settings))))
}

impl PixelKernel for MirrorKernel {
    fn row(&self, _y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        let [d, uv, c, r] = [inputs[0], inputs[1], inputs[2], inputs[3]];
        for ((((o, d), uv), c), r) in outputs[0].iter_mut().zip(d).zip(uv).zip(c).zip(r) {
            *o = self.0.pixel(*d, *uv, *c, *r);
        }
    }
}
