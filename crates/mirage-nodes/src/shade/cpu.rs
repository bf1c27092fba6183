use super::ShadeSettings;
use mirage_core::{Rgba, SubframeContext};
use mirage_cpu::{CpuNode, PixelKernel, PixelNode};
use mirage_graph::{NodeError, Plan, Step};

struct ShadeKernel(ShadeSettings);

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = ShadeSettings::new(&step.params, plan.scene.as_deref()).map_err(|e| NodeError::param(&step.node, e))?;
    Ok(Box::new(PixelNode(ShadeKernel(settings))))
}

impl PixelKernel for ShadeKernel {
    fn row(&self, _y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        let [d, p, n, a] = [inputs[0], inputs[1], inputs[2], inputs[3]];
        // Unlit shading reads neither positions nor normals: the compiler leaves them unconnected.
        let none = [0.0; 4];
        for (i, o) in outputs[0].iter_mut().enumerate() {
            *o = self.0.shade(d[i], *p.get(i).unwrap_or(&none), *n.get(i).unwrap_or(&none), a[i]);
        }
    }
}
