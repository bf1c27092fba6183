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
    fn row(&self, _y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], ctx: &SubframeContext) {
        let moved;
        let s = if self.0.lights_move() {
            moved = self.0.at(ctx.time);
            &moved
        } else {
            &self.0
        };
        let [d, p, n, a] = [inputs[0], inputs[1], inputs[2], inputs[3]];
        let out = &mut *outputs[0];
        // What a model does not read the compiler leaves unconnected: unlit shading reads
        // neither positions, normals nor the material, Lambert's no material.
        if s.model.specular() {
            for (((((o, d), p), n), a), m) in out.iter_mut().zip(d).zip(p).zip(n).zip(a).zip(inputs[4]) {
                *o = s.shade(*d, *p, *n, *a, *m);
            }
        } else if s.lit() {
            for ((((o, d), p), n), a) in out.iter_mut().zip(d).zip(p).zip(n).zip(a) {
                *o = s.shade(*d, *p, *n, *a, [0.0; 4]);
            }
        } else {
            for ((o, d), a) in out.iter_mut().zip(d).zip(a) {
                *o = s.shade_unlit(*d, *a);
            }
        }
    }

    /// Each pixel from the same pixel of the inputs alone.
    fn reads_position(&self) -> bool {
        false
    }
}
