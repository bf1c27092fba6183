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
        let out = &mut *outputs[0];
        // What a model does not read the compiler leaves unconnected: unlit shading reads
        // neither positions, normals nor the material, Lambert's no material.
        if self.0.model.specular() {
            for (((((o, d), p), n), a), m) in out.iter_mut().zip(d).zip(p).zip(n).zip(a).zip(inputs[4]) {
                *o = self.0.shade(*d, *p, *n, *a, *m);
            }
        } else if self.0.lit() {
            for ((((o, d), p), n), a) in out.iter_mut().zip(d).zip(p).zip(n).zip(a) {
                *o = self.0.shade(*d, *p, *n, *a, [0.0; 4]);
            }
        } else {
            for ((o, d), a) in out.iter_mut().zip(d).zip(a) {
                *o = self.0.shade(*d, [0.0; 4], [0.0; 4], *a, [0.0; 4]);
            }
        }
    }
}
