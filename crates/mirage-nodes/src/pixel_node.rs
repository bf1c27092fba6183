//! A per-pixel node from its spec, its parameter struct, its formula and its WGSL pixel
//! function: the CPU kernel, the GPU's standalone pass and its part in fused passes, with no
//! bind-group or fragment-entry code of the node's own.

use crate::NodeKind;
use crate::intern::intern;
use mirage_core::{Rgba, SubframeContext};
use mirage_cpu::{CpuNode, PixelKernel, PixelNode};
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, PixelParams, PixelShader};
use mirage_graph::node_params::NodeParams;
use mirage_graph::{NodeError, NodeSpec, Plan, Step};
use std::sync::Arc;

/// A per-pixel node's WGSL: declarations with its pixel function
/// `fn(px: vec2<i32>, <one vec4<f32> per input>) -> vec4<f32>`, which reads the parameters as
/// `params`, of the struct `Params` that [`NodeParams::wgsl_struct`] declares before it.
#[derive(Clone, Copy, Debug)]
pub struct PixelWgsl {
    pub library: &'static str,
    pub function: &'static str,
}

/// The node kind: `spec` (its ports, `N` inputs and one output, and parameters `P` does not
/// hold) with `P`'s parameters first, declared per-pixel. The CPU computes `formula(params, inputs)` at each pixel (an unconnected
/// input is 0); the GPU runs `wgsl`'s function, alone or inside a fused pass.
pub fn pixel_node<P: NodeParams, const N: usize>(spec: NodeSpec, wgsl: PixelWgsl, formula: fn(&P, [Rgba; N]) -> Rgba) -> NodeKind {
    debug_assert_eq!(spec.inputs.len(), N, "{}: the formula takes {N} inputs", spec.kind);
    // P's parameters first, then those the spec has (the output's `format`).
    let mut spec = spec.per_pixel();
    spec.params.splice(0..0, P::specs());
    let library = intern(&format!("{}{}", P::wgsl_struct("Params"), wgsl.library));
    NodeKind {
        spec,
        cpu: Arc::new(move |step: &Step, _: &Plan| -> Result<Box<dyn CpuNode>, NodeError> { Ok(Box::new(PixelNode(Kernel { params: params::<P>(step)?, formula }))) }),
        gpu: Arc::new(move |step: &Step, plan: &Plan, gpu: &GpuContext| -> Result<Box<dyn GpuNode>, NodeError> {
            let params = params::<P>(step)?;
            let textures: Vec<String> = (0..N).map(|i| format!("mirage_input{i}")).collect();
            let module = format!(
                "{}\n{library}\n{}{}",
                mirage_gpu::COMMON_WGSL,
                mirage_gpu::pixel_pass_bindings("Params", &textures),
                mirage_gpu::pixel_pass_entry("mirage_fragment", wgsl.function, &textures)
            );
            let uniforms = params.uniform_bytes();
            let pass = FullscreenPass::new(gpu, &step.node, &module, "mirage_fragment", N, uniforms.len() as u64, plan.output_format(step, 0))?;
            Ok(Box::new(Pass { pass, uniforms, library, function: wgsl.function }))
        }),
    }
}

fn params<P: NodeParams>(step: &Step) -> Result<P, NodeError> {
    P::from_params(&step.params).map_err(|e| NodeError::param(&step.node, e))
}

struct Kernel<P, const N: usize> {
    params: P,
    formula: fn(&P, [Rgba; N]) -> Rgba,
}

impl<P: NodeParams, const N: usize> PixelKernel for Kernel<P, N> {
    fn row(&self, _: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        for (x, out) in outputs[0].iter_mut().enumerate() {
            *out = (self.formula)(&self.params, std::array::from_fn(|i| inputs[i].get(x).copied().unwrap_or_default()));
        }
    }

    /// The formula sees the pixel's inputs alone.
    fn reads_position(&self) -> bool {
        false
    }
}

struct Pass {
    pass: FullscreenPass,
    uniforms: Vec<u8>,
    library: &'static str,
    function: &'static str,
}

impl GpuNode for Pass {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let inputs = (0..pass.inputs.len()).map(|i| pass.input(i)).collect::<Result<Vec<_>, _>>()?;
        let target = pass.output(0)?;
        self.pass.draw(pass, &self.uniforms, &inputs, target)
    }

    fn pixel_shader(&self) -> Option<PixelShader> {
        Some(PixelShader { library: self.library, function: self.function, params: Some(PixelParams { name: "params", ty: "Params", bytes: self.uniforms.clone() }), overrides: Vec::new() })
    }
}
