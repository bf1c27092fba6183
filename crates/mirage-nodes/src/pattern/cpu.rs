use mirage_core::color::premultiply;
use mirage_core::pattern::Pattern;
use mirage_core::{Rgba, SubframeContext};
use mirage_cpu::{CpuNode, PixelKernel, PixelNode};
use mirage_graph::{NodeError, Plan, Step};

struct PatternKernel {
    pattern: Pattern,
    size: (u32, u32),
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let pattern = super::pattern_of(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    Ok(Box::new(PixelNode(PatternKernel { pattern, size: plan.size })))
}

impl PixelKernel for PatternKernel {
    fn row(&self, y: u32, _inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        let (w, h) = self.size;
        // One colour everywhere: computed once (`eval` of a constant ignores the pixel).
        if let Pattern::Constant { .. } = self.pattern {
            return mirage_cpu::fill_texels(outputs[0], premultiply(self.pattern.eval(0, y, w, h)));
        }
        for (x, px) in outputs[0].iter_mut().enumerate() {
            *px = premultiply(self.pattern.eval(x as u32, y, w, h));
        }
    }
}
